#!/bin/sh
# cmake --install of the build into a fresh prefix, then a project outside the tree
# (tests/consumer) configured with find_package(glass), built and run against it.
# Usage: tests/test_install.sh BUILD_DIR
set -eu
SRC=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$1
WORK=$(mktemp -d "${TMPDIR:-/tmp}/glass-install.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
cmake --install "$BUILD" --prefix "$WORK/prefix" > "$WORK/install.log"
for f in glassConfig.cmake glassConfigVersion.cmake glassTargets.cmake libglass_core.a \
         libglass_vae.a arap_energy.h shape_vae.h; do
  [ -n "$(find "$WORK/prefix" -name "$f")" ] || { echo "test_install: $f not installed" >&2; exit 1; }
done
"$WORK/prefix/bin/glass" help > /dev/null
# The installed Python module imports from its install folder (when the build has it).
module=$(find "$WORK/prefix" -name 'glass.cpython-*.so' | head -n 1)
if [ -n "$module" ]; then
  PYTHONPATH=$(dirname "$module") LD_PRELOAD=${GLASS_PYTHON_PRELOAD:-} \
    /usr/bin/python3 -c 'import glass; glass.ArapEnergy' \
    || { echo "test_install: installed module $module does not import" >&2; exit 1; }
fi
cmake -S "$SRC/tests/consumer" -B "$WORK/consumer" -DCMAKE_PREFIX_PATH="$WORK/prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$WORK/configure.log" || { cat "$WORK/configure.log"; exit 1; }
cmake --build "$WORK/consumer" > "$WORK/build.log" 2>&1 || { cat "$WORK/build.log"; exit 1; }
"$WORK/consumer/consumer"
