#!/bin/bash
# Load time of a 10M-triangle OBJ without normals, flat and with `s 1`, alternating, 7 times
# each (`whitted info`'s "loaded in"). Usage: run.sh [whitted binary]
set -euo pipefail
W=${1:-target/release/whitted}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$W" generate bumpy-sphere --triangles 10000000 -o "$T/big.obj" >/dev/null
grep -v '^vn' "$T/big.obj" | sed -e 's#//[0-9]*##g' > "$T/flat.obj"
sed '2a s 1' "$T/flat.obj" > "$T/s1.obj"
rm "$T/big.obj"
for i in $(seq 7); do
  for f in flat s1; do
    echo "$f $("$W" info "$T/$f.obj" 2>&1 | grep -o 'loaded in *[0-9.]* s' | grep -o '[0-9.]*')"
  done
done | python3 -c '
import sys, statistics as st
d = {}
for l in sys.stdin:
    k, v = l.split(); d.setdefault(k, []).append(float(v))
for k, v in d.items():
    print(f"{k}: median {st.median(v):.3f} s, min {min(v):.3f}, max {max(v):.3f}")'
