#!/usr/bin/env bash
# hoi-eval over a PostgreSQL (or SQLite) store as one job after the optimizer's array:
#
#   jid=$(sbatch --parsable --array=0-7 ... scripts/slurm/optimize-postgres.sbatch)
#   sbatch --dependency=afterok:$jid --export=ALL,HOI_STORE=postgresql://…,HOI_OUT=/shared/eval \
#     scripts/slurm/eval.sbatch --methods coarse,optimized
#
# HOI_BIN: folder with hoi-eval (default: on PATH).
#SBATCH --job-name=hoi-eval
set -euo pipefail
: "${HOI_STORE:?set HOI_STORE to the store}" "${HOI_OUT:?set HOI_OUT to the output folder}"
bin=${HOI_BIN:+$HOI_BIN/}
exec "${bin}hoi-eval" "$HOI_STORE" --out "$HOI_OUT" "$@"
