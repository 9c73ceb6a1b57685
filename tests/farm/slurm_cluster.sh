#!/usr/bin/env bash
# A throwaway single-node Slurm cluster for tests: munged, slurmctld and slurmd from Debian's
# slurm-wlm and munge, run as root with every file (config, key, state, logs, sockets) under
# one directory and unused ports, so nothing of the machine's own setup is read or changed.
#   source tests/farm/slurm_cluster.sh; cluster_start DIR || skip; ...; cluster_stop
# cluster_start exports SLURM_CONF, so sbatch/squeue/scontrol talk to this cluster only.

cluster_free_port() {  # a TCP port nothing listens on
  local port
  for _ in $(seq 50); do
    port=$(( 20000 + RANDOM % 20000 ))
    if ! ss -ltn 2>/dev/null | awk '{print $4}' | grep -q ":$port\$"; then echo "$port"; return; fi
  done
  return 1
}

cluster_start() {  # cluster_start DIR: 0 when the node is idle and accepts jobs
  CLUSTER_DIR="$1"
  mkdir -p "$CLUSTER_DIR"/{munge,ctld,slurmd}
  chmod 700 "$CLUSTER_DIR" "$CLUSTER_DIR/munge"
  local node ctld_port slurmd_port
  node="$(hostname -s)"
  ctld_port=$(cluster_free_port) && slurmd_port=$(cluster_free_port) || return 1
  dd if=/dev/urandom of="$CLUSTER_DIR/munge/munge.key" bs=1024 count=1 status=none
  chmod 400 "$CLUSTER_DIR/munge/munge.key"
  local socket="$CLUSTER_DIR/munge/munge.socket"
  munged --force --socket="$socket" --key-file="$CLUSTER_DIR/munge/munge.key" \
    --pid-file="$CLUSTER_DIR/munge/munged.pid" --log-file="$CLUSTER_DIR/munge/munged.log" \
    --seed-file="$CLUSTER_DIR/munge/munged.seed" >"$CLUSTER_DIR/munged.out" 2>&1 || return 1
  cat >"$CLUSTER_DIR/slurm.conf" <<CONF
ClusterName=pixtrace-test
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$CLUSTER_DIR/ctld
SlurmdSpoolDir=$CLUSTER_DIR/slurmd
SlurmctldPidFile=$CLUSTER_DIR/slurmctld.pid
SlurmdPidFile=$CLUSTER_DIR/slurmd.pid
SlurmctldLogFile=$CLUSTER_DIR/slurmctld.log
SlurmdLogFile=$CLUSTER_DIR/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=1,bf_interval=1
MpiDefault=none
SwitchType=switch/none
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobRequeue=1
ReturnToService=2
KillWait=2
MinJobAge=600
MessageTimeout=5
NodeName=$node NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF="$CLUSTER_DIR/slurm.conf"
  slurmctld -f "$SLURM_CONF" -i >"$CLUSTER_DIR/slurmctld.out" 2>&1 || return 1
  slurmd -f "$SLURM_CONF" >"$CLUSTER_DIR/slurmd.out" 2>&1 || return 1
  local i
  for i in $(seq 40); do  # up to 20 s for the node to register
    if sinfo -h -o '%t' 2>/dev/null | grep -q '^idle'; then return 0; fi
    sleep 0.5
  done
  return 1
}

cluster_stop() {  # stops the three daemons by the pids they wrote
  local pidfile pid
  for pidfile in "$CLUSTER_DIR/slurmd.pid" "$CLUSTER_DIR/slurmctld.pid" "$CLUSTER_DIR/munge/munged.pid"; do
    [ -f "$pidfile" ] || continue
    pid="$(cat "$pidfile")"
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 20); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
    kill -9 "$pid" 2>/dev/null || true
  done
}

cluster_wait_idle() {  # cluster_wait_idle SECONDS: 0 once no job is queued or running
  local deadline=$(( $(date +%s) + $1 ))
  while [ "$(date +%s)" -lt "$deadline" ]; do
    [ -z "$(squeue -h -o %i 2>/dev/null)" ] && return 0
    sleep 0.5
  done
  return 1
}
