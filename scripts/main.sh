#!/usr/bin/env bash
# The main job: install dependencies (Debian packages), build pamctl (Release) and run the
# paper reproduction (`pamctl reproduce`). Extra arguments go to `pamctl reproduce`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DPAMCTL_BUILD_TESTS=OFF >/dev/null
cmake --build build --target pamctl_cli
./build/pamctl reproduce -o results/reproduce "$@"
