#!/usr/bin/env bash
# The main demo: installs what is missing, builds, renders the gallery (every figure of
# the shading chapter, and a contact sheet) into the folder given, gallery/ by default.
set -euo pipefail
cd "$(dirname "$0")/.."
./tools/build.sh release
./build/release/tools/shadelab gallery -o "${1:-gallery}"
