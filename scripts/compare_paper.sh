#!/bin/sh
# The README's Table 1/2 and ablation results: glass compare on five splits of ../shared/data
# (Horses-3/5/10 against the 48 horse-gallop frames; cat and lion, poses 1-5 against the rest).
# The seven methods of Tables 1-2 and the two references (the landmarks and the holdout
# themselves as generated sets) on every split; the ablations (deform, perturb,
# deform-perturb, perturb-project) on Horses-10 only, as the paper ablates on Horses-8.
# Every split's subject is bilaterally symmetric, so the augmenting methods (GLASS and the
# ablations) run with --symmetry mirror: the landmarks' mirror images join them (README,
# "Mirror images"; session 24). The baselines do not read it.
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

# list NAME FOLDER FILE…: a list file of meshes (absolute paths).
list() {
  name=$1 dir=$2
  shift 2
  : > "$OUT/splits/$name.txt"
  for f in "$@"; do echo "$DATA/$dir/$f" >> "$OUT/splits/$name.txt"; done
}
list Horses-3 horse-poses 1.obj 2.obj 3.obj
list Horses-5 horse-poses 1.obj 2.obj 3.obj 4.obj 5.obj
list Horses-10 horse-poses 1.obj 2.obj 3.obj 4.obj 5.obj 6.obj 7.obj 8.obj 9.obj 10.obj
list Cats-5 cat-poses 0001.obj 0002.obj 0003.obj 0004.obj 0005.obj
list cats-holdout cat-poses 0006.obj 0007.obj 0008.obj 0009.obj
list Lions-5 lion-poses 1.obj 2.obj 3.obj 4.obj 5.obj
list lions-holdout lion-poses 6.obj 7.obj 8.obj 9.obj

# run NAME HOLDOUT [FLAG…]: one split, resumed when its folder exists.
run() {
  name=$1 holdout=$2
  shift 2
  if [ -f "$OUT/$name/compare.json" ]; then
    "$GLASS" compare --out "$OUT/$name" --resume
  else
    "$GLASS" compare --data "$OUT/splits/$name.txt" --holdout "$holdout" --out "$OUT/$name" \
      --name "$name" --symmetry mirror "$@"
  fi
}
EXTRA="$*"
TABLES=landmarks,holdout,vanilla,interp,interp-energy,limp,deep-mcmc,arap-interp,glass
for split in Horses-5 Horses-3 Cats-5 Lions-5 Horses-10; do
  methods=$TABLES
  [ "$split" = Horses-10 ] && methods=
  case $split in
    Horses-*) holdout=$DATA/horse-gallop ;;
    Cats-5) holdout=$OUT/splits/cats-holdout.txt ;;
    Lions-5) holdout=$OUT/splits/lions-holdout.txt ;;
  esac
  echo "== $split" >&2
  # shellcheck disable=SC2086  # EXTRA is a list of flags
  run "$split" "$holdout" --methods "$methods" $EXTRA
done
"$GLASS" compare --tables "$OUT/Horses-3" "$OUT/Horses-5" "$OUT/Horses-10" "$OUT/Cats-5" \
  "$OUT/Lions-5" --md "$OUT/tables.md"
