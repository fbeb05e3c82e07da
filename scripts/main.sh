#!/usr/bin/env bash
# The main job: install dependencies (Debian packages), build pamctl (Release) and run the
# paper reproduction (`pamctl reproduce`). Extra arguments go to `pamctl reproduce`. Also builds
# the benchmark binary that the README's quick tour uses. `--force` replaces the previous
# results/reproduce (pamctl's own result only: anything else there is refused).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DPAMCTL_BUILD_TESTS=OFF >/dev/null
cmake --build build --target pamctl_cli pamctl_bench
./build/pamctl reproduce -o results/reproduce --force "$@"
