#!/usr/bin/env bash
# Run one gearscan scenario as a Slurm job array: each array task is one shard
# and all shards write into one output directory (which DuckDB then reads as
# one table). Re-submitting the array resumes: finished chunks are skipped.
#
#   sbatch --array=0-15 scripts/slurm_scan.sh my.toml /scratch/me/scan-out
#
# Re-submitting only some tasks (one that was cancelled, timed out or lost
# its node) needs the shard count, since Slurm counts the new array's tasks:
#
#   GEARSCAN_SHARDS=16 sbatch --array=3,7 scripts/slurm_scan.sh my.toml /scratch/me/scan-out
#
# Environment: SLURM_ARRAY_TASK_ID (this shard), GEARSCAN_SHARDS (the number
# of shards; default SLURM_ARRAY_TASK_COUNT, set by Slurm ≥ 18.08),
# GEARSCAN (the binary, default `gearscan` on PATH), GEARSCAN_THREADS
# (default: SLURM_CPUS_PER_TASK or all).
#SBATCH --job-name=gearscan
#SBATCH --cpus-per-task=2
#SBATCH --time=12:00:00
#SBATCH --output=gearscan-%A_%a.log
set -euo pipefail

scenario=${1:?usage: slurm_scan.sh SCENARIO.toml OUT_DIR}
out=${2:?usage: slurm_scan.sh SCENARIO.toml OUT_DIR}
task=${SLURM_ARRAY_TASK_ID:?not running as a Slurm array task (set SLURM_ARRAY_TASK_ID)}
count=${GEARSCAN_SHARDS:-${SLURM_ARRAY_TASK_COUNT:?set GEARSCAN_SHARDS (or SLURM_ARRAY_TASK_COUNT) to the number of shards}}
if [ "$task" -ge "$count" ]; then
    echo "slurm_scan.sh: array task $task of $count: set GEARSCAN_SHARDS to the original number of shards when re-submitting some tasks (GEARSCAN_SHARDS=N sbatch --array=$task ...)" >&2
    exit 2
fi
# A re-submitted task 0 alone has a count of 1: shard 0/1 is the whole scan
# (gearscan skips what the other shards finished, so the tables are still
# right, but one task then does all that is left). Said, not refused.
if [ -z "${GEARSCAN_SHARDS:-}" ]; then
    for m in "$out"/manifest-shard-*-of-*.json; do
        n=${m##*-of-}
        n=${n%.json}
        if [[ $n =~ ^[0-9]+$ ]] && [ "$((10#$n))" -ne "$count" ]; then
            echo "slurm_scan.sh: note: $out holds shards of $((10#$n)), this task runs shard $task/$count of what is left (GEARSCAN_SHARDS=$((10#$n)) re-runs one shard)" >&2
            break
        fi
    done
fi
bin=${GEARSCAN:-gearscan}
threads=${GEARSCAN_THREADS:-${SLURM_CPUS_PER_TASK:-0}}

exec "$bin" scan "$scenario" --out "$out" --shard "$task/$count" --resume \
    --threads "$threads" --quiet
