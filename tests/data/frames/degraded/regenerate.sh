#!/usr/bin/env bash
# Regenerates the recorded degraded frames of tests/data/frames/degraded/ (issue 12's acceptance
# levels, two frames each) with their truth.csv and degradations.csv: the frames of
# `syclop experiment robustness` itself, written by its --save-frames, so the test
# DegradedFrames.* sees what the experiment measures.
#
# Usage: tests/data/frames/degraded/regenerate.sh [SYCLOP]   (default: build/host-release/app/syclop)
#
# Every frame: paper-lab at a random pose (seed 12), supersampling 4 x 4, then its degradation
# (README "What frames the localizer needs").
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../../.." && pwd)
syclop=${1:-$root/build/host-release/app/syclop}
[ -x "$syclop" ] || { echo "regenerate.sh: no syclop binary at $syclop (build it first)" >&2; exit 2; }
levels=dim:1,tilt:3,tilt:5,height:-30,height:30,blur:1,interlaced:0.5,occluded:2,false-corners:5
report=$(mktemp -d)
trap 'rm -rf "$report"' EXIT
rm -f "$here"/frame_*.p?m "$here"/frame_*.png
cd "$root"
# Exit code 1: some frame came out confidently wrong; the frames are written all the same, and
# the test names the frame.
"$syclop" experiment robustness --only "$levels" --frames 2 --supersample 4 --seed 12 \
  --sensor board/sensors/syclop-paper.toml --map board/maps/paper-lab \
  --save-frames "$here" --out "$report" || [ $? -eq 1 ]
echo "regenerate.sh: degraded: $(tail -n +2 "$here/truth.csv" | wc -l) frames"
