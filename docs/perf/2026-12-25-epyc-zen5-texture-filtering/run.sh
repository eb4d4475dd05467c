#!/bin/bash
# Texture filtering: image quality against samples per pixel for each filter, the time it
# costs against bilinear, and the mip pyramids' memory.
# Usage: docs/perf/2026-12-25-epyc-zen5-texture-filtering/run.sh [whitted binary]
# Needs python3 with numpy and Pillow. Writes rmse.tsv, rmse.svg, timing.tsv, memory.txt and
# the before/after PNGs here.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cd "$here/../../.."
W=${1:-target/release/whitted}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT

# 1. RMSE of each filter at 1, 4, 16 and 64 samples a pixel against a 256-sample render
#    (point-sampled, so the reference is the box-filtered truth), on the two grazing scenes.
for scene in grazing tiled; do
  "$W" render -q "scenes/$scene.toml" --samples 256 --texture-filter bilinear -o "$T/$scene-ref.png"
  for filter in ewa trilinear bilinear nearest; do
    for spp in 1 4 16 64; do
      "$W" render -q "scenes/$scene.toml" --samples "$spp" --texture-filter "$filter" -o "$T/$scene-$filter-$spp.png"
    done
  done
  cp "$T/$scene-bilinear-1.png" "$here/$scene-bilinear-1spp.png"
  cp "$T/$scene-ewa-1.png" "$here/$scene-ewa-1spp.png"
  cp "$T/$scene-ref.png" "$here/$scene-reference-256spp.png"
done
python3 "$here/rmse.py" "$T" "$here"

# 2. Load (with the pyramids) and render time at 1280x960, one thread, EWA and trilinear
#    against bilinear, alternating, 5 rounds, on
#    the textured scenes: the tiled bricks, the cut-out scene (fence, leaves, crate, checker)
#    and the spider (an old 3ds Max export with JPEG maps, from assimp's test models).
scenes=(scenes/tiled.toml scenes/cutout.toml tests/data/assimp/spider.obj)
echo -e "scene\tround\tfilter\tload_s\trender_s" > "$here/timing.tsv"
for round in 1 2 3 4 5; do
  for scene in "${scenes[@]}"; do
    for filter in bilinear ewa trilinear; do
      line=$("$W" render "$scene" --threads 1 --texture-filter "$filter" --width 1280 --height 960 -o "$T/t.png" --verbose 2>&1 | grep '| render ')
      load=$(sed -n 's/.*load \([0-9.]*\) s.*/\1/p' <<< "$line")
      render=$(sed -n 's/.*| render \([0-9.]*\) s.*/\1/p' <<< "$line")
      echo -e "$(basename "$scene")\t$round\t$filter\t$load\t$render" >> "$here/timing.tsv"
    done
  done
done
python3 "$here/timing.py" "$here/timing.tsv"

# 3. What the pyramids add, as `whitted info` counts it.
for scene in "${scenes[@]}"; do
  echo "$scene: $("$W" info "$scene" | grep textures)"
done > "$here/memory.txt"
cat "$here/memory.txt"
