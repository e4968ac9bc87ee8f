#!/usr/bin/env bash
# Print wmr's speed figures: the closed loop and sweep throughput (`wmr bench`), then the
# criterion benches of the core pieces, the potential with 1/10/200 obstacles, and the loop on
# worlds of 1/10/200 obstacles, the simulated lidar and the controller on its scans (with their
# CPU times, issue 21). Run it on an otherwise idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p wmr-cli
for s in paper complex corridor; do
  target/release/wmr bench "$s" --episodes 40
done
quick=(-- --warm-up-time 1 --measurement-time 3)
for b in "wmr-bench core_pieces" "wmr-bench potential" "wmr-bench paper" "wmr-bench worlds" "wmr-bench lidar"; do
  set -- $b
  echo "== cargo bench -p $1 --bench $2"
  cargo bench -q -p "$1" --bench "$2" "${quick[@]}" 2>/dev/null | grep -E "time:|thrpt:" -B0 | sed 's/^/  /' || true
done
echo "== CPU times of the lidar's narrow episode, a scan and the controller's ticks"
WMR_LIDAR_CPU=1 cargo bench -q -p wmr-bench --bench lidar -- cpu 2>&1 | grep -E "^(episode|scan|controller) " | sed 's/^/  /' || true
# MuJoCo as the plant (issue 13's figure: a 60 s paper-traction run, model, settling, loop and
# Result, under 3 s): wall and CPU time of one run per law, when a Python with wmr and mujoco is
# given (PYTHON=/path/to/venv/bin/python scripts/bench.sh).
if [ -n "${PYTHON:-}" ] && "$PYTHON" -c "import mujoco, wmr.mujoco" 2>/dev/null; then
  echo "== MuJoCo: 60 s of paper-traction (60 000 ticks)"
  "$PYTHON" - <<'PY'
import time
import wmr.mujoco as wm
wm.run("paper-traction", "paper")  # warm: imports, first model compile
for law in ("paper", "enhanced"):
    t0, c0 = time.perf_counter(), time.process_time()
    r = wm.run("paper-traction", law)
    print(f"  {law:9s} wall {time.perf_counter() - t0:5.2f} s  cpu {time.process_time() - c0:5.2f} s  ({r.status})")
PY
fi
