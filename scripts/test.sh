#!/usr/bin/env bash
# The README's test command: installs missing dependencies, builds, and runs the whole CTest suite.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PCL_MCHMM_DATA_DIR="${PCL_MCHMM_DATA_DIR:-$ROOT/../shared/data}"
"$ROOT/scripts/install_dependencies.sh"
"$ROOT/scripts/build.sh"
cd "${PCL_MCHMM_BUILD_DIR:-$ROOT/build}"
ctest --output-on-failure -j"$(nproc)" --timeout 600
