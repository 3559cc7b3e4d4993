#!/usr/bin/env bash
# Start a one-node SLURM (munge + slurmctld + slurmd) on 127.0.0.1, as root, without systemd.
#
# Usage: scripts/slurm/start_local_slurm.sh
#   Environment (all optional):
#     DEMCAL_SLURM_TIMEOUT   seconds to wait for each daemon / the node to become idle (30)
#     DEMCAL_SLURM_PARTITION partition name written to slurm.conf (debug)
#     DEMCAL_SLURM_FORCE=1   overwrite an /etc/slurm/slurm.conf not written by this script
#
# Every daemon this script starts is recorded (its pid file) in /run/slurm/demcal-started;
# scripts/slurm/stop_local_slurm.sh stops exactly those PIDs and nothing else. A munged that
# already runs is used and left alone. Exit codes: 0 idle node, 2 not root / missing packages,
# 3 already running or foreign config, 4 a daemon or the node did not come up in time.
set -euo pipefail

TIMEOUT="${DEMCAL_SLURM_TIMEOUT:-30}"
PARTITION="${DEMCAL_SLURM_PARTITION:-debug}"
CONF=/etc/slurm/slurm.conf
RUNDIR=/run/slurm
STATE="$RUNDIR/demcal-started"
MARKER="# written by demcal scripts/slurm/start_local_slurm.sh"
MUNGE_PIDFILE=/run/munge/munged.pid

die() {
    local code=$1
    shift
    echo "start_local_slurm: ERROR: $*" >&2
    exit "$code"
}

# wait_for SECONDS DESCRIPTION COMMAND...: poll COMMAND every 0.2 s until it succeeds.
wait_for() {
    local seconds=$1 what=$2
    shift 2
    local deadline=$((SECONDS + seconds))
    until "$@" >/dev/null 2>&1; do
        ((SECONDS < deadline)) || return 1
        sleep 0.2
    done
    echo "start_local_slurm: $what"
}

node_idle() { [[ "$(sinfo -h -o %T 2>/dev/null)" == "idle" ]]; }
munge_ok() { munge -n | unmunge; }
pid_alive() { [[ -s "$1" ]] && kill -0 "$(cat "$1")" 2>/dev/null; }

[[ $(id -u) -eq 0 ]] || die 2 "must run as root (slurmd runs jobs as their users); uid is $(id -u)"
for cmd in munged munge unmunge slurmctld slurmd sinfo sbatch; do
    command -v "$cmd" >/dev/null ||
        die 2 "'$cmd' not found; install: apt-get install -y --no-install-recommends" \
            "munge slurmctld slurmd slurm-client"
done
id slurm >/dev/null 2>&1 || die 2 "user 'slurm' missing (created by the slurmctld package)"
[[ -s /etc/munge/munge.key ]] || die 2 "/etc/munge/munge.key missing (created by the munge package)"

for pidfile in "$RUNDIR/slurmctld.pid" "$RUNDIR/slurmd.pid"; do
    if pid_alive "$pidfile"; then
        die 3 "$(basename "$pidfile" .pid) already runs (pid $(cat "$pidfile"));" \
            "stop it first: scripts/slurm/stop_local_slurm.sh"
    fi
done
if [[ -e "$CONF" ]] && ! grep -qxF "$MARKER" "$CONF" && [[ "${DEMCAL_SLURM_FORCE:-0}" != 1 ]]; then
    die 3 "$CONF exists and was not written by this script; set DEMCAL_SLURM_FORCE=1 to overwrite"
fi

install -d -m 0755 /etc/slurm /var/spool/slurmd
install -d -m 0755 -o slurm -g slurm /var/spool/slurmctld /var/log/slurm "$RUNDIR"
: >"$STATE"

# munge: authentication between the SLURM clients and daemons.
if munge_ok >/dev/null 2>&1; then
    echo "start_local_slurm: munged already running; using it (it will not be stopped)"
else
    install -d -m 0755 -o munge -g munge /run/munge
    runuser -u munge -- /usr/sbin/munged || die 4 "munged failed to start"
    wait_for "$TIMEOUT" "munged up" munge_ok || die 4 "munged did not answer within ${TIMEOUT}s"
    echo "$MUNGE_PIDFILE" >>"$STATE"
fi

host=$(hostname -s)
cpus=$(nproc)
# slurmd drains a node whose configured memory exceeds what it finds: leave 1 GiB headroom.
mem=$(($(free -m | awk '/^Mem:/ {print $2}') - 1024))
((mem > 0)) || mem=$(free -m | awk '/^Mem:/ {print $2}')

cat >"$CONF" <<EOF
$MARKER
# One-node test cluster on loopback (ports 6817/6818). See docs/cluster.md.
ClusterName=localcluster
SlurmctldHost=${host}(127.0.0.1)
SlurmUser=slurm
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
# Without accounting the executor plugin polls squeue, which forgets a job MinJobAge s after
# it ends; the plugin needs MinJobAge >= 3 x its initial status-check delay.
MinJobAge=600
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=$RUNDIR/slurmctld.pid
SlurmdPidFile=$RUNDIR/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
NodeName=${host} NodeAddr=127.0.0.1 CPUs=${cpus} RealMemory=${mem} State=UNKNOWN
PartitionName=${PARTITION} Nodes=${host} Default=YES MaxTime=INFINITE State=UP
EOF

# -c: start from a clean state (no jobs left over from an earlier cluster).
slurmctld -c || die 4 "slurmctld failed to start; see /var/log/slurm/slurmctld.log"
echo "$RUNDIR/slurmctld.pid" >>"$STATE"
wait_for "$TIMEOUT" "slurmctld up" pid_alive "$RUNDIR/slurmctld.pid" ||
    die 4 "slurmctld did not start within ${TIMEOUT}s; see /var/log/slurm/slurmctld.log"
slurmd || die 4 "slurmd failed to start; see /var/log/slurm/slurmd.log"
echo "$RUNDIR/slurmd.pid" >>"$STATE"
wait_for "$TIMEOUT" "slurmd up" pid_alive "$RUNDIR/slurmd.pid" ||
    die 4 "slurmd did not start within ${TIMEOUT}s; see /var/log/slurm/slurmd.log"
if ! wait_for "$TIMEOUT" "node ${host} idle (partition ${PARTITION}, ${cpus} CPUs, ${mem} MB)" \
    node_idle; then
    die 4 "node not idle within ${TIMEOUT}s (sinfo says '$(sinfo -h -o '%T %E' 2>&1)');" \
        "see /var/log/slurm/slurmctld.log and slurmd.log; stop with stop_local_slurm.sh"
fi
