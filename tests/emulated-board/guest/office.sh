#!/bin/sh
# Stage "office" of the emulated board: stage "firmware" (guest/firmware.sh) on the office
# floor's drive through two doorways (issue 13): syclopd from the package with
# board/config/emulated-board.toml pointed at the generated office-floor map and its image base
# (built by the cross build's arm64 syclop), copied beside the package's map; the recorded
# drive played into vivid; the loop thread's allocations counted by the LD_PRELOAD tracer.
STAGE_MAP=office-floor
. /board/firmware.sh
