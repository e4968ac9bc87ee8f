#!/usr/bin/env bash
# Start a one-node Slurm cluster on localhost for tests: munged, slurmctld and slurmd started
# directly (no systemd, no cgroups, no accounting database), everything under one state folder.
#
#   scripts/slurm/start-cluster.sh          # prints the line to export, e.g. SLURM_CONF=...
#   export SLURM_CONF=/tmp/wmr-slurm/slurm.conf
#   sbatch ...; squeue; scontrol show job ID
#   scripts/slurm/stop-cluster.sh
#
# Environment: WMR_SLURM_DIR (state folder, default /tmp/wmr-slurm), WMR_SLURM_PORT (slurmctld's
# port, default 6817; slurmd listens on the next one), WMR_SLURM_TIMEOUT (seconds to wait for the
# node to become idle, default 60). Installs Debian's slurm-wlm and munge when they are missing
# (needs root, as the daemons do). Tested with Slurm 22.05 and munge 0.5.15 (Debian 12).
set -euo pipefail

DIR="${WMR_SLURM_DIR:-/tmp/wmr-slurm}"
PORT="${WMR_SLURM_PORT:-6817}"
TIMEOUT="${WMR_SLURM_TIMEOUT:-60}"
say() { echo "start-cluster: $*" >&2; }
die() { say "error: $*"; exit 1; }

[ "$(id -u)" = 0 ] || die "run as root (munged, slurmctld and slurmd are started as root here)"
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v sbatch >/dev/null \
   || ! command -v munged >/dev/null; then
  say "installing slurm-wlm and munge from Debian"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi

running() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }
for d in munged slurmctld slurmd; do
  if running "$DIR/run/$d.pid"; then
    die "$d is already running (PID $(cat "$DIR/run/$d.pid")); stop it with scripts/slurm/stop-cluster.sh"
  fi
done

# the folder is wiped: refuse one that this script did not make
if [ -d "$DIR" ] && [ -n "$(ls -A "$DIR")" ] \
   && ! grep -qs '^# Written by scripts/slurm/start-cluster.sh' "$DIR/slurm.conf"; then
  die "$DIR is not empty and holds no cluster of this script; choose another WMR_SLURM_DIR"
fi
rm -rf "$DIR"
mkdir -p "$DIR"/{munge,run,log,state,spool}
# munged refuses a socket directory that others can write and a key that others can read
chmod 755 "$DIR" "$DIR/munge" "$DIR/run"
if command -v mungekey >/dev/null; then
  mungekey --create --keyfile="$DIR/munge/munge.key" --force
else
  dd if=/dev/urandom of="$DIR/munge/munge.key" bs=1024 count=1 status=none
fi
chmod 400 "$DIR/munge/munge.key"
SOCKET="$DIR/munge/munge.socket.2"

CPUS="$(nproc)"
MEM_MB="$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)"
cat >"$DIR/slurm.conf" <<CONF
# Written by scripts/slurm/start-cluster.sh: one node on localhost, for tests.
ClusterName=wmr-test
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$SOCKET
CredType=cred/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
# no cgroups: processes tracked through /proc, no task binding
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
# no accounting database (sacct is disabled; poll squeue / scontrol show job)
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
# start every task that fits at once instead of in waves
SchedulerParameters=batch_sched_delay=0
# a job that depends (afterok) on a failed job is cancelled instead of pending forever
DependencyParameters=kill_invalid_depend
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
MinJobAge=300
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM_MB State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$DIR/slurm.conf"

munged --socket="$SOCKET" --key-file="$DIR/munge/munge.key" --pid-file="$DIR/run/munged.pid" \
  --log-file="$DIR/log/munged.log" --seed-file="$DIR/munge/munged.seed" \
  || die "munged did not start (see $DIR/log/munged.log)"
slurmctld -f "$SLURM_CONF" -L "$DIR/log/slurmctld.log" || die "slurmctld did not start (see $DIR/log/slurmctld.log)"
slurmd -f "$SLURM_CONF" -N localhost -L "$DIR/log/slurmd.log" || die "slurmd did not start (see $DIR/log/slurmd.log)"

t0=$SECONDS
until [ "$(sinfo -h -n localhost -o %t 2>/dev/null)" = idle ]; do
  if [ $((SECONDS - t0)) -ge "$TIMEOUT" ]; then
    sinfo -N -l >&2 || true
    tail -n 20 "$DIR/log/slurmctld.log" "$DIR/log/slurmd.log" >&2 || true
    die "the node did not become idle within $TIMEOUT s (logs in $DIR/log)"
  fi
  sleep 0.2
done
say "node localhost idle after $((SECONDS - t0)) s ($CPUS CPUs); state in $DIR"
echo "export SLURM_CONF=$SLURM_CONF"
