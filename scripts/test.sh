#!/usr/bin/env bash
# Builds (installing packages if needed) and runs the whole test suite with ctest.
#   bash scripts/test.sh [preset] [extra ctest arguments...]    e.g. bash scripts/test.sh asan -L python
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
shift || true
bash scripts/build.sh "$preset"
ctest --preset "$preset" -j "$(nproc)" "$@"
