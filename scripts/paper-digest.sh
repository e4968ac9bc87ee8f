#!/usr/bin/env bash
# Paper mode is sacred: run `paper`, `paper-pd`, `table1` and `compare table1`, and print the
# SHA-256 of every output file (the one non-deterministic value, wall_seconds, zeroed first).
#
#   scripts/paper-digest.sh [WMR]            print the digests
#   scripts/paper-digest.sh --check [WMR]    compare them with tests/golden/paper-digests.txt
#
# Every capability beyond the paper must leave these bytes as they are; CI runs --check.
set -euo pipefail
cd "$(dirname "$0")/.."
check=0
if [ "${1:-}" = "--check" ]; then check=1; shift; fi
wmr="${1:-${CARGO_TARGET_DIR:-$PWD/target}/release/wmr}"
[ -x "$wmr" ] || { echo "paper-digest: no wmr binary at $wmr (cargo build --release -p wmr-cli)" >&2; exit 2; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for s in paper paper-pd table1; do "$wmr" run "$s" --out "$tmp/$s" -q; done
"$wmr" compare table1 --out "$tmp/compare-table1" >/dev/null 2>&1
# zero the wall-clock time wherever it is written
find "$tmp" -type f \( -name '*.json' -o -name '*.html' \) -print0 | xargs -0 sed -i -E \
  -e 's/"wall_seconds": ?[-0-9.eE+]+/"wall_seconds": 0/g' \
  -e 's#(wall_seconds</code></td><td class="num">)[^<]*#\10#g'
(cd "$tmp" && find . -type f | LC_ALL=C sort | xargs sha256sum) > "$tmp.digests"
if [ "$check" = 1 ]; then
  if diff -u tests/golden/paper-digests.txt "$tmp.digests"; then
    echo "paper-digest: all $(wc -l < "$tmp.digests") paper-mode outputs byte-identical to tests/golden/paper-digests.txt"
  else
    echo "paper-digest: paper-mode outputs changed (diff above: - golden, + now)" >&2
    rm -f "$tmp.digests"; exit 1
  fi
else
  cat "$tmp.digests"
fi
rm -f "$tmp.digests"
