#!/bin/sh
# The README's main-job sweep (issue 14's tentacle targets): glass augment on the built-in
# tentacle, as the main job runs it (its preset, final training included), at each target T and
# chain length c, scored with glass eval against builtin:tentacle-between — 30 poses between the
# landmarks (each pair's joint rotations slerped at t = 1/4, 1/2, 3/4), unseen by every run.
# Usage: [SEED=S] scripts/sweep_tentacle.sh OUT T:c…     e.g. scripts/sweep_tentacle.sh out/st 200:1 1000:8
#        SEED (default 0) is augment.seed; finished settings are kept (run again to resume).
# Prints one row per setting: coverage of the poses between the landmarks and its gain over the
# landmarks alone, generation smoothness, novelty (median / max distance of the new shapes to
# their nearest landmark), the deepest chain, the final model's landmark rule and interpolation
# ARAP score, and the run's wall time (time it on an otherwise idle machine).
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
GLASS=${GLASS:-$ROOT/build/src/glass}
SEED=${SEED:-0}
[ $# -ge 2 ] || { echo "usage: scripts/sweep_tentacle.sh OUT T:c…" >&2; exit 2; }
OUT=$1
shift
mkdir -p "$OUT"
for setting in "$@"; do
  target=${setting%%:*} c=${setting#*:}
  run=$OUT/t$target-c$c-s$SEED
  [ -f "$run.eval.json" ] && continue
  if [ -f "$run/glass-folder" ]; then
    "$GLASS" augment --out "$run" --resume > "$run.log" 2>&1
  else
    # max_rounds 60: with c rounds per training the target takes about c·log(T/L)/log(1+c) rounds.
    "$GLASS" augment --out "$run" --target "$target" --chain-steps "$c" --max-rounds 60 \
      --seed "$SEED" > "$run.log" 2>&1
  fi
  "$GLASS" eval --generated "$run" --holdout builtin:tentacle-between --out "$run.eval.json" \
    >> "$run.log" 2>&1
  /usr/bin/python3 "$ROOT/scripts/chain_travel.py" "$run" --json "$run.chain.json" > /dev/null
done
ROOT="$ROOT" /usr/bin/python3 - "$OUT" "$SEED" "$@" <<'PY'
import json, os, re, sys
out, seed = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.environ["ROOT"] + "/scripts")
from run_log import wall_seconds


print("| target | c | seed | coverage between | below the landmarks | gen. smoothness | "
      "novelty median / max | deepest | landmarks behind round 0 | interp. ARAP | wall time |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for setting in sys.argv[3:]:
    target, c = setting.split(":")
    run = f"{out}/t{target}-c{c}-s{seed}"
    m = json.load(open(f"{run}.eval.json"))
    t = json.load(open(f"{run}.chain.json"))
    log = open(f"{run}/log.txt").read()
    behind = re.findall(r"(\d+) of (\d+) landmarks worse than under the round-0 model", log)
    wall = wall_seconds(log)
    cov, lm = m["coverage"], m["landmarks_coverage"]
    print(f"| {target} | {c} | {seed} | {cov:.5f} | {100 * (1 - cov / lm):.1f}% | "
          f"{m['generation_smoothness']:.4g} | {t['novelty_median']:.4f} / {t['novelty_max']:.4f} | "
          f"{t['max_depth']} | {behind[-1][0] + ' of ' + behind[-1][1] if behind else '?'} | "
          f"{m['interpolation_arap']:.4f} | {wall / 60:.1f} min |")
PY
