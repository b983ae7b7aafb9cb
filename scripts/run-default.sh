#!/usr/bin/env bash
# Quick start, command 1: install dependencies, build (Release, in build/), and run the
# main job on the default case.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

echo "=== run-default: setup ==="
bash scripts/setup.sh

echo "=== run-default: build (Release, build/) ==="
bash scripts/build.sh build

# The main job: one magnetostatic solve of the default case (until `mrfluid run` exists),
# then the FMM benchmark it is built on.
MAIN_JOB=(build/bin/mrfluid solve examples/chain-in-box.toml)
echo "=== run-default: ${MAIN_JOB[*]} ==="
"${MAIN_JOB[@]}"

BENCH=(build/bin/fmm_bench --n 200000 --eps 1e-6 --threads 0 --dist circles --repeat 3 --json)
echo "=== run-default: ${BENCH[*]} ==="
"${BENCH[@]}"
