#!/usr/bin/env bash
# The controller as a component (docs/embedding.md): the C example and the C++ plugin close the
# paper's loop through the C ABI and must end at `wmr run paper`'s last logged row bit for bit;
# the C example closes a lidar loop too (scenarios/narrow.toml under enhanced: the plant's scans
# through wmr_plant_scan into wmr_controller_step_scan, stopping at the goal) and must end at
# `wmr run`'s last row of it; then all, and the bad-input test, run again under
# AddressSanitizer and UndefinedBehaviorSanitizer. Needs gcc/g++ and make; builds wmr-ffi and wmr-cli (release).
#   scripts/embedding-check.sh [--no-sanitizers]
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET="${CARGO_TARGET_DIR:-$PWD/target}"
cargo build --release -q -p wmr-cli
cargo build --release -q -p wmr-ffi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$TARGET/release/wmr" run paper --out "$work/run" -q
"$TARGET/release/wmr" run scenarios/narrow.toml --law enhanced --out "$work/narrow" -q

# same_final ROW_FILE NAME: the program's final tick equals trajectory.csv's last row exactly
# (both are shortest or 17-digit decimals, which read back as the same doubles)
same_final() { # same_final ROW_FILE NAME [RUN_FOLDER]
  python3 - "${3:-$work/run}/trajectory.csv" "$1" "$2" <<'PY'
import csv, sys
with open(sys.argv[1], newline="") as f:
    last = list(csv.DictReader(f))[-1]
names, values = open(sys.argv[2]).read().split("\n")[:2]
got = dict(zip(names.split(), map(float, values.split())))
bad = {k: (got[k], float(last[k])) for k in got if got[k] != float(last[k])}
if bad or len(got) != 8:
    sys.exit(f"{sys.argv[3]}: final tick differs from `wmr run`'s: {bad or got}")
print(f"{sys.argv[3]}: final tick = `wmr run`'s last row, bit for bit ({len(got)} values, t = {got['t']} s)")
PY
}

build() { # build [SAN=1]
  make -s -B -C examples/c TARGET_DIR="$TARGET" "$@" >/dev/null
  make -s -B -C examples/cpp TARGET_DIR="$TARGET" "$@" >/dev/null
}

build
examples/c/paper_loop paper >"$work/c.txt"
same_final "$work/c.txt" "C example (examples/c/paper_loop)"
examples/c/paper_loop scenarios/narrow.toml enhanced >"$work/c-lidar.txt"
same_final "$work/c-lidar.txt" "C example, lidar loop on scenarios/narrow.toml" "$work/narrow"
examples/cpp/paper_plugin paper >"$work/cpp.txt"
same_final "$work/cpp.txt" "C++ plugin (examples/cpp/paper_plugin)"
examples/c/bad_input

if [ "${1:-}" != "--no-sanitizers" ]; then
  build SAN=1
  export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1" UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
  examples/c/paper_loop paper >"$work/c-san.txt"
  same_final "$work/c-san.txt" "C example under ASan+UBSan"
  examples/c/paper_loop scenarios/narrow.toml enhanced >"$work/c-lidar-san.txt"
  same_final "$work/c-lidar-san.txt" "C example, lidar loop, under ASan+UBSan" "$work/narrow"
  examples/cpp/paper_plugin paper >"$work/cpp-san.txt"
  same_final "$work/cpp-san.txt" "C++ plugin under ASan+UBSan"
  echo "bad-input test under ASan+UBSan:"
  examples/c/bad_input
fi
