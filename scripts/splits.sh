# shellcheck shell=sh disable=SC2034  # HOLDOUT and SYMMETRY are for the sourcing script
# The README's splits of ../shared/data, sourced by scripts/compare_paper.sh and
# scripts/sweep_chains.sh so that both run the same landmarks against the same holdouts.
# split_lists DIR SPLIT: writes DIR/SPLIT.txt, the landmarks (absolute paths under $DATA, which
# the caller sets), and DIR/SUBJECT-holdout.txt where the holdout is a list of files; sets
# HOLDOUT (that list, or a folder) and SYMMETRY (mirror for the bilaterally symmetric animals,
# none for the cactus). Returns 2 for an unknown split.
# Splits: Horses-3 | Horses-5 | Horses-10 | Cats-5 | Lions-5 | Cactus-5

# split_list FILE FOLDER NAME…: a list file of meshes (absolute paths).
split_list() {
  file=$1 dir=$2
  shift 2
  : > "$file"
  for f in "$@"; do echo "$DATA/$dir/$f" >> "$file"; done
}

split_lists() {
  d=$1 s=$2
  SYMMETRY=mirror
  case $s in
    Horses-3) split_list "$d/$s.txt" horse-poses 1.obj 2.obj 3.obj ;;
    Horses-5) split_list "$d/$s.txt" horse-poses 1.obj 2.obj 3.obj 4.obj 5.obj ;;
    Horses-10) split_list "$d/$s.txt" horse-poses 1.obj 2.obj 3.obj 4.obj 5.obj 6.obj 7.obj 8.obj \
      9.obj 10.obj ;;
    Cats-5) split_list "$d/$s.txt" cat-poses 0001.obj 0002.obj 0003.obj 0004.obj 0005.obj
      split_list "$d/cats-holdout.txt" cat-poses 0006.obj 0007.obj 0008.obj 0009.obj
      HOLDOUT=$d/cats-holdout.txt ;;
    Lions-5) split_list "$d/$s.txt" lion-poses 1.obj 2.obj 3.obj 4.obj 5.obj
      split_list "$d/lions-holdout.txt" lion-poses 6.obj 7.obj 8.obj 9.obj
      HOLDOUT=$d/lions-holdout.txt ;;
    Cactus-5) split_list "$d/$s.txt" cactus cactus0.ply cactus1.ply cactus2.ply cactus3.ply \
      cactus4.ply
      split_list "$d/cactus-holdout.txt" cactus cactus5.ply cactus6.ply cactus7.ply cactus8.ply \
        cactus9.ply cactus10.ply cactus11.ply cactus12.ply cactus13.ply cactus14.ply cactus15.ply \
        cactus16.ply cactus17.ply cactus18.ply
      HOLDOUT=$d/cactus-holdout.txt SYMMETRY=none ;;
    *) return 2 ;;
  esac
  case $s in Horses-*) HOLDOUT=$DATA/horse-gallop ;; esac
}
