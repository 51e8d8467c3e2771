#!/bin/sh
# Stage "firmware" of the emulated board: the arm64 package unpacked as dpkg would lay it out,
# syclopd started from it with board/config/emulated-board.toml (V4L2 on vivid's capture node,
# the libgpiod trigger on gpiochip0 line 3, SocketCAN on vcan0), the recorded Table 4 frames
# played into vivid's output by vivid_feed (one host trigger per frame), the bus recorded by
# can_probe and sent to the host with syclopd's log.
set -euo pipefail
. /board/lib.sh

# busybox's dpkg cannot run the package's maintainer scripts (they need Debian's adduser and
# systemd), so the files are unpacked the way dpkg would place them; check-package.sh checks
# the scripts on the host.
step install dpkg-deb -x /board/syclop.deb / || exit 1
cp /board/emulated-board.toml /etc/syclop/emulated-board.toml
config=/etc/syclop/emulated-board.toml
# Stage "office" (guest/office.sh) names its map: flashed beside the package's, the
# configuration pointed at it, and syclopd under the allocation tracer.
preload=""
if [ -n "${STAGE_MAP:-}" ]; then
  mkdir -p "/etc/syclop/maps/$STAGE_MAP"
  cp /board/maps/"$STAGE_MAP"/* "/etc/syclop/maps/$STAGE_MAP/"
  sed -i "s|maps/paper-lab|maps/$STAGE_MAP|" "$config"
  preload=/usr/lib/libsyclop_alloc_trace.so
fi
rc=0
can_probe record --iface vcan0 --out /tmp/can.log --count 0 --timeout-s 900 &
recorder=$!
for _ in $(seq 50); do [ -e /tmp/can.log ] && break; sleep 0.1; done

# The feeder sets vivid's loop up (HDMI input, loop on) before syclopd opens the capture node.
echo "@@STEP feed"
vivid_feed --frames /board/frames --ready /tmp/feed.ready --iface vcan0 --timeout-s 60 &
feeder=$!
for _ in $(seq 300); do [ -e /tmp/feed.ready ] && break; sleep 0.1; done
step check syclopd --config "$config" --check || rc=1

start=$(cut -d' ' -f1 /proc/uptime)
LD_PRELOAD=$preload syclopd --config "$config" >/tmp/syclopd.log 2>&1 &
daemon=$!
echo "@@EVENT syclopd-started"
if wait "$feeder"; then echo "@@RESULT feed pass"; else echo "@@RESULT feed fail (exit $?)"; rc=1; fi

stopStep stop "$daemon" || rc=1
sleep 0.5
stopStep record "$recorder" || rc=1
echo "@@METRIC syclopd_started_uptime_s=$start"
sendFile /tmp/can.log can.log
sendFile /tmp/syclopd.log syclopd.log
exit "$rc"
