#!/bin/sh
# The README's Table 1/2 and ablation results: glass compare on five splits of ../shared/data
# (Horses-3/5/10 against the 48 horse-gallop frames; cat and lion, poses 1-5 against the rest),
# and a sixth that no setting was tuned on, the cactus (poses 0-4 against 5-18).
# The seven methods of Tables 1-2 and the two references (the landmarks and the holdout
# themselves as generated sets) on every split; the ablations (deform, perturb,
# deform-perturb, perturb-project) on Horses-10 only, as the paper ablates on Horses-8.
# The five animal splits' subjects are bilaterally symmetric, so there the augmenting methods
# (GLASS and the ablations) run with --symmetry mirror: the landmarks' mirror images join them
# (README, "Mirror images"; session 24). The cactus is not symmetric and runs with the
# default (none). The baselines do not read it.
# Usage: scripts/compare_paper.sh [OUT [extra glass compare flags…]]   (default OUT: out/compare)
# Run again to resume: finished splits and methods are kept. Needs a build (scripts/build.sh).
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
GLASS=${GLASS:-$ROOT/build/src/glass}
DATA=${DATA:-$ROOT/../shared/data}
OUT=${1:-out/compare}
[ $# -gt 0 ] && shift
[ -d "$DATA/horse-poses" ] || { echo "compare_paper.sh: $DATA/horse-poses not found (set DATA)" >&2; exit 1; }
DATA=$(cd "$DATA" && pwd)
mkdir -p "$OUT/splits"

# shellcheck source=scripts/splits.sh
. "$ROOT/scripts/splits.sh"

# run NAME HOLDOUT SYMMETRY [FLAG…]: one split, resumed when its folder exists.
run() {
  name=$1 holdout=$2 symmetry=$3
  shift 3
  if [ -f "$OUT/$name/compare.json" ]; then
    "$GLASS" compare --out "$OUT/$name" --resume
  else
    "$GLASS" compare --data "$OUT/splits/$name.txt" --holdout "$holdout" --out "$OUT/$name" \
      --name "$name" --symmetry "$symmetry" "$@"
  fi
}
EXTRA="$*"
TABLES=landmarks,holdout,vanilla,interp,interp-energy,limp,deep-mcmc,arap-interp,glass
for split in Horses-5 Horses-3 Cats-5 Lions-5 Horses-10 Cactus-5; do
  methods=$TABLES
  [ "$split" = Horses-10 ] && methods=
  split_lists "$OUT/splits" "$split"
  echo "== $split" >&2
  # shellcheck disable=SC2086  # EXTRA is a list of flags
  run "$split" "$HOLDOUT" "$SYMMETRY" --methods "$methods" $EXTRA
done
"$GLASS" compare --tables "$OUT/Horses-3" "$OUT/Horses-5" "$OUT/Horses-10" "$OUT/Cats-5" \
  "$OUT/Lions-5" "$OUT/Cactus-5" --md "$OUT/tables.md"
