#!/usr/bin/env bash
# The bem tables of perf/RESULTS.md: solves of random seed-box configurations
# (build/bin/bem_bench), then GMRES iterations against minimum gap and contrast.
set -euo pipefail
B=${B:-build/bin/bem_bench}
out=${1:-perf/results}
mkdir -p "$out"
: > "$out/bem_table.jsonl"
for n in 170 1024; do for acc in 1e-4 1e-6; do for t in 1 2; do
  "$B" --count $n --accuracy $acc --threads $t --repeat 3 --reference >> "$out/bem_table.jsonl"
done; done; done
: > "$out/bem_iterations.jsonl"
for gap in 0.04 0.1 0.5; do for mu in 10 100 2000; do for cg in 0 0.25; do
  "$B" --count 1024 --accuracy 1e-4 --gap $gap --mu-r $mu --cluster-gap $cg --repeat 1 >> "$out/bem_iterations.jsonl"
done; done; done
: > "$out/bem_scaling.jsonl"
# Iterations against N at a fixed area fraction (the box grows with N) and a fixed GMRES
# tolerance: whether the iteration count depends on the number of particles.
for n in 256 1024 4096; do for seed in 1 2 3; do
  "$B" --count $n --fraction 0.3 --seed $seed --accuracy 1e-4 --tolerance 1e-6 --repeat 1 \
    --no-cross-checks --solve-only >> "$out/bem_scaling.jsonl"
done; done
: > "$out/bem_equal_time.jsonl"
# Both discretizations on the same random suspensions: the seed's panels at fixed counts
# (their GMRES tolerance and reference from accuracy 1e-6), the Fourier nodes at their own
# accuracies; force errors against a Fourier solve at a thousandth of the accuracy.
for n in 170 1024; do
  for p in 64 128 256 512; do
    "$B" --count $n --accuracy 1e-6 --discretization panel --nodes $p --repeat 1 --reference \
      --solve-only >> "$out/bem_equal_time.jsonl"
  done
  for acc in 1e-3 1e-4 1e-6; do
    "$B" --count $n --accuracy $acc --repeat 3 --reference --solve-only >> "$out/bem_equal_time.jsonl"
  done
done
