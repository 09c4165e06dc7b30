#!/usr/bin/env python3
"""The README's conversion table (issue 14): the GLASS authors' projection energy (mean over
vertices of the mean-value one-ring ARAP energy at unit diagonal) against glass's relative energy,
per shared dataset, at full and at working resolution.

For each dataset the first pose is the rest and every other pose a deformation of it;
`glass energy --convention paper` gives both energies of each pair. The ratio relative/paper
converts a threshold from the paper's units into glass's; the uniform-strain ratio (1 / the
paper's energy scale) is the same conversion for a strain spread evenly over the mesh.

Usage: scripts/energy_conventions.py [OUT]   (default out/energy-conventions; GLASS and DATA
environment variables as in the other scripts)
"""
import os
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GLASS = os.environ.get("GLASS", os.path.join(ROOT, "build/src/glass"))
DATA = os.environ.get("DATA", os.path.join(ROOT, "..", "shared", "data"))
OUT = sys.argv[1] if len(sys.argv) > 1 else "out/energy-conventions"
VERTICES = 1000
DATASETS = ["horse-poses", "horse-gallop", "cat-poses", "lion-poses", "cactus"]
MESH = (".obj", ".off", ".ply")


def glass(*args):
    return subprocess.run([GLASS, *args], check=True, capture_output=True, text=True).stdout


def meshes(folder):
    return sorted(os.path.join(folder, f) for f in os.listdir(folder) if f.endswith(MESH))


def vertices(path):
    if path.endswith(".obj"):
        with open(path) as f:
            return sum(1 for line in f if line.startswith("v "))
    with open(path, errors="replace") as f:  # PLY/OFF header
        for line in f:
            if line.startswith("element vertex"):
                return int(line.split()[2])
            parts = line.split()
            if len(parts) == 3 and all(p.isdigit() for p in parts):
                return int(parts[0])
    return 0


def row(name, folder):
    files = meshes(folder)
    rest, others = files[0], files[1:]
    ratios, paper, relative = [], [], []
    uniform = 0.0
    for f in others:
        w = glass("energy", rest, f, "--convention", "paper").split()
        p, r, uniform = float(w[1]), float(w[3]), float(w[8])
        paper.append(p)
        relative.append(r)
        ratios.append(r / p)
    k = statistics.median(ratios)
    return (f"| {name} | {vertices(rest)} | {len(others)} | {statistics.median(paper):.3g} | "
            f"{statistics.median(relative):.3g} | {k:.3g} ({min(ratios):.3g}–{max(ratios):.3g}) | "
            f"{uniform:.3g} | {1e-5 * k:.1e} | {1e-4 * k:.1e} | {1e-3 * k:.1e} |")


def main():
    os.makedirs(OUT, exist_ok=True)
    print("| data | vertices | pairs | paper energy (median) | relative (median) | ratio "
          "relative/paper (min–max) | uniform-strain ratio | τ 1e-5 → | τ 1e-4 → | reject 1e-3 → |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in DATASETS:
        src = os.path.join(DATA, name)
        if not os.path.isdir(src):
            print(f"energy_conventions.py: {src} not found, skipped", file=sys.stderr)
            continue
        print(row(name, src))
        low = os.path.join(OUT, f"{name}-{VERTICES}")
        if not os.path.isdir(low):
            glass("decimate", "--data", src, "--vertices", str(VERTICES), "--out", low)
        print(row(f"{name} at {VERTICES}", low))
    # The built-in tentacle: its five poses as the landmarks of a one-epoch run.
    tent = os.path.join(OUT, "tentacle")
    if not os.path.isdir(tent):
        cfg = os.path.join(OUT, "tentacle.json")
        with open(cfg, "w") as f:
            f.write('{"augment": {"target": 6, "max_rounds": 1, "first_epochs": 1, '
                    '"final_training": false}}\n')
        glass("augment", "--out", tent, "--config", cfg)
    shapes = os.path.join(OUT, "tentacle-poses")
    os.makedirs(shapes, exist_ok=True)
    for i in range(5):
        src = os.path.join(tent, "shapes", f"{i:06d}.obj")
        dst = os.path.join(shapes, f"{i:06d}.obj")
        if not os.path.exists(dst):
            with open(src) as a, open(dst, "w") as b:
                b.write(a.read())
    print(row("tentacle (built-in)", shapes))


if __name__ == "__main__":
    main()
