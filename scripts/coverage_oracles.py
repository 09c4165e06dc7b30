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
and the coverage 15% below the landmarks' (issue 14's target), and one generator that does not
look at the holdout:
  landmarks turned     the landmarks and every landmark turned onto every other one (the
                       least-squares rotation about its centroid, augment/orientation.h): each
                       articulation in each landmark's orientation, at zero ARAP energy
  turned halfway       those, and each landmark also turned halfway between every two of its
                       turns (the rotation Q_j (Q_jᵀQ_k)^½, Q_i = I for its own orientation):
                       orientations between the landmarks' (issue 14, session 23)
  turned + mirrors     those of "landmarks turned", and the landmarks' mirror images
                       (augment.symmetry = mirror, read from the compare's GLASS run: its
                       landmarks after the given ones, listed as "mirror of" in landmarks.txt),
                       each also turned onto every landmark (issue 14, session 24); "–" when the
                       compare's GLASS run has none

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


def rotation_onto(X, T):
    """The proper rotation Q (det +1) minimising Σ‖(t − t̄) − Q(x − x̄)‖² (Kabsch)."""
    Xc, Tc = X - X.mean(0), T - T.mean(0)
    U, _, Vt = np.linalg.svd(Tc.T @ Xc)
    return U @ np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))]) @ Vt


def rotate_onto(X, T):
    """X turned about its centroid by the rotation that best maps it onto T (proper, det +1)."""
    c = X.mean(0)
    return (X - c) @ rotation_onto(X, T).T + c


def half_rotation(R):
    """The rotation S with S·S = R about R's own axis (the half angle, 0 ≤ θ/2 ≤ π/2)."""
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0))
    w, v = np.linalg.eig(R)
    axis = np.real(v[:, np.argmin(np.abs(w - 1))])  # the eigenvector of eigenvalue 1
    skew = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if skew @ axis < 0:  # the axis about which R turns by +angle (either sign at angle = π)
        axis = -axis
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    h = angle / 2
    return np.eye(3) + np.sin(h) * K + (1 - np.cos(h)) * K @ K


def halfway_turns(raw):
    """Each raw landmark turned halfway between every two of its orientations (its own and its
    turns onto the others), normalised: what the "turned halfway" set adds to turned(raw)."""
    out = []
    for i, a in enumerate(raw):
        c = a.mean(0)
        Q = [np.eye(3) if i == j else rotation_onto(a, b) for j, b in enumerate(raw)]
        for j in range(len(raw)):
            for k in range(j + 1, len(raw)):
                S = Q[j] @ half_rotation(Q[j].T @ Q[k])
                out.append(normalize((a - c) @ S.T + c))
    return out


def turned(raw):
    """Each raw landmark (#V×3) and its turns onto every other landmark, normalised."""
    return [normalize(a if i == j else rotate_onto(a, b))
            for i, a in enumerate(raw) for j, b in enumerate(raw)]


def mirror_images(folder, count):
    """The raw mirror images of the `count` landmarks that the compare's GLASS run added
    (augment.symmetry = mirror), or [] when it added none."""
    run = folder + "/methods/glass/run"
    try:
        listing = open(run + "/landmarks.txt").read().splitlines()
    except OSError:
        return []
    ids = [int(line.split()[0]) for line in listing
           if line and not line.startswith("#") and " mirror of " in line]
    if sorted(ids) != list(range(count, 2 * count)):
        return []
    return [read_obj(f"{run}/shapes/{i:06d}.obj") for i in ids]


def coverage(G, H):
    return np.mean([min(distance(h, g) for g in G) for h in H])


def oracles(folder):
    raw = [read_obj(f) for f in sorted(glob.glob(folder + "/landmarks/*.obj"))]
    L = np.array([normalize(x) for x in raw])
    H = np.array([normalize(read_obj(f)) for f in sorted(glob.glob(folder + "/holdout/*.obj"))])
    if len(L) < 2 or len(H) == 0:
        sys.exit(f"{folder}: needs landmarks/ (≥ 2 meshes) and holdout/ (a glass compare folder)")
    n = len(L)
    landmarks = coverage(L, H)
    ts = np.linspace(0, 1, 41)
    pairwise = np.mean([min(distance(h, normalize((1 - t) * L[i] + t * L[j]))
                            for i in range(n) for j in range(i + 1, n) for t in ts) for h in H])
    A = (L[1:] - L[0]).reshape(n - 1, -1).T
    span = []
    for h in H:
        w = np.linalg.lstsq(A, (h - L[0]).ravel(), rcond=None)[0]
        span.append(distance(h, L[0] + (A @ w).reshape(-1, 3)))
    T = turned(raw)
    M = mirror_images(folder, n)
    mirrored = (coverage(T + [normalize(m) for m in M] +
                         [normalize(rotate_onto(m, b)) for m in M for b in raw], H)
                if M else None)
    return (landmarks, pairwise, np.mean(span), coverage(T, H), coverage(T + halfway_turns(raw), H),
            mirrored)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print("| split | landmarks | pairwise interpolation | affine span | 15% below landmarks | "
          "landmarks turned | turned halfway | turned + mirrors |")
    print("|---|---|---|---|---|---|---|---|")
    for folder in sys.argv[1:]:
        lm, pair, span, turn, half, mir = oracles(folder.rstrip("/"))
        name = folder.rstrip("/").split("/")[-1]
        mirrored = "–" if mir is None else f"{mir:.5f} ({100 * (1 - mir / lm):.1f}% below)"
        print(f"| {name} | {lm:.5f} | {pair:.5f} | {span:.5f} | {0.85 * lm:.5f} | {turn:.5f} "
              f"({100 * (1 - turn / lm):.1f}% below) | {half:.5f} "
              f"({100 * (1 - half / lm):.1f}% below) | {mirrored} |")


if __name__ == "__main__":
    main()
