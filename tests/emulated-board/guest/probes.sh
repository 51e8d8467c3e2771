#!/bin/sh
# Stage "probes" of the emulated board: proves the kernel interfaces syclopd uses with the probe
# programs (V4L2 loopback through vivid, GPIO edges from QMP system_powerdown, SocketCAN on vcan0)
# and sends the CAN recording to the host.
set -euo pipefail
. /board/lib.sh

rc=0
step v4l2 v4l2_loopback_probe --width 768 --height 576 --timeout-s 60 || rc=1
step gpio gpio_edge_probe --chip /dev/gpiochip0 --line 3 --pulses 3 --timeout-s 15 || rc=1

# The recorder runs beside the self-test, as it will beside syclopd; it has to see every frame.
can_probe record --iface vcan0 --out /tmp/can.log --count 16 --timeout-s 30 &
recorder=$!
# It creates its log once its socket is bound: from then on it sees every frame.
for _ in $(seq 50); do [ -e /tmp/can.log ] && break; sleep 0.1; done
step can can_probe selftest --iface vcan0 --frames 16 || rc=1
step can-record wait "$recorder" || rc=1
[ -f /tmp/can.log ] && sendFile /tmp/can.log can.log
exit "$rc"
