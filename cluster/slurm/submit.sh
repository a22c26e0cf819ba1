#!/usr/bin/env bash
# Submit a railimpact Monte Carlo study to Slurm as a job array of M shards plus a merge job that
# runs once every shard has succeeded (--dependency=afterok:<array job id>).
#
#   bash cluster/slurm/submit.sh STUDY --samples N --seed S --shards M --out DIR \
#        [--partition P] [--time T] [--bin PATH] [--array-base 0|1] [--cpus-per-task C]
#        [--mem MEM] [--max-running K] [--account A] [--merge-time T] [--sbatch-opt OPT]...
#        [-- extra `railimpact run` args, e.g. --set solver.step_s=1e-4]
#
# Prints the two job ids and where the results will be:
#   array_job=<id>   merge_job=<id>   shards=DIR/shards   merged=DIR/merged   logs=DIR/logs
# Task i (i = 1..M, or 0..M-1 with --array-base 0) writes DIR/shards/i; the merge job writes
# DIR/merged/{cases,exceedance,fragility}.parquet (byte-identical to an unsharded run), run.json,
# summary.md. Logs: DIR/logs/run-<array id>_<task>.out (appended to across requeues) and
# DIR/logs/merge-<id>.out. Follow with: squeue -j <array id>,<merge id>; cancel with scancel.
# Errors in the arguments: a one-line message and exit code 2.
#
# On a real cluster
# -----------------
# * Paths: STUDY, DIR and the binary are made absolute here and must be on a file system that the
#   compute nodes see (home or project/scratch space, not the login node's /tmp). Files the study
#   refers to (e.g. draft gear curves) resolve relative to the study file as usual.
# * --partition: pick a CPU partition (`sinfo -s`); without it the cluster's default is used.
# * --time: give a realistic limit per task (e.g. --time 00:30:00); short limits start sooner under
#   backfill. Estimate it from a local run: cases/s from `railimpact run` (without --quiet) times
#   N/M cases per shard, plus a margin. The merge job is short (--merge-time, default 00:30:00 or
#   --time when that is given).
# * --cpus-per-task C: each task runs `railimpact run --threads C` (unless you pass --threads after
#   --). More, smaller tasks schedule more easily than few wide ones; results do not depend on
#   M, C or the thread count.
# * --mem: memory per task (sbatch --mem, e.g. 1G). A shard streams its cases to disk, so its
#   memory does not grow with them: measured peak about 50 MB for 1e6 gondola cases
#   (results/bench/run_scaling.md); disk takes about 300 bytes a case in cases.parquet and as
#   much in the checkpoint while the task runs. Clusters that schedule memory (CR_*_Memory) may
#   give a small default per CPU: set it.
# * Array size: the largest task index must stay below MaxArraySize (default 1001, so indices up
#   to 1000): `scontrol show config | grep -i -E 'MaxArraySize|MaxJobCount'` (max_array_tasks in
#   SchedulerParameters may cap the number of tasks further). This script refuses arrays that do
#   not fit. The easy way out is fewer, bigger shards (500 shards of 2000 cases are a million
#   cases). If more shards are really needed, split by hand: `--shard env` numbers shards within
#   one array, so give each sub-array its shards explicitly, e.g. for 2500 shards as arrays
#   1-1000, 1-1000, 1-500 with OFFSET = 0, 1000, 2000, each task runs
#   `railimpact run ... --shard $((SLURM_ARRAY_TASK_ID + OFFSET))/2500 --out shards/$((SLURM_ARRAY_TASK_ID + OFFSET))`,
#   and the merge job depends on all of them: --dependency=afterok:<id1>:<id2>:<id3>.
#   --max-running K adds the array throttle %K (at most K tasks at once), to be fair to others.
# * Requeue and preemption: tasks are submitted with --requeue and log with --open-mode=append.
#   When a task is preempted (PreemptMode=REQUEUE), its node fails, or an admin runs `scontrol
#   requeue`, Slurm puts it back in the queue; it starts again after about AuthInfo cred_expire +
#   1 s (default 121 s), and `railimpact run` resumes from the shard's last complete chunk. The merge
#   job waits: afterok is satisfied only when every task has finally succeeded. A task that fails
#   (non-zero exit) makes the dependency impossible, and the merge job is then cancelled
#   (--kill-on-invalid-dep=yes); fix the cause and resubmit the same command with the same --out
#   (each shard run started again with the same arguments resumes where it stopped). `scontrol requeue <id>_<task>`
#   re-runs a single task by hand. Sites where preemption cancels instead of requeueing
#   (PreemptMode=CANCEL) need that resubmission.
set -uo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/../.." && pwd)

usage() {
    sed -n '4,8p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
}
bad() {
    echo "submit.sh: error: $*" >&2
    echo "usage: bash cluster/slurm/submit.sh STUDY --samples N --seed S --shards M --out DIR [options] [-- run args]" >&2
    exit 2
}
need_value() { [ $# -ge 2 ] && [ -n "$2" ] || bad "$1 needs a value"; }
is_uint() { [[ "$1" =~ ^[0-9]+$ ]]; }

study="" samples="" seed="" shards="" out="" partition="" time_limit="" merge_time=""
bin=${RAILIMPACT_BIN:-} base=1 cpus=1 mem="" max_running="" account=""
sbatch_opts=() run_args=()
while [ $# -gt 0 ]; do
    case "$1" in
        -h|--help) usage; exit 0 ;;
        --samples) need_value "$@"; samples=$2; shift 2 ;;
        --seed) need_value "$@"; seed=$2; shift 2 ;;
        --shards) need_value "$@"; shards=$2; shift 2 ;;
        --out) need_value "$@"; out=$2; shift 2 ;;
        --partition) need_value "$@"; partition=$2; shift 2 ;;
        --time) need_value "$@"; time_limit=$2; shift 2 ;;
        --merge-time) need_value "$@"; merge_time=$2; shift 2 ;;
        --bin) need_value "$@"; bin=$2; shift 2 ;;
        --array-base) need_value "$@"; base=$2; shift 2 ;;
        --cpus-per-task) need_value "$@"; cpus=$2; shift 2 ;;
        --mem) need_value "$@"; mem=$2; shift 2 ;;
        --max-running) need_value "$@"; max_running=$2; shift 2 ;;
        --account) need_value "$@"; account=$2; shift 2 ;;
        --sbatch-opt) need_value "$@"; sbatch_opts+=("$2"); shift 2 ;;
        --) shift; run_args=("$@"); break ;;
        -*) bad "unknown option $1 (arguments for \`railimpact run\` go after --)" ;;
        *) [ -z "$study" ] || bad "more than one STUDY given ($study, $1)"; study=$1; shift ;;
    esac
done

[ -n "$study" ] || bad "missing STUDY (a study file, e.g. studies/gondola_double_stack_mc.toml)"
[ -n "$samples" ] || bad "missing --samples N"
[ -n "$seed" ] || bad "missing --seed S"
[ -n "$shards" ] || bad "missing --shards M"
[ -n "$out" ] || bad "missing --out DIR"
is_uint "$samples" && [ "$samples" -ge 1 ] || bad "--samples $samples: must be a whole number >= 1"
is_uint "$seed" || bad "--seed $seed: must be a whole number >= 0"
is_uint "$shards" && [ "$shards" -ge 1 ] || bad "--shards $shards: must be a whole number >= 1"
[ "$shards" -le "$samples" ] || bad "--shards $shards: more shards than samples ($samples)"
[ "$base" = 0 ] || [ "$base" = 1 ] || bad "--array-base $base: must be 0 or 1"
is_uint "$cpus" && [ "$cpus" -ge 1 ] || bad "--cpus-per-task $cpus: must be a whole number >= 1"
[ -z "$max_running" ] || { is_uint "$max_running" && [ "$max_running" -ge 1 ]; } || bad "--max-running $max_running: must be a whole number >= 1"
[ -f "$study" ] || bad "STUDY $study: no such file"

if [ -z "$bin" ]; then
    if command -v railimpact >/dev/null; then bin=$(command -v railimpact)
    elif [ -x "$REPO/target/release/railimpact" ]; then bin=$REPO/target/release/railimpact
    else bad "no railimpact binary: give --bin PATH (or set RAILIMPACT_BIN)"; fi
fi
[ -x "$bin" ] || bad "--bin $bin: not an executable file"
command -v sbatch >/dev/null || { echo "submit.sh: error: sbatch not found (is Slurm set up? SLURM_CONF=${SLURM_CONF:-unset})" >&2; exit 1; }

abs() { realpath -m -- "$1"; }
study=$(abs "$study"); out=$(abs "$out"); bin=$(abs "$bin")

first=$base
last=$((base + shards - 1))

# The array must fit under MaxArraySize (largest index = MaxArraySize - 1).
max_array=$(scontrol show config 2>/dev/null | awk -F= '/^MaxArraySize/ {gsub(/[[:space:]]/, "", $2); print $2}')
if [ -n "$max_array" ] && is_uint "$max_array" && [ "$last" -ge "$max_array" ]; then
    bad "--shards $shards: the largest task index $last is not below this cluster's MaxArraySize=$max_array; use at most $((max_array - base)) shards (bigger shards), or ask the admins to raise MaxArraySize"
fi

# Old shard folders that are not tasks of this array would be swept into the merge (and make it
# fail). Folders of the same tasks are fine: a resubmission resumes them. Nothing is deleted here.
if [ -d "$out/shards" ]; then
    for d in "$out"/shards/*; do
        [ -e "$d" ] || continue
        name=$(basename "$d")
        if ! is_uint "$name" || [ "$name" -lt "$first" ] || [ "$name" -gt "$last" ]; then
            bad "$out/shards/$name is not one of this array's tasks ($first-$last): choose another --out or move the old shards away"
        fi
    done
fi
mkdir -p "$out/shards" "$out/logs" || { echo "submit.sh: error: cannot create $out" >&2; exit 1; }

common=(--parsable --export=ALL)
[ -n "$partition" ] && common+=(--partition="$partition")
[ -n "$account" ] && common+=(--account="$account")
common+=(${sbatch_opts[@]+"${sbatch_opts[@]}"})

array_opts=(--array="$first-$last${max_running:+%$max_running}" --cpus-per-task="$cpus"
            --output="$out/logs/run-%A_%a.out" --open-mode=append --requeue)
[ -n "$time_limit" ] && array_opts+=(--time="$time_limit")
[ -n "$mem" ] && array_opts+=(--mem="$mem")

merge_opts=(--output="$out/logs/merge-%j.out" --open-mode=append --cpus-per-task=1
            --kill-on-invalid-dep=yes)
[ -n "$merge_time" ] || merge_time=${time_limit:-00:30:00}
merge_opts+=(--time="$merge_time")
[ -n "$mem" ] && merge_opts+=(--mem="$mem")

# The job scripts read these from the environment (exported with --export=ALL; sbatch keeps a
# copy, so a requeued task sees the same values).
export RAILIMPACT_BIN=$bin STUDY=$study SAMPLES=$samples SEED=$seed OUT=$out

array_out=$(sbatch "${common[@]}" "${array_opts[@]}" "$HERE/run-array.sbatch" ${run_args[@]+"${run_args[@]}"}) || {
    echo "submit.sh: error: sbatch of the job array failed" >&2; exit 1; }
array_id=${array_out%%;*}
merge_out=$(sbatch "${common[@]}" "${merge_opts[@]}" --dependency=afterok:"$array_id" "$HERE/merge.sbatch") || {
    echo "submit.sh: error: sbatch of the merge job failed; cancelling array $array_id" >&2
    scancel "$array_id" 2>/dev/null
    exit 1
}
merge_id=${merge_out%%;*}

echo "submitted: array job $array_id (tasks $first-$last, $samples cases, seed $seed), merge job $merge_id (afterok:$array_id)"
echo "array_job=$array_id"
echo "merge_job=$merge_id"
echo "shards=$out/shards"
echo "merged=$out/merged"
echo "logs=$out/logs"
