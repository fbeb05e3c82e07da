#!/usr/bin/env bash
# The test job (also CI's, through .ci/run): install dependencies, check formatting, build
# everything (library, CLI, tests, benchmarks) with warnings as errors and with
# AddressSanitizer + UndefinedBehaviorSanitizer, run the whole CTest suite, then build the
# libFuzzer targets (clang) and fuzz the scenario and CSV readers for PAMCTL_FUZZ_SECONDS
# (default 60) per target (fuzz/run.sh; 0 skips).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh

echo "== clang-format check [${SECONDS} s]"
mapfile -t sources < <(git ls-files '*.cpp' '*.hpp' 2>/dev/null || find include src apps tests bench -name '*.[ch]pp')
clang-format --dry-run --Werror "${sources[@]}"

echo "== build (Werror, ASan + UBSan) [${SECONDS} s]"
cmake -S . -B build-test -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPAMCTL_WERROR=ON -DPAMCTL_SANITIZE=ON >/dev/null
cmake --build build-test -j "$(nproc)"

echo "== tests [${SECONDS} s]"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build-test --output-on-failure -j "$(nproc)"

fuzz_seconds=${PAMCTL_FUZZ_SECONDS:-60}
if [ "$fuzz_seconds" != 0 ]; then
  echo "== fuzz (${fuzz_seconds} s per target) [${SECONDS} s]"
  bash fuzz/run.sh "$fuzz_seconds"
fi
echo "== test.sh passed [${SECONDS} s]"
