#!/usr/bin/env bash
# Builds the libFuzzer targets (clang-14) and runs them for a bounded time, side by side, seeded
# from the malformed-input corpus (tests/corpus/), the shipped scenarios and fuzz/seeds/.
# CI runs it from scripts/test.sh with the default 60 s per target.
#
#   bash fuzz/run.sh [SECONDS] [TARGET...]     e.g.  bash fuzz/run.sh 1800 fuzz_scenario
#
# Environment: FUZZ_BUILD (build folder, default build-fuzz), FUZZ_CXX (default clang++-14),
# FUZZ_FLAGS (extra libFuzzer flags, e.g. "-fork=2" or "-runs=100000"), FUZZ_BUILD_ONLY=1 (build
# the targets and stop: scripts/test.sh builds them beside the browser tests).
# Exits 1 when a target reports a crash, a sanitizer error, an input slower than 30 s or above
# 2 GiB; the reproducer is kept in FUZZ_BUILD/artifacts/ and printed (hex) with the log's tail.
# New inputs accumulate in FUZZ_BUILD/corpus/<target>/, so repeated runs continue where the
# last one stopped.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=${1:-60}
shift $(($# > 0 ? 1 : 0))
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_scenario fuzz_csv fuzz_packet fuzz_identify_log fuzz_scope_log fuzz_campaign fuzz_tuning fuzz_fll)
build=${FUZZ_BUILD:-build-fuzz}
cxx=${FUZZ_CXX:-clang++-14}
jobs=$(nproc)

echo "fuzz: building ${targets[*]} with $cxx in $build"
cmake -S . -B "$build" -G Ninja -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DPAMCTL_BUILD_FUZZERS=ON -DPAMCTL_BUILD_TESTS=OFF -DPAMCTL_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" -j "$jobs" --target "${targets[@]}"
[ "${FUZZ_BUILD_ONLY:-0}" = 1 ] && exit 0

# Dictionary for the scenario reader: YAML syntax (fuzz/scenario.dict) plus every short string
# literal of the reader and of the parameter declarations (visit_params in src/control/,
# src/model/: keys and choice values), so new keys are picked up without editing a list.
dict_dir="$build/fuzz/dict"
mkdir -p "$dict_dir"
{
  cat fuzz/scenario.dict
  grep -ohE '"[A-Za-z_][A-Za-z0-9_.-]{0,39}"' src/io/*.cpp src/control/*.cpp src/control/eafsmc/params.cpp \
    src/model/*.cpp | sort -u
} >"$dict_dir/fuzz_scenario.dict"
cp fuzz/csv.dict "$dict_dir/fuzz_csv.dict"
printf '"PMCL"\n"PMCL\\x01\\x03"\n"PMCL\\x01\\x04"\n' >"$dict_dir/fuzz_packet.dict"
{
  cat fuzz/csv.dict
  printf '"\\x0a%%%%\\x0a"\n'
  grep -ohE '"[A-Za-z_][A-Za-z0-9_.{}-]{0,39}"' src/identify/log.cpp | sort -u
} >"$dict_dir/fuzz_identify_log.dict"
cp fuzz/csv.dict "$dict_dir/fuzz_scope_log.dict"
printf '"t,"\n"-inf"\n"1e-310"\n"1e309"\n"plant.P_ag1,"\n' >>"$dict_dir/fuzz_scope_log.dict"

{
  cat fuzz/scenario.dict
  printf '"\\x0a%%%%\\x0a"\n"uniform"\n"normal"\n"log_normal"\n"choice"\n"grid"\n"linspace"\n"logspace"\n'
  grep -ohE '"[A-Za-z_][A-Za-z0-9_.-]{0,39}"' src/study/campaign_file.cpp src/io/*.cpp | sort -u
} >"$dict_dir/fuzz_campaign.dict"

# Tuning files: YAML syntax, the reader's keys and choices (tuning_file.cpp), the algorithm names
# (backends.cpp's table, "nlopt:LN_BOBYQA"), the controllers' parameter keys and the
# scenario keys a case sets.
{
  cat fuzz/scenario.dict
  grep -ohE '"[A-Za-z_][A-Za-z0-9_.:-]{0,39}"' src/tune/tuning_file.cpp src/tune/backends.cpp src/control/*.cpp \
    src/control/eafsmc/params.cpp src/study/campaign_file.cpp src/io/*.cpp | sort -u
} >"$dict_dir/fuzz_tuning.dict"

seeds() {
  case $1 in
    fuzz_scenario) echo tests/corpus/scenarios scenarios fuzz/seeds/scenario ;;
    fuzz_csv) echo tests/corpus/csv fuzz/seeds/csv ;;
    fuzz_packet) echo fuzz/seeds/packet ;;
    fuzz_identify_log) echo tests/corpus/csv fuzz/seeds/csv fuzz/seeds/identify_log ;;
    fuzz_scope_log) echo tests/corpus/csv fuzz/seeds/identify_log fuzz/seeds/scope_log ;;
    fuzz_campaign) echo fuzz/seeds/campaign ;;
    fuzz_tuning) echo scenarios/tuning fuzz/seeds/tuning ;;
    fuzz_fll) echo fuzz/seeds/fll ;;
  esac
}

# No allocation stacks by default: they halve the executions per second; the report of the bad
# access itself keeps its stack (FUZZ_ASAN_OPTIONS=detect_leaks=1 for full reports).
export ASAN_OPTIONS=${FUZZ_ASAN_OPTIONS:-detect_leaks=1:malloc_context_size=0} UBSAN_OPTIONS=print_stacktrace=1
mkdir -p "$build/artifacts" "$build/logs"
pids=()
# FLL / FIS files (fuzz_fll: the warm-start reader, fuzzy::read_consequents): fuzzylite's
# keywords and the term classes and MATLAB names the exporter writes.
{
  printf '"Engine:"\n"InputVariable:"\n"OutputVariable:"\n"RuleBlock:"\n"term:"\n"rule:"\n"range:"\n'
  printf '"lock-range:"\n"enabled:"\n"conjunction:"\n"defuzzifier:"\n"if"\n"then"\n"and"\n"is"\n"with"\n'
  printf '"Gaussian"\n"Sigmoid"\n"Triangle"\n"Trapezoid"\n"Constant"\n"AlgebraicProduct"\n"WeightedAverage"\n'
  printf '"[System]"\n"[Input1]"\n"[Output1]"\n"[Rules]"\n"Name="\n"NumInputs="\n"NumMFs="\n"MF1="\n'
  printf '"Range="\n"gaussmf"\n"sigmf"\n"trimf"\n"trapmf"\n"constant"\n"sugeno"\n"wtaver"\n"inf"\n"nan"\n'
} >"$dict_dir/fuzz_fll.dict"

for t in "${targets[@]}"; do
  mkdir -p "$build/corpus/$t"
  max_len=4096
  [ "$t" = fuzz_fll ] && max_len=16384  # an exported 49-rule system is 6-9 kB
  # shellcheck disable=SC2046,SC2086
  "$build/fuzz/$t" "$build/corpus/$t" $(seeds "$t") \
    -max_total_time="$seconds" -max_len="$max_len" -timeout=30 -rss_limit_mb=2048 \
    -dict="$dict_dir/$t.dict" -artifact_prefix="$build/artifacts/$t-" -print_final_stats=1 \
    ${FUZZ_FLAGS:-} >"$build/logs/$t.log" 2>&1 &
  pids+=($!)
done

failed=0
for i in "${!targets[@]}"; do
  t=${targets[$i]}
  log="$build/logs/$t.log"
  if wait "${pids[$i]}"; then rc=0; else rc=$?; fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n 1)
  added=$(sed -n 's/^stat::new_units_added: *//p' "$log" | tail -n 1)
  echo "fuzz: $t: ${runs:-?} inputs in ${seconds} s (${rate:-?}/s), ${added:-?} new corpus units, exit $rc"
  if [ "$rc" -ne 0 ]; then
    failed=1
    echo "---- $log (last 60 lines)"
    tail -n 60 "$log"
    for a in "$build/artifacts/$t"-*; do
      [ -e "$a" ] || continue
      echo "---- reproducer $a ($(wc -c <"$a") bytes; replay: $build/fuzz/$t $a)"
      od -A d -c "$a" | head -n 40
    done
  fi
done
exit "$failed"
