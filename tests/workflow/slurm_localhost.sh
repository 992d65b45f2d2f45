#!/usr/bin/env bash
# A one-node SLURM cluster on localhost, for the workflow's SLURM test.
#
#   slurm_localhost.sh start DIR   install slurm-wlm and munge if missing (root,
#                                  Debian), start munged, slurmctld and slurmd
#                                  with their state under DIR, wait for the node
#   slurm_localhost.sh stop DIR    stop the daemons started from DIR
#
# Exit status 3 means SLURM cannot be had here (not root, no apt-get, or a
# daemon would not start); the reason is the last line on stderr.
# No accounting: Snakemake then needs --slurm-status-command squeue, and
# MinJobAge=300 keeps finished jobs visible to squeue long enough.
set -euo pipefail

action=${1:?usage: slurm_localhost.sh start|stop DIR}
dir=$(realpath -m "${2:?usage: slurm_localhost.sh start|stop DIR}")

cannot() { echo "cannot start SLURM here: $*" >&2; exit 3; }

stop() {
    for name in slurmd slurmctld; do
        if [[ -f "$dir/$name.pid" ]]; then
            kill "$(cat "$dir/$name.pid")" 2>/dev/null || true
        fi
    done
    for name in slurmd slurmctld; do
        for _ in $(seq 50); do
            [[ -f "$dir/$name.pid" ]] && kill -0 "$(cat "$dir/$name.pid")" 2>/dev/null || break
            sleep 0.1
        done
        rm -f "$dir/$name.pid"
    done
}

if [[ $action == stop ]]; then
    stop
    # Leave no configuration without its controller: scontrol, which Snakemake's SLURM plugin runs
    # whenever it is imported (every snakemake command), waits 10 s on one before it gives up.
    if [[ -L /etc/slurm/slurm.conf && $(readlink /etc/slurm/slurm.conf) == "$dir/slurm.conf" ]]; then
        rm -f /etc/slurm/slurm.conf
    fi
    exit 0
fi
[[ $action == start ]] || cannot "unknown action '$action'"

[[ $(id -u) == 0 ]] || cannot "the daemons need root (running as $(id -un))"
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    command -v apt-get >/dev/null || cannot "slurm-wlm is not installed and there is no apt-get"
    mkdir -p "$dir"
    { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y slurm-wlm munge; } > "$dir/apt.log" 2>&1 \
        || cannot "apt-get install slurm-wlm munge failed (see $dir/apt.log)"
fi

# munge: the socket folder 755, the key folder 700, both owned by munge.
install -d -m 755 -o munge -g munge /run/munge
install -d -m 700 -o munge -g munge /etc/munge
[[ -s /etc/munge/munge.key ]] || runuser -u munge -- mungekey --create >&2
if ! pgrep -u munge -x munged >/dev/null; then
    runuser -u munge -- munged >&2 || cannot "munged would not start"
fi

mkdir -p "$dir/state" "$dir/spool" "$dir/log"
cpus=$(nproc)
memory=$(( $(awk '/MemAvailable/ {print int($2 / 1024)}' /proc/meminfo) * 8 / 10 ))
cat > "$dir/slurm.conf" <<EOF
ClusterName=drumflow
SlurmctldHost=localhost
AuthType=auth/munge
SlurmUser=root
SlurmdUser=root
MailProg=/bin/true
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/linux
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
MinJobAge=300
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
NodeName=localhost CPUs=$cpus Boards=1 SocketsPerBoard=1 CoresPerSocket=$cpus ThreadsPerCore=1 RealMemory=$memory State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
# Only /etc/slurm/slurm.conf works: the executor plugin strips SLURM_CONF
# (with every SLURM_* variable) before the srun inside each job.
mkdir -p /etc/slurm
if [[ -e /etc/slurm/slurm.conf && ! -L /etc/slurm/slurm.conf ]]; then
    cannot "/etc/slurm/slurm.conf exists and is not this test's; refusing to replace it"
fi
ln -sfn "$dir/slurm.conf" /etc/slurm/slurm.conf

stop
slurmctld >&2 || cannot "slurmctld would not start (see $dir/log/slurmctld.log)"
slurmd -N localhost >&2 || cannot "slurmd would not start (see $dir/log/slurmd.log)"
for _ in $(seq 100); do
    if sinfo -h -N -o %T 2>/dev/null | grep -qx idle; then
        echo "SLURM is up: node localhost idle, $cpus CPUs, ${memory} MB, state in $dir" >&2
        exit 0
    fi
    sleep 0.2
done
stop
cannot "the node did not become idle within 20 s (see $dir/log/)"
