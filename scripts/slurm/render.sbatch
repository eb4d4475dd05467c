#!/usr/bin/env bash
# One task of a planned whitted job, as a Slurm job-array element: whitted reads the task index
# from SLURM_ARRAY_TASK_ID. submit.sh sets the array's range. Usage: sbatch render.sbatch JOB
#SBATCH --job-name=whitted-render
#SBATCH --output=whitted-render-%A_%a.out
set -euo pipefail
job="${1:?usage: render.sbatch JOB}"
whitted="${WHITTED:-whitted}"
# Use the CPUs Slurm allocated, not the whole node.
threads=()
if [ -n "${SLURM_CPUS_PER_TASK:-}" ]; then threads=(--threads "$SLURM_CPUS_PER_TASK"); fi
exec "$whitted" render --job "$job" "${threads[@]}"
