#!/usr/bin/env bash
# Quick start, command 1: install dependencies, build (Release, in build/), and run the
# main job on the default case.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

echo "=== run-default: setup ==="
bash scripts/setup.sh

echo "=== run-default: build (Release, build/) ==="
bash scripts/build.sh build

# The main job: a short simulation of the default case into runs/default (replaced if an
# earlier run left it there).
MAIN_JOB=(build/bin/mrfluid run examples/default-run.toml --out runs/default --force)
echo "=== run-default: ${MAIN_JOB[*]} ==="
"${MAIN_JOB[@]}"
echo "=== run-default: outputs in runs/default (docs/output.md) ==="
ls -l runs/default
