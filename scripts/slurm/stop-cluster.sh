#!/usr/bin/env bash
# Stop the cluster started by scripts/slurm/start-cluster.sh: slurmd, slurmctld and munged, by
# the PID files in its state folder (WMR_SLURM_DIR, default /tmp/wmr-slurm). Waits (bounded) for
# each daemon to exit, then kills what is left. Running it when nothing runs is not an error.
set -euo pipefail

DIR="${WMR_SLURM_DIR:-/tmp/wmr-slurm}"
say() { echo "stop-cluster: $*" >&2; }
running() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

# cancel what is still queued or running, so that no job step outlives slurmd
if running "$DIR/run/slurmctld.pid"; then
  export SLURM_CONF="$DIR/slurm.conf"
  jobs="$(squeue -h -o %A 2>/dev/null | sort -u | tr '\n' ' ')"
  if [ -n "${jobs// /}" ]; then
    say "cancelling jobs $jobs"
    # shellcheck disable=SC2086
    scancel $jobs || true
    for _ in $(seq 100); do [ -z "$(squeue -h -o %A 2>/dev/null)" ] && break; sleep 0.1; done
  fi
fi

for d in slurmd slurmctld munged; do
  pidfile="$DIR/run/$d.pid"
  [ -s "$pidfile" ] || continue
  pid="$(cat "$pidfile")"
  if running "$pidfile"; then
    kill -TERM "$pid"
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then
      say "$d (PID $pid) did not exit within 5 s; killing it"
      kill -KILL "$pid" 2>/dev/null || true
    fi
    say "stopped $d (PID $pid)"
  fi
  rm -f "$pidfile"
done
