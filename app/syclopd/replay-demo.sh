#!/usr/bin/env bash
# The host demo of the firmware: syclopd's real loop over the recorded Table 4 frames into a
# candump log, then the log decoded (E2E-checked) with each pose beside truth.csv.
# Usage: app/syclopd/replay-demo.sh [BUILD_DIR]   (default build/host-release, built if needed)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/host-release}
frames=tests/data/frames/table4
if [ ! -f "$build/build.ninja" ]; then cmake --preset host-release >/dev/null; fi
cmake --build "$build" -j "$(nproc)" --target syclopd syclop_decode >/dev/null
if [ ! -f "$frames/truth.csv" ]; then
  echo "replay-demo: $frames: no recorded frames yet (the simulator issue produces them)" >&2
  exit 1
fi
log=$(mktemp --suffix=.log)
trap 'rm -f "$log"' EXIT
echo "== syclopd --config board/config/replay-table4.toml --can-log $log =="
"$build/app/syclopd" --config board/config/replay-table4.toml --can-log "$log"
echo "== the bus, decoded ($(wc -l <"$log") frames), next to the truth =="
"$build/app/syclop-decode" "$log" --truth "$frames"
