#!/usr/bin/python3
"""Coverage with and without orientation, for every method of `glass compare` folders (issue 14).

glass's coverage (the paper's) compares poses as normalised, so a holdout pose that differs from
every generated one by a global rotation counts as uncovered, although the ARAP energy, and so
every ARAP-based generator, cannot tell the two apart. This scores each method's generated set
again with `glass eval --alignment rigid` (each generated pose rotated onto each holdout pose by the
least-squares rotation first) and prints, per split, both coverages of every method divided by
the split's Vanilla VAE's, and each method's gain over the landmarks alone.

The generated sets are the compare's own: a GLASS run's shapes, the landmarks, and 2000 decodes
of each VAE method's model at scale 0.1 with seed 0 (compare's defaults, so the unaligned column
reproduces compare's metrics.json). Deep-MCMC is left out: compare does not store its HMC codes
(`glass compare --alignment rigid --methods vanilla,deep-mcmc` with the compare's own config reruns
it aligned).

Usage: scripts/aligned_coverage.py OUT COMPARE… (e.g. out/paper/Horses-5 out/paper/Lions-5);
each evaluation is kept as OUT/SPLIT-METHOD-{none,rigid}.json and reused when present.
GLASS environment variable: the glass binary (default build/src/glass).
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
    """The --generated argument glass eval takes for a method folder, or None when absent."""
    folder = os.path.join(compare, "methods", method)
    if method == "landmarks":
        return os.path.join(compare, "landmarks")
    if os.path.isfile(os.path.join(folder, "run", "glass-folder")):
        return os.path.join(folder, "run")
    if os.path.isfile(os.path.join(folder, "model.vae")):
        return os.path.join(folder, "model.vae")
    return None


def evaluate(glass, compare, method, align, out):
    """glass eval's coverage of the method's set against the compare's holdout (cached)."""
    path = os.path.join(out, "%s-%s-%s.json" % (os.path.basename(compare.rstrip("/")), method,
                                                align))
    if not os.path.isfile(path):
        generated = generated_of(compare, method)
        if generated is None:
            return None
        subprocess.run([glass, "eval", "--generated", generated, "--holdout",
                        os.path.join(compare, "holdout"), "--alignment", align, "--out", path],
                       check=True, stdout=subprocess.DEVNULL)
    with open(path) as f:
        return json.load(f)["coverage"]


def rows(split, coverage):
    """Markdown rows of one split: coverage[align][method] (None where not run)."""
    out = []
    for align, label in (("none", "as normalised (the tables')"), ("rigid", "rigidly aligned")):
        c = coverage[align]
        base, land = c["vanilla"], c["landmarks"]
        cells = ["%.2f" % (c[m] / base) if c.get(m) is not None else "—" for m, _ in METHODS]
        gain = (land - c["glass"]) / land if c.get("glass") is not None else None
        out.append("| %s | %s | %s | %s | %s |" % (
            split, label, " | ".join(cells), "%.5g" % c["glass"] if gain is not None else "—",
            "%.1f%%" % (100 * gain) if gain is not None else "—"))
    return out


def main(argv):
    if len(argv) < 3:
        sys.stderr.write(__doc__)
        return 2
    out, compares = argv[1], argv[2:]
    glass = os.environ.get("GLASS", os.path.join(os.path.dirname(__file__), "..", "build", "src",
                                                 "glass"))
    os.makedirs(out, exist_ok=True)
    print("| split | coverage | " + " | ".join(l for _, l in METHODS) +
          " | GLASS coverage | GLASS below the landmarks |")
    print("|---|---|" + "---|" * len(METHODS) + "---|---|")
    for compare in compares:
        split = os.path.basename(compare.rstrip("/"))
        coverage = {a: {m: evaluate(glass, compare, m, a, out) for m, _ in METHODS}
                    for a in ("none", "rigid")}
        for r in rows(split, coverage):
            print(r)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
