#!/bin/sh
# The README's chain sweep (issue 14, augment.chain_steps): GLASS on one split of ../shared/data
# grown to TARGET shapes (default 2000, the paper's size) at each chain length c, otherwise the
# defaults, without the final training (the generated set is complete without it); each set
# scored with glass eval against the split's holdout and scripts/chain_travel.py.
# Usage: [SEED=S] [TARGET=T] [FLAGS="--alpha-max 8" TAG=a8] scripts/sweep_chains.sh OUT SPLIT C…
#        SPLIT: Horses-3 | Horses-5 | Horses-10 | Cats-5 | Lions-5 | Cactus-5 (those of
#        scripts/compare_paper.sh); SEED (default 0) is augment.seed; FLAGS go to glass augment,
#        TAG names their runs; finished settings are kept.
# Prints one row per c: coverage, its gain over the landmarks alone, generation smoothness,
# novelty (median / max distance of the new shapes to their nearest landmark), the deepest chain,
# the trainings the run made and its wall time.
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
GLASS=${GLASS:-$ROOT/build/src/glass}
DATA=${DATA:-$ROOT/../shared/data}
TARGET=${TARGET:-2000}
SEED=${SEED:-0}
FLAGS=${FLAGS:-}
SUFFIX=
[ "$SEED" = 0 ] || SUFFIX=-s$SEED
[ -z "${TAG:-}" ] || SUFFIX=$SUFFIX-$TAG
[ $# -ge 3 ] || { echo "usage: scripts/sweep_chains.sh OUT SPLIT C…" >&2; exit 2; }
OUT=$1 SPLIT=$2
shift 2
[ -d "$DATA/horse-poses" ] || { echo "sweep_chains.sh: $DATA/horse-poses not found (set DATA)" >&2; exit 1; }
DATA=$(cd "$DATA" && pwd)
mkdir -p "$OUT"
# shellcheck source=scripts/splits.sh
. "$ROOT/scripts/splits.sh"
split_lists "$OUT" "$SPLIT" || { echo "sweep_chains.sh: unknown split $SPLIT" >&2; exit 2; }
for c in "$@"; do
  run=$OUT/$SPLIT-c$c$SUFFIX
  [ -f "$run.eval.json" ] && continue
  if [ -f "$run/glass-folder" ]; then
    "$GLASS" augment --out "$run" --resume > "$run.log" 2>&1
  else
    # max_rounds 60: with c rounds per training the target takes about c·log(T/L)/log(1+c) rounds.
    # shellcheck disable=SC2086  # FLAGS is a list of flags
    "$GLASS" augment --data "$OUT/$SPLIT.txt" --out "$run" --target "$TARGET" --chain-steps "$c" \
      --max-rounds 60 --seed "$SEED" --no-final-training $FLAGS > "$run.log" 2>&1
  fi
  "$GLASS" eval --generated "$run" --holdout "$HOLDOUT" --out "$run.eval.json" >> "$run.log" 2>&1
  /usr/bin/python3 "$ROOT/scripts/chain_travel.py" "$run" --json "$run.chain.json" > /dev/null
done
ROOT="$ROOT" /usr/bin/python3 - "$OUT" "$SPLIT" "$SUFFIX" "$SEED" "${TAG:-}" "$@" <<'PY'
import json, os, re, sys
out, split, suffix, seed, tag = sys.argv[1:6]
sys.path.insert(0, os.environ["ROOT"] + "/scripts")
from run_log import wall_seconds


print("| split | c | seed | coverage | below the landmarks | gen. smoothness | novelty median / max | "
      "deepest | trainings | wall time |")
print("|---|---|---|---|---|---|---|---|---|---|")
seed += f" ({tag})" if tag else ""
for c in sys.argv[6:]:
    run = f"{out}/{split}-c{c}{suffix}"
    m = json.load(open(f"{run}.eval.json"))
    t = json.load(open(f"{run}.chain.json"))
    log = open(f"{run}/log.txt").read()
    trainings = len(re.findall(r"^round \d+ trained ", log, re.M))  # round 0's included
    wall = wall_seconds(log)
    cov, lm = m["coverage"], m["landmarks_coverage"]
    print(f"| {split} | {c} | {seed} | {cov:.5f} | {100 * (1 - cov / lm):.1f}% | "
          f"{m['generation_smoothness']:.4g} | {t['novelty_median']:.4f} / {t['novelty_max']:.4f} | "
          f"{t['max_depth']} | {trainings} | {wall / 60:.1f} min |")
PY
