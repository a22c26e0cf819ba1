#!/usr/bin/env bash
# End-to-end test of the Slurm job scripts on a running cluster (CI: after
# `bash cluster/slurm/local-cluster.sh start`):
#
#   bash cluster/slurm/ci-test.sh target/release/railimpact
#
# Scenarios (each prints PASS or FAIL; the last line is "N passed, N failed"):
#   submit-args     submit.sh rejects missing or bad arguments with exit code 2
#   array-merge     4 shards x 2000 cases (solver.step_s=1e-4) as an array 1-4 + afterok merge job:
#                   merged {cases,exceedance,fragility}.parquet byte-identical (cmp) to one
#                   unsharded `BIN run` with the same samples, seed and --set
#   array-base-0    the same as an array 0-3 (--array-base 0)
#   requeue         a slower run (12000 cases with RK4 at solver.step_s=1e-5); task 1 is requeued with
#                   `scontrol requeue <job>_1` while it runs; it must run again (Restarts=1, its
#                   appended log shows both attempts) and the merge must still be byte-identical
# Exit code: 0 if all passed, 1 otherwise. Takes about 1 minute on 2 cores.
#
# The cluster is found through SLURM_CONF, or the env file that local-cluster.sh writes
# (${RAILIMPACT_CLUSTER_DIR:-/tmp/railimpact-slurm}/env). Work files go to a temporary folder,
# removed when everything passed (unless RAILIMPACT_CI_KEEP=1) and kept (and printed) otherwise.
set -uo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/../.." && pwd)
STUDY=$REPO/studies/gondola_double_stack_mc.toml
SEED=2026
JOB_TIMEOUT=${RAILIMPACT_CI_JOB_TIMEOUT:-90}

if [ $# -lt 1 ]; then
    echo "usage: bash cluster/slurm/ci-test.sh RAILIMPACT_BIN" >&2
    exit 2
fi
BIN=$(realpath -m -- "$1")
if [ ! -x "$BIN" ]; then
    echo "ci-test: $1 is not an executable file" >&2
    echo "0 passed, 1 failed"
    exit 1
fi

if [ -z "${SLURM_CONF:-}" ]; then
    envf=${RAILIMPACT_CLUSTER_DIR:-/tmp/railimpact-slurm}/env
    # shellcheck disable=SC1090
    [ -f "$envf" ] && . "$envf"
fi
export SLURM_CONF=${SLURM_CONF:-}

PASSED=0 FAILED=0
WORK=$(mktemp -d "${TMPDIR:-/tmp}/railimpact-slurm-ci.XXXXXX")
chmod 755 "$WORK"

pass() { PASSED=$((PASSED + 1)); echo "PASS: $1${2:+ ($2)}"; }
fail() { FAILED=$((FAILED + 1)); echo "FAIL: $1: $2"; }
note() { echo "  $*"; }

# Print what helps to see why a scenario failed: queue, jobs, job logs, daemon logs.
diagnose() {
    local out=$1; shift
    echo "----- squeue"; timeout 10 squeue 2>&1
    local j
    for j in "$@"; do
        echo "----- scontrol show job $j"; timeout 10 scontrol show job "$j" 2>&1 | head -n 60
    done
    local f
    for f in "$out"/logs/*; do
        [ -f "$f" ] || continue
        echo "----- $f"; tail -n 30 "$f"
    done
    if [ -n "$SLURM_CONF" ]; then
        local d
        d=$(dirname "$(dirname "$SLURM_CONF")")
        for f in "$d"/log/slurmctld.log "$d"/log/slurmd.log "$d"/log/jobcomp.txt; do
            [ -f "$f" ] || continue
            echo "----- $f (last 30 lines)"; tail -n 30 "$f"
        done
    fi
}

# wait_gone SECONDS JOBID...: until none of the jobs is pending, running or completing.
wait_gone() {
    local limit=$1; shift
    local ids deadline left
    ids=$(IFS=,; echo "$*")
    deadline=$((SECONDS + limit))
    while [ $SECONDS -lt $deadline ]; do
        left=$(timeout 10 squeue -h -j "$ids" -o '%i' 2>/dev/null | wc -l)
        [ "$left" -eq 0 ] && return 0
        sleep 0.5
    done
    return 1
}

# job_field JOBID FIELD: FIELD=value of a job (first record), from scontrol (kept for MinJobAge).
job_field() {
    timeout 10 scontrol -o show job "$1" 2>/dev/null | head -n 1 | tr ' ' '\n' | sed -n "s/^$2=//p" | head -n 1
}

# task_states ARRAYID: one "TaskId State ExitCode" line per array task.
task_states() {
    timeout 10 scontrol -o show job "$1" 2>/dev/null |
        sed -n 's/.*ArrayTaskId=\([0-9]*\) .*JobState=\([A-Z_]*\) .*ExitCode=\([0-9:]*\).*/\1 \2 \3/p;
                s/.*JobState=\([A-Z_]*\) .*ArrayTaskId=\([0-9]*\) .*ExitCode=\([0-9:]*\).*/\2 \1 \3/p'
}

# submit NAME OUT ARGS...: run submit.sh, set ARRAY_ID / MERGE_ID; false on failure.
submit() {
    local name=$1 out=$2; shift 2
    local text
    if ! text=$(bash "$HERE/submit.sh" "$STUDY" --out "$out" --bin "$BIN" --time 00:10:00 "$@" 2>&1); then
        fail "$name" "submit.sh failed: $text"
        return 1
    fi
    note "$(head -n 1 <<<"$text")"
    ARRAY_ID=$(sed -n 's/^array_job=//p' <<<"$text")
    MERGE_ID=$(sed -n 's/^merge_job=//p' <<<"$text")
    if [ -z "$ARRAY_ID" ] || [ -z "$MERGE_ID" ]; then
        fail "$name" "submit.sh printed no job ids: $text"
        return 1
    fi
}

# check_done NAME OUT NTASKS: all tasks and the merge job completed with exit code 0.
check_done() {
    local name=$1 out=$2 n=$3
    local states ok merge_state merge_exit
    states=$(task_states "$ARRAY_ID")
    ok=$(grep -c ' COMPLETED 0:0$' <<<"$states")
    if [ "$ok" -ne "$n" ]; then
        fail "$name" "$ok of $n array tasks completed: $(tr '\n' ';' <<<"$states")"
        diagnose "$out" "$ARRAY_ID" "$MERGE_ID"
        return 1
    fi
    merge_state=$(job_field "$MERGE_ID" JobState)
    merge_exit=$(job_field "$MERGE_ID" ExitCode)
    if [ "$merge_state" != COMPLETED ] || [ "$merge_exit" != 0:0 ]; then
        fail "$name" "merge job $MERGE_ID: state ${merge_state:-unknown}, exit code ${merge_exit:-unknown}"
        diagnose "$out" "$ARRAY_ID" "$MERGE_ID"
        return 1
    fi
}

# reference NAME DIR SAMPLES ARGS...: one unsharded run.
reference() {
    local name=$1 dir=$2 samples=$3; shift 3
    if [ -d "$dir" ]; then return 0; fi
    local text
    if ! text=$("$BIN" run "$STUDY" --samples "$samples" --seed "$SEED" --out "$dir" --quiet "$@" 2>&1); then
        fail "$name" "unsharded reference run failed: $text"
        return 1
    fi
}

# same_outputs NAME MERGED REFERENCE: cmp of the three Parquet files.
same_outputs() {
    local name=$1 merged=$2 ref=$3 f bad=""
    for f in cases.parquet exceedance.parquet fragility.parquet; do
        if [ ! -f "$merged/$f" ]; then bad="$bad $f(missing)"
        elif ! cmp -s "$merged/$f" "$ref/$f"; then bad="$bad $f(differs)"; fi
    done
    if [ -n "$bad" ]; then
        fail "$name" "merged outputs not byte-identical to the unsharded run:$bad"
        return 1
    fi
}

# ---------------------------------------------------------------------------------------------

preflight() {
    if ! command -v sbatch >/dev/null || ! command -v scontrol >/dev/null; then
        fail "cluster" "Slurm client commands not found (run: bash cluster/slurm/local-cluster.sh start)"
        return 1
    fi
    local st
    st=$(timeout 10 sinfo -h -o '%t' 2>&1 | head -n 1)
    case "$st" in
        idle*|mix*|alloc*) note "cluster: SLURM_CONF=${SLURM_CONF:-default}, node state $st, $(timeout 10 sinfo -h -o '%c' | head -n 1) CPUs" ;;
        *) fail "cluster" "no usable Slurm node (sinfo: ${st:-nothing}); start it with: bash cluster/slurm/local-cluster.sh start"
           return 1 ;;
    esac
}

scenario_submit_args() {
    local name=submit-args out=$WORK/args rc bad=""
    bash "$HERE/submit.sh" >/dev/null 2>&1; rc=$?; [ $rc -eq 2 ] || bad="$bad no-args:$rc"
    bash "$HERE/submit.sh" "$STUDY" --seed 1 --shards 2 --out "$out" --bin "$BIN" >/dev/null 2>&1; rc=$?
    [ $rc -eq 2 ] || bad="$bad no-samples:$rc"
    bash "$HERE/submit.sh" "$STUDY" --samples 10 --seed 1 --out "$out" --bin "$BIN" >/dev/null 2>&1; rc=$?
    [ $rc -eq 2 ] || bad="$bad no-shards:$rc"
    bash "$HERE/submit.sh" "$STUDY" --samples 10 --seed 1 --shards 2 --bin "$BIN" >/dev/null 2>&1; rc=$?
    [ $rc -eq 2 ] || bad="$bad no-out:$rc"
    bash "$HERE/submit.sh" "$STUDY" --samples ten --seed 1 --shards 2 --out "$out" --bin "$BIN" >/dev/null 2>&1; rc=$?
    [ $rc -eq 2 ] || bad="$bad bad-samples:$rc"
    bash "$HERE/submit.sh" "$WORK/nope.toml" --samples 10 --seed 1 --shards 2 --out "$out" --bin "$BIN" >/dev/null 2>&1; rc=$?
    [ $rc -eq 2 ] || bad="$bad no-study:$rc"
    if [ -n "$bad" ]; then fail "$name" "expected exit code 2 for:$bad"; else pass "$name" "exit code 2 for 6 bad calls"; fi
}

# scenario_array NAME BASE: the 4-shard coarse-step run, as array BASE..BASE+3.
scenario_array() {
    local name=$1 base=$2 out=$WORK/$1 t0=$SECONDS
    local samples=2000 set=(--set solver.step_s=1e-4)
    submit "$name" "$out" --samples $samples --seed $SEED --shards 4 --array-base "$base" -- "${set[@]}" || return
    if ! wait_gone "$JOB_TIMEOUT" "$ARRAY_ID" "$MERGE_ID"; then
        fail "$name" "jobs $ARRAY_ID, $MERGE_ID not done after ${JOB_TIMEOUT} s"
        diagnose "$out" "$ARRAY_ID" "$MERGE_ID"
        scancel "$ARRAY_ID" "$MERGE_ID" 2>/dev/null
        return
    fi
    local t_jobs=$((SECONDS - t0))
    check_done "$name" "$out" 4 || return
    local d ids=""
    for d in "$out"/shards/*; do ids="$ids $(basename "$d")"; done
    if [ "$ids" != " $base $((base + 1)) $((base + 2)) $((base + 3))" ]; then
        fail "$name" "shard folders are [$ids ], expected $base..$((base + 3))"
        return
    fi
    reference "$name" "$WORK/ref-coarse" $samples "${set[@]}" || return
    same_outputs "$name" "$out/merged" "$WORK/ref-coarse" || { diagnose "$out"; return; }
    pass "$name" "array $ARRAY_ID tasks$ids + merge $MERGE_ID in ${t_jobs} s, 3 Parquet files identical"
}

scenario_requeue() {
    local name=requeue out=$WORK/requeue t0=$SECONDS
    # The fixed-step RK4 at h = 1e-5 s: slow enough (tens of seconds) to catch a task while it runs.
    local samples=12000 set=(--set solver.method=rk4 --set solver.step_s=1e-5)
    submit "$name" "$out" --samples $samples --seed $SEED --shards 4 -- "${set[@]}" || return
    local task="${ARRAY_ID}_1" st="" deadline=$((SECONDS + JOB_TIMEOUT))
    # Wait until task 1 runs, give it a moment, and requeue it while it still runs.
    while [ $SECONDS -lt $deadline ]; do
        st=$(job_field "$task" JobState)
        [ "$st" = RUNNING ] || [ "$st" = COMPLETED ] || [ "$st" = FAILED ] && break
        sleep 0.2
    done
    if [ "$st" != RUNNING ]; then
        fail "$name" "task $task never seen running (state ${st:-unknown})"
        diagnose "$out" "$ARRAY_ID" "$MERGE_ID"; scancel "$ARRAY_ID" "$MERGE_ID" 2>/dev/null; return
    fi
    sleep 1
    st=$(job_field "$task" JobState)
    if [ "$st" != RUNNING ]; then
        fail "$name" "task $task ended (state $st) before it could be requeued: make it slower (more samples)"
        scancel "$ARRAY_ID" "$MERGE_ID" 2>/dev/null; return
    fi
    local text
    if ! text=$(timeout 10 scontrol requeue "$task" 2>&1); then
        fail "$name" "scontrol requeue $task failed: $text"
        scancel "$ARRAY_ID" "$MERGE_ID" 2>/dev/null; return
    fi
    note "requeued $task while it was running, $((SECONDS - t0)) s after submission"
    # Meanwhile, the unsharded reference (it competes for the CPUs; that only slows things down).
    reference "$name" "$WORK/ref-fine" $samples "${set[@]}" || { scancel "$ARRAY_ID" "$MERGE_ID" 2>/dev/null; return; }
    if ! wait_gone "$JOB_TIMEOUT" "$ARRAY_ID" "$MERGE_ID"; then
        fail "$name" "jobs $ARRAY_ID, $MERGE_ID not done after ${JOB_TIMEOUT} s"
        diagnose "$out" "$ARRAY_ID" "$MERGE_ID"
        scancel "$ARRAY_ID" "$MERGE_ID" 2>/dev/null
        return
    fi
    local t_jobs=$((SECONDS - t0))
    check_done "$name" "$out" 4 || return
    local restarts log starts
    restarts=$(job_field "$task" Restarts)
    log=$(ls "$out"/logs/run-"${ARRAY_ID}"_1.out 2>/dev/null)
    starts=$(grep -c '^=== .* start: ' "$log" 2>/dev/null)
    if [ "${restarts:-0}" -lt 1 ] || [ "${starts:-0}" -lt 2 ]; then
        fail "$name" "task $task was not run again (Restarts=${restarts:-?}, $starts starts in its log)"
        diagnose "$out" "$ARRAY_ID" "$MERGE_ID"
        return
    fi
    if ! grep -q 'DUE TO JOB REQUEUE' "$log"; then
        fail "$name" "the log of $task does not show it was killed by the requeue"
        diagnose "$out" "$ARRAY_ID" "$MERGE_ID"
        return
    fi
    same_outputs "$name" "$out/merged" "$WORK/ref-fine" || { diagnose "$out"; return; }
    pass "$name" "task $task killed and run again (Restarts=$restarts), merge $MERGE_ID in ${t_jobs} s, 3 Parquet files identical"
}

T0=$SECONDS
echo "ci-test: railimpact Slurm job scripts, BIN=$BIN, work folder $WORK"
if preflight; then
    scenario_submit_args
    scenario_array array-merge 1
    scenario_array array-base-0 0
    scenario_requeue
fi
echo "ci-test: $((SECONDS - T0)) s"
if [ $FAILED -eq 0 ] && [ "${RAILIMPACT_CI_KEEP:-0}" != 1 ]; then
    rm -rf -- "$WORK"
else
    echo "ci-test: work files kept in $WORK"
fi
echo "$PASSED passed, $FAILED failed"
[ $FAILED -eq 0 ]
