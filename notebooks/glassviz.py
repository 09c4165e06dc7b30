"""Reading glass output folders and drawing meshes, for the notebooks (issue 7).

Everything numeric comes from glass's files (codes.csv, manifest.csv, attempts.csv, metrics.csv,
the meshes, and `glass interpolate` / `glass energy` for decodes); this module only reads,
selects and draws. Rendering is a software painter's algorithm over matplotlib polygons: fixed
camera, Lambert shading, deterministic output.
"""
import csv
import os
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402


def params():
    """The notebook parameters from the environment: run folder, figure folder, glass binary."""
    run = os.environ.get("GLASS_RUN", "../out/augment")
    figures = os.environ.get("GLASS_FIGURES", os.path.join(run, "figures"))
    os.makedirs(figures, exist_ok=True)
    here = os.path.dirname(os.path.abspath(__file__))
    glass = os.environ.get("GLASS", os.path.join(here, "..", "build", "src", "glass"))
    return run, figures, glass


def read_obj(path):
    """(V #V×3 float, F #F×3 int) of a triangle OBJ as glass writes it."""
    V, F = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                V.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                F.append([int(x.split("/")[0]) - 1 for x in line.split()[1:4]])
    return np.asarray(V), np.asarray(F, dtype=int)


def read_csv(path):
    """Rows of a CSV file as dicts (header line first)."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def read_manifest(run):
    """manifest.csv as dict rows plus numeric arrays id, parent, root, round."""
    rows = read_csv(os.path.join(run, "manifest.csv"))
    arr = {k: np.array([int(r[k]) for r in rows]) for k in ("id", "parent", "root", "round")}
    return rows, arr


def read_codes(run):
    """codes.csv of the final model (one row per shape id): ids, Z (#shapes×K)."""
    rows = read_csv(os.path.join(run, "codes.csv"))
    ids = np.array([int(r["id"]) for r in rows])
    keys = [k for k in rows[0] if k.startswith("z_")]
    Z = np.array([[float(r[k]) for k in keys] for r in rows])
    return ids, Z


def landmark_count(run):
    with open(os.path.join(run, "landmarks.txt")) as f:
        return sum(1 for line in f if line.strip() and not line.startswith("#"))


def read_shapes(run, rows):
    """The shapes of manifest rows, each normalised as glass's metrics do (centred on its
    bounding box, unit diagonal) and flattened: #shapes×3N."""
    X = []
    for r in rows:
        V, _ = read_obj(os.path.join(run, r["file"]))
        lo, hi = V.min(0), V.max(0)
        X.append(((V - (lo + hi) / 2) / max(np.linalg.norm(hi - lo), 1e-300)).ravel())
    return np.asarray(X)


def landmark_plane(X, L):
    """Rows of X (#shapes×3N, landmarks first) projected onto the plane of the landmarks' two
    largest principal directions, through their mean: a linear map, so distances along that
    plane are the shapes' own (in the metrics' units) and each blend of two landmarks is the
    segment between them; with 2 landmarks, their axis and the set's next principal direction."""
    mu = X[:L].mean(0)
    _, _, Vt = np.linalg.svd(X[:L] - mu, full_matrices=False)
    axes = Vt[: min(2, L - 1)]
    if len(axes) < 2:  # two landmarks span a line: add the set's largest direction off it
        R = (X - mu) - ((X - mu) @ axes.T) @ axes
        axes = np.vstack([axes, np.linalg.svd(R, full_matrices=False)[2][:1]])
    return (X - mu) @ axes.T


def farthest_points(Z, count, start):
    """Greedy farthest-point selection on the rows of Z, from the rows in `start`."""
    chosen = list(start)
    d = np.min(np.linalg.norm(Z[:, None, :] - Z[None, chosen, :], axis=2), axis=1)
    while len(chosen) < min(count + len(start), len(Z)):
        k = int(np.argmax(d))
        chosen.append(k)
        d = np.minimum(d, np.linalg.norm(Z - Z[k], axis=1))
    return chosen[len(start):]


class Camera:
    """A fixed orthographic camera for every shape of a set: it looks along the smallest
    principal axis of the reference shapes taken together (each centred; e.g. the landmarks), so
    the plane in which they differ most faces the viewer (a side view of an animal, a tentacle's
    bending plane). The picture's up is the data's up axis (`up`, default +y, the OBJ convention
    of the Sumner-Popovic animals; GLASS_UP=x|y|z|-x|-y|-z overrides) projected onto that plane,
    so a horse stands; where the data's up is nearly the viewing axis (a shape lying in that
    plane) the second principal axis is up instead."""

    def __init__(self, references, up=None):
        if isinstance(references, np.ndarray):
            references = [references]
        c = np.concatenate([R - R.mean(axis=0) for R in references])
        _, _, vt = np.linalg.svd(c, full_matrices=False)
        self.view = vt[2]
        world_up = self.axis(up or os.environ.get("GLASS_UP", "y"))
        along = float(np.dot(world_up, self.view))
        if abs(along) < 0.9:
            self.up = world_up - along * self.view
            self.up /= np.linalg.norm(self.up)
        else:
            self.up = vt[1]
            if np.dot(c[np.argmax(np.abs(c @ self.up))], self.up) < 0:
                self.up = -self.up
        # Deterministic view sign: the first vertex on the positive side; right completes a
        # right-handed frame (right x up = view, the viewer on +view).
        if np.dot(c[np.argmax(np.abs(c @ self.view))], self.view) < 0:
            self.view = -self.view
        self.right = np.cross(self.up, self.view)
        self.light = (0.3 * self.right + 0.5 * self.up + 0.8 * self.view)
        self.light /= np.linalg.norm(self.light)

    @staticmethod
    def axis(name):
        """The unit world axis named "x", "y", "z", "-x", "-y" or "-z"."""
        sign = -1.0 if name.startswith("-") else 1.0
        key = name.lstrip("+-")
        if key not in ("x", "y", "z"):
            raise ValueError(f"GLASS_UP {name!r}: use x, y, z, -x, -y or -z")
        return sign * np.eye(3)["xyz".index(key)]


def draw_mesh(ax, V, F, camera, color=(0.55, 0.62, 0.85), extent=None):
    """Draws mesh (V, F) on axes `ax` seen by `camera`, shaded, back to front."""
    c = V - 0.5 * (V.min(axis=0) + V.max(axis=0))
    x, y, depth = c @ camera.right, c @ camera.up, c @ camera.view
    P = np.stack([x, y], axis=1)[F]  # (#F, 3, 2)
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-30
    facing = n @ camera.view
    n[facing < 0] *= -1  # two-sided lighting
    shade = 0.25 + 0.75 * np.clip(n @ camera.light, 0, 1)
    order = np.argsort(depth[F].mean(axis=1))  # the viewer is on +view: far faces first
    colors = np.clip(np.outer(shade, color), 0, 1)
    ax.add_collection(PolyCollection(P[order], facecolors=colors[order], edgecolors="none",
                                     antialiased=False))
    r = extent if extent is not None else 0.55 * max(np.ptp(x), np.ptp(y))
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal")
    ax.axis("off")


def glass_energy(glass, rest, deformed):
    """Relative ARAP energy of mesh file `deformed` w.r.t. `rest`, from `glass energy`."""
    out = subprocess.run([glass, "energy", rest, deformed], check=True, capture_output=True,
                         text=True).stdout.split()
    return float(out[out.index("relative") + 1])


def save(fig, path):
    """Writes the figure (its bounding box grown to every label, none clipped) and, in a notebook,
    shows it inline so that the executed notebook keeps the picture."""
    fig.savefig(path, dpi=100, facecolor="white", bbox_inches="tight", pad_inches=0.1)
    try:
        from IPython import get_ipython
        from IPython.display import Image, display
        if get_ipython() is not None:
            display(Image(filename=path))
    except ImportError:
        pass
    plt.close(fig)
    print("wrote", path)
