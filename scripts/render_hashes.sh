#!/bin/bash
# The SHA-256 of what a set of renders writes: every scene in scenes/ with both backends (PNG, and
# EXR with every AOV), a bare mesh, and a farm job's merged image. A refactor that changes no
# behaviour leaves every line the same. Usage: scripts/render_hashes.sh [whitted binary]
set -euo pipefail
cd "$(dirname "$0")/.."
W=${1:-target/release/whitted}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
SIZE=(--width 160 --height 100)
for scene in scenes/*.toml; do
  name=$(basename "$scene" .toml)
  for b in embree native; do
    "$W" render -q "$scene" --backend "$b" "${SIZE[@]}" -o "$T/$name.$b.png"
    "$W" render -q "$scene" --backend "$b" "${SIZE[@]}" --samples 4 --aov depth,normal,albedo -o "$T/$name.$b.exr"
  done
done
"$W" render -q scenes/assets/torus.obj "${SIZE[@]}" -o "$T/torus.png"
"$W" plan -q scenes/showcase.toml -o "$T/job" --tiles 2x2 "${SIZE[@]}" >/dev/null
for i in 0 1 2 3; do "$W" render -q --job "$T/job" --task "$i"; done
"$W" merge -q "$T/job" -o "$T/job.exr"
cd "$T"
sha256sum -- *.png *.exr
