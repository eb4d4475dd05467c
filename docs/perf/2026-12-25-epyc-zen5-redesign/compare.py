"""Summarises run.sh's output: validate's verdicts and figures before and after, and the bench's
rates after over before (medians over the rounds, with their spread)."""
import glob, json, os, statistics, sys

out = sys.argv[1]
print("validate (passed, image PSNR dB, primary-ray agreement), before -> after:")
for after in sorted(glob.glob(os.path.join(out, "validate-after-*.json"))):
    before = after.replace("validate-after-", "validate-before-")
    a, b = json.load(open(after)), json.load(open(before))
    fig = lambda r: (r["passed"], round(r["psnr_db"], 2), round(r["families"]["primary"]["agreement"], 6))
    print(f"  {os.path.basename(after)[15:-5]:12} {fig(b)} -> {fig(a)}")
runs = {w: [json.load(open(p)) for p in sorted(glob.glob(os.path.join(out, f"bench-{w}-*.json")))] for w in ("before", "after")}
print("bench, after / before (median of the rounds' ratios, range):")
kinds = ["primary_mrays", "coherent_primary_mrays", "incoherent_mrays", "shadow_mrays", "build_ms"]
for i, inp in enumerate(runs["after"][0]["inputs"]):
    for backend in sorted(inp["backends"]):
        cells = []
        for k in kinds:
            ratios = [a["inputs"][i]["backends"][backend][k] / b["inputs"][i]["backends"][backend][k]
                      for a, b in zip(runs["after"], runs["before"])]
            cells.append(f"{k.replace('_mrays', '').replace('_primary', '')} {statistics.median(ratios):.3f} ({min(ratios):.3f}-{max(ratios):.3f})")
        print(f"  {inp['name']:20} {backend:7} " + ", ".join(cells))
    agree = [r["inputs"][i]["agreement"] for r in runs["after"] + runs["before"]]
    print(f"  {inp['name']:20} agreement between the backends: {min(agree):.6f} to {max(agree):.6f}")
