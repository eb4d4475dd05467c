#!/usr/bin/env bash
# 100M unique triangles on one machine, both backends: a generated 100M-triangle PLY (no
# normals, as scans come) in the end-to-end scene (bench/peers/e2e.toml: a mirror sphere and a
# checker floor, 1280x960, 1 spp), `whitted info`'s memory prediction, then a render with each
# backend under /usr/bin/time -v (peak resident memory), on every core; and the same at 10M.
# Usage: run.sh [WHITTED]  (needs about 2 GB of disk and 13 GB of memory)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
whitted=$(realpath "${1:-$here/../../../target/release/whitted}")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for n in 10000000 100000000; do
  /usr/bin/time -f "generate $n: %e s" "$whitted" generate bumpy-sphere --triangles $n --no-normals -o "$work/mesh.ply" -q
  sed 's/bumpy1m.obj/mesh.ply/' "$here/../../../bench/peers/e2e.toml" > "$work/scene.toml"
  "$whitted" info "$work/scene.toml" | grep -E 'triangles|memory'
  for b in embree native; do
    /usr/bin/time -f "$b: peak resident %M kB, whole %e s" "$whitted" render "$work/scene.toml" \
      -o "$work/$b.png" --backend $b 2>&1 | grep -E 'load|peak|resident'
  done
done
