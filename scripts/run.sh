#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds glass and runs the main job: glass augment on the
# built-in default dataset (five poses of a generated tentacle grown to 1000 shapes, about 1½ minutes on
# 2 cores). Usage: scripts/run.sh [OUT_DIR]   (default out/augment; an existing finished run there
# is kept: pass a new folder, or delete it, to run again)
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
GLASS_TARGET=glass bash scripts/build.sh  # the glass executable only: no tests or benchmarks
out="${1:-out/augment}"
if [[ -f "$out/state.json" ]] && grep -q '"done"' "$out/state.json"; then
  echo "run.sh: $out holds a finished run (delete it or pass another folder to run again)"
  exit 0
fi
if [[ -f "$out/glass-folder" ]]; then
  exec ./build/src/glass augment --out "$out" --resume
fi
exec ./build/src/glass augment --out "$out"
