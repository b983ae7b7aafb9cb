#!/usr/bin/env bash
# Quick start, command 2: install dependencies, build and run the test suite twice:
# a Release build in build/ and an AddressSanitizer + UBSan build in build-asan/, then
# the output worker under ThreadSanitizer in build-tsan/. Between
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

# ThreadSanitizer on what it can judge: the output worker's own threads and locks.
# oneTBB is not instrumented, so TSan reports the hand-over inside TBB's task pool as
# races (test_task_graph and test_fmm_schedule do, in blocked_range's split); those
# tests run under ASan above instead.
banner "ThreadSanitizer build and test of the output worker (build-tsan/)"
cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMRFLUID_TSAN=ON \
  -DMRFLUID_BUILD_PERF=OFF
cmake --build build-tsan --target test_serial_worker -j"$(nproc)"
TSAN_OPTIONS=halt_on_error=1 build-tsan/bin/test_serial_worker

banner "all phases passed"
