#!/usr/bin/env bash
# Installs what is missing, builds (release preset) and runs every test through CTest; then
# builds the dev preset (AddressSanitizer + UndefinedBehaviorSanitizer) and runs every test
# again under the sanitizers. The README's test command and what CI runs.
#
#   scripts/test.sh              release tests, then the sanitizer run (~25 min more on 2 cores)
#   SANITIZE=0 scripts/test.sh   release tests only
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
jobs=$(nproc)
cmake --preset release -DVGRADE_BUILD_TESTS=ON -DVGRADE_BUILD_BENCHMARKS=ON
cmake --build --preset release -j "$jobs"
ctest --preset release -j "$jobs"

if [[ "${SANITIZE:-1}" != "0" ]]; then
  echo "test.sh: the whole suite again under ASan + UBSan (dev preset)"
  cmake --preset dev -DVGRADE_BUILD_TESTS=ON -DVGRADE_BUILD_BENCHMARKS=OFF
  cmake --build --preset dev -j "$jobs"
  ctest --preset dev -j "$jobs"
fi
