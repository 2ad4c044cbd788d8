#!/usr/bin/env bash
# Installs every Debian package horti-bench needs (when missing), then configures and builds into
# build/. Safe to re-run: installed packages are detected and skipped, and the build is incremental.
#
#   scripts/setup.sh            install + build (Release)
#   scripts/setup.sh --no-build install only
#   BUILD_TYPE=Debug scripts/setup.sh
#   SANITIZE=1 scripts/setup.sh (ASan + UBSan build into build-asan/)
#   JOBS=N scripts/setup.sh     (compile jobs; default: scripts/jobs.sh)
# It builds the horti-bench program; scripts/test.sh builds the tests and runs them.
set -euo pipefail

cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake ninja-build pkg-config git file
  libmujoco-dev libosmesa6-dev
  libeigen3-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libtinyxml2-dev libstb-dev
  liboctomap-dev libompl-dev libfcl-dev libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  libcurl4-openssl-dev libcpp-httplib-dev libssl-dev
  libgtest-dev libgmock-dev
  libboost-dev      # Boost.Math's distributions (metrics/paired.cc)
  libbenchmark-dev  # build/metrics/paired_bench
  libcairo2-dev     # compare --chart (built without it, the rest works and --chart says so)
  python3-scipy     # paired_scipy_test (skipped without it)
  libsqlite3-dev libssl-dev sqlite3
  python3  # scripts/arm_pose.py, which a docs block (docs_test) runs
)

missing=()
for pkg in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done

if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all ${#PACKAGES[@]} Debian packages already installed"
fi

if [[ "${1:-}" == "--no-build" ]]; then exit 0; fi

BUILD_TYPE=${BUILD_TYPE:-Release}
BUILD_DIR=build
EXTRA=()
if [[ "${SANITIZE:-0}" == "1" ]]; then
  BUILD_DIR=build-asan
  BUILD_TYPE=Debug
  EXTRA+=(-DHORTI_SANITIZE=ON)
fi
# A new build directory uses Ninja: it compiles a library's files while the libraries it links are
# still being compiled, where Make waits for them, so both cores stay busy to the end. An existing
# one keeps the generator it was made with (CMake refuses to switch).
if [[ ! -f "$BUILD_DIR/CMakeCache.txt" ]]; then EXTRA+=(-G Ninja); fi
source scripts/jobs.sh  # (the working directory is the repository root, above)
JOBS=$(horti_jobs)
echo "setup: building with $JOBS jobs"

cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE="$BUILD_TYPE" "${EXTRA[@]}" >/dev/null
# The benchmark itself; scripts/test.sh builds the tests (another 40-odd programs) when they run.
cmake --build "$BUILD_DIR" -j"$JOBS" --target horti-bench
echo "setup: built $BUILD_DIR/harness/cli/horti-bench"
