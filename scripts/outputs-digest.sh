#!/usr/bin/env bash
# Digests of a broad set of wmr's outputs beyond paper mode, to compare two builds byte for byte
# (a refactor must leave them all as they were; issue 23):
#
#   scripts/outputs-digest.sh WMR OUT     write OUT/ and OUT.digests (sha256 of every file)
#   diff OLD.digests NEW.digests          then compare two builds' lists
#
# It runs `wmr sweep sweeps/ci-clutter.toml` (50 episodes), a two-density `wmr study`,
# `wmr run complex --law enhanced --mcap`, `wmr run corridor --law dwa` and `wmr compare` of
# three scenarios under four laws (paper, pd, enhanced, dwa), with wall-clock values zeroed. Replay commands in reports
# name their output folder, so use the same OUT path for both builds (or compare after
# replacing it).
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: scripts/outputs-digest.sh WMR OUT" >&2; exit 2; }
W="$(realpath "$1")"; O="$(realpath -m "$2")"
cd "$(dirname "$0")/.."
rm -rf "$O"; mkdir -p "$O"
"$W" sweep sweeps/ci-clutter.toml --out "$O/sweep" --threads 2 >/dev/null 2>&1
"$W" run complex --law enhanced --out "$O/run/complex-enh" -q --mcap --mcap-every 10
"$W" run corridor --law dwa --out "$O/run/corridor-dwa" -q
"$W" study sweeps/ci-clutter.toml --densities 0.1,0.2 --out "$O/study" --threads 2 --set simulation.duration=20 >/dev/null 2>&1
"$W" compare complex corridor paper --laws paper,pd,enhanced,dwa --out "$O/compare" >/dev/null 2>&1
find "$O" -type f \( -name '*.json' -o -name '*.html' -o -name '*.md' \) -print0 | xargs -0 sed -i -E \
  -e 's/"wall_seconds": ?[-0-9.eE+]+/"wall_seconds": 0/g' \
  -e 's#(wall_seconds</code></td><td class="num">)[^<]*#\10#g' \
  -e 's/"(seconds|episodes_per_second|elapsed[a-z_]*)": ?[-0-9.eE+]+/"\1": 0/g'
(cd "$O" && find . -type f | LC_ALL=C sort | xargs sha256sum) > "$O.digests"
echo "outputs-digest: $(wc -l < "$O.digests") files, digests in $O.digests"
