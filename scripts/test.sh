#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine (apt packages), builds glass and runs the whole test suite.
# Usage: scripts/test.sh [--sanitize]   (--sanitize: ASan+UBSan build in build-asan/)
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
dir=build
if [[ "${1:-}" == "--sanitize" ]]; then
  dir=build-asan
  bash scripts/build.sh --sanitize
  export ASAN_OPTIONS="abort_on_error=1"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
  export LSAN_OPTIONS="suppressions=$PWD/tests/lsan.supp"
else
  bash scripts/build.sh
fi
cd "$dir"
ctest --output-on-failure --parallel "$(nproc)" --timeout 900
