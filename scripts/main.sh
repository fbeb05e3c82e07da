#!/usr/bin/env bash
# The main job: install what it needs (Debian packages: scripts/install-deps.sh, without the
# test job's), build pamctl, the benchmark binary and the Python module (Release: what the
# README's quick tour uses) and run the paper reproduction (`pamctl reproduce`). Extra arguments
# go to `pamctl reproduce`. `--force` replaces the previous results/reproduce (pamctl's own
# result only: anything else there is refused).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DPAMCTL_BUILD_TESTS=OFF -DPAMCTL_BUILD_BENCHMARKS=ON \
  -DPAMCTL_BUILD_PYTHON=ON >/dev/null
cmake --build build --target pamctl_cli pamctl_bench pamctl_py
./build/pamctl reproduce -o results/reproduce --force "$@"
