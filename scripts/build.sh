#!/usr/bin/env bash
# Configure and build mrfluid with CMake + Ninja.
#   scripts/build.sh [BUILD_DIR] [extra cmake args...]
# BUILD_DIR defaults to "build" (relative to the repository root). Extra arguments go to
# the configure step and may override the default build type, e.g.
#   scripts/build.sh build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMRFLUID_SANITIZE=ON
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

dir=${1:-build}
shift || true

echo "build.sh: configuring in $dir"
cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@"
echo "build.sh: building in $dir with $(nproc) jobs"
cmake --build "$dir" -j"$(nproc)"
echo "build.sh: $dir built"
