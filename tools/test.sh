#!/usr/bin/env bash
# Every test: installs what is missing, fetches the Stanford dragon (tools/fetch_dragon.sh),
# then builds and runs the suite three ways:
#   1. Release (the build people use),
#   2. AddressSanitizer + UndefinedBehaviorSanitizer, the whole suite,
#   3. ThreadSanitizer, the threading tests (label "threading"),
# checks the installed package as a program linking it sees it (tools/check_install.sh), and
# replays a fixed, seeded run of each libFuzzer target (tools/fuzz.sh --ci; longer runs by hand).
# The comparison with Mesa's llvmpipe (label llvmpipe, tests/conformance) runs in 1 and 2:
# under AddressSanitizer llvmpipe reports no leaks and needs no suppressions (its JIT code is
# not instrumented), and its scenes' huge, clipped and sliver triangles exercise the pipeline
# there too. Elsewhere its tests skip without an llvmpipe context; here setup.sh has installed
# Mesa, so a missing context fails them (SHADELAB_REQUIRE_LLVMPIPE).
# Stops at the first failure.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="$(nproc)"
export SHADELAB_REQUIRE_LLVMPIPE=1
# The dragon's tests (the cross-check on its 48k-triangle level, the loader on every level)
# skip without it; npm's registry is reachable wherever npm is, so fetch it when possible.
# Setup first: it installs npm, which a clean machine lacks.
./tools/setup.sh
./tools/fetch_dragon.sh || echo "test: the dragon could not be fetched; its tests will skip"
for preset in release asan tsan; do
  echo "== $preset =="
  ./tools/build.sh "$preset"
  ctest --preset "$preset" --parallel "$jobs"
done
./tools/check_install.sh
./tools/fuzz.sh --ci
