#!/usr/bin/env bash
# Installs every build, test and report dependency of pamctl from Debian's packages.
# Idempotent: packages already present are skipped. Needs root (or sudo) for apt-get.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev            # linear algebra (fixed-size kernels)
  libboost-dev             # Boost.Odeint (header-only)
  libyaml-cpp-dev          # scenario files
  libcli11-dev             # command line
  nlohmann-json3-dev       # metrics / report JSON
  libmd4c-html0-dev libmd4c-dev   # report.html: markdown renderer (md4c.h is in libmd4c-dev)
  libgtest-dev libgmock-dev googletest   # tests
  libbenchmark-dev         # benchmarks
  gnuplot-nox              # figures (PNG via pngcairo, SVG)
  libfuzzylite-dev         # independent oracle for the fuzzy kernel, FIS/FLL interchange
  liborocos-kdl-dev        # independent oracle for manipulator dynamics
  libmatio-dev             # MAT files for MATLAB users
  libnlopt-cxx-dev         # pamctl tune: NLopt (BOBYQA, Subplex, COBYLA, CRS2, ISRES)
  libpagmo-dev             # pamctl tune: pagmo2 2.18 (CMA-ES, PSO); about 20 MB with libboost-serialization
  libceres-dev             # pamctl identify: nonlinear least squares and covariance (src/identify/)
  libcomedi-dev            # pamctl rt --hardware comedi (D/A card and encoder counters)
  libopenmpi-dev openmpi-bin   # pamctl-mpi: campaigns over MPI (docs/campaigns.md); about 60 MB, 20 s to install
  pybind11-dev python3-dev python3-numpy python3-pytest   # the Python module (python/, docs/interop.md); about 40 MB
  libcpp-httplib-dev       # the live scope's HTTP server (src/live/, docs/live.md)
  chromium fonts-dejavu-core   # browser tests (tests/browser/): headless Debian chromium; about 300 MB, 15 s
  octave                   # the Octave check of log.mat (tests/octave/); about 45 MB, 60 s to install
  octave-fuzzy-logic-toolkit   # the Octave check of the FIS files (CTest octave.fis); 62 kB download, 0.6 MB installed (apt-cache); its install time was not measured (it was already installed here)
  rt-tests                 # cyclictest: the latency reference for pamctl rt (scripts/rt-vs-cyclictest.sh)
  clang-format
  clang-14 libclang-rt-14-dev   # libFuzzer targets (fuzz/, run by scripts/test.sh)
)

# node and npm (uPlot for the live scope's page, puppeteer-core for the browser tests): Debian's
# packages where the machine has none (a NodeSource nodejs already brings npm and conflicts with
# Debian's npm package).
command -v node >/dev/null 2>&1 || PACKAGES+=(nodejs)
command -v npm >/dev/null 2>&1 || PACKAGES+=(npm)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# The npm packages (web/package-lock.json, exact versions): uPlot, embedded in the binary by the
# build, and puppeteer-core for the browser tests; into web/node_modules, skipped when npm ci
# ran after the lock file last changed.
npm_deps() {
  if [ ! web/node_modules/.package-lock.json -nt web/package-lock.json ]; then
    echo "install-deps: npm ci --prefix web (uplot, puppeteer-core)"
    npm ci --prefix web --no-audit --no-fund --loglevel=error >/dev/null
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
