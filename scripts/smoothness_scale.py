#!/usr/bin/python3
"""Generation smoothness at the paper's scale and scale-free, with the truth's own (issue 14).

glass's generation smoothness (the paper's) brings each pose to unit bounding-box diagonal, the
authors' input normalisation. Per pose that value is the surface's scale-free curvature (the
pose at unit area) times its extent, diagonal/√area, so a compact pose scores smoother than the
same surface stretched out. This scores every method's generated set of `glass compare` folders
again with `glass eval --smoothness-scale area` and prints, per split, both smoothnesses of every
method ÷ the split's Vanilla VAE's, beside two sets no method made: the landmarks and the
holdout itself (the true unseen poses: what a generator that found them exactly would score),
and each set's extents (glass eval's extent_mean and extent_min: the mean and the most compact
shape's diagonal/√area).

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


def metrics(glass, compare, method, scale, out):
    """glass eval's metrics.json of the method's set at `scale` (cached), or None."""
    return compare_eval.evaluate(glass, compare, generated_set(compare, method),
                                 ["--smoothness-scale", scale], out, "%s-%s" % (method, scale))


def rows(split, metrics):
    """Markdown rows of one split: metrics[scale][method], glass eval's JSON (None where not
    run)."""
    out = []
    for scale, label in (("diagonal", "unit diagonal (the tables')"),
                         ("area", "unit area (scale-free)")):
        s = {m: j["generation_smoothness"] for m, j in metrics[scale].items() if j is not None}
        base = s["vanilla"]
        cells = ["%.3f" % (s[m] / base) if s.get(m) is not None else "—" for m, _ in METHODS]
        truth = "%.3f" % (s["glass"] / s["holdout"]) if s.get("glass") is not None else "—"
        out.append("| %s | %s | %s | %s |" % (split, label, " | ".join(cells), truth))
    for key, label in (("extent_mean", "extent, mean"), ("extent_min", "extent, most compact")):
        d = metrics["diagonal"]
        cells = ["%.3f" % d[m][key] if d.get(m) is not None else "—" for m, _ in METHODS]
        out.append("| %s | %s | %s | — |" % (split, label, " | ".join(cells)))
    return out


HEADER = ("| split | smoothness, each pose at | " + " | ".join(l for _, l in METHODS) +
          " | GLASS ÷ holdout |\n|---|---|" + "---|" * len(METHODS) + "---|")

if __name__ == "__main__":
    sys.exit(compare_eval.main(sys.argv, __doc__, HEADER, METHODS, ("diagonal", "area"),
                               metrics, rows))
