#!/usr/bin/env bash
# The cost of splitting a render into a 16-tile job: the summed wall time of the 16 task
# processes against one whole render (same scene, same settings, one thread each), and the
# merge time. Repetitions alternate whole and split runs; medians and ranges are printed.
# Usage: scripts/farm_bench.sh [whitted] [reps]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
whitted="${1:-$root/target/release/whitted}"
reps="${2:-3}"
work="$(mktemp -d /tmp/whitted-farm-bench.XXXXXX)"
trap 'rm -rf "$work"' EXIT
scene="$root/scenes/showcase.toml"
settings=(--width 640 --height 400 --samples 4 --threads 1)
now() { date +%s.%N; }
whole=() split=() merge=()
for r in $(seq "$reps"); do
  t0=$(now); "$whitted" render "$scene" -o "$work/whole.png" "${settings[@]}" -q; t1=$(now)
  whole+=("$(awk "BEGIN {print $t1 - $t0}")")
  rm -rf "$work/job"
  "$whitted" plan "$scene" -o "$work/job" --tiles 4x4 --image "$work/merged.png" "${settings[@]:0:6}" -q >/dev/null
  sum=0
  for i in $(seq 0 15); do
    t0=$(now); "$whitted" render --job "$work/job" --task "$i" --threads 1 -q; t1=$(now)
    sum=$(awk "BEGIN {print $sum + $t1 - $t0}")
  done
  split+=("$sum")
  t0=$(now); "$whitted" merge "$work/job" -q; t1=$(now)
  merge+=("$(awk "BEGIN {print $t1 - $t0}")")
  cmp -s "$work/whole.png" "$work/merged.png" || { echo "merged image differs" >&2; exit 1; }
done
stats() { printf '%s\n' "$@" | sort -n | awk '{v[NR]=$1} END {printf "median %.3f s (%.3f-%.3f)", v[int((NR+1)/2)], v[1], v[NR]}'; }
echo "whole render:        $(stats "${whole[@]}")"
echo "16 tasks, summed:    $(stats "${split[@]}")"
echo "merge:               $(stats "${merge[@]}")"
w=$(printf '%s\n' "${whole[@]}" | sort -n | awk '{v[NR]=$1} END {print v[int((NR+1)/2)]}')
s=$(printf '%s\n' "${split[@]}" | sort -n | awk '{v[NR]=$1} END {print v[int((NR+1)/2)]}')
echo "split overhead:      $(awk "BEGIN {printf \"%.2f\", $s / $w}")x the whole render"
