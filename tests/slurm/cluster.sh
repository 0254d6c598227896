#!/usr/bin/env bash
# A real single-node SLURM cluster on this machine, for tests/test_slurm.py.
#   cluster.sh start DIR   install (if needed) and start munged, slurmctld, slurmd; state in DIR
#   cluster.sh stop DIR    stop every daemon started here, by PID
# Needs root (no systemd: the daemons are started by hand).
set -euo pipefail
cmd=$1
dir=$(realpath -m "$2")

stop() {
  for name in slurmd slurmctld munged; do
    if [ -f "$dir/$name.pid" ]; then
      pid=$(cat "$dir/$name.pid")
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
      rm -f "$dir/$name.pid"
    fi
  done
}

if [ "$cmd" = stop ]; then
  stop
  if [ -f "$dir/installed-etc-conf" ]; then rm -f /etc/slurm/slurm.conf "$dir/installed-etc-conf"; fi
  exit 0
fi
[ "$cmd" = start ] || { echo "usage: $0 start|stop DIR" >&2; exit 2; }
[ "$(id -u)" = 0 ] || { echo "cluster.sh: needs root" >&2; exit 3; }
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null
  apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi
mkdir -p "$dir"/{spool/ctld,spool/d,log}
# munged runs as the munge user, which cannot enter a root-only $dir: its files live in /run/munge
mdir=/run/munge
mkdir -p "$mdir"; chown munge:munge "$mdir"
# munge: a fresh key, the daemon as the munge user
if [ ! -s /etc/munge/munge.key ]; then
  dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  chown munge:munge /etc/munge/munge.key; chmod 400 /etc/munge/munge.key
fi
rm -f "$mdir/granstat-munged.pid"
su -s /bin/sh munge -c "munged --force --socket=$mdir/munge.socket.2 --pid-file=$mdir/granstat-munged.pid --log-file=$mdir/granstat-munged.log"
for _ in $(seq 50); do [ -s "$mdir/granstat-munged.pid" ] && break; sleep 0.1; done
cp "$mdir/granstat-munged.pid" "$dir/munged.pid"
cpus=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 1024 ))
host=$(hostname -s)
cat > "$dir/slurm.conf" <<CONF
ClusterName=granstat-test
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
DefMemPerCPU=1000
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
MinJobAge=300
ReturnToService=2
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
StateSaveLocation=$dir/spool/ctld
SlurmdSpoolDir=$dir/spool/d
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
# job steps look for the config at the default path: install ours there unless a real one exists
mkdir -p /etc/slurm
if [ ! -e /etc/slurm/slurm.conf ] || grep -q '^ClusterName=granstat-test' /etc/slurm/slurm.conf; then
  cp "$dir/slurm.conf" /etc/slurm/slurm.conf
  touch "$dir/installed-etc-conf"
else
  echo "cluster.sh: /etc/slurm/slurm.conf belongs to another cluster; not touching it" >&2
  exit 4
fi
export SLURM_CONF=/etc/slurm/slurm.conf
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 100); do
  if sinfo -h -o %T 2>/dev/null | grep -q idle; then echo "$SLURM_CONF"; exit 0; fi
  sleep 0.2
done
echo "cluster.sh: node did not become idle; see $dir/log" >&2
sinfo >&2 || true
exit 1
