#!/usr/bin/env bash
# PNG write time against render time, one thread, on the end-to-end scene of the speed issue:
# 1280x960, a 1M-triangle mesh, a mirror sphere and a checker floor under a point light, 1 spp.
# Usage: run.sh [WHITTED] [REPS]; alternates the compression levels, REPS rounds (default 5).
set -euo pipefail
whitted=${1:-$(dirname "$0")/../../../target/release/whitted}
reps=${2:-5}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$whitted" generate bumpy-sphere --triangles 1000000 -o "$work/bumpy1m.obj" -q
cat > "$work/scene.toml" <<'TOML'
[camera]
position = [0, 2, 7]
look_at = [0, 0.8, 0]
fov = 40
[render]
width = 1280
height = 960
[[lights]]
kind = "point"
position = [-4, 6, 5]
intensity = 1.0
[materials.mirror]
kd = 0.05
ks = 0.5
ns = 100
kr = 0.9
[materials.floor]
kd = [0.9, 0.9, 0.9]
checker = { kd = [0.1, 0.1, 0.1], size = 1.0 }
[[objects]]
kind = "mesh"
path = "bumpy1m.obj"
translate = [-1.2, 1, 0]
[[objects]]
kind = "sphere"
center = [1.3, 1, 0]
radius = 1
material = "mirror"
[[objects]]
kind = "plane"
normal = [0, 1, 0]
point = [0, 0, 0]
material = "floor"
TOML
for r in $(seq "$reps"); do
  for level in fast default best; do
    line=$("$whitted" render "$work/scene.toml" --threads 1 --png-compression "$level" -o "$work/$level.png" 2>&1 \
      | grep -oE "render [0-9.]+ s \| write [0-9.]+ s")
    echo "$level $line $(stat -c %s "$work/$level.png") bytes"
  done
done
