#!/bin/sh
# Stage "usb-camera" of the emulated board (tests/emulated-board/usb-camera.sh): the UVC camera
# that usbredir_camera serves from the host appears on QEMU's xHCI; uvcvideo must bind it, V4L2
# must capture the recorded frame byte for byte, and libcamera's uvcvideo pipeline must find the
# camera and deliver frames equal to it. libcamera's debug log is sent to the host.
set -uo pipefail
. /board/lib.sh

rc=0
modprobe xhci-pci
modprobe uvcvideo
# The capture node of the USB camera (vivid's nodes are there too).
node=""
for _ in $(seq 100); do
  for n in /sys/class/video4linux/video*; do
    if grep -q DRIVER=uvcvideo "$n/device/uevent" 2>/dev/null && [ "$(cat "$n/index")" = 0 ]; then
      node=/dev/${n##*/}
    fi
  done
  [ -n "$node" ] && break
  sleep 0.1
done
step usb test -n "$node" || rc=1
dmesg | grep -E "usb 1-1|uvcvideo|UVC" | sed 's/^/guest: /'
echo "guest: capture node $node at $(readlink -f "/sys/class/video4linux/${node##*/}/device")"

# Five frames through V4L2 (the camera serves one recorded frame), each compared with its MD5.
v4l2() {
  v4l2-ctl -d "$node" --set-fmt-video=width=768,height=576,pixelformat=YUYV --stream-mmap \
    --stream-count=5 --stream-to=/tmp/out.yuv || return 1
  for i in 0 1 2 3 4; do
    sum=$(dd if=/tmp/out.yuv bs=884736 skip=$i count=1 2>/dev/null | md5sum | cut -d' ' -f1)
    echo "guest: V4L2 frame $i md5 $sum"
    [ "$sum" = "$(cat /board/expected.md5)" ] || return 1
  done
}
[ -n "$node" ] && { step v4l2 v4l2 || rc=1; }

# busybox has no udevd, and libcamera's udev enumerator skips devices udev has not initialised:
# the marks udevd would write for the media and video nodes.
mkdir -p /run/udev/data
for d in /sys/class/video4linux/* /sys/bus/media/devices/*; do
  echo "I:1" >"/run/udev/data/c$(cat "$d/dev")"
done
# libcamera FORMAT LOG: five frames in FORMAT (YUYV, or NV12: what syclopd's driver asks for).
libcamera() {
  LIBCAMERA_LOG_LEVELS='*:DEBUG' timeout 120 libcamera_probe --format "$1" --frames 5 \
    --expect /board/frames/frame_01.pgm >"$2" 2>&1
}
step libcamera libcamera YUYV /tmp/libcamera.log || rc=1
grep libcamera_probe: /tmp/libcamera.log | sed 's/^/guest: /'
step libcamera-nv12 libcamera NV12 /tmp/libcamera-nv12.log || rc=1
grep libcamera_probe: /tmp/libcamera-nv12.log | sed 's/^/guest: /'
sendFile /tmp/libcamera.log libcamera.log
sendFile /tmp/libcamera-nv12.log libcamera-nv12.log
exit "$rc"
