#!/usr/bin/env bash
# Submits a planned whitted job to Slurm: the render array over its tasks, then the merge with
# --dependency=afterany (afterok would cancel the merge for good after one failed task; the
# merge itself checks completeness and names the tasks to rerun). Extra arguments go to both
# sbatch calls (e.g. --partition=render). Prints the two Slurm job ids.
# Usage: scripts/slurm/submit.sh JOB [sbatch options...]
# WHITTED names the binary (default: whitted on PATH); OUT, if set, is the merged image.
set -euo pipefail
job="${1:?usage: submit.sh JOB [sbatch options...]}"
shift
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
manifest="$job/manifest.json"
[ -f "$manifest" ] || { echo "submit.sh: $manifest not found (run whitted plan first)" >&2; exit 2; }
tasks=$(grep -c '"index":' "$manifest")
[ "$tasks" -ge 1 ] || { echo "submit.sh: $manifest lists no tasks" >&2; exit 2; }
max=$(scontrol show config 2>/dev/null | awk '/^MaxArraySize/ {print $3}')
if [ -n "$max" ] && [ "$tasks" -gt "$max" ]; then
  echo "submit.sh: $tasks tasks exceed this cluster's MaxArraySize ($max); plan again with more --tiles-per-task" >&2
  exit 2
fi
export WHITTED="${WHITTED:-whitted}"
array=$(sbatch --parsable --export=ALL --array="0-$((tasks - 1))" "$@" "$here/render.sbatch" "$job")
array="${array%%;*}"
merge=$(sbatch --parsable --export=ALL --dependency="afterany:$array" "$@" "$here/merge.sbatch" "$job" ${OUT:+"$OUT"})
echo "$array ${merge%%;*}"
