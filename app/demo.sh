#!/usr/bin/env bash
# The main job, from a fresh Debian 12 machine: installs what is missing, builds the release
# preset, renders a frame of the paper's lab, runs the paper's Table 4 experiment on the recorded
# frames, then runs the real firmware loop (syclopd) over them and decodes its CAN stream next to
# the truth. Outputs go to out/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
toolchain/deps.sh host drivers backports
cmake --preset host-release >/dev/null
cmake --build --preset host-release -j "$(nproc)" --target syclop syclopd syclop_decode >/dev/null
syclop=build/host-release/app/syclop
out=out/demo
mkdir -p "$out"

echo "== A frame of board/maps/paper-lab at Table 4's position 11 (exact reflection) =="
"$syclop" render --sensor board/sensors/syclop-paper.toml --map board/maps/paper-lab \
  --pose 1430.26,1052.05,512.35,0,0,106 --blur 0.7 --noise 2 -o "$out/frame.png"
echo "wrote $out/frame.png"

echo
echo "== The paper's experiment (Table 4) on tests/data/frames/table4 =="
"$syclop" experiment table4 --out "$out"

echo
app/syclopd/replay-demo.sh build/host-release
