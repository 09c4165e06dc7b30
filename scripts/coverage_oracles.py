#!/usr/bin/python3
"""How far a split's holdout is from anything its landmarks can blend into (issue 14).

For each `glass compare` folder (its landmarks/ and holdout/ at working resolution), prints the
coverage (glass eval's metric: every shape centred on its bounding box and scaled to unit
diagonal, mean per-vertex distance, mean over the holdout of the nearest) of three sets that use
the holdout itself, so they are bounds for blending, not generators:
  landmarks            the landmarks alone (the compare's `landmarks` row)
  pairwise             the best of 41 linear interpolants of every landmark pair, per holdout shape
  affine span          per holdout shape, its least-squares projection onto the affine span of
                       the landmarks (any blend of all of them, weights unconstrained)
and the coverage 15% below the landmarks' (issue 14's target).

Usage: scripts/coverage_oracles.py out/compare/Horses-5 [more compare folders]
Needs Debian's python3-numpy (scripts/install-deps.sh).
"""
import glob
import sys

import numpy as np


def read_obj(path):
    with open(path) as f:
        return np.array([[float(x) for x in l.split()[1:4]] for l in f if l.startswith("v ")])


def normalize(X):
    lo, hi = X.min(0), X.max(0)
    return (X - (lo + hi) / 2) / np.linalg.norm(hi - lo)


def distance(a, b):
    return np.linalg.norm(a - b, axis=1).mean()


def oracles(folder):
    L = np.array([normalize(read_obj(f)) for f in sorted(glob.glob(folder + "/landmarks/*.obj"))])
    H = np.array([normalize(read_obj(f)) for f in sorted(glob.glob(folder + "/holdout/*.obj"))])
    if len(L) < 2 or len(H) == 0:
        sys.exit(f"{folder}: needs landmarks/ (≥ 2 meshes) and holdout/ (a glass compare folder)")
    n = len(L)
    landmarks = np.mean([min(distance(h, l) for l in L) for h in H])
    ts = np.linspace(0, 1, 41)
    pairwise = np.mean([min(distance(h, normalize((1 - t) * L[i] + t * L[j]))
                            for i in range(n) for j in range(i + 1, n) for t in ts) for h in H])
    A = (L[1:] - L[0]).reshape(n - 1, -1).T
    span = []
    for h in H:
        w = np.linalg.lstsq(A, (h - L[0]).ravel(), rcond=None)[0]
        span.append(distance(h, L[0] + (A @ w).reshape(-1, 3)))
    return landmarks, pairwise, np.mean(span)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print("| split | landmarks | pairwise interpolation | affine span | 15% below landmarks |")
    print("|---|---|---|---|---|")
    for folder in sys.argv[1:]:
        lm, pair, span = oracles(folder.rstrip("/"))
        name = folder.rstrip("/").split("/")[-1]
        print(f"| {name} | {lm:.5f} | {pair:.5f} | {span:.5f} | {0.85 * lm:.5f} |")


if __name__ == "__main__":
    main()
