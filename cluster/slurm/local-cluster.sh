#!/usr/bin/env bash
# A real single-node Slurm cluster (munged + slurmctld + slurmd) on this machine, for CI and for
# trying the job scripts. No systemd, no cgroups, nothing written to /etc/slurm or /etc/munge:
# everything (config, munge key and socket, spool, logs, pid files) lives in one state folder.
#
#   bash cluster/slurm/local-cluster.sh start    # install what is missing, start, wait until idle
#   source /tmp/railimpact-slurm/env             # or: eval "$(bash cluster/slurm/local-cluster.sh env)"
#   bash cluster/slurm/local-cluster.sh status   # sinfo + squeue
#   bash cluster/slurm/local-cluster.sh stop     # cancel jobs, stop our daemons, remove the state
#
# Environment:
#   RAILIMPACT_CLUSTER_DIR   state folder (default /tmp/railimpact-slurm)
#   RAILIMPACT_SLURM_PORT    slurmctld port; slurmd uses it + 1 (default 16817, away from a real
#                            cluster's 6817/6818)
#   RAILIMPACT_CLUSTER_KEEP=1  `stop` keeps the state folder (logs) instead of removing it
#
# Tested with Debian 12's Slurm 22.05 (packages slurmctld slurmd slurm-client munge), as root.
# Needs root: slurmd must run as root to start jobs, and munged is started as the munge user.
set -uo pipefail

STATE=${RAILIMPACT_CLUSTER_DIR:-/tmp/railimpact-slurm}
PORT=${RAILIMPACT_SLURM_PORT:-16817}
CONF="$STATE/etc/slurm.conf"
MARKER="$STATE/.railimpact-local-cluster"
START_TIMEOUT=${RAILIMPACT_CLUSTER_START_TIMEOUT:-30}

log() { echo "local-cluster: $*" >&2; }
die() { log "error: $*"; exit 1; }

# ---------------------------------------------------------------------------------------------
# install

install_packages() {
    local missing=()
    command -v munged >/dev/null || missing+=(munge)
    command -v slurmctld >/dev/null || missing+=(slurmctld)
    command -v slurmd >/dev/null || missing+=(slurmd)
    command -v sbatch >/dev/null || missing+=(slurm-client)
    [ ${#missing[@]} -eq 0 ] && return 0
    [ "$(id -u)" -eq 0 ] || die "missing ${missing[*]} and not root: install them (apt-get install slurmctld slurmd slurm-client munge)"
    command -v apt-get >/dev/null || die "missing ${missing[*]} and no apt-get: install Slurm and munge by hand"
    log "installing ${missing[*]}"
    # Keep the packages' init scripts from starting system-wide munged/slurm daemons: on machines
    # without a policy-rc.d, add a temporary one that forbids service starts.
    local own_policy=0
    if [ ! -e /usr/sbin/policy-rc.d ]; then
        printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d && chmod 755 /usr/sbin/policy-rc.d && own_policy=1
    fi
    local t0=$SECONDS ok=0
    export DEBIAN_FRONTEND=noninteractive
    if apt-get install -y -q --no-install-recommends "${missing[@]}" </dev/null >"/tmp/railimpact-slurm-apt.log" 2>&1; then
        ok=1
    else
        log "apt-get install failed; running apt-get update and trying again"
        apt-get update -q </dev/null >>"/tmp/railimpact-slurm-apt.log" 2>&1 || true
        apt-get install -y -q --no-install-recommends "${missing[@]}" </dev/null >>"/tmp/railimpact-slurm-apt.log" 2>&1 && ok=1
    fi
    [ $own_policy -eq 1 ] && rm -f /usr/sbin/policy-rc.d
    if [ $ok -ne 1 ]; then
        tail -n 30 /tmp/railimpact-slurm-apt.log >&2
        die "could not install ${missing[*]}"
    fi
    log "installed in $((SECONDS - t0)) s"
}

# ---------------------------------------------------------------------------------------------
# pid files

# pid_alive NAME: true if $STATE/run/NAME.pid names a live process whose command is NAME.
pid_alive() {
    local f="$STATE/run/$1.pid" pid
    [ -s "$f" ] || return 1
    pid=$(tr -dc 0-9 <"$f")
    [ -n "$pid" ] && [ -d "/proc/$pid" ] || return 1
    # Guard against a recycled pid: the process must be the daemon we started.
    tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | grep -q "$1" || return 1
    echo "$pid"
}

# stop_daemon NAME: TERM, wait up to 10 s, then KILL; only the pid in our pid file.
stop_daemon() {
    local pid
    pid=$(pid_alive "$1") || { rm -f "$STATE/run/$1.pid"; return 0; }
    kill -TERM "$pid" 2>/dev/null
    for _ in $(seq 1 100); do
        [ -d "/proc/$pid" ] || break
        # a zombie of ours counts as ended
        grep -q '^State:.*Z' "/proc/$pid/status" 2>/dev/null && break
        sleep 0.1
    done
    if [ -d "/proc/$pid" ] && ! grep -q '^State:.*Z' "/proc/$pid/status" 2>/dev/null; then
        log "$1 ($pid) did not stop on TERM; sending KILL"
        kill -KILL "$pid" 2>/dev/null
        sleep 0.2
    fi
    rm -f "$STATE/run/$1.pid"
}

# ---------------------------------------------------------------------------------------------
# config

write_config() {
    local host cpus mem nodeline
    host=$(hostname -s)
    # The node as slurmd sees it; a RealMemory (or CPU count) above the real one drains the node.
    nodeline=$(slurmd -C 2>/dev/null | head -n 1)
    cpus=$(sed -n 's/.*CPUs=\([0-9]*\).*/\1/p' <<<"$nodeline")
    mem=$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<<"$nodeline")
    [ -n "$cpus" ] || cpus=$(nproc)
    [ -n "$mem" ] || mem=1000
    if [ "$cpus" -ge 2 ] && [ -n "$nodeline" ]; then
        nodeline="$nodeline NodeAddr=127.0.0.1 State=UNKNOWN"
    else
        # Fewer than 2 CPUs: declare 2 so two array tasks can run at once (config_overrides below
        # keeps slurmd from draining the node for having fewer than configured).
        nodeline="NodeName=$host CPUs=2 RealMemory=$mem NodeAddr=127.0.0.1 State=UNKNOWN"
    fi
    nodeline=$(sed "s/^NodeName=[^ ]*/NodeName=$host/" <<<"$nodeline")

    cat >"$CONF" <<EOF
# Generated by cluster/slurm/local-cluster.sh: a throw-away single-node cluster.
ClusterName=railimpact
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
# cred_expire: a requeued job waits cred_expire + 1 s before it may start again (default 120)
AuthInfo=socket=$STATE/munge/munge.socket.2,cred_expire=${RAILIMPACT_SLURM_CRED_EXPIRE:-10}
StateSaveLocation=$STATE/spool/ctld
SlurmdSpoolDir=$STATE/spool/d
SlurmctldPidFile=$STATE/run/slurmctld.pid
SlurmdPidFile=$STATE/run/slurmd.pid
SlurmctldLogFile=$STATE/log/slurmctld.log
SlurmdLogFile=$STATE/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
PlugStackConfig=$STATE/etc/plugstack.conf
# no cgroups: plain /proc process tracking, no task binding
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
# without slurmdbd there is no sacct: keep one line per ended job (and requeue) in a text file
JobCompType=jobcomp/filetxt
JobCompLoc=$STATE/log/jobcomp.txt
MpiDefault=none
MailProg=/bin/true
SwitchType=switch/none
SchedulerType=sched/backfill
# a tiny cluster: schedule at once, and pass over the queue every 2 s (a requeued job becomes
# eligible by time, which triggers no scheduling event; defaults: 60 s main, 30 s backfill)
SchedulerParameters=batch_sched_delay=0,sched_interval=2,bf_interval=2
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmdParameters=config_overrides
ReturnToService=2
# keep ended jobs visible to scontrol/squeue for 10 minutes
MinJobAge=600
KillWait=5
InactiveLimit=0
SlurmctldTimeout=30
SlurmdTimeout=30
$nodeline
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
EOF
    : >"$STATE/etc/plugstack.conf"
}

write_env() {
    cat >"$STATE/env" <<EOF
export SLURM_CONF=$CONF
EOF
}

# ---------------------------------------------------------------------------------------------
# start

print_logs() {
    local f
    for f in "$STATE"/log/munged.log "$STATE"/log/slurmctld.log "$STATE"/log/slurmd.log \
             "$STATE"/log/slurmctld.out "$STATE"/log/slurmd.out; do
        [ -s "$f" ] || continue
        echo "----- $f (last 40 lines)" >&2
        tail -n 40 "$f" >&2
    done
    if [ -n "${SLURM_CONF:-}" ] && command -v sinfo >/dev/null; then
        echo "----- sinfo -N -l" >&2
        timeout 5 sinfo -N -l >&2 2>&1 || true
    fi
}

node_state() {
    SLURM_CONF=$CONF timeout 5 sinfo -h -N -o '%t' 2>/dev/null | head -n 1
}

all_running() {
    pid_alive munged >/dev/null && pid_alive slurmctld >/dev/null && pid_alive slurmd >/dev/null
}

start() {
    [ "$(id -u)" -eq 0 ] || die "must run as root (slurmd starts jobs as their users)"
    if [ -e "$MARKER" ] && all_running; then
        case "$(node_state)" in
            idle*|mix*|alloc*|comp*)
                write_env
                log "already running ($STATE)"
                echo "export SLURM_CONF=$CONF"
                return 0 ;;
        esac
    fi
    # Anything half-started from an earlier run: stop it and start afresh.
    if [ -e "$MARKER" ]; then
        log "stale or unhealthy state in $STATE: stopping it first"
        stop >/dev/null
    elif [ -e "$STATE" ] && [ -n "$(ls -A "$STATE" 2>/dev/null)" ]; then
        die "$STATE exists and was not made by this script; set RAILIMPACT_CLUSTER_DIR elsewhere"
    fi
    local t0=$SECONDS
    install_packages

    mkdir -p "$STATE"/{etc,run,log,spool/ctld,spool/d,munge}
    chmod 755 "$STATE"
    touch "$MARKER"
    write_config
    write_env

    # munge: our own key, socket, pid and log in the state folder; munged runs as the munge user
    # and wants its folder owned by that user, searchable by all (so clients reach the socket) and
    # writable by none else; the key itself readable by munge only.
    local mu=munge
    getent passwd munge >/dev/null || mu=root
    dd if=/dev/urandom of="$STATE/munge/munge.key" bs=1024 count=1 status=none
    touch "$STATE/log/munged.log"
    chown -R "$mu:" "$STATE/munge" "$STATE/log/munged.log"
    chmod 755 "$STATE/munge"
    chmod 400 "$STATE/munge/munge.key"
    local as=()
    [ "$mu" = root ] || as=(runuser -u "$mu" --)
    "${as[@]}" munged \
        --socket="$STATE/munge/munge.socket.2" \
        --key-file="$STATE/munge/munge.key" \
        --pid-file="$STATE/munge/munged.pid" \
        --log-file="$STATE/log/munged.log" \
        --seed-file="$STATE/munge/munged.seed" \
        </dev/null >"$STATE/log/munged.out" 2>&1
    for _ in $(seq 1 50); do
        [ -S "$STATE/munge/munge.socket.2" ] && [ -s "$STATE/munge/munged.pid" ] && break
        sleep 0.1
    done
    # the pid file lives in munge's own folder (munged writes it as the munge user); copy it
    [ -s "$STATE/munge/munged.pid" ] && cp "$STATE/munge/munged.pid" "$STATE/run/munged.pid"
    if ! pid_alive munged >/dev/null; then
        log "munged did not start"; print_logs; stop >/dev/null; exit 1
    fi
    if ! munge -n -S "$STATE/munge/munge.socket.2" </dev/null | unmunge -S "$STATE/munge/munge.socket.2" >/dev/null 2>&1; then
        log "munge round trip failed"; print_logs; stop >/dev/null; exit 1
    fi

    # slurmctld and slurmd daemonise and write their pid files (SlurmctldPidFile/SlurmdPidFile).
    # -c: no state to recover (a fresh cluster every time).
    SLURM_CONF=$CONF slurmctld -c -f "$CONF" </dev/null >"$STATE/log/slurmctld.out" 2>&1
    SLURM_CONF=$CONF slurmd -f "$CONF" -N "$(hostname -s)" </dev/null >"$STATE/log/slurmd.out" 2>&1

    local deadline=$((SECONDS + START_TIMEOUT)) st=""
    local t_start=$SECONDS
    while [ $SECONDS -lt $deadline ]; do
        # a daemon that exited (e.g. its port is taken) will not come back: fail at once
        if [ $((SECONDS - t_start)) -ge 2 ] && ! all_running; then st="daemon exited"; break; fi
        st=$(node_state)
        case "$st" in
            idle*) break ;;
            drain*|drng*|fail*) break ;;
        esac
        sleep 0.2
    done
    if [ "$st" != idle ] || ! all_running; then
        log "the node did not become idle (waited at most ${START_TIMEOUT} s; state: ${st:-none})"
        export SLURM_CONF=$CONF
        print_logs
        stop >/dev/null
        exit 1
    fi
    log "up in $((SECONDS - t0)) s: node $(hostname -s) idle, $(SLURM_CONF=$CONF sinfo -h -o %c) CPUs; state in $STATE"
    log "use it with: source $STATE/env"
    echo "export SLURM_CONF=$CONF"
}

# ---------------------------------------------------------------------------------------------
# stop

stop() {
    if [ ! -e "$MARKER" ]; then
        log "nothing to stop ($STATE has no cluster of ours)"
        return 0
    fi
    # Cancel our jobs first, so no slurmstepd or job process outlives slurmd.
    if pid_alive slurmctld >/dev/null && [ -s "$CONF" ]; then
        SLURM_CONF=$CONF timeout 5 scancel --full --quiet --partition=debug 2>/dev/null || true
        SLURM_CONF=$CONF timeout 5 scancel --full --quiet --state=PENDING 2>/dev/null || true
        local n
        for _ in $(seq 1 50); do
            n=$(SLURM_CONF=$CONF timeout 5 squeue -h -t R,CG,S -o %i 2>/dev/null | wc -l)
            [ "$n" -eq 0 ] && break
            sleep 0.2
        done
    fi
    stop_daemon slurmd
    stop_daemon slurmctld
    stop_daemon munged
    if [ "${RAILIMPACT_CLUSTER_KEEP:-0}" = 1 ]; then
        log "stopped; state kept in $STATE"
    else
        # Only a folder this script made (it has our marker file).
        case "$STATE" in ""|/|/tmp|/root|/etc*|/usr*|/var) die "refusing to remove '$STATE'" ;; esac
        rm -rf -- "$STATE"
        log "stopped; removed $STATE"
    fi
}

status() {
    if [ ! -e "$MARKER" ]; then
        echo "no local cluster in $STATE"
        return 3
    fi
    local d rc=0
    for d in munged slurmctld slurmd; do
        if p=$(pid_alive $d); then echo "$d: running (pid $p)"; else echo "$d: not running"; rc=3; fi
    done
    echo "SLURM_CONF=$CONF"
    if pid_alive slurmctld >/dev/null; then
        SLURM_CONF=$CONF timeout 5 sinfo || rc=3
        SLURM_CONF=$CONF timeout 5 squeue || rc=3
    fi
    return $rc
}

case "${1:-}" in
    start) start ;;
    stop) stop ;;
    status) status ;;
    env) echo "export SLURM_CONF=$CONF" ;;
    logs) print_logs ;;
    *) echo "usage: $0 start|stop|status|env|logs" >&2; exit 2 ;;
esac
