"""Shared fixtures: the CLI binary the Python results are compared with."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _find_cli():
    env = os.environ.get("WMR_BIN")
    if env:
        return Path(env), True
    for p in (REPO / "target" / "release" / "wmr", REPO / "target" / "debug" / "wmr"):
        if p.exists():
            return p, False
    w = shutil.which("wmr")
    return (Path(w), False) if w else (None, False)


@pytest.fixture(scope="session")
def wmr_bin():
    """The `wmr` CLI: $WMR_BIN (must exist when set), else the repository's target/, else PATH."""
    path, required = _find_cli()
    if path is None or not path.exists():
        if required:
            pytest.fail(f"WMR_BIN={os.environ['WMR_BIN']} does not exist")
        pytest.skip("no wmr CLI binary (build it with `cargo build --release -p wmr-cli` or set WMR_BIN)")
    return path


@pytest.fixture
def cli(wmr_bin, tmp_path):
    """Run the CLI in a temporary folder: cli("show", "paper") -> CompletedProcess (text)."""

    def run(*args, check=None):
        p = subprocess.run([str(wmr_bin), *map(str, args)], cwd=tmp_path, capture_output=True, text=True)
        if check is not None:
            assert p.returncode == check, f"exit {p.returncode}\nstdout:\n{p.stdout}\nstderr:\n{p.stderr}"
        return p

    return run
