#!/bin/bash
# Shadow acne at every scale: the floor-and-sphere scene (scene.py) at 1e-3, 1, 1e2, 1e4 and
# 1e5 units and shifted 1e4 from the origin, rendered by both backends; prints the share of
# pixels that differ (by more than 8 of 255) from the metre render. Needs pillow and numpy.
# Usage: run.sh [whitted binary] [work folder]
set -euo pipefail
W=${1:-$(pwd)/target/release/whitted}
HERE=$(cd "$(dirname "$0")" && pwd)
T=${2:-$(mktemp -d)}
cd "$T"
python3 "$HERE/scene.py" 1 0 s1
python3 "$HERE/scene.py" 0.001 0 s0001
python3 "$HERE/scene.py" 100 0 s100
python3 "$HERE/scene.py" 10000 0 s1e4
python3 "$HERE/scene.py" 100000 0 s1e5
python3 "$HERE/scene.py" 1 10000 shift
for b in embree native; do
  for s in s1 s0001 s100 s1e4 s1e5 shift; do "$W" render -q --backend $b $s.toml -o $s.$b.png; done
  echo -n "$b:"
  for s in s0001 s100 s1e4 s1e5 shift; do echo -n " $s $(python3 "$HERE/compare.py" s1.$b.png $s.$b.png)"; done
  echo
done
