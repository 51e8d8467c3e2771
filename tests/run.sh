#!/usr/bin/env bash
# The whole test suite from a fresh Debian 12 machine: installs what is missing, then
#   1. the host release build (everything, benchmarks built but not run) and all its tests;
#   2. the arm64 cross build: its unit tests under qemu-user (the NEON kernels among them), the
#      .deb, and the emulated board - syclopd from that package on the kernel's vivid, PL061 GPIO
#      and vcan drivers under qemu-system-aarch64 (tests/emulated-board/README.md);
#   3. the unit tests again under AddressSanitizer + UndefinedBehaviorSanitizer;
#   4. every libFuzzer target (clang) over its corpus and a few thousand new inputs.
set -euo pipefail
cd "$(dirname "$0")/.."
toolchain/deps.sh host drivers backports cross cross-backports cross-libcamera cross-libcamera-dev board fuzz
jobs=$(nproc)
stage() { echo "== tests/run.sh: $* ($(date +%T))"; }

stage "host release"
cmake --preset host-release >/dev/null
cmake --build --preset host-release -j "$jobs"
ctest --preset host-release -j "$jobs"

stage "arm64 cross build, unit tests under qemu-user, package, emulated board"
cmake --preset cross-arm64 >/dev/null
cmake --build --preset cross-arm64 -j "$jobs"
ctest --preset cross-arm64 -j "$jobs"

stage "host AddressSanitizer + UndefinedBehaviorSanitizer"
cmake --preset host-asan >/dev/null
cmake --build --preset host-asan -j "$jobs"
ctest --preset host-asan -j "$jobs"

stage "libFuzzer targets (clang), corpus and 4000 new inputs each"
tests/fuzz/run.sh 4000
stage "done"
