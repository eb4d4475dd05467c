#!/usr/bin/env bash
# Assembles a planned whitted job once its render array has ended (submit.sh makes it depend on
# the array with afterany). whitted merge checks every tile and names the tasks to rerun when
# some are missing. Usage: sbatch merge.sbatch JOB [OUT]
#SBATCH --job-name=whitted-merge
#SBATCH --output=whitted-merge-%j.out
set -euo pipefail
job="${1:?usage: merge.sbatch JOB [OUT]}"
whitted="${WHITTED:-whitted}"
if [ -n "${2:-}" ]; then exec "$whitted" merge "$job" -o "$2"; else exec "$whitted" merge "$job"; fi
