#!/bin/sh
# The README's estimator check (issue 13): GLASS on Horses-5 (horse-poses 1-5, 300 shapes, rounds
# capped at 200 Adam steps, as in the README's comparison) trained with the exact ARAPReg trace on
# 4 codes per batch (energy_probes 0, energy_samples 4: the former default) and with the probe
# estimate on all 16 (the default), three seeds each; glass eval of every run against the 48
# horse-gallop frames. Prints one row per run and the mean ± std per estimator.
# Usage: [SEEDS="0 1 2"] scripts/estimator_check.sh [OUT]   (default out/estimator-check; finished
# runs are kept, a stopped one resumes)
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
GLASS=${GLASS:-$ROOT/build/src/glass}
DATA=${DATA:-$ROOT/../shared/data}
OUT=${1:-out/estimator-check}
[ -d "$DATA/horse-poses" ] || { echo "estimator_check.sh: $DATA/horse-poses not found" >&2; exit 1; }
DATA=$(cd "$DATA" && pwd)
mkdir -p "$OUT"
: > "$OUT/horses-5.txt"
for i in 1 2 3 4 5; do echo "$DATA/horse-poses/$i.obj" >> "$OUT/horses-5.txt"; done
echo '{"train": {"energy_probes": 0, "energy_samples": 4}}' > "$OUT/exact.json"
echo '{"train": {"energy_probes": 4, "energy_samples": 0}}' > "$OUT/probes.json"
SEEDS=${SEEDS:-0 1 2}
for seed in $SEEDS; do
  for est in exact probes; do
    run=$OUT/$est-$seed
    if [ ! -f "$run.json" ]; then
      if [ -f "$run/glass-folder" ]; then
        "$GLASS" augment --out "$run" --resume
      else
        "$GLASS" augment --data "$OUT/horses-5.txt" --out "$run" --target 300 \
          --max-round-steps 200 --seed "$seed" --config "$OUT/$est.json"
      fi
      "$GLASS" eval --generated "$run" --holdout "$DATA/horse-gallop" --out "$run.json"
    fi
  done
done
/usr/bin/python3 - "$OUT" $SEEDS <<'PY'
import json, sys, statistics as st
out, seeds = sys.argv[1], [int(x) for x in sys.argv[2:]]
keys = ["coverage", "generation_smoothness", "landmark_reconstruction", "interpolation_arap"]
print("| estimator | seed | " + " | ".join(keys) + " |")
print("|---|---|" + "---|" * len(keys))
rows = {}
for est in ["exact", "probes"]:
    for seed in seeds:
        m = json.load(open(f"{out}/{est}-{seed}.json"))
        rows.setdefault(est, []).append([m[k] for k in keys])
        print(f"| {est} | {seed} | " + " | ".join(f"{m[k]:.4g}" for k in keys) + " |")
for est, r in rows.items():
    cols = list(zip(*r))
    print(f"| {est} | mean ± std | " +
          " | ".join(f"{st.mean(c):.4g} ± {st.stdev(c) if len(c) > 1 else 0:.2g}" for c in cols) + " |")
PY
