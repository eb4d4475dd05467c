#!/bin/bash
# The redesign's proof of no change in behaviour: the SHA-256 of a set of renders, `validate` on
# every scene, and `whitted bench` on the same rays, with the binary before and after, the two
# alternating for the benchmarks. Usage, from the repository's root:
#   docs/perf/2026-12-25-epyc-zen5-redesign/run.sh OLD_WHITTED NEW_WHITTED [ROUNDS]
# OLD here was f3c58ec with the EXR line-order fix of 5b979f7 applied (before it, EXR blocks were
# written in completion order, so the same image could be another file).
set -euo pipefail
OLD=$1 NEW=$2 ROUNDS=${3:-3}
OUT=$(dirname "$0")
scripts/render_hashes.sh "$OLD" > "$OUT/hashes-before.txt"
scripts/render_hashes.sh "$NEW" > "$OUT/hashes-after.txt"
diff "$OUT/hashes-before.txt" "$OUT/hashes-after.txt" && echo "renders: identical ($(wc -l < "$OUT/hashes-after.txt") files)"
for scene in scenes/*.toml; do
  for which in before after; do
    bin=$OLD; [ "$which" = after ] && bin=$NEW
    "$bin" validate -q "$scene" --rays 20000 --json "$OUT/validate-$which-$(basename "$scene" .toml).json" > /dev/null
  done
done
INPUTS=(sphere-100k city-300k scenes/showcase.toml)
for round in $(seq 1 "$ROUNDS"); do
  for which in before after; do
    bin=$OLD; [ "$which" = after ] && bin=$NEW
    "$bin" bench -q "${INPUTS[@]}" --reps 5 --json "$OUT/bench-$which-$round.json" > /dev/null
  done
done
python3 "$OUT/compare.py" "$OUT"
