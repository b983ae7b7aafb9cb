#!/usr/bin/env bash
# Quick start, command 2: install dependencies, build and run the test suite twice:
# a Release build in build/ and an AddressSanitizer + UBSan build in build-asan/. Between
# the two, build/ is installed into a temporary prefix and examples/embed, a host project,
# is built and run against it (scripts/check_install.sh).
# Exits non-zero on the first failure.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

banner() { printf '\n=== test.sh: %s ===\n' "$*"; }

banner "setup"
bash scripts/setup.sh

banner "Release build (build/)"
bash scripts/build.sh build

banner "Release tests (build/)"
ctest --test-dir build --output-on-failure --no-tests=error -j2

banner "install of build/ and examples/embed against it"
bash scripts/check_install.sh build

banner "ASan + UBSan build (build-asan/)"
bash scripts/build.sh build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMRFLUID_SANITIZE=ON \
  -DMRFLUID_BUILD_PERF=OFF

banner "ASan + UBSan tests (build-asan/)"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure --no-tests=error -j2

banner "all phases passed"
