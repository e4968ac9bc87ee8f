"""The example reproduces Table I and Fig. 5."""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "table1_fig5.py"


def test_table1_fig5_example(tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, str(EXAMPLE), "--out", str(tmp_path)], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    assert "| This paper (wmr, `paper`) | 0.400 | 0.400 | 3.14 |" in p.stdout
    assert "| PD (wmr, `pd`) |" in p.stdout
    if importlib.util.find_spec("matplotlib") is None:
        assert "skipping Fig. 5" in p.stdout
    else:
        png = tmp_path / "fig5_path.png"
        assert png.stat().st_size > 10_000 and (tmp_path / "fig5_path.svg").exists()
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
