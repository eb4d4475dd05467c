#!/usr/bin/env bash
# The lean native build: peak memory at 10M and 100M triangles (generated bumpy spheres, binary
# PLY without normals, in bench/peers/e2e.toml at 1280x960, 1 spp, both cores) against
# `whitted info`'s prediction; and, given an older binary, the native trace and build speed of
# both on the 10M mesh: `whitted bench` rounds alternating between them, each figure as the
# native backend's speed over Embree's in the same run (Embree is the same in both, so the
# ratio cancels the machine's drift), medians and ranges over the rounds.
# Usage: run.sh [WHITTED] [BEFORE] [ROUNDS]  (about 2 GB of disk and 6 GB of memory)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
whitted=$(realpath "${1:-$here/../../../target/release/whitted}")
before=${2:+$(realpath "$2")}
rounds=${3:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for n in 10000000 100000000; do
  "$whitted" generate bumpy-sphere --triangles $n --no-normals -o "$work/mesh.ply" -q
  sed 's/bumpy1m.obj/mesh.ply/' "$here/../../../bench/peers/e2e.toml" > "$work/scene.toml"
  echo "== $n triangles"
  "$whitted" info "$work/scene.toml" | grep -E 'triangles|memory'
  /usr/bin/time -f "native: peak resident %M kB, whole %e s" "$whitted" render "$work/scene.toml" \
    -o "$work/native.png" --backend native 2>&1 | grep -E 'load|peak|resident'
  if [ $n = 10000000 ] && [ -n "$before" ]; then
    cp "$work/mesh.ply" "$work/m10.ply"
    for r in $(seq "$rounds"); do
      for w in before after; do
        bin=$whitted; [ $w = before ] && bin=$before
        "$bin" bench "$work/m10.ply" --reps 5 --json "$work/$w-$r.json" -q
      done
    done
  fi
done
[ -n "$before" ] || exit 0
python3 - "$work" "$rounds" <<'PYEOF'
import json, statistics, sys
work, rounds = sys.argv[1], int(sys.argv[2])
keys = ["primary_mrays", "coherent_primary_mrays", "incoherent_mrays", "shadow_mrays",
        "coherent_shadow_mrays"]
def ratios(w):
    out = {k: [] for k in keys + ["build_ms"]}
    for r in range(1, rounds + 1):
        b = json.load(open(f"{work}/{w}-{r}.json"))["inputs"][0]["backends"]
        for k in keys:
            out[k].append(b["native"][k] / b["embree"][k])
        out["build_ms"].append(b["embree"]["build_ms"] / b["native"]["build_ms"])
    return out
before, after = ratios("before"), ratios("after")
print("native over Embree in the same run (higher is faster), medians [ranges] of", rounds, "rounds")
for k in keys + ["build_ms"]:
    mb, ma = statistics.median(before[k]), statistics.median(after[k])
    print(f"{k:24} before {mb:.3f} [{min(before[k]):.3f}-{max(before[k]):.3f}]"
          f"  after {ma:.3f} [{min(after[k]):.3f}-{max(after[k]):.3f}]  after/before {ma / mb:.3f}")
PYEOF
