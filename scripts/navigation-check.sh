#!/usr/bin/env bash
# Issue 21's CI check of the navigation benchmark's machinery: `wmr sweep sweeps/ci-narrow.toml`
# (20 generated narrow worlds, a Jackal-sized robot seeing only through its lidar, `enhanced`
# and `dwa`). It checks what must hold whatever the laws achieve: every episode valid (each world
# was generated with a way through, and its narrowest gap is reported and wider than the
# robot), the benchmark's columns and aggregates present and consistent (rates adding up to at
# most 1, scores within [0, 0.5], a score only for a success), and the worst episode replayable
# (`wmr sweep --episode`, whose summary gives the sweep's own outcome). How well the laws do is
# measured by sweeps/narrow.toml (docs/navigation-benchmark.md), not here.
#
#   scripts/navigation-check.sh [WMR_BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
wmr="${1:-${CARGO_TARGET_DIR:-$PWD/target}/release/wmr}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
"$wmr" sweep sweeps/ci-narrow.toml --out "$out/sweep" >/dev/null
python3 - "$out/sweep" <<'PY' > "$out/replay"
import csv, json, sys
folder = sys.argv[1]
agg = json.load(open(f"{folder}/aggregate.json"))
rows = list(csv.DictReader(open(f"{folder}/episodes.csv")))
bad = []
for law in agg["laws"]:
    n = law.get("navigation")
    name = law["law"]
    if n is None:
        bad.append(f"{name}: no navigation aggregate")
        continue
    line = {k: n[k] for k in ("valid", "success_rate", "collision_rate", "timeout_rate", "mean_score", "mean_time_to_goal")}
    print("navigation-check:", name, json.dumps(line), file=sys.stderr)
    if n["valid"] != 20 or law["invalid"] != 0:
        bad.append(f"{name}: {n['valid']} valid episodes of 20")
    if n["success_rate"] + n["collision_rate"] + n["timeout_rate"] > 1 + 1e-12:
        bad.append(f"{name}: the rates add up to more than 1")
    if not (0.0 <= n["mean_score"] <= 0.5):
        bad.append(f"{name}: mean score {n['mean_score']} outside [0, 0.5]")
for r in rows:
    score, gap = float(r["score"]), float(r["narrowest_gap"])
    if not (0.0 <= score <= 0.5) or (score > 0) != (r["success"] == "true"):
        bad.append(f"episode {r['episode']} {r['law']}: score {score} with success {r['success']}")
    if not gap > 0.33:
        bad.append(f"episode {r['episode']}: narrowest gap {gap} m, not wider than the robot's 0.33 m")
worst = min(rows, key=lambda r: float(r["score"]))
print(worst["episode"], worst["law"], worst["status"])
if bad:
    print("navigation-check: FAILED: " + "; ".join(bad[:10]), file=sys.stderr)
    sys.exit(1)
PY
read -r episode law status < "$out/replay"
"$wmr" sweep sweeps/ci-narrow.toml --episode "$episode" --law "$law" --out "$out/replay-run" >/dev/null
got="$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["status"])' "$out/replay-run/summary.json")"
if [ "$got" != "$status" ]; then
  echo "navigation-check: FAILED: episode $episode ($law) replays as $got, the sweep had $status" >&2
  exit 1
fi
echo "navigation-check: ok (worst episode $episode under $law replays as $status)"
