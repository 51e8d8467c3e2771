#!/bin/sh
# Stage "faults" of the emulated board: syclopd from the package, as in stage "firmware", driven
# through the faults a robot meets, each phase announced by a marker on the bus (can_raw.hpp) so
# that the host can judge every group by what syclopd was shown (check_faults.py):
#   frame    recorded Table 4 frames, one trigger each (valid poses expected)
#   blank    the feed stopped: vivid captures its own test pattern
#   bus-down vcan0 taken down with triggers coming (syclopd can only log), then bus-up
#   unplug   vivid's driver unbound from its device (the camera unplugged) with triggers coming,
#            then bound again (replug) and the feed restarted
#   noise    frames with no scene in them (noise, flat grey)
#   damaged  recorded frames with a part of the mirror disc blacked out (someone in the way)
#   storm    rising edges at 200 Hz for 2 s on the trigger line while a recorded frame is shown
# systemd's watchdog is judged by notify_probe on syclopd's NOTIFY_SOCKET, the loop thread's
# allocations by the LD_PRELOAD tracer, the resident memory by syclopd's own log lines.
set -euo pipefail
. /board/lib.sh

step install dpkg-deb -x /board/syclop.deb / || exit 1
# No debounce: the kernel debounces PL061 (no hardware debounce) in software with a work item
# re-armed on every edge and a delay of whole jiffies (4 ms here), so with debounce_us = 50 a
# 200 Hz storm never settles and reaches syclopd as one edge when it ends (measured: 400 edges,
# 1 group). Without it every edge reaches the loop, the harder case.
sed 's/^debounce_us = .*/debounce_us = 0/' /board/emulated-board.toml >/etc/syclop/faults.toml
config=/etc/syclop/faults.toml
grep -q '^debounce_us = 0$' "$config" || { echo "@@RESULT install fail (no debounce_us)"; exit 1; }
phase=/board/phase
rc=0
can_probe record --iface vcan0 --out /tmp/can.log --count 0 --timeout-s 900 &
recorder=$!
# WatchdogSec= of board/systemd/syclopd.service, in ms; systemd kills the service past it.
watchdogMs=$(sed -n 's/^WatchdogSec=\([0-9]*\)s$/\1000/p' /lib/systemd/system/syclopd.service)
notify_probe --socket /run/syclopd.notify --watchdog-ms "$watchdogMs" &
notifier=$!
for _ in $(seq 50); do [ -e /tmp/can.log ] && [ -e /run/syclopd.notify ] && break; sleep 0.1; done

# feed NAME [vivid_feed options]: plays /board/phase/NAME into vivid, one marker and trigger per
# frame, as step feed-NAME.
feed() {
  name=$1
  shift
  step "feed-$name" vivid_feed --frames "$phase/$name" --iface vcan0 --timeout-s 120 "$@" || rc=1
}
# triggers NAME N: N triggers with nothing fed, each waited for on the bus (step NAME).
triggers() {
  for k in $(seq "$2"); do
    step "$1-$k" can_probe await --trigger "$1-$k" --iface vcan0 --timeout-s 120 || rc=1
  done
}

echo "@@STEP feed-normal"
vivid_feed --frames "$phase/normal" --ready /tmp/feed.ready --mark frame --iface vcan0 \
  --timeout-s 120 &
feeder=$!
for _ in $(seq 300); do [ -e /tmp/feed.ready ] && break; sleep 0.1; done
# The allocation tracer (tests/support/alloc_trace.cpp) counts the loop thread's allocations.
NOTIFY_SOCKET=/run/syclopd.notify WATCHDOG_USEC=$((watchdogMs * 1000)) \
  LD_PRELOAD=/usr/lib/libsyclop_alloc_trace.so syclopd --config "$config" >/tmp/syclopd.log 2>&1 &
daemon=$!
echo "@@EVENT syclopd-started"
if wait "$feeder"; then echo "@@RESULT feed-normal pass"; else echo "@@RESULT feed-normal fail"; rc=1; fi

# The feed has stopped: vivid's capture shows its test pattern.
can_probe mark --kind blank
triggers blank 2

# The bus goes down: nothing can be sent, and nothing awaited on it.
can_probe mark --kind bus-down
ip link set vcan0 down
for k in 1 2; do
  echo "@@TRIGGER-WAIT bus-down-$k"
  sleep 4
done
ip link set vcan0 up
can_probe mark --kind bus-up
feed after-bus --mark frame

# The camera unplugged: the driver let go of its device while syclopd streams from it.
can_probe mark --kind unplug
step unbind sh -c 'echo vivid.0 >/sys/bus/platform/drivers/vivid/unbind' || rc=1
triggers unplug 2
step bind sh -c 'echo vivid.0 >/sys/bus/platform/drivers/vivid/bind' || rc=1
can_probe mark --kind replug
feed after-camera --mark frame

feed noise --mark noise
feed damaged --mark damaged
feed storm --mark storm --storm-hz 200 --storm-s 2
feed after-storm --mark frame

report "$daemon"  # latencies and memory before the stop
stopStep stop "$daemon" || rc=1
sleep 0.5
stopStep watchdog "$notifier" || rc=1
stopStep record "$recorder" || rc=1
sendFile /tmp/can.log can.log
sendFile /tmp/syclopd.log syclopd.log
exit "$rc"
