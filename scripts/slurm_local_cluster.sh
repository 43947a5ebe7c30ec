#!/usr/bin/env bash
# A one-node Slurm cluster on this machine (Debian 12 `slurm-wlm`, run as root), for CI to run
# scripts/slurm_build.sh through real Slurm. Writes its config under $1 (default: a temp dir),
# starts munged, slurmctld and slurmd, waits until the node is idle and prints
# `export SLURM_CONF=…` for the caller to eval. `scripts/slurm_local_cluster.sh stop DIR` ends
# the daemons it started (by their pid files).
set -euo pipefail

if [[ "${1:-}" == "stop" ]]; then
  dir="$2"
  for p in "$dir"/slurmd.pid "$dir"/slurmctld.pid "$dir"/munged.pid; do
    [[ -f "$p" ]] && kill "$(cat "$p")" 2>/dev/null || true
  done
  exit 0
fi

dir="${1:-$(mktemp -d /tmp/confmap-slurm.XXXXXX)}"
mkdir -p "$dir/ctld" "$dir/d" "$dir/munge"
chmod 755 "$dir" # munged runs as user munge and must reach its socket folder (mktemp -d is 700)
host="$(hostname -s)"
# The node's real CPUs and memory, as slurmd sees them.
node="$(slurmd -C | head -1 | sed "s/^NodeName=[^ ]*/NodeName=$host/")"

# munge: its own socket and pid file under $dir, so nothing system-wide is touched.
chown munge:munge "$dir/munge"
sock="$dir/munge/munge.socket"
sudo_munge() { runuser -u munge -- "$@"; }
sudo_munge /usr/sbin/munged --socket="$sock" --pid-file="$dir/munge/munged.pid" \
  --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munged.seed" --force
cp "$dir/munge/munged.pid" "$dir/munged.pid"

cat > "$dir/slurm.conf" <<CONF
ClusterName=confmap-ci
SlurmctldHost=$host
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
StateSaveLocation=$dir/ctld
SlurmdSpoolDir=$dir/d
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SlurmctldPort=6917
SlurmdPort=6918
$node State=UNKNOWN
PartitionName=ci Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$dir/slurm.conf"
/usr/sbin/slurmctld
/usr/sbin/slurmd
for _ in $(seq 60); do
  if sinfo -h -o %T 2>/dev/null | grep -qx idle; then
    echo "export SLURM_CONF=$SLURM_CONF"
    exit 0
  fi
  sleep 1
done
echo "slurm_local_cluster: the node did not become idle in 60 s; logs in $dir" >&2
exit 1
