# A one-node Slurm cluster on localhost, for tests and measurements: munged, slurmctld and
# slurmd as root, with a generated slurm.conf in a folder of their own (no systemd, no cgroups:
# proctrack/linuxproc, task/none), on ports of their own so that another copy (or a real Slurm)
# does not answer. Debian's slurm-wlm and munge provide the daemons. Source it, then:
#   cluster_start DIR [CPUS] [MAX_MINUTES]  start the daemons, export SLURM_CONF, wait for the node
#   cluster_wait_idle [SECONDS]             wait until squeue lists no job (default 180 s)
#   cluster_stop DIR                        stop the daemons (TERM, then KILL)
# The first two print why on stderr and return 1 when they fail.

cluster_start() {
  local dir="$1" cpus="${2:-2}" minutes="${3:-10}" port=$((20000 + RANDOM % 20000))
  chmod 755 "$dir" # munged wants its socket's folder searchable by all
  mkdir -p "$dir/state" "$dir/spool"
  head -c 1024 /dev/urandom >"$dir/munge.key"
  chmod 400 "$dir/munge.key"
  cat >"$dir/slurm.conf" <<CONF
ClusterName=vdbpaint$port
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge.sock
CredType=cred/munge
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
SchedulerType=sched/builtin
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
SlurmdParameters=config_overrides
NodeName=vdbpaintnode NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=vdbpaintnode Default=YES MaxTime=$minutes State=UP
CONF
  export SLURM_CONF="$dir/slurm.conf"
  timeout 20 munged --key-file="$dir/munge.key" --socket="$dir/munge.sock" --pid-file="$dir/munged.pid" \
    --log-file="$dir/munged.log" --seed-file="$dir/munged.seed" --force || { echo "munged did not start" >&2; return 1; }
  timeout 20 slurmctld -i || { echo "slurmctld did not start" >&2; return 1; }
  timeout 20 slurmd -N vdbpaintnode || { echo "slurmd did not start" >&2; return 1; }
  for _ in $(seq 60); do
    timeout 5 sinfo -h -o %t 2>/dev/null | grep -q idle && return 0
    sleep 1
  done
  echo "the node never became idle: $(timeout 5 sinfo 2>&1)" >&2
  return 1
}

cluster_wait_idle() {
  for _ in $(seq "${1:-180}"); do
    [ -z "$(timeout 5 squeue -h -o %i)" ] && return 0
    sleep 1
  done
  echo "jobs still queued after ${1:-180} s: $(timeout 5 squeue 2>&1)" >&2
  return 1
}

cluster_stop() {
  local dir="$1" daemon
  for daemon in slurmd slurmctld munged; do
    [ -s "$dir/$daemon.pid" ] && kill "$(cat "$dir/$daemon.pid")" 2>/dev/null || true
  done
  sleep 1
  for daemon in slurmd slurmctld munged; do
    [ -s "$dir/$daemon.pid" ] && kill -9 "$(cat "$dir/$daemon.pid")" 2>/dev/null || true
  done
}
