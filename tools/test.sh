#!/usr/bin/env bash
# Every test: installs what is missing, then builds and runs the suite three ways:
#   1. Release (the build people use),
#   2. AddressSanitizer + UndefinedBehaviorSanitizer, the whole suite,
#   3. ThreadSanitizer, the threading tests (label "threading").
# Stops at the first failure.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="$(nproc)"
for preset in release asan tsan; do
  echo "== $preset =="
  ./tools/build.sh "$preset"
  ctest --preset "$preset" --parallel "$jobs"
done
