#!/usr/bin/env bash
# A single-node Slurm cluster in a folder, for trying `perch study run --scheduler slurm`
# on one machine and for its end-to-end test. Needs root (munged runs as user munge), no
# systemd; private ports; everything (state, spool, logs, pids, munge socket) in DIR.
#   scripts/slurm_single_node.sh start DIR   prints `export SLURM_CONF=DIR/slurm.conf`
#   scripts/slurm_single_node.sh stop DIR    stops the daemons it started (by pid)
# `start` exits with 77 and the reason on stderr when the cluster cannot run here.
set -uo pipefail

usage() { echo "usage: $0 start|stop DIR" >&2; exit 2; }
[ $# -eq 2 ] || usage
action=$1
dir=$(realpath -m "$2")
skip() { echo "slurm_single_node: $*" >&2; exit 77; }

stop() {
  for pid_file in "$dir/slurmd.pid" "$dir/slurmctld.pid" "$dir/munge/munged.pid"; do
    [ -f "$pid_file" ] && kill "$(cat "$pid_file")" 2>/dev/null
  done
  return 0
}

wait_for() {  # a file, up to 10 s
  for _ in $(seq 100); do [ -e "$1" ] && return 0; sleep 0.1; done
  return 1
}

case "$action" in
  stop) stop; exit 0 ;;
  start) ;;
  *) usage ;;
esac

[ "$(id -u)" -eq 0 ] || skip "needs root (munged runs as user munge)"
for tool in munged slurmctld slurmd sbatch sinfo runuser; do
  command -v "$tool" >/dev/null || [ -x "/usr/sbin/$tool" ] || skip "$tool not installed"
done
id munge >/dev/null 2>&1 || skip "no munge user"
[ -r /etc/munge/munge.key ] || skip "no /etc/munge/munge.key"

mkdir -p "$dir/state" "$dir/spool" "$dir/munge"
chown munge:munge "$dir/munge"
chmod 755 "$dir/munge"
host=$(hostname -s)
# Ports from the folder's name, so that two clusters on one machine do not collide.
port=$((20000 + $(echo "$dir" | cksum | cut -d' ' -f1) % 20000))
cat >"$dir/slurm.conf" <<CONF
ClusterName=perch
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=perch Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

runuser -u munge -- /usr/sbin/munged --socket="$dir/munge/munge.socket" \
  --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
  --seed-file="$dir/munge/seed" || skip "munged did not start ($dir/munge/munged.log)"
wait_for "$dir/munge/munge.socket" || { stop; skip "no munge socket"; }
/usr/sbin/slurmctld -f "$dir/slurm.conf" || { stop; skip "slurmctld did not start ($dir/slurmctld.log)"; }
/usr/sbin/slurmd -f "$dir/slurm.conf" || { stop; skip "slurmd did not start ($dir/slurmd.log)"; }
export SLURM_CONF="$dir/slurm.conf"
for _ in $(seq 100); do
  sinfo -h -o %t 2>/dev/null | grep -q idle && { echo "export SLURM_CONF=$dir/slurm.conf"; exit 0; }
  sleep 0.1
done
stop
skip "the node did not become idle ($dir/slurmctld.log, $dir/slurmd.log)"
