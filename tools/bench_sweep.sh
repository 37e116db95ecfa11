#!/usr/bin/env bash
# The per-vertex against per-fragment sweep, in one command: installs what is missing,
# builds, fetches the dragon when it can, runs bench/bench_sweep.cpp (every mesh x
# resolution x shading model x thread count) into OUT/results.json, and writes the report
# (plots and a summary, tools/bench_report.py) into OUT/. Extra arguments go to the
# benchmark, e.g. --benchmark_filter='sweep/sphere-.*/256x256/' for a subset.
#
# Usage: tools/bench_sweep.sh [OUT] [BENCHMARK ARGUMENTS...]   (OUT: bench-report/)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-bench-report}"
shift || true
./tools/build.sh release
./tools/fetch_dragon.sh || echo "bench_sweep: the dragon could not be fetched; the sweep runs without it"
mkdir -p "$out"
# Five repetitions of every run, in random order over the whole sweep: a shared machine's
# slow spells (on this project's VMs, one vCPU's memory latency has been seen to double
# for minutes at a time) then hit single repetitions, not whole runs. The report's tables
# take the repetition with the median frame, its linearity fit each stage's fastest
# repetition (tools/bench_report.py says why); with three, all of a run's repetitions
# were sometimes slow. 0.1 s per repetition (at least one frame after an untimed one)
# keeps the 3000 repetitions near 10 minutes on two cores. Arguments given to this script
# come after these, so they override them.
./build/release/bench/bench_sweep --benchmark_repetitions=5 \
  --benchmark_enable_random_interleaving=true --benchmark_min_time=0.1 \
  --benchmark_out="$out/results.json" --benchmark_out_format=json "$@"
/usr/bin/python3 tools/bench_report.py "$out/results.json" -o "$out"
echo "bench_sweep: the report is $out/README.md"
