#!/usr/bin/python3
"""GLASS's generation scores over several seeds per split, against issue 14's targets.

Usage: scripts/seed_spread.py COMPARE SWEEP [--tag TAG] [--seeds 0 1 2] [--splits S …] [--json F]

COMPARE is a `scripts/compare_paper.sh` folder (COMPARE/SPLIT/methods/{vanilla,glass}/metrics.json:
the split's Vanilla VAE, and GLASS's seed-0 set where SWEEP has none); SWEEP a
`scripts/sweep_chains.sh` folder, whose runs SPLIT-c1[-sS][-TAG].eval.json (c = 1, seed S, no -sS
for seed 0) are the other seeds' sets. Prints one row per split: each seed's coverage and its gain
over the landmarks alone, their mean and standard deviation, the mean coverage and generation
smoothness ÷ the seed-0 Vanilla VAE's, and how many seeds meet each target (coverage ≤ 0.85 of
Vanilla, ≥ 15% below the landmarks, smoothness ≤ 0.75 of Vanilla). "The landmarks" are the given
ones: COMPARE/SPLIT/methods/landmarks/metrics.json's coverage where the compare has that row (a
run with augment.symmetry = mirror counts its mirror images among its own landmarks), else each
run's landmarks_coverage. Python 3 standard library only.
"""
import argparse
import json
import math
import os
import sys

SPLITS = ["Horses-3", "Horses-5", "Horses-10", "Cats-5", "Lions-5"]
COVERAGE_TARGET, GAIN_TARGET, SMOOTHNESS_TARGET = 0.85, 0.15, 0.75


def load(path):
    with open(path) as f:
        return json.load(f)


def seed_metrics(compare, sweep, split, seed, tag):
    """The eval metrics of one seed's set: the sweep's run, else (seed 0) the compare's GLASS."""
    name = f"{split}-c1" + (f"-s{seed}" if seed else "") + (f"-{tag}" if tag else "")
    path = os.path.join(sweep, name + ".eval.json")
    if os.path.exists(path):
        return load(path)
    fallback = os.path.join(compare, split, "methods", "glass", "metrics.json")
    if seed == 0 and os.path.exists(fallback):
        return load(fallback)
    raise FileNotFoundError(f"{path} not found" + (f" (nor {fallback})" if seed == 0 else ""))


def mean_sd(values):
    m = sum(values) / len(values)
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0.0
    return m, sd


def split_row(compare, sweep, split, seeds, tag):
    vanilla = load(os.path.join(compare, split, "methods", "vanilla", "metrics.json"))
    runs = [seed_metrics(compare, sweep, split, s, tag) for s in seeds]
    given = os.path.join(compare, split, "methods", "landmarks", "metrics.json")
    alone = load(given)["coverage"] if os.path.exists(given) else None
    cov = [r["coverage"] for r in runs]
    gain = [1 - r["coverage"] / (alone or r["landmarks_coverage"]) for r in runs]
    ratio = [c / vanilla["coverage"] for c in cov]
    smooth = [r["generation_smoothness"] / vanilla["generation_smoothness"] for r in runs]
    return {
        "split": split,
        "seeds": seeds,
        "coverage": cov,
        "below_landmarks": gain,
        "coverage_mean_sd": mean_sd(cov),
        "below_landmarks_mean_sd": mean_sd(gain),
        "coverage_vs_vanilla_mean": mean_sd(ratio)[0],
        "smoothness_vs_vanilla_mean": mean_sd(smooth)[0],
        "seeds_meeting": {
            "coverage": sum(r <= COVERAGE_TARGET for r in ratio),
            "below_landmarks": sum(g >= GAIN_TARGET for g in gain),
            "smoothness": sum(s <= SMOOTHNESS_TARGET for s in smooth),
        },
    }


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("compare")
    p.add_argument("sweep")
    p.add_argument("--tag", default="")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--splits", nargs="+", default=SPLITS)
    p.add_argument("--json")
    a = p.parse_args(argv)
    try:
        rows = [split_row(a.compare, a.sweep, s, a.seeds, a.tag) for s in a.splits]
    except (OSError, KeyError, ValueError) as e:
        print(f"seed_spread.py: {e}", file=sys.stderr)
        return 1
    n = len(a.seeds)
    print("| split | coverage per seed (below the landmarks) | mean ± sd | below the landmarks, mean "
          "| ÷ Vanilla, mean | smoothness ÷ Vanilla, mean | seeds meeting ≤ 0.85 / 15% / ≤ 0.75 |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        per = ", ".join(f"{c:.5f} ({100 * g:.1f}%)" for c, g in zip(r["coverage"], r["below_landmarks"]))
        (cm, csd), (gm, _) = r["coverage_mean_sd"], r["below_landmarks_mean_sd"]
        k = r["seeds_meeting"]
        print(f"| {r['split']} | {per} | {cm:.5f} ± {csd:.5f} | {100 * gm:.1f}% | "
              f"{r['coverage_vs_vanilla_mean']:.3f} | {r['smoothness_vs_vanilla_mean']:.3f} | "
              f"{k['coverage']}/{n}, {k['below_landmarks']}/{n}, {k['smoothness']}/{n} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
