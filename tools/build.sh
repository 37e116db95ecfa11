#!/usr/bin/env bash
# Configures and builds one CMake preset (default: release) after making sure the
# dependencies are installed. Used by demo.sh and test.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
./tools/setup.sh
cmake --preset "$preset" > /dev/null
cmake --build --preset "$preset"
