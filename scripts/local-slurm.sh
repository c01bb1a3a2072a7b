#!/usr/bin/env bash
# A one-machine Slurm cluster on loopback (munge, slurmctld, slurmd), for the cluster tests.
#
#   scripts/local-slurm.sh start   # install slurm-wlm + munge if missing, start what is not running
#   scripts/local-slurm.sh stop    # stop the daemons this script started (by PID), nothing else
#   scripts/local-slurm.sh status  # exit 0 when `srun` works
#
# Needs root (it writes /etc/munge, /etc/slurm and starts daemons) and Debian's packages.
# Idempotent: a second `start` starts nothing; daemons that were already running are left
# alone by `stop`. No systemd and no cgroups are needed (proctrack/linuxproc, task/none), so it
# works in a container. The node advertises at least 8 CPUs whatever the machine has
# (`SlurmdParameters=config_overrides`), so tests can run 4 one-CPU workers at once on 2 cores.
set -euo pipefail

STATE="${SPOTLANG_SLURM_STATE:-/tmp/spotlang-local-slurm}"
CONF=/etc/slurm/slurm.conf
MARK="# written by spotlang scripts/local-slurm.sh"

log() { echo "local-slurm: $*" >&2; }

works() { timeout 20 srun --quiet -n1 -t 1 true >/dev/null 2>&1; }

running() { # pidfile
    [[ -s "$1" ]] && kill -0 "$(cat "$1")" 2>/dev/null
}

install() {
    if command -v slurmctld >/dev/null && command -v munged >/dev/null && command -v srun >/dev/null; then
        return
    fi
    log "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq slurm-wlm munge >/dev/null
}

start_munge() {
    if running /run/munge/munged.pid; then return; fi
    mkdir -p /etc/munge /run/munge /var/lib/munge /var/log/munge
    if [[ ! -s /etc/munge/munge.key ]]; then
        head -c 1024 /dev/urandom >/etc/munge/munge.key
    fi
    chown munge:munge /etc/munge/munge.key /run/munge /var/lib/munge /var/log/munge
    chmod 400 /etc/munge/munge.key
    munged --force 2>/dev/null || munged --force
    echo munged >>"$STATE/started"
}

write_conf() {
    if [[ -e "$CONF" ]] && ! grep -qF "$MARK" "$CONF"; then
        log "$CONF exists and is not ours; using it as it is"
        return
    fi
    local host cpus
    host=$(hostname)
    cpus=$(nproc)
    ((cpus < 8)) && cpus=8
    mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
    cat >"$CONF.new" <<CONF
$MARK
ClusterName=local
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SlurmdParameters=config_overrides
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ReturnToService=2
KillWait=2
MinJobAge=10
NodeName=$host CPUs=$cpus RealMemory=4096 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    mv "$CONF.new" "$CONF"
}

start() {
    mkdir -p "$STATE"
    install
    start_munge
    write_conf
    if ! running /run/slurmctld.pid; then
        slurmctld
        echo slurmctld >>"$STATE/started"
    fi
    if ! running /run/slurmd.pid; then
        slurmd
        echo slurmd >>"$STATE/started"
    fi
    for _ in $(seq 1 60); do
        if works; then
            log "up: $(sinfo -h -o '%P %a %D %T' | tr '\n' ' ')"
            return 0
        fi
        sleep 0.5
    done
    log "srun does not work after 30 s; see /var/log/slurm/"
    return 1
}

stop() {
    [[ -s "$STATE/started" ]] || { log "nothing of ours to stop"; return 0; }
    scancel --user="$(id -un)" 2>/dev/null || true
    local name pidfile pid
    for name in slurmd slurmctld munged; do
        grep -qx "$name" "$STATE/started" || continue
        case $name in
            munged) pidfile=/run/munge/munged.pid ;;
            *) pidfile=/run/$name.pid ;;
        esac
        if running "$pidfile"; then
            pid=$(cat "$pidfile")
            kill "$pid" 2>/dev/null || true
            for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
            kill -0 "$pid" 2>/dev/null && kill -9 "$pid" 2>/dev/null || true
        fi
    done
    rm -f "$STATE/started"
    log "stopped"
}

case "${1:-}" in
    start) start ;;
    stop) stop ;;
    status) works ;;
    *) echo "usage: $0 start|stop|status" >&2; exit 2 ;;
esac
