#!/usr/bin/env bash
# EXR write time against render time, one core, on the end-to-end scene (bench/peers/e2e.toml:
# 1280x960, a 1M-triangle mesh, a mirror sphere and a checker floor, 1 spp), the
# --exr-compression methods alternating, REPS rounds (default 3); float and half colour.
# Usage: run.sh [WHITTED] [REPS]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
whitted=$(realpath "${1:-$here/../../../target/release/whitted}")
reps=${2:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$whitted" generate bumpy-sphere --triangles 1000000 -o "$work/bumpy1m.obj" -q
cp "$here/../../../bench/peers/e2e.toml" "$work/scene.toml"
for ((r = 0; r < reps; r++)); do
  for half in "" --half; do
    for m in none rle zips zip piz; do
      line=$(taskset -c "$(( $(nproc) - 1 ))" "$whitted" render "$work/scene.toml" -o "$work/out.exr" --threads 1 \
        --backend native --exr-compression "$m" $half 2>&1 | grep -o 'render [0-9.]* s | write [0-9.]* s')
      echo "$m ${half:---float} $(stat -c %s "$work/out.exr") $line"
    done
  done
done
