#!/usr/bin/env bash
# One task of a railimpact Monte Carlo job array: runs shard SLURM_ARRAY_TASK_ID of the study.
# Submitted by cluster/slurm/submit.sh, which exports RAILIMPACT_BIN, STUDY, SAMPLES, SEED and
# OUT (absolute paths, on a file system the compute nodes share) and sets --array, --output,
# --partition, --time and --cpus-per-task. Arguments to this script ("$@") go to `railimpact run`
# unchanged (e.g. --set solver.step_s=1e-4).
#
# `--shard env` makes railimpact take its shard from SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN
# and SLURM_ARRAY_TASK_COUNT (shard K = ID - MIN + 1 of M = COUNT), so arrays numbered from 0 or 1
# both work.
#
# Safe to requeue (preemption, node failure, `scontrol requeue`): a requeued task runs this
# script again with the same environment and arguments, and `railimpact run` started again with
# the same arguments resumes from its last complete chunk. So this script never deletes or
# empties the shard folder, and its log is appended to, not truncated.
#
#SBATCH --job-name=railimpact-run
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
set -uo pipefail

for v in RAILIMPACT_BIN STUDY SAMPLES SEED OUT; do
    if [ -z "${!v:-}" ]; then
        echo "run-array.sbatch: $v is not set (submit with cluster/slurm/submit.sh)" >&2
        exit 2
    fi
done
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
    echo "run-array.sbatch: not a job array task (submit with sbatch --array=...)" >&2
    exit 2
fi

echo "=== $(date -Is) start: task ${SLURM_ARRAY_JOB_ID:-?}_${SLURM_ARRAY_TASK_ID} (job ${SLURM_JOB_ID:-?}," \
     "restart ${SLURM_RESTART_COUNT:-0}) on $(hostname -s); array ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?}," \
     "${SLURM_ARRAY_TASK_COUNT:-?} tasks"

# One thread per allocated CPU, unless the caller chose --threads (without task binding the
# program would otherwise see, and use, every core of the node).
threads=()
if [ -n "${SLURM_CPUS_PER_TASK:-}" ]; then
    want=1
    for a in "$@"; do
        case "$a" in --threads|--threads=*) want=0 ;; esac
    done
    [ $want -eq 1 ] && threads=(--threads "$SLURM_CPUS_PER_TASK")
fi

mkdir -p "$OUT/shards"
"$RAILIMPACT_BIN" run "$STUDY" --samples "$SAMPLES" --seed "$SEED" --shard env \
    --out "$OUT/shards/$SLURM_ARRAY_TASK_ID" --quiet ${threads[@]+"${threads[@]}"} "$@"
rc=$?
echo "=== $(date -Is) end: task ${SLURM_ARRAY_JOB_ID:-?}_${SLURM_ARRAY_TASK_ID}, exit code $rc"
exit $rc
