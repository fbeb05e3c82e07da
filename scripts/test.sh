#!/usr/bin/env bash
# The test job (also CI's, through .ci/run): install dependencies (`install-deps.sh test`: the
# main job's and the tests'), check formatting, build everything (library, CLI, tests,
# benchmarks) with warnings as errors and with AddressSanitizer + UndefinedBehaviorSanitizer,
# run the whole CTest suite, build and run an external CMake project against the installed tree
# (tests/consumer/), run the browser tests in headless chromium (tests/browser/: report.html,
# the live scope; the libFuzzer targets build beside them, with clang), then fuzz the scenario and CSV
# readers for PAMCTL_FUZZ_SECONDS (default 60) per target (fuzz/run.sh; 0 skips).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh test

echo "== clang-format check [${SECONDS} s]"
mapfile -t sources < <(git ls-files '*.cpp' '*.hpp' 2>/dev/null || find include src apps tests bench -name '*.[ch]pp')
clang-format --dry-run --Werror "${sources[@]}"

echo "== the house: no file over 500 lines, no function over 80, no include up the floors [${SECONDS} s]"
python3 scripts/structure.py --check >/dev/null || python3 scripts/structure.py --check

echo "== build (Werror, ASan + UBSan) [${SECONDS} s]"
cmake -S . -B build-test -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPAMCTL_WERROR=ON -DPAMCTL_SANITIZE=ON >/dev/null
cmake --build build-test -j "$(nproc)"

echo "== tests [${SECONDS} s]"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build-test --output-on-failure -j "$(nproc)"

echo "== CMake consumer: find_package(pamctl) against an installed tree [${SECONDS} s]"
consumer=$(mktemp -d)
trap 'rm -rf "$consumer"' EXIT
cmake --install build-test --prefix "$consumer/prefix" >/dev/null
# The installed libraries are the sanitized test build: the consumer is built the same way.
cmake -S tests/consumer -B "$consumer/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_PREFIX_PATH="$consumer/prefix" -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -DEIGEN_MALLOC_ALREADY_ALIGNED=1" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build "$consumer/build"
"$consumer/build/pamctl_consumer"
# A plug-in law built in its own project against the installed tree (examples/cpp-plugin/, the
# README's commands): pamctl::plugin carries the sanitizer flags of this build (the ABI check
# compares them), and the installed pamctl loads it in run and compare.
cmake -S examples/cpp-plugin -B "$consumer/plugin" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_PREFIX_PATH="$consumer/prefix" >/dev/null
cmake --build "$consumer/plugin"
"$consumer/prefix/bin/pamctl" run paper-steps --plugin "$consumer/plugin/libpamctl_tsmc.so" --controller tsmc \
  --no-plots -o "$consumer/run"
"$consumer/prefix/bin/pamctl" compare paper-steps --plugin "$consumer/plugin/libpamctl_tsmc.so" \
  --controllers smc,tsmc --no-plots -o "$consumer/compare"
# ... in a campaign, and in the real-time loop (lockstep on the sim backend, from run's config.yaml,
# which names the plug-in): its log is run's, column for column (rt appends its rt.* columns).
printf 'name: plugin-smoke\nbase: paper-steps\ncontrollers: [tsmc, smc]\nsamples: 2\nseed: 36\nset:\n  simulation.duration: 3\n  metrics.from: 1\nparameters:\n  - path: plant.P2\n    uniform: [1.8, 2.2]\n' \
  >"$consumer/campaign.yaml"
"$consumer/prefix/bin/pamctl" campaign "$consumer/campaign.yaml" --plugin "$consumer/plugin/libpamctl_tsmc.so" \
  --no-plots -q -o "$consumer/campaign" >/dev/null
"$consumer/prefix/bin/pamctl" rt "$consumer/run/config.yaml" --lockstep --priority 0 -o "$consumer/rt" >/dev/null
cols=$(head -1 "$consumer/run/log.csv" | tr ',' '\n' | wc -l)
cut -d, -f1-"$cols" "$consumer/rt/log.csv" | cmp - "$consumer/run/log.csv"
echo "   the plug-in built against the installed tree ran in run, compare, campaign and rt --lockstep (log = run's)"

fuzz_seconds=${PAMCTL_FUZZ_SECONDS:-60}
# The fuzz targets build (clang, ~130 s of both cores) at the lowest priority beside the browser
# tests, which mostly wait on chromium: the two took 125 + 131 s one after the other.
fuzz_build=
if [ "$fuzz_seconds" != 0 ]; then
  FUZZ_BUILD_ONLY=1 nice -n 19 bash fuzz/run.sh >build-test/fuzz-build.log 2>&1 &
  fuzz_build=$!
  trap 'rm -rf "$consumer"; kill "$fuzz_build" 2>/dev/null || true' EXIT
fi

echo "== browser tests: headless chromium (tests/browser/) [${SECONDS} s]"
PAMCTL=build-test/pamctl PAMCTL_ARTIFACTS=build-test/browser-artifacts node --test tests/browser/
echo "   screenshots in build-test/browser-artifacts/"

if [ "$fuzz_seconds" != 0 ]; then
  echo "== fuzz (${fuzz_seconds} s per target) [${SECONDS} s]"
  wait "$fuzz_build" || { cat build-test/fuzz-build.log; exit 1; }
  bash fuzz/run.sh "$fuzz_seconds"
fi
echo "== test.sh passed [${SECONDS} s]"
