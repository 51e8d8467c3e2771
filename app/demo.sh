#!/usr/bin/env bash
# The main job, from a fresh Debian 12 machine: installs what is missing, builds the release
# preset and shows the sensor model at work on the worked examples of SPEC §5.
set -euo pipefail
cd "$(dirname "$0")/.."
toolchain/deps.sh host
cmake --preset host-release >/dev/null
cmake --build --preset host-release -j "$(nproc)" --target syclop >/dev/null
syclop=build/host-release/app/syclop
sensor=board/sensors/syclop-paper.toml

echo "== Virtual-point model (paper), sensor at 1000,900,513 mm, rz 106 deg =="
printf '2000 900 513\n1000 2000 450\n300 300 600\n1000 900 1500\n1100 900 300\n' |
  "$syclop" project --sensor "$sensor" --pose 1000,900,513,0,0,106
echo "== The same points with exact reflection =="
printf '2000 900 513\n1000 2000 450\n300 300 600\n1000 900 1500\n1100 900 300\n' |
  "$syclop" project --exact --sensor "$sensor" --pose 1000,900,513,0,0,106
echo "== Pixel (500, 300) back-projected: mirror point and reflected ray in the world =="
echo "500 300" | "$syclop" backproject --sensor "$sensor" --pose 1000,900,513,0,0,106
