#!/usr/bin/env bash
# The FMM table of perf/RESULTS.md: N = 1e3..1e6, eps 1e-3/1e-6/1e-10, 1 and 2 threads,
# uniform and circles, 3 repeats each (medians). Writes one JSON line per run to
# ${1:-perf/results/fmm_table.jsonl}; perf/fmm_table.py formats it.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out=${1:-perf/results/fmm_table.jsonl}
mkdir -p "$(dirname "$out")"
: > "$out"
for dist in uniform circles; do
  for n in 1000 10000 100000 1000000; do
    for eps in 1e-3 1e-6 1e-10; do
      for threads in 1 2; do
        build/bin/fmm_bench --n "$n" --eps "$eps" --threads "$threads" --dist "$dist" \
          --repeat 3 --json >> "$out"
      done
    done
  done
done
echo "wrote $out"
