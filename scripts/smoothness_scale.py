#!/usr/bin/python3
"""Generation smoothness at the paper's scale and scale-free, with the truth's own (issue 14).

glass's generation smoothness (the paper's) brings each pose to unit bounding-box diagonal, the
authors' input normalisation. Per pose that value is the surface's scale-free curvature (the
pose at unit area) times its extent, diagonal/√area, so a compact pose scores smoother than the
same surface stretched out. This scores every method's generated set of `glass compare` folders
again with `glass eval --smoothness-scale area` and prints, per split, both smoothnesses of every
method ÷ the split's Vanilla VAE's, beside two sets no method made: the landmarks and the
holdout itself (the true unseen poses: what a generator that found them exactly would score),
and each set's extent (its diagonal-scale value ÷ its area-scale value).

The generated sets are the compare's own, as scripts/aligned_coverage.py takes them (a GLASS
run's shapes, the landmarks, 2000 decodes of each VAE method's model at scale 0.1 with seed 0,
so the diagonal column reproduces compare's metrics.json); Deep-MCMC is left out.

Usage: scripts/smoothness_scale.py OUT COMPARE… (e.g. out/p24/Cats-5 out/p24/Lions-5); each
evaluation is kept as OUT/SPLIT-METHOD-{diagonal,area}.json and reused when present.
GLASS environment variable: the glass binary (default build/src/glass).
"""
import os
import sys

import compare_eval
from compare_eval import generated_of

# The compare's methods, and the holdout after the landmarks.
METHODS = compare_eval.METHODS[:2] + [("holdout", "Holdout (the truth)")] + compare_eval.METHODS[2:]


def generated_set(compare, method):
    """glass eval's --generated for a method, the holdout included; None when absent."""
    if method == "holdout":
        return os.path.join(compare, "holdout")
    return generated_of(compare, method)


def smoothness(glass, compare, method, scale, out):
    """glass eval's generation smoothness of the method's set at `scale` (cached), or None."""
    m = compare_eval.evaluate(glass, compare, generated_set(compare, method),
                              ["--smoothness-scale", scale], out, "%s-%s" % (method, scale))
    return None if m is None else m["generation_smoothness"]


def rows(split, smooth):
    """Markdown rows of one split: smooth[scale][method] (None where not run)."""
    out = []
    for scale, label in (("diagonal", "unit diagonal (the tables')"),
                         ("area", "unit area (scale-free)")):
        s = smooth[scale]
        base = s["vanilla"]
        cells = ["%.3f" % (s[m] / base) if s.get(m) is not None else "—" for m, _ in METHODS]
        truth = "%.3f" % (s["glass"] / s["holdout"]) if s.get("glass") is not None else "—"
        out.append("| %s | %s | %s | %s |" % (split, label, " | ".join(cells), truth))
    extent = ["%.3f" % (smooth["diagonal"][m] / smooth["area"][m])
              if smooth["diagonal"].get(m) is not None else "—" for m, _ in METHODS]
    out.append("| %s | extent (diagonal ÷ area values) | %s | — |" % (split, " | ".join(extent)))
    return out


HEADER = ("| split | smoothness, each pose at | " + " | ".join(l for _, l in METHODS) +
          " | GLASS ÷ holdout |\n|---|---|" + "---|" * len(METHODS) + "---|")

if __name__ == "__main__":
    sys.exit(compare_eval.main(sys.argv, __doc__, HEADER, METHODS, ("diagonal", "area"),
                               smoothness, rows))
