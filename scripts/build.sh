#!/usr/bin/env bash
# Configures and builds glass (Release) into build/, or build-asan/ with --sanitize.
# Usage: scripts/build.sh [--sanitize] [extra cmake -D options...]
# GLASS_TARGET=glass builds only that target (scripts/run.sh: the main job needs no tests).
set -euo pipefail
cd "$(dirname "$0")/.."

dir=build
opts=(-DCMAKE_BUILD_TYPE=Release)
if [[ "${1:-}" == "--sanitize" ]]; then
  shift
  dir=build-asan
  # RelWithDebInfo keeps the suite fast enough while giving line numbers in reports.
  opts=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DGLASS_SANITIZE=ON -DGLASS_BUILD_BENCH=OFF)
fi
generator=()
command -v ninja >/dev/null 2>&1 && generator=(-G Ninja)
if [[ -f "$dir/CMakeCache.txt" ]]; then generator=(); fi
cmake -S . -B "$dir" "${generator[@]}" "${opts[@]}" "$@"
target=()
[[ -n "${GLASS_TARGET:-}" ]] && target=(--target "$GLASS_TARGET")
cmake --build "$dir" --parallel "$(nproc)" "${target[@]}"
