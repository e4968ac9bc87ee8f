#!/usr/bin/env bash
# Issue 11's CI check: `wmr sweep sweeps/ci-clutter.toml` (50 random worlds at density 0.25,
# mixed shapes, 1.5 N m per wheel, the enhanced law) must have 0 collisions, 0 avoidance
# violations, 0 diverged and 0 invalid episodes. Prints the aggregate line and exits non-zero
# otherwise.
#
#   scripts/clutter-check.sh [WMR_BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
wmr="${1:-${CARGO_TARGET_DIR:-$PWD/target}/release/wmr}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
"$wmr" sweep sweeps/ci-clutter.toml --out "$out/sweep" >/dev/null
python3 - "$out/sweep/aggregate.json" <<'PY'
import json, sys
agg = json.load(open(sys.argv[1]))
rows = agg["laws"] if isinstance(agg, dict) and "laws" in agg else agg
bad = []
for r in rows:
    line = {k: r.get(k) for k in ("law", "episodes", "invalid", "success_rate", "collisions", "avoidance_violations", "diverged")}
    print("clutter-check:", json.dumps(line))
    for k in ("collisions", "avoidance_violations", "diverged", "invalid"):
        if r.get(k, 0) != 0:
            bad.append(f"{r.get('law')}: {k} = {r.get(k)}")
    if r.get("episodes") != 50:
        bad.append(f"{r.get('law')}: {r.get('episodes')} episodes, expected 50")
if not rows:
    bad.append("no laws in aggregate.json")
if bad:
    print("clutter-check: FAILED: " + "; ".join(bad), file=sys.stderr)
    sys.exit(1)
print("clutter-check: ok")
PY
