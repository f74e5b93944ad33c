#!/usr/bin/env bash
# A single-node Slurm on this machine, for testing `demlab sweep --executor slurm` for real (Debian's
# slurm-wlm and munge; no systemd or cgroups needed). Run as root (CI runs as root).
#   scripts/slurm-local.sh start DIR    writes DIR/slurm.conf, starts munged, slurmctld, slurmd; prints
#                                       `export SLURM_CONF=DIR/slurm.conf`
#   scripts/slurm-local.sh stop DIR     stops them (by the PIDs recorded in DIR)
set -euo pipefail
cmd=${1:-} dir=${2:-}
[ -n "$cmd" ] && [ -n "$dir" ] || { echo "usage: $0 start|stop DIR" >&2; exit 2; }
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
host=$(hostname -s)
case "$cmd" in
start)
  for p in munged slurmctld slurmd sbatch; do command -v "$p" > /dev/null || [ -x "/usr/sbin/$p" ] || { echo "slurm-local: $p missing (apt-get install slurm-wlm munge)" >&2; exit 3; }; done
  mkdir -p "$dir/state" "$dir/spool" "$dir/munge"
  if [ ! -s /etc/munge/munge.key ]; then
    mkdir -p /etc/munge
    dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2> /dev/null
    chmod 400 /etc/munge/munge.key
  fi
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  if ! pgrep -x munged > /dev/null; then
    /usr/sbin/munged --force --pid-file="$dir/munge/munged.pid"
  fi
  base=$((6800 + $$ % 1000))
  cat > "$dir/slurm.conf" <<CONF
ClusterName=demlab
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$base
SlurmdPort=$((base + 1))
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  /usr/sbin/slurmctld -c -f "$dir/slurm.conf"
  /usr/sbin/slurmd -f "$dir/slurm.conf"
  export SLURM_CONF="$dir/slurm.conf"
  for _ in $(seq 1 100); do
    if sinfo -h -o %T 2> /dev/null | grep -qE "idle|mixed"; then echo "export SLURM_CONF=$dir/slurm.conf"; exit 0; fi
    sleep 0.2
  done
  echo "slurm-local: the node did not come up; see $dir/slurmctld.log and $dir/slurmd.log" >&2
  exit 1
  ;;
stop)
  for f in slurmd slurmctld; do
    [ -s "$dir/$f.pid" ] && kill "$(cat "$dir/$f.pid")" 2> /dev/null || true
  done
  [ -s "$dir/munge/munged.pid" ] && kill "$(cat "$dir/munge/munged.pid")" 2> /dev/null || true
  ;;
*) echo "usage: $0 start|stop DIR" >&2; exit 2 ;;
esac
