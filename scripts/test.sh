#!/usr/bin/env bash
# Installs what is missing, builds (release preset) and runs every test through CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
jobs=$(nproc)
cmake --preset release -DVGRADE_BUILD_TESTS=ON -DVGRADE_BUILD_BENCHMARKS=ON
cmake --build --preset release -j "$jobs"
ctest --preset release -j "$jobs"
