#!/usr/bin/env bash
# Installs pamctl's dependencies from Debian's packages (docs/dependencies.md).
#   install-deps.sh        what the main job (scripts/main.sh) needs: the Release build of
#                          pamctl, pamctl_bench and the Python module, and what reproduce runs
#                          (gnuplot for the figures)
#   install-deps.sh test   also what the test job (scripts/test.sh) needs: GoogleTest, the
#                          oracles, MPI, the browser, Octave, clang-14 for the fuzzers, ...
# Idempotent: packages already present are skipped. Needs root (or sudo) for apt-get.
set -euo pipefail

case "${1:-main}" in
  main) with_test=0 ;;
  test) with_test=1 ;;
  *) echo "usage: install-deps.sh [main|test]" >&2; exit 2 ;;
esac

# The main job: what CMakeLists.txt, bench/CMakeLists.txt and python/CMakeLists.txt need for
# pamctl_cli, pamctl_bench and the Python module, and what `pamctl reproduce` runs.
PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev            # linear algebra (fixed-size kernels)
  libboost-dev             # Boost.Odeint (header-only)
  libyaml-cpp-dev          # scenario files
  libcli11-dev             # command line
  nlohmann-json3-dev       # metrics / report JSON
  libmd4c-html0-dev libmd4c-dev   # report.html: markdown renderer (md4c.h is in libmd4c-dev)
  libmatio-dev             # MAT files for MATLAB users (--mat)
  libfuzzylite-dev         # FIS/FLL export and warm start (src/fuzzy/export.cpp)
  libnlopt-cxx-dev         # pamctl tune: NLopt (BOBYQA, Subplex, COBYLA, CRS2, ISRES)
  libpagmo-dev             # pamctl tune: pagmo2 2.18 (CMA-ES, PSO); about 20 MB with libboost-serialization
  libceres-dev             # pamctl identify: nonlinear least squares and covariance (src/identify/)
  libcpp-httplib-dev       # the live scope's HTTP server (src/live/, docs/live.md)
  libcomedi-dev            # pamctl rt --hardware comedi (optional in CMake; without it the backend is not built)
  libbenchmark-dev         # pamctl_bench (docs/performance.md)
  pybind11-dev python3-dev python3-numpy   # the Python module (python/, docs/interop.md)
  gnuplot-nox fonts-dejavu-core   # figures (PNG via pngcairo, SVG)
)

# The test job adds these.
TEST_PACKAGES=(
  git                      # the clang-format check lists the tracked sources
  libgtest-dev libgmock-dev googletest   # tests
  liborocos-kdl-dev        # independent oracle for manipulator dynamics (tests only)
  python3-pytest           # the Python module's tests
  libopenmpi-dev openmpi-bin   # pamctl-mpi: campaigns over MPI (docs/campaigns.md); about 60 MB, 20 s to install
  chromium                 # browser tests (tests/browser/): headless Debian chromium; about 300 MB, 15 s
  octave                   # the Octave check of log.mat (tests/octave/); about 45 MB, 60 s to install
  octave-fuzzy-logic-toolkit   # the Octave check of the FIS files (CTest octave.fis); 62 kB download, 0.6 MB installed (apt-cache); its install time was not measured (it was already installed here)
  rt-tests                 # cyclictest: the latency reference for pamctl rt (scripts/rt-vs-cyclictest.sh)
  clang-format
  clang-14 libclang-rt-14-dev   # libFuzzer targets (fuzz/, run by scripts/test.sh)
)
if [ "$with_test" = 1 ]; then PACKAGES+=("${TEST_PACKAGES[@]}"); fi

# node and npm (uPlot for the live scope's page, which the build embeds; puppeteer-core for the
# browser tests): Debian's packages where the machine has none (a NodeSource nodejs already
# brings npm and conflicts with Debian's npm package).
command -v node >/dev/null 2>&1 || PACKAGES+=(nodejs)
command -v npm >/dev/null 2>&1 || PACKAGES+=(npm)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# The npm packages (web/package-lock.json, exact versions) into web/node_modules: uPlot (a
# dependency: the build embeds it) for both jobs, puppeteer-core (a devDependency) for the test
# job only. Skipped when npm ci ran after the lock file last changed and brought what is needed.
npm_deps() {
  local fresh=1
  [ web/node_modules/.package-lock.json -nt web/package-lock.json ] || fresh=0
  if [ "$with_test" = 1 ] && [ ! -d web/node_modules/puppeteer-core ]; then fresh=0; fi
  [ "$fresh" = 1 ] && return 0
  if [ "$with_test" = 1 ]; then
    echo "install-deps: npm ci --prefix web (uplot, puppeteer-core)"
    npm ci --prefix web --no-audit --no-fund --loglevel=error >/dev/null
  else
    echo "install-deps: npm ci --prefix web --omit=dev (uplot)"
    npm ci --prefix web --omit=dev --no-audit --no-fund --loglevel=error >/dev/null
  fi
}
cd "$(dirname "$0")/.."

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  npm_deps
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps: need root to install: ${missing[*]}" >&2; exit 1
  fi
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
npm_deps
