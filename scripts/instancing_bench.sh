#!/bin/sh
# Issue 13's memory and speed figures for instancing: a 1M-triangle mesh placed once, and the same
# mesh placed 400 times on a 20 x 20 grid (400M triangles), each seen from above one copy at the
# same distance. Peak RSS of a render of each with either backend (`/usr/bin/time -v`), and
# `whitted bench` of both scenes in alternating order, four rounds of three repetitions: the
# median and spread of the single mesh's rays/s over the instanced scene's, per ray kind.
# Usage: scripts/instancing_bench.sh [WORKDIR]   (needs a release build: cargo build --release)
set -eu
W="$(cd "$(dirname "$0")/.." && pwd)/target/release/whitted"
D="${1:-$(mktemp -d)}"
mkdir -p "$D" && cd "$D"
"$W" generate bumpy-sphere --triangles 1000000 -o mesh.obj -q
awk 'BEGIN { print "tx,ty,tz,rx,ry,rz,scale";
  for (i = 0; i < 20; i++) for (j = 0; j < 20; j++)
    printf "%.3f,0,%.3f,0,%d,0,1\n", (i - 9.5) * 2.2, (j - 9.5) * 2.2, (i * 37 + j * 11) % 360 }' > grid.csv
scene() { # name, camera x, camera z, look-at x, look-at z, extra object keys
  cat > "$1.toml" <<TOML
[camera]
position = [$2, 4.0, $3]
look_at = [$4, 0.0, $5]
fov = 12

[render]
width = 800
height = 600

[[lights]]
kind = "directional"
direction = [0.4, -1.0, -0.5]
intensity = 0.9

[[objects]]
kind = "mesh"
path = "mesh.obj"
$6
TOML
}
scene single 0.0 0.1 0.0 0.0 ""
scene instanced -1.1 -1.0 -1.1 -1.1 'instances = "grid.csv"'
"$W" info instanced.toml
for s in single instanced; do
  for b in embree native; do
    kb=$(/usr/bin/time -v "$W" render $s.toml -o $s-$b.png --backend $b -q 2>&1 | awk '/Maximum resident/ { print $6 }')
    echo "$s $b: peak RSS $((kb / 1024)) MiB"
  done
done
for k in 1 2 3 4; do
  if [ $((k % 2)) = 1 ]; then order="single instanced"; else order="instanced single"; fi
  for s in $order; do "$W" bench $s.toml --reps 3 --json "bench-$s-$k.json" -q; done
done
python3 - <<'PY'
import json, statistics as st
def load(s, k):
    return json.load(open(f"bench-{s}-{k}.json"))["inputs"][0]["backends"]
for b in ["embree", "native"]:
    for f in ["primary", "incoherent", "shadow"]:
        r = [load("single", k)[b][f + "_mrays"] / load("instanced", k)[b][f + "_mrays"] for k in range(1, 5)]
        print(f"{b:7} {f:10} single/instanced rays/s: median {st.median(r):.2f}x (spread {min(r):.2f}-{max(r):.2f})")
PY
