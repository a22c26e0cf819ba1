#!/usr/bin/env bash
# Merge job of a railimpact job array: combines $OUT/shards/* into $OUT/merged (the same Parquet
# files, to the byte, as one unsharded run). Submitted by cluster/slurm/submit.sh with
# --dependency=afterok:<array job id>, so it starts only once every array task has succeeded;
# `railimpact merge` itself checks that the shards belong to one run and that none is missing.
#
#SBATCH --job-name=railimpact-merge
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
set -uo pipefail

for v in RAILIMPACT_BIN OUT; do
    if [ -z "${!v:-}" ]; then
        echo "merge.sbatch: $v is not set (submit with cluster/slurm/submit.sh)" >&2
        exit 2
    fi
done
shopt -s nullglob
shards=("$OUT"/shards/*)
if [ ${#shards[@]} -eq 0 ]; then
    echo "merge.sbatch: no shard folders in $OUT/shards" >&2
    exit 1
fi

echo "=== $(date -Is) start: merge job ${SLURM_JOB_ID:-?} (restart ${SLURM_RESTART_COUNT:-0}), ${#shards[@]} shards"
"$RAILIMPACT_BIN" merge "${shards[@]}" --out "$OUT/merged"
rc=$?
echo "=== $(date -Is) end: merge job ${SLURM_JOB_ID:-?}, exit code $rc"
exit $rc
