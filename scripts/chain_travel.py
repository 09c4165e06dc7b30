#!/usr/bin/env python3
"""How far a glass augment run's chains travel, by depth (issue 14's diagnostic).

Usage: scripts/chain_travel.py RUN [--json FILE]     (Debian python3 with numpy)

Every shape of RUN/manifest.csv descends from a landmark through its parents; its depth is the
number of steps from that landmark. Per depth the table gives the median of
  step      distance to the parent,
  root      distance to the root landmark,
  nearest   distance to the nearest landmark (the novelty of `glass eval`),
  path      the summed steps from the root,
  root/path how straight the chain is (1: every step leads away from the root),
distances being mean vertex distances after each shape is centred on its bounding box and
scaled to unit diagonal: the units of `glass eval`'s novelty and coverage. The last lines compare the landmarks' spacing (median
distance of a landmark to its nearest other) with the median step: the depth a straight chain
needs to reach the next landmark; and the novelty of all new shapes (median and max).
"""
import csv
import json
import os
import sys

import numpy as np


def read_obj_vertices(path):
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                rows.append([float(x) for x in line.split()[1:4]])
    if not rows:
        sys.exit(f"chain_travel.py: {path}: no vertices")
    return np.array(rows)


def main():
    args = sys.argv[1:]
    if not args or args[0] in ("-h", "--help"):
        print(__doc__)
        sys.exit(0 if args else 2)
    run = args[0]
    json_out = args[args.index("--json") + 1] if "--json" in args else None
    manifest = os.path.join(run, "manifest.csv")
    if not os.path.isfile(manifest):
        sys.exit(f"chain_travel.py: {manifest}: not found (not a glass augment run?)")
    with open(manifest) as f:
        reader = csv.reader(line for line in f if not line.startswith("#"))
        header = next(reader)
        col = {name.strip(): i for i, name in enumerate(header)}
        rows = list(reader)
    for name in ("id", "file", "parent", "root"):
        if name not in col:
            sys.exit(f"chain_travel.py: {manifest}: no '{name}' column")
    parent, root, shape = {}, {}, {}
    for r in rows:
        i = int(r[col["id"]])
        parent[i], root[i] = int(r[col["parent"]]), int(r[col["root"]])
        shape[i] = read_obj_vertices(os.path.join(run, r[col["file"]]))
    landmarks = sorted(i for i in parent if parent[i] < 0)
    for i, X in shape.items():  # glass eval's NormalizeEach: own box centred, unit diagonal
        lo, hi = X.min(0), X.max(0)
        shape[i] = (X - (lo + hi) / 2) / np.linalg.norm(hi - lo)

    def dist(a, b):
        return float(np.linalg.norm(shape[a] - shape[b], axis=1).mean())

    depth, path = {}, {}
    for i in sorted(parent):  # parents have smaller ids
        p = parent[i]
        depth[i] = 0 if p < 0 else depth[p] + 1
        path[i] = 0.0 if p < 0 else path[p] + dist(i, p)
    by_depth = {}
    for i in parent:
        if depth[i] > 0:
            by_depth.setdefault(depth[i], []).append(i)
    table = []
    print("depth  shapes  step    root    nearest  path    root/path")
    for d in sorted(by_depth):
        ids = by_depth[d]
        step = np.median([dist(i, parent[i]) for i in ids])
        to_root = np.array([dist(i, root[i]) for i in ids])
        nearest = np.median([min(dist(i, l) for l in landmarks) for i in ids])
        lengths = np.array([path[i] for i in ids])
        row = dict(depth=d, shapes=len(ids), step=float(step), root=float(np.median(to_root)),
                   nearest=float(nearest), path=float(np.median(lengths)),
                   straightness=float(np.median(np.divide(
                       to_root, lengths, out=np.ones_like(lengths), where=lengths > 0))))
        table.append(row)
        print(f"{d:5d}  {len(ids):6d}  {step:.4f}  {row['root']:.4f}  {nearest:.4f}   "
              f"{row['path']:.4f}  {row['straightness']:.2f}")
    spacing = float(np.median([min(dist(a, b) for b in landmarks if b != a) for a in landmarks]))
    new = [i for i in parent if parent[i] >= 0]
    step_all = float(np.median([dist(i, parent[i]) for i in new]))
    novelty = [min(dist(i, l) for l in landmarks) for i in new]
    print(f"novelty (nearest landmark) median {np.median(novelty):.4f}, max {max(novelty):.4f}")
    print(f"landmark spacing (median nearest other) {spacing:.4f}; median step {step_all:.4f}; "
          f"a straight chain needs depth {spacing / step_all:.1f} to reach the next landmark, "
          f"the run's deepest shape is at depth {max(by_depth)}")
    if json_out:
        with open(json_out, "w") as f:
            json.dump(dict(run=run, by_depth=table, landmark_spacing=spacing, median_step=step_all,
                           max_depth=max(by_depth), novelty_median=float(np.median(novelty)),
                           novelty_max=float(max(novelty))), f, indent=1)


if __name__ == "__main__":
    main()
