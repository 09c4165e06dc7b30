#!/bin/sh
# Renders the figures of a glass run without opening Jupyter: executes every notebook headless.
# usage: notebooks/render.sh RUN_DIR [COMPARE_DIR]
#   RUN_DIR      a glass augment output folder (figures go to RUN_DIR/figures, or $GLASS_FIGURES)
#   COMPARE_DIR  optional glass compare folder for metrics.ipynb's method comparison
# Environment: PYTHON (default /usr/bin/python3, Debian's, with the packages of
# scripts/install-deps.sh), GLASS (default build/src/glass).
set -eu
HERE=$(cd "$(dirname "$0")" && pwd)
[ $# -ge 1 ] || { echo "usage: notebooks/render.sh RUN_DIR [COMPARE_DIR]" >&2; exit 2; }
[ -f "$1/manifest.csv" ] || { echo "render.sh: $1 is not a glass augment run (no manifest.csv)" >&2; exit 2; }
[ -f "$1/codes.csv" ] || { echo "render.sh: $1 has no codes.csv (the run has not finished)" >&2; exit 2; }
GLASS_RUN=$(cd "$1" && pwd)
export GLASS_RUN
GLASS_FIGURES=${GLASS_FIGURES:-$GLASS_RUN/figures}
mkdir -p "$GLASS_FIGURES"
GLASS_FIGURES=$(cd "$GLASS_FIGURES" && pwd)  # the kernels run in notebooks/
export GLASS_FIGURES
GLASS=${GLASS:-$HERE/../build/src/glass}
case $GLASS in /*) ;; */*) GLASS=$(pwd)/$GLASS ;; esac  # the kernels run in notebooks/
[ -x "$GLASS" ] || command -v "$GLASS" > /dev/null || { echo "render.sh: no glass binary at $GLASS (build first, or set GLASS)" >&2; exit 2; }
export GLASS
if [ $# -ge 2 ]; then
  [ -f "$2/metrics.csv" ] || { echo "render.sh: $2 is not a finished glass compare (no metrics.csv)" >&2; exit 2; }
  GLASS_COMPARE=$(cd "$2" && pwd)
  export GLASS_COMPARE
fi
PYTHON=${PYTHON:-/usr/bin/python3}
export PYDEVD_DISABLE_FILE_VALIDATION=1  # the kernel's frozen-modules debugger notice
exec "$PYTHON" "$HERE/execute.py" "$HERE/latent_map.ipynb" "$HERE/gallery.ipynb" \
  "$HERE/interpolation.ipynb" "$HERE/metrics.ipynb"
