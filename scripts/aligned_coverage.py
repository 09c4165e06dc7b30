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
import sys

import compare_eval
from compare_eval import METHODS, generated_of  # noqa: F401 (generated_of: tested here)


def coverage(glass, compare, method, align, out):
    """glass eval's coverage of the method's set against the compare's holdout (cached)."""
    m = compare_eval.evaluate(glass, compare, generated_of(compare, method),
                              ["--alignment", align], out, "%s-%s" % (method, align))
    return None if m is None else m["coverage"]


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


HEADER = ("| split | coverage | " + " | ".join(l for _, l in METHODS) +
          " | GLASS coverage | GLASS below the landmarks |\n|---|---|" + "---|" * len(METHODS) +
          "---|---|")

if __name__ == "__main__":
    sys.exit(compare_eval.main(sys.argv, __doc__, HEADER, METHODS, ("none", "rigid"), coverage,
                               rows))
