#!/usr/bin/env bash
# CTest bench.quick_table (bench/CMakeLists.txt): pamctl_bench's quick set, as a smoke run (one
# repetition, a tiny minimum time), ends with the headline table, each of its rows with a finite,
# positive number. No timing is checked.
set -euo pipefail
bench=$1
out=$("$bench" --benchmark_min_time=0.001 --benchmark_repetitions=1 2>&1) || { echo "$out"; echo "pamctl_bench failed"; exit 1; }
echo "$out"
grep -q '^Headline (this run' <<<"$out" || { echo "no headline table"; exit 1; }
for label in 'EAFSMC fuzzy system vs fuzzylite, eval + update' 'EAFSMC fuzzy system vs fuzzylite, eval only' \
  'PAM rig, EAFSMC, rig default' 'rigid two-link arm, paper-steps' 'SMC 2-DOF step' 'EAFSMC 2-DOF step' \
  'EAFSMC 6-DOF sparse step'; do
  line=$(grep -F "  $label" <<<"$out") || { echo "no row: $label"; exit 1; }
  value=$(awk '{ split(substr($0, 54), f, " "); print f[1] }' <<<"$line")  # after the 2 + 50 + 1 label columns
  awk -v v="$value" 'BEGIN { exit !(v + 0 > 0 && v + 0 < 1e300 && v ~ /^[0-9.eE+-]+$/) }' || { echo "not finite: $line"; exit 1; }
done
echo "quick table: 7 rows, all finite"
