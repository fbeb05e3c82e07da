#!/usr/bin/env bash
# The test job (also CI's, through .ci/run): install dependencies, check formatting, build
# everything (library, CLI, tests, benchmarks) with warnings as errors and with
# AddressSanitizer + UndefinedBehaviorSanitizer, then run the whole CTest suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh

echo "== clang-format check"
mapfile -t sources < <(git ls-files '*.cpp' '*.hpp' 2>/dev/null || find include src apps tests bench -name '*.[ch]pp')
clang-format --dry-run --Werror "${sources[@]}"

echo "== build (Werror, ASan + UBSan)"
cmake -S . -B build-test -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPAMCTL_WERROR=ON -DPAMCTL_SANITIZE=ON >/dev/null
cmake --build build-test

echo "== tests"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build-test --output-on-failure -j "$(nproc)"
