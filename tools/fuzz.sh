#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/, the fuzz preset: clang with AddressSanitizer and
# UndefinedBehaviorSanitizer) and runs each for SECONDS (default 60) from its checked-in
# seed corpus. libFuzzer runs every corpus input first, so each reproducer a past run found
# and tests/fuzz/corpus/ keeps is a regression test. A crash, a sanitizer report, a failed
# invariant or an input slower than 10 s stops it with the reproducer in build/fuzz/findings/;
# add it to the corpus with the fix.
#
# Usage: tools/fuzz.sh [SECONDS] [TARGET...]   (targets: fuzz_scene_file fuzz_mesh fuzz_rasterizer)
#        tools/fuzz.sh --ci
# --ci (the test command's): a fixed seed and a fixed number of inputs per target (80 s in
# all here), so that CI replays the same inputs on every run and a finding there is one a
# developer reproduces; longer, randomly seeded runs are for developers.
set -euo pipefail
cd "$(dirname "$0")/.."
ci=false
if [ "${1:-}" = "--ci" ]; then
  ci=true
  shift
fi
seconds="${1:-60}"
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(fuzz_scene_file fuzz_mesh fuzz_rasterizer)
./tools/setup.sh
cmake --preset fuzz > /dev/null
cmake --build --preset fuzz
findings="build/fuzz/findings"
mkdir -p "$findings"
for target in "${targets[@]}"; do
  limits=(-max_total_time="$seconds")
  if $ci; then
    # 36, 3 and 41 s on the workplace machine (-O1; from an empty scratch corpus, as on a
    # clean clone), at most 120 s each on a slower one.
    declare -A ci_runs=([fuzz_scene_file]=150000 [fuzz_mesh]=3000 [fuzz_rasterizer]=5000)
    limits=(-seed=20261213 -runs="${ci_runs[$target]}" -max_total_time=120)
  fi
  echo "== $target: ${limits[*]} =="
  # New inputs go to a scratch corpus: the checked-in one only grows by hand, with the fix.
  scratch="build/fuzz/corpus/$target"
  mkdir -p "$scratch"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "build/fuzz/tests/fuzz/$target" "${limits[@]}" -timeout=10 -rss_limit_mb=4096 \
    -max_len=65536 -print_final_stats=1 -artifact_prefix="$findings/$target-" \
    "$scratch" "tests/fuzz/corpus/$target" 2>&1 | grep -E "^#[0-9]+ *DONE|stat::number_of_executed_units|stat::peak_rss|ERROR|SUMMARY|artifact|Done" || true
  if ls "$findings/$target-"* > /dev/null 2>&1; then
    echo "fuzz: $target found a problem: $(ls "$findings/$target-"*)"
    exit 1
  fi
done
echo "fuzz: no findings"
