#!/usr/bin/env bash
# A one-node Slurm cluster on 127.0.0.1, for tests: slurmctld and slurmd as root, munge for
# authentication, state and logs in DIR. No packet leaves the machine.
#
#   scripts/slurm/local-cluster.sh start DIR    # writes DIR/slurm.conf, starts the daemons, waits for the node
#   SLURM_CONF=DIR/slurm.conf sbatch ...        # use it
#   scripts/slurm/local-cluster.sh stop DIR
set -euo pipefail
cmd=${1:?start or stop} dir=${2:?a folder for the cluster}
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
conf="$dir/slurm.conf"

stop() {
  for d in slurmd slurmctld; do
    if [[ -f "$dir/$d.pid" ]]; then kill "$(cat "$dir/$d.pid")" 2>/dev/null || true; fi
  done
  sleep 1
  for d in slurmd slurmctld; do
    if [[ -f "$dir/$d.pid" ]]; then kill -9 "$(cat "$dir/$d.pid")" 2>/dev/null || true; rm -f "$dir/$d.pid"; fi
  done
  if [[ -f "$dir/munged.pid" ]]; then kill "$(cat "$dir/munged.pid")" 2>/dev/null || true; rm -f "$dir/munged.pid"; fi
}

if [[ $cmd == stop ]]; then stop; exit 0; fi
[[ $cmd == start ]] || { echo "local-cluster: start or stop" >&2; exit 2; }

# munge: its own socket, key, log and pid in DIR, run as the munge user (munged refuses root).
mkdir -p "$dir/munge" "$dir/state" "$dir/spool"
chmod 755 "$dir"
if ! runuser -u munge -- test -x "$dir"; then
  echo "local-cluster: the munge user cannot reach $dir: make its parent folders searchable (chmod o+x)" >&2
  exit 1
fi
if [[ ! -f "$dir/munge/munge.key" ]]; then
  dd if=/dev/urandom of="$dir/munge/munge.key" bs=1 count=1024 status=none
fi
chown -R munge:munge "$dir/munge"
chmod 700 "$dir/munge"
chmod 400 "$dir/munge/munge.key"
runuser -u munge -- /usr/sbin/munged --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
  --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munged.seed" --force
cp "$dir/munge/munged.pid" "$dir/munged.pid"

cpus=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2 ))
cat > "$conf" <<CONF
# A one-node test cluster on 127.0.0.1 (scripts/slurm/local-cluster.sh).
ClusterName=skyfix-test
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CryptoType=crypto/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MinJobAge=600
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$conf"
/usr/sbin/slurmctld -f "$conf"
/usr/sbin/slurmd -f "$conf" -N localhost
for _ in $(seq 1 60); do
  if sinfo -h -o "%T" 2>/dev/null | grep -qE "^idle"; then
    echo "local-cluster: up ($conf)"
    exit 0
  fi
  sleep 1
done
echo "local-cluster: the node did not come up in 60 s; logs: $dir/slurmctld.log $dir/slurmd.log" >&2
tail -5 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
stop
exit 1
