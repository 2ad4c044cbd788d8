#!/usr/bin/env bash
# Builds everything in build/ (the tests too; scripts/setup.sh builds only the horti-bench program)
# and runs the test suite. Arguments go to ctest, after the defaults:
#
#   scripts/test.sh                      every test, as CI (.ci/run) runs them
#   scripts/test.sh -R 'store_test'      the tests whose names match
set -euo pipefail

cd "$(dirname "$0")/.."
source scripts/jobs.sh
if [[ ! -f build/CMakeCache.txt ]]; then
  echo "test: no build/ yet; run scripts/setup.sh first" >&2
  exit 2
fi
cmake --build build -j"$(horti_jobs)"
ctest --test-dir build --output-on-failure -j"$(horti_jobs)" "$@"
