#!/usr/bin/env bash
# The emulated board with a USB camera that libcamera opens (README, "A USB camera for
# libcamera"): usbredir_camera serves a UVC camera from the host to QEMU's usb-redir device on its
# xHCI controller; inside the board uvcvideo binds it, V4L2 captures the recorded frame byte for
# byte and libcamera_probe captures it through libcamera's uvcvideo pipeline. Exit 0 on pass; the
# last line is a JSON summary. The first evidence that this path works (README, "A USB camera for
# libcamera: what was tried"), kept as it was run: it builds its programs itself, from its own
# unpacked libcamera. What ctest runs is the libcamera stage (run.sh libcamera), with syclopd.
#
# Usage: tests/emulated-board/usb-camera.sh [--work DIR]   (default build/board/run-usb-camera)
# Needs toolchain/deps.sh cross board; downloads (cached in build/board/cache) libcamera-dev and
# libcamera0.3 for arm64 from bookworm-backports and libusbredirparser-dev for the host, unpacked
# into the cache rather than installed (the arm64 libcamera-dev cannot be installed beside the
# host's; the host's usbredir headers are needed by this build only).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
work=$root/build/board/run-usb-camera
while [ $# -gt 0 ]; do
  case $1 in
    --work) work=$2; shift 2 ;;
    *) echo "usb-camera.sh: unknown argument '$1' (see the header of $0)" >&2; exit 2 ;;
  esac
done
cache=${SYCLOP_BOARD_CACHE:-$root/build/board/cache}
die() {
  echo "usb-camera.sh: FAILED: $*" >&2
  exit 1
}
for tool in qemu-system-aarch64 aarch64-linux-gnu-g++ g++ apt-get dpkg-deb timeout; do
  command -v "$tool" >/dev/null || die "'$tool' not found: run toolchain/deps.sh cross board"
done
mkdir -p "$work" "$cache"
work=$(cd "$work" && pwd)

# unpack DIR PKG...: each PKG (NAME:ARCH[/SUITE], apt-get download syntax) unpacked into DIR once.
unpack() {
  local dir=$1 pkg deb
  shift
  [ -f "$dir/.unpacked" ] && return 0
  rm -rf "$dir" "$dir.debs"
  mkdir -p "$dir.debs"
  for pkg in "$@"; do
    (cd "$dir.debs" && timeout 300 apt-get -q -o APT::Sandbox::User=root download "$pkg" \
      >/dev/null) || die "apt-get download $pkg failed"
  done
  for deb in "$dir.debs"/*.deb; do dpkg-deb -x "$deb" "$dir"; done
  touch "$dir/.unpacked"
}
lc=$cache/libcamera-arm64
unpack "$lc" libcamera-dev:arm64/bookworm-backports libcamera0.3:arm64/bookworm-backports
ur=$cache/usbredir-host
unpack "$ur" libusbredirparser-dev libusbredirparser1

# The three programs: the camera (host), the probes (arm64).
bin=$work/bin
mkdir -p "$bin"
probes=$here/probes
hostArch=$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || echo x86_64-linux-gnu)
flags=(-std=c++20 -O2 -Wall -Wextra)
g++ "${flags[@]}" -I"$ur/usr/include" -o "$bin/usbredir_camera" "$probes/usbredir_camera.cpp" \
  "$ur/usr/lib/$hostArch/libusbredirparser.so.1" -Wl,-rpath,"$ur/usr/lib/$hostArch" ||
  die "building usbredir_camera failed"
# libcamera's own libraries reach the board from its Debian package (make-initramfs --deb); the
# link only needs the unpacked ones, whose dependencies are not on the build machine.
aarch64-linux-gnu-g++ "${flags[@]}" -I"$lc/usr/include/libcamera" -o "$bin/libcamera_probe" \
  "$probes/libcamera_probe.cpp" -L"$lc/usr/lib/aarch64-linux-gnu" -lcamera -lcamera-base \
  -Wl,--allow-shlib-undefined || die "building libcamera_probe failed"

frame=$root/tests/data/frames/table4/frame_01.pgm
# The MD5 of the frame as the camera sends it: YUYV, Y = the grey level, U = V = 128.
/usr/bin/python3 - "$frame" >"$work/expected.md5" <<'EOF'
import hashlib, re, sys
data = open(sys.argv[1], "rb").read()
m = re.match(rb"P5\s+(\d+)\s+(\d+)\s+255\s", data)
grey = data[m.end():]
yuyv = bytearray(2 * len(grey))
yuyv[0::2] = grey
yuyv[1::2] = b"\x80" * len(grey)
print(hashlib.md5(yuyv).hexdigest())
EOF

# libcamera0.3 and the libraries it needs that the build machine's arm64 multiarch lacks.
debs=(libcamera0.3/bookworm-backports libdw1 libelf1 libbz2-1.0 libgnutls30 libp11-kit0 libidn2-0
  libunistring2 libtasn1-6 libgmp10 libhogweed6 libnettle8 liblttng-ust1 liblttng-ust-common1
  liblttng-ust-ctl5 libnuma1 libudev1 libunwind8 libyaml-0-2
  v4l-utils libv4l-0 libv4lconvert0 libjpeg62-turbo libv4l2rds0)
debArgs=()
for d in "${debs[@]}"; do debArgs+=(--deb "$d"); done
t0=$(date +%s.%N)
timeout --foreground --kill-after=10 900 "$here/make-initramfs.sh" --cache "$cache" --out "$work" \
  --module vivid --module vcan --module can-raw --module xhci-pci --module uvcvideo \
  --program "$bin/libcamera_probe" "${debArgs[@]}" \
  --file "$here/guest/init:/init" --file "$here/guest/lib.sh:/board/lib.sh" \
  --file "$here/guest/usb-camera.sh:/board/usb-camera.sh" \
  --file "$frame:/board/frames/frame_01.pgm" --file "$work/expected.md5:/board/expected.md5" ||
  die "making the initramfs failed or took over 900 s"
t1=$(date +%s.%N)

sock=$work/camera.sock
"$bin/usbredir_camera" --socket "$sock" --seconds 300 "$frame" >"$work/camera.log" 2>&1 &
camera=$!
trap 'kill "$camera" 2>/dev/null || true' EXIT
for _ in $(seq 50); do [ -S "$sock" ] && break; sleep 0.1; done
[ -S "$sock" ] || die "usbredir_camera did not listen on $sock (see $work/camera.log)"
rc=0
timeout --foreground --kill-after=10 270 /usr/bin/python3 "$here/board.py" \
  --kernel "$work/vmlinuz" --initrd "$work/initrd.cpio" --stage usb-camera --work "$work" \
  --expect-steps board,usb,v4l2,libcamera,libcamera-nv12 --timeout 240 --memory 1024M \
  --qemu-arg=-chardev --qemu-arg="socket,id=ucam,path=$sock" --qemu-arg=-device \
  --qemu-arg=qemu-xhci --qemu-arg=-device --qemu-arg=usb-redir,chardev=ucam || rc=$?
[ -f "$work/report.json" ] || die "the board driver wrote no report (exit $rc)"

/usr/bin/python3 - "$work/report.json" "$work/camera.log" "$t0" "$t1" "$rc" <<'EOF'
import json, re, sys
report = json.load(open(sys.argv[1]))
t0, t1, rc = float(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
log = open(report["files"]["libcamera.log"]).read() if "libcamera.log" in report["files"] else ""
camera = re.search(r"libcamera_probe: camera '([^']*)'", log)
frames = re.search(r"libcamera_probe: (\d+) of (\d+) frames, (\d+) equal to the PGM", log)
nv12 = open(report["files"]["libcamera-nv12.log"]).read() if "libcamera-nv12.log" in report["files"] else ""
nv12_frames = re.search(r"libcamera_probe: (\d+) of (\d+) frames, (\d+) equal to the PGM", nv12)
summary = {
    "stage": "usb-camera",
    "pipeline": "uvcvideo" if 'Pipeline handler "uvcvideo" matched' in log else None,
    "camera": camera.group(1) if camera else None,
    "libcamera_frames": int(frames.group(1)) if frames else 0,
    "libcamera_frames_equal": int(frames.group(3)) if frames else 0,
    "libcamera_nv12_frames_equal": int(nv12_frames.group(3)) if nv12_frames else 0,
    "pass": rc == 0 and not report["failures"],
    "initramfs_s": round(t1 - t0, 1),
    "board_s": report.get("elapsed_s"),
    "failures": report["failures"],
}
print(json.dumps(summary))
sys.exit(0 if summary["pass"] else 1)
EOF
