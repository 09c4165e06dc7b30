"""`glass eval` over the methods of `glass compare` folders, for the diagnostic scripts.

scripts/aligned_coverage.py and scripts/smoothness_scale.py score every method's generated set
again under other options; this module finds those sets, runs and caches the evaluations, and
prints one markdown table over the folders.
"""
import json
import os
import subprocess
import sys

# compare's method folders in its tables' order, with their labels.
METHODS = [("vanilla", "Vanilla VAE"), ("landmarks", "Landmarks"), ("interp", "+Interpolation"),
           ("interp-energy", "+Interp. +Energy"), ("limp", "LIMP-ARAP"),
           ("arap-interp", "+ARAP SI"), ("glass", "GLASS")]


def generated_of(compare, method):
    """The --generated argument glass eval takes for a method folder, or None when absent. A
    GLASS run is scored by its shapes folder, the set the run folder itself would give (same
    coverage and smoothness), so that glass eval skips the model's interpolation scores, which
    these scripts never read (about a minute per run and option)."""
    folder = os.path.join(compare, "methods", method)
    if method == "landmarks":
        return os.path.join(compare, "landmarks")
    if os.path.isfile(os.path.join(folder, "run", "glass-folder")):
        return os.path.join(folder, "run", "shapes")
    if os.path.isfile(os.path.join(folder, "model.vae")):
        return os.path.join(folder, "model.vae")
    return None


def evaluate(glass, compare, generated, flags, out, tag):
    """glass eval's metrics.json of `generated` against the compare's holdout with the extra
    `flags`, kept as OUT/SPLIT-TAG.json and reused when present; None when generated is None."""
    path = os.path.join(out, "%s-%s.json" % (os.path.basename(compare.rstrip("/")), tag))
    if not os.path.isfile(path):
        if generated is None:
            return None
        subprocess.run([glass, "eval", "--generated", generated, "--holdout",
                        os.path.join(compare, "holdout")] + flags + ["--out", path],
                       check=True, stdout=subprocess.DEVNULL)
    with open(path) as f:
        return json.load(f)


def main(argv, doc, header, methods, variants, score, rows):
    """Usage OUT COMPARE…: prints `header` (markdown heading lines), then for each folder
    rows(split, {variant: {method: score(glass, compare, method, variant, out)}}) over the
    (method, label) pairs of `methods`."""
    if len(argv) < 3:
        sys.stderr.write(doc)
        return 2
    out, compares = argv[1], argv[2:]
    glass = os.environ.get("GLASS", os.path.join(os.path.dirname(__file__), "..", "build", "src",
                                                 "glass"))
    os.makedirs(out, exist_ok=True)
    print(header)
    for compare in compares:
        split = os.path.basename(compare.rstrip("/"))
        scores = {v: {m: score(glass, compare, m, v, out) for m, _ in methods} for v in variants}
        for r in rows(split, scores):
            print(r)
    return 0

