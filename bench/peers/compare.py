#!/usr/bin/env python3
"""The difference of two pictures: RMSE of their 8-bit sRGB values in [0, 1].

Usage: compare.py A B [--max RMSE] [--png OUT]
A and B are PNG (read as 8-bit sRGB) or PFM (linear, encoded to sRGB). Prints the RMSE and the
share of pixels whose largest channel differs by more than 0.1; exits 1 when the RMSE is above
--max. --png writes B (e.g. a PFM) as an sRGB PNG to look at.
"""
import sys

import numpy as np
from PIL import Image


def read(path):
    if path.endswith(".pfm"):
        with open(path, "rb") as f:
            kind = f.readline().strip()
            w, h = map(int, f.readline().split())
            scale = float(f.readline())
            data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
        lin = data.reshape(h, w, 3 if kind == b"PF" else 1)[::-1]
        lin = np.clip(np.nan_to_num(lin), 0.0, 1.0)
        srgb = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)
        return np.round(srgb * 255.0) / 255.0
    return np.asarray(Image.open(path).convert("RGB"), dtype=np.float64) / 255.0


def main():
    args = sys.argv[1:]
    limit, png = None, None
    if "--max" in args:
        k = args.index("--max")
        limit = float(args[k + 1])
        del args[k : k + 2]
    if "--png" in args:
        k = args.index("--png")
        png = args[k + 1]
        del args[k : k + 2]
    if len(args) != 2:
        sys.exit("usage: compare.py A B [--max RMSE] [--png OUT]")
    a, b = read(args[0]), read(args[1])
    if png:
        Image.fromarray((b * 255.0 + 0.5).astype(np.uint8)).save(png)
    if a.shape != b.shape:
        sys.exit(f"compare.py: {args[0]} is {a.shape}, {args[1]} is {b.shape}")
    rmse = float(np.sqrt(np.mean((a - b) ** 2)))
    far = float(np.mean(np.abs(a - b).max(axis=2) > 0.1))
    print(f"rmse {rmse:.4f} pixels_off_by_0.1 {far:.4f}")
    if limit is not None and rmse > limit:
        sys.exit(1)


if __name__ == "__main__":
    main()
