#!/usr/bin/env bash
# The fuzzy-logic-toolkit on pamctl's FIS files (CTest octave.fis, registered when CMake finds
# octave and its fuzzy-logic-toolkit): pamctl_fis_points runs one scenario per exported system
# kind and writes the points with pamctl's and fuzzylite's values; check_fis.m evaluates every
# FIS file with readfis + evalfis there.  Usage: fis.sh PAMCTL_FIS_POINTS OUT_DIR
set -euo pipefail
points=$1 out=$2
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
rm -rf "$out" && mkdir -p "$out"
"$points" "$src" "$out"
cd "$here"
octave --no-gui --no-window-system --quiet --eval "check_fis('$out')"
