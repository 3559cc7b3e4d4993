#!/usr/bin/env bash
# Stop the one-node SLURM started by scripts/slurm/start_local_slurm.sh.
#
# Only the daemons recorded in /run/slurm/demcal-started are stopped, by the PID in their pid
# file, and only when that PID still belongs to the expected program (a reused PID is left
# alone). Jobs still in the queue are cancelled first so that no slurmstepd outlives slurmd.
# Nothing is killed by name. Exit 0 when every recorded daemon is gone.
set -uo pipefail

STATE=/run/slurm/demcal-started
GRACE="${DEMCAL_SLURM_TIMEOUT:-15}"

if [[ ! -s "$STATE" ]]; then
    echo "stop_local_slurm: nothing recorded in $STATE; nothing to stop"
    exit 0
fi

ctld_pidfile=/run/slurm/slurmctld.pid
if grep -qxF "$ctld_pidfile" "$STATE" && [[ -s "$ctld_pidfile" ]] &&
    kill -0 "$(cat "$ctld_pidfile")" 2>/dev/null; then
    jobs=$(squeue -h -o %i 2>/dev/null || true)
    if [[ -n "$jobs" ]]; then
        echo "stop_local_slurm: cancelling jobs $(echo "$jobs" | tr '\n' ' ')"
        # shellcheck disable=SC2086  # one job id per word
        scancel $jobs 2>/dev/null || true
        deadline=$((SECONDS + GRACE))
        while [[ -n "$(squeue -h -t R,CG -o %i 2>/dev/null)" ]] && ((SECONDS < deadline)); do
            sleep 0.2
        done
    fi
fi

status=0
# Reverse start order: slurmd, slurmctld, then munged.
while read -r pidfile; do
    [[ -n "$pidfile" ]] || continue
    name=$(basename "$pidfile" .pid)
    if [[ ! -s "$pidfile" ]]; then
        echo "stop_local_slurm: $name: no pid file $pidfile (not running)"
        continue
    fi
    pid=$(cat "$pidfile")
    if ! kill -0 "$pid" 2>/dev/null; then
        echo "stop_local_slurm: $name: pid $pid already gone"
    elif [[ "$(cat "/proc/$pid/comm" 2>/dev/null)" != "$name" ]]; then
        echo "stop_local_slurm: $name: pid $pid is now '$(cat "/proc/$pid/comm")'; left alone"
    else
        kill -TERM "$pid"
        deadline=$((SECONDS + GRACE))
        while kill -0 "$pid" 2>/dev/null && ((SECONDS < deadline)); do sleep 0.1; done
        if kill -0 "$pid" 2>/dev/null; then
            echo "stop_local_slurm: $name: pid $pid ignored SIGTERM for ${GRACE}s; SIGKILL"
            kill -KILL "$pid" 2>/dev/null
            sleep 0.2
        fi
        if kill -0 "$pid" 2>/dev/null; then
            echo "stop_local_slurm: ERROR: $name: pid $pid still alive" >&2
            status=1
            continue
        fi
        echo "stop_local_slurm: $name (pid $pid) stopped"
    fi
    rm -f "$pidfile"
done < <(tac "$STATE")

((status == 0)) && rm -f "$STATE"
exit "$status"
