#!/usr/bin/env bash
# The glTF loader's measurements: load speed of a generated 10M-triangle .glb, and the
# metallic-roughness grid rendered by whitted and by Blender's glTF importer with Cycles.
# Usage: run.sh [WHITTED] (default target/release/whitted). Needs blender (Debian: blender,
# python3-numpy) for the second part.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
whitted=${1:-$here/../../../target/release/whitted}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "== load speed: 10M-triangle .glb, whitted info, 7 runs (the first after writing it)"
"$whitted" generate torus --triangles 10000000 -o "$work/10m.glb" >/dev/null 2>&1
ls -l "$work/10m.glb" | awk '{print $5 " bytes"}'
for i in 1 2 3 4 5 6 7; do "$whitted" info "$work/10m.glb" 2>/dev/null | grep "loaded in"; done

echo "== metallic-roughness grid: whitted (16 spp) and Blender Cycles (64 spp), 400x300"
python3 "$here/metal_rough_grid.py" "$work/grid.gltf"
"$whitted" render "$work/grid.gltf" -o "$work/whitted.png" --width 400 --height 300 --samples 16 2>&1 | grep -E "render|wrote"
if command -v blender >/dev/null; then
    blender -b --python "$here/blender_import.py" -- "$work/grid.gltf" "$work/blender.png" 64 2>/dev/null \
        | grep -E "^(material|m[0-9]|floor|light)" > "$here/blender-import.tsv"
    python3 - "$work/whitted.png" "$work/blender.png" "$here/../../images/gltf/metal-rough-whitted-vs-cycles.png" <<'PY'
import sys
from PIL import Image
a, b = (Image.open(p).convert("RGB") for p in sys.argv[1:3])
m = Image.new("RGB", (a.width + b.width, a.height)); m.paste(a, (0, 0)); m.paste(b, (a.width, 0)); m.save(sys.argv[3])
PY
fi
