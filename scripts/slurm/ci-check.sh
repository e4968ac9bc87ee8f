#!/usr/bin/env bash
# The Slurm check (issue 15), run by .ci/run: on a one-node cluster started here,
#  1. `wmr sweep sweeps/slurm-check.toml --slurm 4 --submit` gives, once its merge job has run,
#     episodes.csv and aggregate.* byte-identical to the single-machine `wmr sweep` of the file;
#  2. the same with task 1 cancelled while it runs and task 3 cancelled (pending, on 2 cores):
#     the merge job fails and its log names shards 1/4 and 3/4; the rerun command that log prints
#     is run as printed, and the new merge is byte-identical again.
# The cluster is stopped on every exit. Prints the time from nothing (no cluster) to the merged
# result and from submission to the merged result. Every wait is bounded.
#
#   scripts/slurm/ci-check.sh            # WMR_BIN=path/to/wmr to use a built binary
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT="$PWD"
SWEEP="$ROOT/sweeps/slurm-check.toml"
WAIT="${WMR_SLURM_CHECK_TIMEOUT:-240}"   # s, the longest wait for one job
WORK="$(mktemp -d "${TMPDIR:-/tmp}/wmr-slurm-check.XXXXXX")"
chmod 755 "$WORK"   # munged wants every folder above its socket searchable by all
export WMR_SLURM_DIR="$WORK/cluster"
say() { echo "slurm-check: $*"; }
die() { echo "slurm-check: FAILED: $*" >&2; exit 1; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

finish() {
  local rc=$?
  if [ "$rc" != 0 ]; then
    say "logs of the failed check:"
    for f in "$WORK"/*/slurm/*.out "$WMR_SLURM_DIR"/log/*.log; do
      [ -f "$f" ] && { echo "--- $f"; tail -n 30 "$f"; }
    done
  fi
  "$ROOT/scripts/slurm/stop-cluster.sh" || true
  rm -rf "$WORK"
  exit "$rc"
}
trap finish EXIT

if [ -z "${WMR_BIN:-}" ]; then
  cargo build --release -p wmr-cli --quiet
  WMR_BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/wmr"
fi
[ -x "$WMR_BIN" ] || die "no wmr binary at $WMR_BIN"

# state of a job (or of an array task, ID_I) as scontrol shows it
state() { scontrol show job "$1" -o 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1; }
# wait_job ID: wait until the job has ended, print its final state
wait_job() {
  local t0=$SECONDS s
  while :; do
    s="$(state "$1")"
    case "$s" in
      COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE | PREEMPTED)
        echo "$s"; return ;;
    esac
    [ $((SECONDS - t0)) -lt "$WAIT" ] || { squeue >&2 || true; die "job $1 still ${s:-unknown} after $WAIT s"; }
    sleep 0.2
  done
}
# submit DIR: `wmr sweep --slurm 4 --submit` into DIR; sets ARRAY and MERGE to the job ids
submit() {
  local out
  out="$("$WMR_BIN" sweep "$SWEEP" --slurm 4 --submit --out "$1")" || die "wmr sweep --slurm 4 --submit failed: $out"
  echo "$out"
  ARRAY="$(sed -n 's/^submitted the array job \([0-9]*\) .*merge job \([0-9]*\) .*/\1/p' <<<"$out")"
  MERGE="$(sed -n 's/^submitted the array job \([0-9]*\) .*merge job \([0-9]*\) .*/\2/p' <<<"$out")"
  [ -n "$ARRAY" ] && [ -n "$MERGE" ] || die "no job ids in the output of --submit"
}
# same DIR: the merged result in DIR is byte-identical to the single-machine sweep
same() {
  for f in episodes.csv aggregate.json aggregate.md; do
    cmp "$WORK/single/$f" "$1/$f" || die "$1/$f differs from the single-machine sweep's"
  done
  [ -s "$1/report.html" ] || die "$1/report.html is missing"
  say "$1: episodes.csv, aggregate.json, aggregate.md byte-identical to the single-machine sweep"
}

say "single-machine reference: wmr sweep $SWEEP"
t=$(now)
"$WMR_BIN" sweep "$SWEEP" --out "$WORK/single" >/dev/null
say "single-machine sweep: $(since "$t") s"

# ---- 1. from nothing to the merged result ---------------------------------------------------
t_nothing=$(now)
conf="$("$ROOT/scripts/slurm/start-cluster.sh")"
eval "$conf"     # export SLURM_CONF=...
say "cluster up: $(since "$t_nothing") s"
t_submit=$(now)
submit "$WORK/a"
[ "$(wait_job "$MERGE")" = COMPLETED ] || die "the merge job $MERGE did not complete"
say "from nothing to the merged result: $(since "$t_nothing") s (from submission: $(since "$t_submit") s)"
for i in 0 1 2 3; do
  [ "$(state "${ARRAY}_$i")" = COMPLETED ] || die "task ${ARRAY}_$i did not complete"
done
same "$WORK/a"

# ---- 2. tasks cancelled on purpose, detected, rerun, merged ---------------------------------
submit "$WORK/b"
journal="$WORK/b/shards/shard-1-of-4/episodes.journal.csv"
t0=$SECONDS
until [ -s "$journal" ]; do
  [ ! -e "$WORK/b/shards/shard-1-of-4/episodes.csv" ] || die "shard 1 finished before it could be cancelled"
  [ $((SECONDS - t0)) -lt "$WAIT" ] || die "shard 1 wrote no result within $WAIT s"
  sleep 0.05
done
s3="$(squeue -h -r -j "${ARRAY}_3" -o %T 2>/dev/null || true)"
scancel "${ARRAY}_1" "${ARRAY}_3"
say "cancelled task 1 (running, results in its journal: $(wc -l <"$journal")) and task 3 (${s3:-?})"
s="$(wait_job "$MERGE")"
[ "$s" = FAILED ] || die "the merge job $MERGE ended $s, expected FAILED"
log="$WORK/b/slurm/merge-job-$MERGE.out"
grep -q 'shard 1/4' "$log" && grep -q 'shard 3/4' "$log" || die "the merge log $log does not name shards 1/4 and 3/4"
rerun="$(grep -A1 '^  on Slurm:' "$log" | tail -n 1 | sed 's/^ *//')"
grep -q -- '--array=1,3 ' <<<"$rerun" || die "the merge log prints no rerun of tasks 1,3: $rerun"
say "the merge job failed and names the missing shards; rerunning as it says: $rerun"
out="$(eval "$rerun")" || die "the rerun command failed: $out"
MERGE="$(sed -n 's/^Submitted batch job \([0-9]*\).*/\1/p' <<<"$out")"
[ -n "$MERGE" ] || die "no merge job id in: $out"
[ "$(wait_job "$MERGE")" = COMPLETED ] || die "the merge job $MERGE after the rerun did not complete"
grep -q 'resuming' "$WORK"/b/slurm/shard-1-job-*.out || die "shard 1 did not resume its journal"
same "$WORK/b"
say "passed"
