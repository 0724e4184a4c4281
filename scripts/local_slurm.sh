#!/usr/bin/env bash
# A throwaway single-node Slurm cluster on this machine, from the distribution's packages
# (Debian 12: slurm-wlm 22.05, slurmdbd, munge, mariadb-server), with accounting through slurmdbd
# so that `sacct` answers (the official Snakemake executor plugin polls job states with it).
# Run as root. Idempotent: installs what is missing, (re)writes its configs (never one it did not
# write), starts each daemon unless it already runs, cancels any job an earlier, killed run left
# queued, and returns when `sinfo` shows the node idle.
# The daemons are started by hand, since the packages' service scripts do not start them in a
# container without systemd.
#
#   bash scripts/local_slurm.sh            # then: sbatch --wrap hostname; sacct
#
# The node is named after `hostname`, with the CPUs and memory `slurmd -C` finds; one partition
# (`debug`, the default) holds it. Memory is a consumable resource (CR_Core_Memory), so a job asking
# for more than the node has is refused at submission, as on a real cluster; sacct keeps each job's
# comment (the executor plugin writes the rule's name there). Processes are tracked
# without cgroups (proctrack/linuxproc, task/none) so that it also runs where cgroups are read-only.
# Exit status 2: the packages cannot be installed here (no root, no apt, no reachable mirror).
set -euo pipefail

CLUSTER=phygrasp-local
ACCOUNT=phygrasp
PARTITION=debug
DB_PASSWORD=phygrasp-local-slurmdbd   # the local database's slurm user; reachable from localhost only
NODE=$(hostname -s)
LOG=/var/log/slurm

MARKER="# written by scripts/local_slurm.sh"

say() { echo "local_slurm: $*" >&2; }

RECONFIGURE=0  # set when slurm.conf changed under a running slurmctld

write_config() {  # path; content on stdin. Refuses to replace a config this script did not write.
    if [[ -s $1 ]] && ! head -1 "$1" | grep -q "^$MARKER"; then
        say "$1 exists and was not written by this script (a real cluster's?): left alone, stopping"
        exit 1
    fi
    local content
    content=$(cat)
    if [[ ! -e $1 || $content != "$(cat "$1")" ]]; then
        printf '%s\n' "$content" >"$1"
        [[ $1 == */slurm.conf ]] && running /run/slurmctld.pid && RECONFIGURE=1
    fi
    return 0
}

running() {  # pid file -> success when its process is alive
    [[ -s $1 ]] && kill -0 "$(cat "$1")" 2>/dev/null
}

wait_for() {  # seconds, description, command...
    local seconds=$1 what=$2
    shift 2
    for _ in $(seq "$seconds"); do
        "$@" >/dev/null 2>&1 && return 0
        sleep 1
    done
    say "$what did not come up within ${seconds} s"
    return 1
}

install_packages() {
    local missing=()
    for pkg in slurm-wlm slurmdbd munge mariadb-server; do
        dpkg-query -W -f '${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
    done
    ((${#missing[@]})) || return 0
    if ! command -v apt-get >/dev/null; then
        say "cannot install ${missing[*]}: no apt-get"
        exit 2
    fi
    say "installing ${missing[*]}"
    # no service start-up from the packages' scripts (policy-rc.d 101); we start the daemons below
    local policy=/usr/sbin/policy-rc.d created_policy=0
    if [[ ! -e $policy ]]; then
        printf '#!/bin/sh\nexit 101\n' >"$policy" && chmod +x "$policy" && created_policy=1
    fi
    if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"; } >&2; then
        ((created_policy)) && rm -f "$policy"
        say "cannot install ${missing[*]} from the distribution's registries"
        exit 2
    fi
    ((created_policy)) && rm -f "$policy"
    return 0
}

write_configs() {
    mkdir -p /etc/slurm "$LOG" /var/spool/slurmctld /var/spool/slurmd /run/munge /run/mysqld
    chown slurm:slurm "$LOG" /var/spool/slurmctld
    chown munge:munge /run/munge
    chown mysql:mysql /run/mysqld
    if [[ ! -s /etc/munge/munge.key ]]; then
        mungekey --create --keyfile /etc/munge/munge.key
        chown munge:munge /etc/munge/munge.key
        chmod 400 /etc/munge/munge.key
    fi
    # CPUs, Boards, SocketsPerBoard, CoresPerSocket, ThreadsPerCore and RealMemory as slurmd sees them
    local hardware
    hardware=$(slurmd -C | head -1 | tr ' ' '\n' | grep -E '^(CPUs|Boards|SocketsPerBoard|CoresPerSocket|ThreadsPerCore|RealMemory)=' | tr '\n' ' ')
    write_config /etc/slurm/slurm.conf <<EOF
$MARKER: a single-node cluster for testing
ClusterName=$CLUSTER
SlurmctldHost=$NODE
SlurmUser=slurm
AuthType=auth/munge
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=$LOG/slurmctld.log
SlurmdLogFile=$LOG/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=localhost
AccountingStoreFlags=job_comment
JobAcctGatherType=jobacct_gather/linux
JobCompType=jobcomp/none
NodeName=$NODE NodeAddr=127.0.0.1 $hardware State=UNKNOWN
PartitionName=$PARTITION Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
    write_config /etc/slurm/cgroup.conf <<EOF
$MARKER: no cgroup plugin is configured in slurm.conf (proctrack/linuxproc,
# task/none), so nothing is confined; the file only keeps slurmd from looking for systemd's cgroups
CgroupPlugin=cgroup/v1
IgnoreSystemd=yes
EOF
    write_config /etc/slurm/slurmdbd.conf <<EOF
$MARKER
AuthType=auth/munge
DbdHost=localhost
SlurmUser=slurm
PidFile=/run/slurmdbd.pid
LogFile=$LOG/slurmdbd.log
StorageType=accounting_storage/mysql
StorageHost=localhost
StorageUser=slurm
StoragePass=$DB_PASSWORD
StorageLoc=slurm_acct_db
EOF
    chown slurm:slurm /etc/slurm/slurmdbd.conf
    chmod 600 /etc/slurm/slurmdbd.conf
}

start_daemons() {
    running /run/munge/munged.pid || runuser -u munge -- /usr/sbin/munged --pid-file=/run/munge/munged.pid
    wait_for 30 munged munge -n

    if ! running /run/mysqld/mysqld.pid; then
        [[ -d /var/lib/mysql/mysql ]] || mariadb-install-db --user=mysql --datadir=/var/lib/mysql >/dev/null
        setsid /usr/sbin/mariadbd --user=mysql --pid-file=/run/mysqld/mysqld.pid >>"$LOG/mariadb.log" 2>&1 < /dev/null &
    fi
    wait_for 60 mariadb mariadb -e "SELECT 1"
    mariadb -e "CREATE DATABASE IF NOT EXISTS slurm_acct_db;
                CREATE USER IF NOT EXISTS 'slurm'@'localhost' IDENTIFIED BY '$DB_PASSWORD';
                GRANT ALL ON slurm_acct_db.* TO 'slurm'@'localhost';"

    running /run/slurmdbd.pid || /usr/sbin/slurmdbd
    wait_for 60 slurmdbd sacctmgr -n list cluster
    sacctmgr -i -Q add cluster "$CLUSTER" >/dev/null || true   # exists already on a rerun
    sacctmgr -n list account "$ACCOUNT" format=account | grep -q . || sacctmgr -i -Q add account "$ACCOUNT" cluster="$CLUSTER" >/dev/null
    sacctmgr -n list assoc user="$(id -un)" account="$ACCOUNT" format=account | grep -q . ||
        sacctmgr -i -Q add user "$(id -un)" account="$ACCOUNT" cluster="$CLUSTER" >/dev/null
    sacctmgr -i -Q modify user "$(id -un)" set defaultaccount="$ACCOUNT" >/dev/null || true   # unchanged on a rerun

    running /run/slurmctld.pid || /usr/sbin/slurmctld
    wait_for 60 slurmctld scontrol ping
    ((RECONFIGURE)) && scontrol reconfigure
    running /run/slurmd.pid || /usr/sbin/slurmd
}

node_idle() {
    sinfo -h -n "$NODE" -o %T | grep -qx idle
}

if [[ $(id -u) -ne 0 ]]; then
    say "needs root (it installs packages and starts the daemons)"
    exit 2
fi
install_packages
write_configs
start_daemons
# jobs of an earlier run that was killed (its workflow and folders gone) would hold the node for
# good: this cluster is the script's own throwaway, so they are cancelled
mapfile -t leftover < <(squeue -h -o %i)
if ((${#leftover[@]})); then
    say "cancelling ${#leftover[@]} job(s) left by an earlier run"
    scancel "${leftover[@]}"
fi
if ! wait_for 30 "node $NODE" node_idle; then
    scontrol update nodename="$NODE" state=resume 2>/dev/null || true   # down after an unclean stop
    wait_for 60 "node $NODE" node_idle || { sinfo -N -l >&2; exit 1; }
fi
say "up: cluster $CLUSTER, partition $PARTITION, account $ACCOUNT, node $NODE ($(sinfo -h -n "$NODE" -o '%c CPUs, %m MB'))"
