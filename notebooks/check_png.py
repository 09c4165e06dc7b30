"""Checks that figures are real pictures: readable PNGs of at least MIN×MIN pixels, with enough
distinct colours, enough non-white pixels, and enough coloured ("shape") pixels — the shaded
meshes, scatter points, bars and curves; axes and text are black or grey and do not count.

usage: check_png.py [--min 300] FILE.png...   exit 1 naming the first bad file
"""
import argparse
import sys

import matplotlib.image as mpimg
import numpy as np

p = argparse.ArgumentParser()
p.add_argument("--min", type=int, default=300, help="smallest width and height in pixels")
p.add_argument("--colours", type=int, default=32, help="fewest distinct colours")
p.add_argument("--ink", type=float, default=0.02, help="smallest fraction of non-white pixels")
p.add_argument("--shape", type=float, default=0.001,
               help="smallest fraction of coloured pixels (saturation > 0.25)")
p.add_argument("files", nargs="+")
a = p.parse_args()
bad = []
for f in a.files:
    try:
        img = mpimg.imread(f)
    except Exception as e:  # noqa: BLE001 — any reader error is a bad file
        bad.append(f"{f}: not a readable PNG ({e})")
        continue
    h, w = img.shape[:2]
    rgb = (np.asarray(img[..., :3]) * 255).round().astype(np.uint8).reshape(-1, 3)
    colours = len(np.unique(rgb[:, 0].astype(np.int64) * 65536 + rgb[:, 1] * 256 + rgb[:, 2]))
    ink = float(np.mean(np.any(rgb < 245, axis=1)))
    hi, lo = rgb.max(axis=1).astype(float), rgb.min(axis=1).astype(float)
    shape = float(np.mean((hi > 50) & ((hi - lo) > 0.25 * hi)))
    problems = []
    if h < a.min or w < a.min:
        problems.append(f"{w}x{h} pixels, below {a.min}x{a.min}")
    if colours < a.colours:
        problems.append(f"{colours} distinct colours, fewer than {a.colours}")
    if ink < a.ink:
        problems.append(f"{100 * ink:.1f}% non-white pixels, below {100 * a.ink:.0f}%")
    if shape < a.shape:
        problems.append(f"{100 * shape:.2f}% coloured pixels, below {100 * a.shape:.1f}%")
    print(f"{f}: {w}x{h}, {colours} colours, {100 * ink:.1f}% drawn, {100 * shape:.1f}% coloured" +
          (" — BAD: " + "; ".join(problems) if problems else ""))
    if problems:
        bad.append(f"{f}: " + "; ".join(problems))
if bad:
    sys.exit("check_png: " + "\n".join(bad))
