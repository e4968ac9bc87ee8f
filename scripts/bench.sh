#!/usr/bin/env bash
# Print wmr's speed figures: the closed loop and sweep throughput (`wmr bench`), then the
# criterion benches of the core pieces, the potential with 1/10/200 obstacles, and the loop on
# worlds of 1/10/200 obstacles. Run it on an otherwise idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p wmr-cli
for s in paper complex corridor; do
  target/release/wmr bench "$s" --episodes 40
done
quick=(-- --warm-up-time 1 --measurement-time 3)
for b in "wmr-bench core_pieces" "wmr-bench potential" "wmr-bench paper" "wmr-bench worlds"; do
  set -- $b
  echo "== cargo bench -p $1 --bench $2"
  cargo bench -q -p "$1" --bench "$2" "${quick[@]}" 2>/dev/null | grep -E "time:|thrpt:" -B0 | sed 's/^/  /' || true
done
