#!/usr/bin/env bash
# The main demo: installs what is missing, builds, renders shadelab-demo.png.
set -euo pipefail
cd "$(dirname "$0")/.."
./tools/build.sh release
./build/release/tools/shadelab-demo "${1:-shadelab-demo.png}"
