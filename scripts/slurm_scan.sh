#!/usr/bin/env bash
# Run one gearscan scenario as a Slurm job array: each array task is one shard
# and all shards write into one output directory (which DuckDB then reads as
# one table). Re-submitting the array resumes: finished chunks are skipped.
#
#   sbatch --array=0-15 scripts/slurm_scan.sh my.toml /scratch/me/scan-out
#
# Environment: SLURM_ARRAY_TASK_ID (this shard), SLURM_ARRAY_TASK_COUNT (the
# number of shards; set by Slurm ≥ 18.08), GEARSCAN (the binary, default
# `gearscan` on PATH), GEARSCAN_THREADS (default: SLURM_CPUS_PER_TASK or all).
#SBATCH --job-name=gearscan
#SBATCH --cpus-per-task=2
#SBATCH --time=12:00:00
#SBATCH --output=gearscan-%A_%a.log
set -euo pipefail

scenario=${1:?usage: slurm_scan.sh SCENARIO.toml OUT_DIR}
out=${2:?usage: slurm_scan.sh SCENARIO.toml OUT_DIR}
task=${SLURM_ARRAY_TASK_ID:?not running as a Slurm array task (set SLURM_ARRAY_TASK_ID)}
count=${SLURM_ARRAY_TASK_COUNT:?set SLURM_ARRAY_TASK_COUNT to the number of shards}
bin=${GEARSCAN:-gearscan}
threads=${GEARSCAN_THREADS:-${SLURM_CPUS_PER_TASK:-0}}

exec "$bin" scan "$scenario" --out "$out" --shard "$task/$count" --resume \
    --threads "$threads" --quiet
