#!/bin/sh
# Stage "libcamera" of the emulated board: syclopd from the package with camera.source =
# "libcamera", on a USB camera. The camera is probes/usbredir_camera on the host, a UVC device
# that QEMU's usb-redir puts on the board's xHCI controller; uvcvideo binds it and libcamera's
# camera manager opens it through its uvcvideo pipeline. Each recorded Table 4 frame is shown by
# the camera (@@CAMERA show: board.py answers once the camera has sent it whole), announced by a
# marker on the bus and triggered; mid-run the camera is unplugged (@@CAMERA unplug: the device
# disconnects from QEMU, the kernel removes it, udevd tells libcamera) for two triggers and
# plugged back. Judged on the host by check_faults.py, as the fault stage: every frame a valid
# pose, CameraLost while the camera is away, poses again after it returns, no allocation on the
# loop thread.
set -uo pipefail
. /board/lib.sh

step install dpkg-deb -x /board/syclop.deb / || exit 1
# The emulated board's configuration with the camera changed: libcamera, its first camera, the
# first format of syclopd's list the camera offers (NV12 here, as a Pi camera gives it).
config=/etc/syclop/libcamera.toml
sed -e 's/^source = "v4l2".*/source = "libcamera"/' -e '/^card = /d' \
  -e 's/^format = "GREY".*/format = "auto"/' /board/emulated-board.toml >"$config"
grep -q '^source = "libcamera"$' "$config" || { echo "@@RESULT install fail (config)"; exit 1; }
rc=0

# udevd: libcamera opens only devices udev has initialised and learns from udev's events that a
# camera came or went (busybox has no udevd; Debian's own runs here, as in Debian's initramfs).
modprobe xhci-pci
modprobe uvcvideo
step udev sh -c '/lib/systemd/systemd-udevd --daemon --resolve-names=never &&
  udevadm trigger --action=add && udevadm settle --timeout=60' || rc=1

# cameraNode: the USB camera's capture node, or nothing.
cameraNode() {
  for n in /sys/class/video4linux/video*; do
    if grep -q DRIVER=uvcvideo "$n/device/uevent" 2>/dev/null && [ "$(cat "$n/index")" = 0 ]; then
      echo "/dev/${n##*/}"
      return
    fi
  done
}
# waitCamera present|absent: up to 30 s for the camera to appear or go, and udev to settle.
waitCamera() {
  for _ in $(seq 300); do
    node=$(cameraNode)
    if { [ "$1" = present ] && [ -n "$node" ]; } || { [ "$1" = absent ] && [ -z "$node" ]; }; then
      udevadm settle --timeout=30
      return 0
    fi
    sleep 0.1
  done
  return 1
}
step camera waitCamera present || rc=1
dmesg | grep -E "usb 1-1|uvcvideo|UVC" | sed 's/^/guest: /'

can_probe record --iface vcan0 --out /tmp/can.log --count 0 --timeout-s 900 &
recorder=$!
for _ in $(seq 50); do [ -e /tmp/can.log ] && break; sleep 0.1; done
# The allocation tracer (tests/support/alloc_trace.cpp) counts the loop thread's allocations;
# libcamera's Camera category at debug level names the pipeline handler that took the camera.
LIBCAMERA_LOG_LEVELS='Camera:DEBUG,*:WARN' LD_PRELOAD=/usr/lib/libsyclop_alloc_trace.so \
  syclopd --config "$config" >/tmp/syclopd.log 2>&1 &
daemon=$!
echo "@@EVENT syclopd-started"
# The loop runs once its log says so; the first trigger comes after.
started() {
  for _ in $(seq 600); do
    grep -q "running: " /tmp/syclopd.log && return 0
    kill -0 "$daemon" 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}
step started started || { cat /tmp/syclopd.log; rc=1; }

# frames FIRST LAST: the recorded frames of truth.csv rows FIRST..LAST (1-based), each shown by
# the camera, marked and triggered (step frame-N waits for its group on the bus).
frames() {
  sed -n "$(($1 + 1)),$(($2 + 1))p" /board/frames/truth.csv | while IFS=, read -r id _; do
    echo "@@CAMERA show $(printf 'frame_%02d.pgm' "$id")"
    can_probe mark --kind frame --frame "$id" --iface vcan0
    step "frame-$id" can_probe await --trigger "$id" --iface vcan0 --timeout-s 120 ||
      echo "@@RESULT frames fail"
  done
}
frames 1 10

# The camera unplugged: two triggers while it is away, then plugged back. syclopd reopens it on
# the next trigger (its first frame after the return).
can_probe mark --kind unplug --iface vcan0
echo "@@CAMERA unplug"
step unplugged waitCamera absent || rc=1
for k in 1 2; do
  step "unplug-$k" can_probe await --trigger "unplug-$k" --iface vcan0 --timeout-s 120 || rc=1
done
echo "@@CAMERA plug"
step replugged waitCamera present || rc=1
can_probe mark --kind replug --iface vcan0
frames 11 12
# From this report on, the loop thread must allocate nothing (the reopen before it does, inside
# libcamera); the tracer prints its count so far with each report.
report "$daemon"
frames 13 "$(($(wc -l </board/frames/truth.csv) - 1))"

report "$daemon"  # latencies and memory before the stop
stopStep stop "$daemon" || rc=1
sleep 0.5
stopStep record "$recorder" || rc=1
sendFile /tmp/can.log can.log
sendFile /tmp/syclopd.log syclopd.log
exit "$rc"
