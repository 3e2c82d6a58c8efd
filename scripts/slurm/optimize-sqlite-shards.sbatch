#!/usr/bin/env bash
# hoi-optimize as a job array over an SQLite store, for a cluster without a database server:
# each task copies the store to a shard store of its own, optimizes its share of the samples
# there (--shard = task id / task count) and leaves the shard for `hoi-store merge`.
#
#   sbatch --array=0-7 --export=ALL,HOI_STORE=/shared/store.hoidb,HOI_SHARDS=/shared/shards,HOI_OUT=/shared/opt \
#     scripts/slurm/optimize-sqlite-shards.sbatch [hoi-optimize options, e.g. --preset full]
#   # after the array (or as a job with --dependency=afterok:<array job id>):
#   hoi-store merge /shared/store.hoidb /shared/shards/shard_*.hoidb
#
# HOI_BIN: folder with hoi-store and hoi-optimize (default: on PATH). The store file is only
# read (each task copies it), so a network filesystem is safe here: every task writes its own
# shard file, and the one merge writes the store.
#SBATCH --job-name=hoi-optimize
#SBATCH --cpus-per-task=1
set -euo pipefail
: "${HOI_STORE:?set HOI_STORE to the .hoidb file}" "${HOI_SHARDS:?set HOI_SHARDS to a folder for the shards}"
: "${HOI_OUT:?set HOI_OUT to the output folder}"
bin=${HOI_BIN:+$HOI_BIN/}
i=${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=0-N)}
n=${SLURM_ARRAY_TASK_COUNT:?run as a job array (sbatch --array=0-N)}
shard="$HOI_SHARDS/shard_$i.hoidb"
mkdir -p "$HOI_SHARDS"
# A re-run of the task continues its shard (hoi-optimize resumes the run).
[ -f "$shard" ] || "${bin}hoi-store" copy "$HOI_STORE" "$shard" > /dev/null
exec "${bin}hoi-optimize" "$shard" --shard "$i/$n" --out "$HOI_OUT" "$@"
