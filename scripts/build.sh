#!/usr/bin/env bash
# Installs the Debian packages (if missing), configures and builds a CMake preset
# (default: release, into build/). Idempotent; used by demo.sh, test.sh and CI.
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
bash scripts/install_deps.sh
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j "$(nproc)"
