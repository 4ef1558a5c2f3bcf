#!/usr/bin/env bash
# Sourced: start_slurm_cluster DIR starts a one-node Slurm cluster of its own in DIR (munged,
# slurmctld, slurmd; a generated slurm.conf with ports of its own), exports SLURM_CONF and
# appends the daemons' pids to the array `pids` (the caller stops them). Returns non-zero,
# with the logs printed, when the node does not come up idle.
start_slurm_cluster() {
    local s=$1
    for tool in munged slurmctld slurmd sbatch scontrol scancel sinfo; do
        command -v "$tool" >/dev/null || [ -x "/usr/sbin/$tool" ] || {
            echo "$tool is missing (scripts/setup.sh installs slurm-wlm and munge)"
            return 1
        }
    done
    export PATH="$PATH:/usr/sbin"
    mkdir -p "$s/state" "$s/spool" "$s/log" "$s/munge"
    chmod 700 "$s/munge"
    head -c 1024 /dev/urandom > "$s/munge/munge.key"
    chmod 400 "$s/munge/munge.key"
    munged --force -S "$s/munge/socket" --key-file="$s/munge/munge.key" --log-file="$s/log/munged.log" \
        --pid-file="$s/munge/munged.pid" --seed-file="$s/munge/seed" || { echo "munged did not start"; return 1; }
    for _ in $(seq 50); do [ -s "$s/munge/munged.pid" ] && break; sleep 0.1; done
    pids+=("$(cat "$s/munge/munged.pid")")
    local port=$((20000 + $$ % 20000)) host
    host=$(hostname -s)
    cat > "$s/slurm.conf" <<CONF
ClusterName=reyesfarmtest
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$s/munge/socket
CredType=cred/munge
StateSaveLocation=$s/state
SlurmdSpoolDir=$s/spool
SlurmctldPidFile=$s/slurmctld.pid
SlurmdPidFile=$s/slurmd.pid
SlurmctldLogFile=$s/log/slurmctld.log
SlurmdLogFile=$s/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MinJobAge=3600
KillWait=5
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=farmtest Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    export SLURM_CONF="$s/slurm.conf"
    slurmctld -D -c -f "$SLURM_CONF" > "$s/log/ctld.out" 2>&1 &
    pids+=($!)
    slurmd -D -f "$SLURM_CONF" > "$s/log/d.out" 2>&1 &
    pids+=($!)
    for _ in $(seq 100); do sinfo -h -o %T 2>/dev/null | grep -q idle && break; sleep 0.2; done
    sinfo -h -o %T | grep -q idle || { tail -20 "$s/log/"*; echo "the one-node cluster did not come up"; return 1; }
    echo "slurm: one-node cluster up on $host:$port"
}
