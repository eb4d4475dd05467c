#!/bin/bash
# Binary PLY load speed with and without vertex normals: a generated 10M-triangle bumpy sphere
# written both ways, `whitted info` five times each, alternating; then criterion's ply_load.
# Usage: docs/perf/2026-12-25-epyc-zen5-ply-no-normals/run.sh [whitted binary]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cd "$here/../../.."
W=${1:-target/release/whitted}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$W" generate bumpy-sphere --triangles 10000000 -o "$T/normals.ply" -q
"$W" generate bumpy-sphere --triangles 10000000 --no-normals -o "$T/bare.ply" -q
ls -l "$T"/*.ply
for round in 1 2 3 4 5; do
  for f in normals bare; do
    echo "$f $("$W" info "$T/$f.ply" | grep 'loaded in')"
  done
done
cargo bench --bench obj -- "ply_load/whitted" 2>&1 | grep -E "^ply_load|time:|thrpt:"
