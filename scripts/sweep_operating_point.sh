#!/bin/sh
# The README's exploration sweep (issue 14): GLASS on Horses-5 (horse-poses 1-5 at 1000 vertices,
# 300 shapes, rounds capped at 200 Adam steps, seed 0) under several step rules and thresholds, each
# run evaluated with glass eval against the 48 horse-gallop frames. Prints one row per setting:
# coverage, the landmarks' own coverage, novelty (median / max distance of the new shapes to their
# nearest landmark), generation smoothness, final-model landmark reconstruction and interpolation
# ARAP, and the exploration's acceptance, median alpha and median energy before projection.
# The rows were run before landmark anchoring existed, so every setting pins it off; "default" is
# the current default (paper units, anchoring, the final training's landmark rule).
# Usage: scripts/sweep_operating_point.sh [OUT [SETTING…]]   (default out/sweep-op, all settings;
# finished settings are kept)
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
GLASS=${GLASS:-$ROOT/build/src/glass}
DATA=${DATA:-$ROOT/../shared/data}
OUT=${1:-out/sweep-op}
[ $# -gt 0 ] && shift
[ -d "$DATA/horse-poses" ] || { echo "sweep_operating_point.sh: $DATA/horse-poses not found" >&2; exit 1; }
DATA=$(cd "$DATA" && pwd)
mkdir -p "$OUT"
: > "$OUT/horses-5.txt"
for i in 1 2 3 4 5; do echo "$DATA/horse-poses/$i.obj" >> "$OUT/horses-5.txt"; done
OLD='"threshold_units": "relative", "anchor_landmarks": false, "final_until_landmarks": false'
QUAD='"step_rule": "quadratic", "directions": "hessian"'
setting() {  # NAME JSON-of-the-augment-section
  echo "{\"augment\": {$2}}" > "$OUT/$1.json"
}
setting base "$OLD, $QUAD, \"tolerance\": 1e-5, \"reject\": 1e-3, \"delta\": 5e-6, \"max_step_energy\": 5e-4"
setting A "$OLD, $QUAD, \"tolerance\": 1e-4, \"reject\": 3e-3, \"delta\": 1e-4, \"max_step_energy\": 1e-3"
setting B "$OLD, $QUAD, \"tolerance\": 3e-4, \"reject\": 1e-2, \"delta\": 1e-3, \"max_step_energy\": 3e-3"
setting C "$OLD, \"directions\": \"hessian\", \"tolerance\": 3e-4, \"reject\": 1e-2, \"step_energy\": 1e-3"
setting D "$OLD, \"tolerance\": 3e-4, \"reject\": 1e-2, \"step_energy\": 1e-3"
setting E "$OLD, \"tolerance\": 1e-3, \"reject\": 3e-2, \"step_energy\": 3e-3"
setting F "$OLD, \"tolerance\": 1e-3, \"reject\": 3e-2, \"step_energy\": 3e-3, \"alpha_max\": 4"
setting G "$OLD, \"tolerance\": 1e-3, \"reject\": 3e-2, \"step_energy\": 3e-3, \"samples\": 6, \"eigen_directions\": 8"
setting H "$OLD, \"tolerance\": 1e-3, \"reject\": 3e-2, \"step_energy\": 1e-3"
echo '{}' > "$OUT/default.json"
setting default-unanchored '"anchor_landmarks": false'
SETTINGS=${*:-base A B C D E F G H default default-unanchored}
for s in $SETTINGS; do
  [ -f "$OUT/$s.eval.json" ] && continue
  if [ -f "$OUT/run-$s/glass-folder" ]; then
    "$GLASS" augment --out "$OUT/run-$s" --resume > "$OUT/$s.log" 2>&1
  else
    "$GLASS" augment --data "$OUT/horses-5.txt" --out "$OUT/run-$s" --target 300 \
      --max-round-steps 200 --seed 0 --config "$OUT/$s.json" > "$OUT/$s.log" 2>&1
  fi
  "$GLASS" eval --generated "$OUT/run-$s" --holdout "$DATA/horse-gallop" --out "$OUT/$s.eval.json" \
    >> "$OUT/$s.log" 2>&1
done
/usr/bin/python3 - "$OUT" $SETTINGS <<'PY'
import csv, json, statistics as st, sys
out = sys.argv[1]
print("| setting | coverage | landmarks' coverage | novelty median / max | smoothness | "
      "landmark rec. (final) | interp. ARAP | accepted | median α | median E before |")
print("|---|---|---|---|---|---|---|---|---|---|")
for s in sys.argv[2:]:
    m = json.load(open(f"{out}/{s}.eval.json"))
    rows = list(csv.DictReader(open(f"{out}/run-{s}/attempts.csv")))
    acc = sum(r["id"] != "-1" for r in rows)
    a = st.median(float(r["alpha"]) for r in rows)
    e = st.median(float(r["energy_before"]) for r in rows)
    print(f"| {s} | {m['coverage']:.4f} | {m['landmarks_coverage']:.4f} | "
          f"{m['novelty_median']:.4f} / {m['novelty_max']:.4f} | {m['generation_smoothness']:.4g} | "
          f"{m['landmark_reconstruction']:.4f} | {m['interpolation_arap']:.3g} | {acc}/{len(rows)} | "
          f"{a:.2f} | {e:.2e} |")
PY
