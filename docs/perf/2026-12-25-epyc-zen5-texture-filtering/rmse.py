"""RMSE (8-bit sRGB values in [0, 1]) of each filter's renders against the reference, as
rmse.tsv and a plot, rmse.svg. Usage: rmse.py RENDERS_DIR OUT_DIR"""
import sys
from pathlib import Path

import numpy as np
from PIL import Image

renders, out = Path(sys.argv[1]), Path(sys.argv[2])
filters = ["ewa", "trilinear", "bilinear", "nearest"]
spps = [1, 4, 16, 64]
load = lambda p: np.asarray(Image.open(p).convert("RGB"), dtype=np.float64) / 255
rows = ["scene\tfilter\tspp\trmse"]
table = {}
for scene in ["grazing", "tiled"]:
    ref = load(renders / f"{scene}-ref.png")
    for f in filters:
        for s in spps:
            e = float(np.sqrt(((load(renders / f"{scene}-{f}-{s}.png") - ref) ** 2).mean()))
            table[(scene, f, s)] = e
            rows.append(f"{scene}\t{f}\t{s}\t{e:.4f}")
(out / "rmse.tsv").write_text("\n".join(rows) + "\n")
print("\n".join(rows))

# A log-log plot, one panel a scene, one line a filter.
W, H, pad = 360, 260, 50
colours = {"ewa": "#1b9e77", "trilinear": "#7570b3", "bilinear": "#d95f02", "nearest": "#999999"}
# Dashed where a line may lie on another (the checker is the same for ewa and trilinear, and
# for bilinear and nearest).
dashes = {"ewa": "", "trilinear": ' stroke-dasharray="6 4"', "bilinear": "", "nearest": ' stroke-dasharray="6 4"'}
lo, hi = np.log10(0.003), np.log10(0.2)
svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{2 * W}" height="{H}" font-family="sans-serif" font-size="11">']
for k, scene in enumerate(["grazing", "tiled"]):
    x0 = k * W
    px = lambda s: x0 + pad + (np.log2(s) / np.log2(64)) * (W - pad - 20)
    py = lambda e: 20 + (hi - np.log10(max(e, 10 ** lo))) / (hi - lo) * (H - pad - 20)
    svg.append(f'<text x="{x0 + W / 2}" y="14" text-anchor="middle">scenes/{scene}.toml</text>')
    svg.append(f'<rect x="{x0 + pad}" y="20" width="{W - pad - 20}" height="{H - pad - 20}" fill="none" stroke="#000"/>')
    for s in spps:
        svg.append(f'<text x="{px(s)}" y="{H - pad + 14}" text-anchor="middle">{s}</text>')
    svg.append(f'<text x="{x0 + W / 2}" y="{H - 12}" text-anchor="middle">samples per pixel</text>')
    for e in [0.005, 0.01, 0.02, 0.05, 0.1]:
        svg.append(f'<text x="{x0 + pad - 4}" y="{py(e) + 4}" text-anchor="end">{e}</text>')
        svg.append(f'<line x1="{x0 + pad}" x2="{x0 + W - 20}" y1="{py(e)}" y2="{py(e)}" stroke="#ddd"/>')
    if k == 0:
        svg.append(f'<text x="12" y="{H / 2}" transform="rotate(-90 12 {H / 2})" text-anchor="middle">RMSE against 256 spp</text>')
    for j, f in enumerate(filters):
        pts = " ".join(f"{px(s):.1f},{py(table[(scene, f, s)]):.1f}" for s in spps)
        svg.append(f'<polyline points="{pts}" fill="none" stroke="{colours[f]}" stroke-width="2"{dashes[f]}/>')
        svg.append(f'<text x="{x0 + W - 90}" y="{34 + 14 * j}" fill="{colours[f]}">{f}</text>')
svg.append("</svg>")
(out / "rmse.svg").write_text("\n".join(svg) + "\n")
