#!/usr/bin/env bash
# The Octave side of log.mat (CTest octave.log_mat, registered when CMake finds octave):
# a paper-steps EAFSMC run and a PAM-rig run with --mat, each loaded by Octave's own `load`
# and checked against its log.csv by check_log_mat.m.  Usage: run.sh PAMCTL OUT_DIR
set -euo pipefail
pamctl=$1 out=$2
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
rm -rf "$out" && mkdir -p "$out"
"$pamctl" run "$src/scenarios/paper-eafsmc.yaml" -o "$out/paper" --mat --no-plots -q >/dev/null
"$pamctl" run "$src/scenarios/robustness/nominal.yaml" -o "$out/rig" --mat --no-plots -q >/dev/null
cd "$here"
for d in paper rig; do
  octave --no-gui --no-window-system --quiet --eval "check_log_mat('$out/$d')"
done
