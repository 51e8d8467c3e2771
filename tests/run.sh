#!/usr/bin/env bash
# The whole test suite from a fresh Debian 12 machine: installs what is missing, builds the
# release preset (everything, benchmarks built but not run) and runs all tests, then the unit
# tests again under AddressSanitizer + UndefinedBehaviorSanitizer.
set -euo pipefail
cd "$(dirname "$0")/.."
toolchain/deps.sh host drivers backports
jobs=$(nproc)

cmake --preset host-release >/dev/null
cmake --build --preset host-release -j "$jobs"
ctest --preset host-release -j "$jobs"

cmake --preset host-asan >/dev/null
cmake --build --preset host-asan -j "$jobs"
ctest --preset host-asan -j "$jobs"

