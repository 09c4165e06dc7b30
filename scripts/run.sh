#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds glass and runs the main job on the built-in default.
# Until `glass augment` lands this is the solver demo: the bent-tube problem with every solver.
# Usage: scripts/run.sh [OUT_DIR]   (default out/demo)
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
bash scripts/build.sh
./build/src/glass demo --out "${1:-out/demo}"
