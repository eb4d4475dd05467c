#!/usr/bin/env bash
# whitted against its peers, side by side on one core: POV-Ray 3.7 (the same Whitted-style
# picture) and Mitsuba 3 `scalar_rgb` with its `direct` integrator (primary and shadow rays), on
# the end-to-end scene (1280x960, a 1M-triangle mesh, a mirror sphere and a checker floor under
# a point light, 1 spp) or a scene given, converted by convert.py. Each round runs every
# renderer once, in an order that turns from round to round; all are pinned to one core
# (`taskset`) and asked for one thread. Reports medians and ranges of the whole command and of
# the render phase (whitted's "render", POV-Ray's "Trace Time", Mitsuba's "Rendering
# finished"), the ratios with their targets, and checks that the pictures agree.
#
# Usage: [WARM_GIB=N] bench/peers/run.sh [WHITTED] [ROUNDS] [OUT_DIR] [SCENE.toml]
# WARM_GIB=N first writes N GiB of memory once: on a VM whose kernel initialises its memory
# lazily (`deferred_init=lazy`, as Firecracker guests boot), memory never used since boot costs
# about 220 MB/s on first touch against 7 GB/s after, which would otherwise fall on whichever
# renderer first touches it.
# Needs: povray (apt-get install povray), mitsuba, numpy and pillow (pip install mitsuba numpy
# pillow), taskset (util-linux).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
whitted=$(realpath "${1:-$here/../../target/release/whitted}")
rounds=${2:-5}
out=$(realpath -m "${3:-$PWD/peers-run}")
scene=${4:-}
for tool in povray mitsuba taskset python3; do
  command -v "$tool" >/dev/null || { echo "run.sh: $tool not found (see the usage line)" >&2; exit 2; }
done
python3 -c "import numpy, PIL" 2>/dev/null || { echo "run.sh: pip install numpy pillow" >&2; exit 2; }
mkdir -p "$out"
if [ "${WARM_GIB:-0}" -gt 0 ]; then
  python3 -c "
import numpy as np
held = [np.ones(1 << 28, dtype=np.float32) for _ in range(${WARM_GIB})]
"
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
core=$(( $(nproc) - 1 ))
pin() { taskset -c "$core" "$@"; }

if [ -z "$scene" ]; then
  "$whitted" generate bumpy-sphere --triangles 1000000 -o "$work/bumpy1m.obj" -q
  cp "$here/e2e.toml" "$work/scene.toml"
  scene="$work/scene.toml"
fi
python3 "$here/convert.py" "$scene" "$work"
cp "$work/scene.pov" "$work/scene.xml" "$out/"

# One run of one renderer: "<name> <whole seconds> <render seconds>" on stdout.
run() {
  local name=$1 log="$work/$1.log" t0 t1 render
  t0=$(date +%s.%N)
  case $name in
    whitted-embree|whitted-native)
      pin "$whitted" render "$scene" -o "$out/$name.png" --threads 1 --backend "${name#whitted-}" 2>"$log"
      render=$(grep -o 'render [0-9.]* s' "$log" | awk '{print $2}') ;;
    povray)
      (cd "$work" && pin povray +Iscene.pov +O"$out/povray.png" +W"$width" +H"$height" -D +WT1 +FN -A -V 2>"$log")
      render=$(grep 'Trace Time' "$log" | sed 's/.*(\([0-9.]*\) seconds).*/\1/') ;;
    mitsuba)
      # (Mitsuba logs to stdout.)
      (cd "$work" && pin mitsuba -t 1 -m scalar_rgb -o "$work/mitsuba.pfm" scene.xml >"$log" 2>&1)
      render=$(grep 'Rendering finished' "$log" | sed 's/.*took \([0-9.]*\)\(m\?s\)).*/\1 \2/' |
        awk '{print ($2 == "ms") ? $1 / 1000 : $1}') ;;
  esac
  t1=$(date +%s.%N)
  echo "$name $(python3 -c "print(round($t1 - $t0, 3))") $render"
}

width=$(grep -m1 '^width' "$scene" | awk '{print $3}')
height=$(grep -m1 '^height' "$scene" | awk '{print $3}')
names=(whitted-embree whitted-native povray mitsuba)
: >"$out/times.txt"
for ((r = 0; r < rounds; r++)); do
  for ((k = 0; k < ${#names[@]}; k++)); do
    run "${names[$(( (k + r) % ${#names[@]} ))]}" | tee -a "$out/times.txt"
  done
done

# The pictures: whitted's against POV-Ray's (the same model), and whitted's against Mitsuba's
# on the check scene (what Mitsuba's direct integrator computes: no ambient, highlights or
# mirror, inverse-square light).
(cd "$work" && pin mitsuba -t 1 -m scalar_rgb -o "$work/check.pfm" check.xml >/dev/null 2>&1)
"$whitted" render "$work/check.toml" -o "$out/check-whitted.png" -q
{
  echo "whitted-native vs povray: $(python3 "$here/compare.py" "$out/whitted-native.png" "$out/povray.png")"
  echo "whitted-embree vs povray: $(python3 "$here/compare.py" "$out/whitted-embree.png" "$out/povray.png")"
  echo "whitted check vs mitsuba check: $(python3 "$here/compare.py" "$out/check-whitted.png" "$work/check.pfm" --png "$out/check-mitsuba.png")"
} | tee "$out/pictures.txt"
python3 "$here/summary.py" "$out/times.txt" "$out/pictures.txt" | tee "$out/summary.txt"
