#!/usr/bin/env bash
# hoi-optimize as a job array over a PostgreSQL store: every task writes its share of the
# samples (--shard = task id / task count) straight into the database; nothing to merge.
#
#   sbatch --array=0-7 --export=ALL,HOI_STORE=postgresql://hoi@db.example:5432/open3dhoi,HOI_OUT=/shared/opt \
#     scripts/slurm/optimize-postgres.sbatch [hoi-optimize options, e.g. --preset full]
#
# Tasks of one configuration continue the same run, and each sample is claimed by one process
# (a task that is re-queued continues where it stopped). HOI_BIN: folder with hoi-optimize.
#SBATCH --job-name=hoi-optimize
#SBATCH --cpus-per-task=1
set -euo pipefail
: "${HOI_STORE:?set HOI_STORE to the store URL}" "${HOI_OUT:?set HOI_OUT to the output folder}"
bin=${HOI_BIN:+$HOI_BIN/}
i=${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=0-N)}
n=${SLURM_ARRAY_TASK_COUNT:?run as a job array (sbatch --array=0-N)}
exec "${bin}hoi-optimize" "$HOI_STORE" --shard "$i/$n" --out "$HOI_OUT" "$@"
