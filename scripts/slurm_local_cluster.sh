#!/usr/bin/env bash
# A one-node SLURM cluster with accounting, from Debian's packages, in one directory.
#   apt-get install -y slurm-wlm slurmdbd munge mariadb-server   (as root)
#   scripts/slurm_local_cluster.sh start DIR   # then: export SLURM_CONF=DIR/slurm.conf
#   scripts/slurm_local_cluster.sh stop DIR
# No systemd: munged, mariadbd, slurmdbd, slurmctld and slurmd are started by hand,
# every file (sockets, logs, state, database) under DIR, on free ports, partition
# "cpu". Needs root. Used by tests/test_slurm_cluster.py (make test-all).
set -euo pipefail
cmd=${1:?usage: $0 start|stop DIR}
dir=$(realpath -m "${2:?usage: $0 start|stop DIR}")

stop() {
    # End this cluster's jobs first: a job step outlives a stopped slurmd.
    if [[ -f $dir/slurmctld.pid && -f $dir/slurm.conf ]]; then
        export SLURM_CONF=$dir/slurm.conf
        jobs=$(timeout 10 squeue -h -o %A 2>/dev/null || true)
        if [[ -n $jobs ]]; then
            timeout 10 scancel $jobs 2>/dev/null || true
            for _ in $(seq 60); do
                [[ -z $(timeout 10 squeue -h -o %A 2>/dev/null) ]] && break; sleep 0.5
            done
        fi
    fi
    for name in slurmd slurmctld slurmdbd mariadbd munged; do
        [[ -f $dir/$name.pid ]] || continue
        pid=$(cat "$dir/$name.pid")
        kill "$pid" 2>/dev/null || true
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
        kill -9 "$pid" 2>/dev/null || true
        rm -f "$dir/$name.pid"
    done
}
if [[ $cmd == stop ]]; then stop; exit 0; fi
[[ $cmd == start ]] || { echo "usage: $0 start|stop DIR" >&2; exit 2; }
[[ $(id -u) == 0 ]] || { echo "$0: needs root" >&2; exit 1; }
for exe in munged mariadbd mariadb-install-db slurmdbd slurmctld slurmd sacctmgr; do
    command -v "$exe" >/dev/null || { echo "$0: $exe not installed" >&2; exit 1; }
done
trap 'echo "$0: failed; logs in $dir" >&2; stop' ERR
mkdir -p "$dir"/{state,spool,db}
chmod 700 "$dir"
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
wait_for() {  # wait_for WHAT COMMAND...: up to 30 s of tries
    local what=$1; shift
    for _ in $(seq 60); do timeout 5 "$@" >/dev/null 2>&1 && return 0; sleep 0.5; done
    echo "$0: $what did not start (logs in $dir)" >&2; return 1
}

# munge on its default socket: SLURM's accounting connection ignores AuthInfo=socket.
# A munged already running there is used (and left running), else ours is started.
if ! timeout 5 munge -n >/dev/null 2>&1; then
    mkdir -p /run/munge
    dd if=/dev/urandom of="$dir/munge.key" bs=1024 count=1 status=none
    chmod 400 "$dir/munge.key"
    munged --force --key-file="$dir/munge.key" --pid-file="$dir/munged.pid" \
        --log-file="$dir/munged.log" --seed-file="$dir/munged.seed"
fi

db_port=$(free_port)
mariadb-install-db --datadir="$dir/db" --user=root --auth-root-authentication-method=normal \
    >"$dir/mariadb-install.log" 2>&1
mariadbd --no-defaults --datadir="$dir/db" --user=root --bind-address=127.0.0.1 \
    --port="$db_port" --socket="$dir/mysql.sock" --pid-file="$dir/mariadbd.pid" \
    --log-error="$dir/mariadbd.log" 2>>"$dir/mariadbd.log" &
wait_for mariadb mariadb --no-defaults --socket="$dir/mysql.sock" -uroot -e 'select 1'

dbd_port=$(free_port); ctld_port=$(free_port); slurmd_port=$(free_port)
cpus=$(nproc)
mem_mb=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
cat >"$dir/slurmdbd.conf" <<EOF
AuthType=auth/munge
DbdHost=localhost
DbdPort=$dbd_port
SlurmUser=root
PidFile=$dir/slurmdbd.pid
LogFile=$dir/slurmdbd.log
StorageType=accounting_storage/mysql
StorageHost=127.0.0.1
StoragePort=$db_port
StorageUser=root
StorageLoc=slurm_acct_db
EOF
chmod 600 "$dir/slurmdbd.conf"
cat >"$dir/slurm.conf" <<EOF
ClusterName=local
SlurmctldHost=localhost
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=localhost
AccountingStoragePort=$dbd_port
JobCompType=jobcomp/none
MinJobAge=30
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=cpu Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$dir/slurm.conf
slurmdbd  # reads slurmdbd.conf beside $SLURM_CONF
wait_for slurmdbd sacctmgr -n list cluster
sacctmgr -i add cluster local >/dev/null 2>&1 || true
slurmctld -f "$dir/slurm.conf"
wait_for slurmctld scontrol ping
slurmd -f "$dir/slurm.conf" -N localhost
wait_for slurmd bash -c 'sinfo -h -N -o %t | grep -qx idle'
echo "export SLURM_CONF=$dir/slurm.conf"
