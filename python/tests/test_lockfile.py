"""The extension is its own Cargo workspace with its own lockfile: every crate it shares with
the root workspace must be locked at the same version, or the CLI and the package could compute
different numbers (the parity tests would then fail less clearly)."""

import tomllib
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FIX = (
    "to sync: cp Cargo.lock python/rust/Cargo.lock && "
    "cargo metadata --format-version 1 --manifest-path python/rust/Cargo.toml > /dev/null"
)


def versions(path):
    out = defaultdict(set)
    for p in tomllib.loads(path.read_text())["package"]:
        out[p["name"]].add(p["version"])
    return out


def test_shared_crates_are_locked_at_the_root_versions():
    root, ours = ROOT / "Cargo.lock", ROOT / "python" / "rust" / "Cargo.lock"
    if not root.exists():
        pytest.skip("no root Cargo.lock")
    r, o = versions(root), versions(ours)
    differ = {n: (sorted(r[n]), sorted(o[n])) for n in r.keys() & o.keys() if not o[n] <= r[n]}
    assert not differ, f"crates locked at other versions than in the root Cargo.lock: {differ}; {FIX}"
