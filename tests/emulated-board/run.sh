#!/usr/bin/env bash
# The emulated arm64 board test: makes the kernel and initramfs from Debian's arm64 packages,
# boots them under qemu-system-aarch64 and runs one stage inside; exit 0 on pass, and the last
# line printed is a JSON summary.
#
# Usage: tests/emulated-board/run.sh [STAGE] [--programs DIR] [--package DEB] [--work DIR]
#   STAGE           firmware (default): syclopd from the package, end to end on the Table 4
#                   frames; faults: the same syclopd through bus-off, camera unplug, a stopped
#                   feed, noise and damaged frames and a trigger storm (guest/faults.sh);
#                   libcamera: the same syclopd with camera.source = "libcamera" on a USB camera
#                   (probes/usbredir_camera on the host, through QEMU's usb-redir and xHCI),
#                   unplugged and plugged back mid-run (guest/libcamera.sh);
#                   office: the firmware stage on the office floor's drive through two
#                   doorways, its map and base made by the cross build (guest/office.sh);
#                   probes: the kernel interfaces, proved with the probe programs
#   --programs DIR  the cross-arm64 build's tests/emulated-board folder (default: the preset's)
#   --package DEB   the arm64 package (default: the cross build's syclop_*_arm64.deb; make it
#                   with `cpack -G DEB` in build/cross-arm64, or ctest's package_deb)
#   --work DIR      initramfs, console log and report (default: build/board/run-STAGE)
# Downloads are cached in build/board/cache (or $SYCLOP_BOARD_CACHE). Each step has a time
# limit; the whole run stops itself with a clear message when one runs out.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)

stage=firmware
programs="$root/build/cross-arm64/tests/emulated-board"
package=""
work=""
while [ $# -gt 0 ]; do
  case $1 in
    probes | firmware | faults | libcamera | office) stage=$1; shift ;;
    --programs) programs=$2; shift 2 ;;
    --package) package=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    *) echo "run.sh: unknown argument '$1' (see the header of $0)" >&2; exit 2 ;;
  esac
done
work=${work:-$root/build/board/run-$stage}
cache=${SYCLOP_BOARD_CACHE:-$root/build/board/cache}

die() {
  echo "run.sh: FAILED: $*" >&2
  exit 1
}
for tool in qemu-system-aarch64 timeout; do
  command -v "$tool" >/dev/null || die "'$tool' not found: run toolchain/deps.sh cross board"
done
python=/usr/bin/python3
[ -x "$python" ] || die "no $python: run toolchain/deps.sh board"

# Time limits, seconds: the initramfs (the first run downloads about 60 MB) and one boot.
initramfsLimit=600
boardLimit=240
[ "$stage" = firmware ] && boardLimit=420  # 21 frames localized on an emulated CPU
[ "$stage" = faults ] && boardLimit=600    # 23 frames, 6 unfed triggers and a storm
[ "$stage" = libcamera ] && boardLimit=600 # 21 frames through USB, an unplug and a replug
[ "$stage" = office ] && boardLimit=600    # 35 frames, a 175-landmark map

# Each stage names its programs, its guest script, the steps that must pass and the triggers it
# takes. A new stage adds a block here and guest/STAGE.sh.
guest=$here/guest
files=(--file "$guest/init:/init" --file "$guest/lib.sh:/board/lib.sh")
modules=(--module vivid --module vcan --module can-raw)
debArgs=()
qemuArgs=()
case $stage in
  probes)
    stagePrograms=(v4l2_loopback_probe gpio_edge_probe can_probe)
    expectSteps=board,v4l2,gpio,can,can-record
    expectTriggers=3
    expectCanLines=16
    ;;
  firmware | faults | libcamera | office)
    if [ -z "$package" ]; then
      package=$(ls -t "$root"/build/cross-arm64/syclop_*_arm64.deb 2>/dev/null | head -n 1 || true)
    fi
    [ -n "$package" ] && [ -f "$package" ] ||
      die "no arm64 package${package:+ $package}: run ctest --preset cross-arm64 -R package_deb"
    frames="$root/tests/data/frames/table4"
    stagePrograms=(vivid_feed can_probe)
    files+=(--file "$package:/board/syclop.deb"
      --file "$root/board/config/emulated-board.toml:/board/emulated-board.toml")
    expectCanLines=0
    tracer=$programs/../support/libsyclop_alloc_trace.so
    if [ "$stage" = office ]; then
      # The map tests/app generates and the base the cross build's syclop made of it
      # (tests/emulated-board/CMakeLists.txt), flashed beside the package's map.
      frames="$root/tests/data/frames/office/drive"
      officeMap=$programs/../app/maps/office-floor
      [ -f "$programs/office-floor.base" ] && [ -f "$officeMap/landmarks.csv" ] && [ -f "$tracer" ] ||
        die "no office-floor map, base or tracer: build the cross preset (syclop_office_base)"
      files+=(--file "$guest/firmware.sh:/board/firmware.sh"
        --file "$programs/office-floor.base:/board/maps/office-floor/base.bin"
        --file "$tracer:/usr/lib/libsyclop_alloc_trace.so")
      for f in "$officeMap"/*; do
        files+=(--file "$f:/board/maps/office-floor/$(basename "$f")")
      done
    fi
    if [ "$stage" = firmware ] || [ "$stage" = office ]; then
      for f in "$frames"/truth.csv "$frames"/frame_*.p?m "$frames"/frame_*.png; do
        [ -f "$f" ] && files+=(--file "$f:/board/frames/$(basename "$f")")
      done
      expectSteps=board,install,check,feed,stop,record
      expectTriggers=$(($(wc -l <"$frames/truth.csv") - 1))
    elif [ "$stage" = libcamera ]; then
      [ -f "$tracer" ] || die "no $tracer: build the cross preset's syclop_alloc_trace"
      files+=(--file "$tracer:/usr/lib/libsyclop_alloc_trace.so"
        --file "$frames/truth.csv:/board/frames/truth.csv")
      modules=(--module vcan --module can-raw --module xhci-pci --module uvcvideo)
      # Debian's udevd (libcamera's hotplug events); its libraries that the cross build's
      # multiarch lacks come as packages too.
      for d in udev libacl1 libblkid1 libcap2 libkmod2 libselinux1 libpcre2-8-0 liblzma5 \
        libzstd1; do
        debArgs+=(--deb "$d")
      done
      expectSteps=board,install,udev,camera,started,unplugged,unplug-1,unplug-2,replugged
      expectSteps+=,stop,record
      expectTriggers=$(($(wc -l <"$frames/truth.csv") - 1 + 2))
      # The camera, a host program: built here (the cross build makes arm64 programs only).
      command -v g++ >/dev/null && pkg-config --exists libusbredirparser-0.5 ||
        die "no g++ or libusbredirparser-dev: run toolchain/deps.sh host board"
      mkdir -p "$work/bin"
      g++ -std=c++20 -O2 -Wall -Wextra $(pkg-config --cflags libusbredirparser-0.5) \
        -o "$work/bin/usbredir_camera" "$here/probes/usbredir_camera.cpp" \
        $(pkg-config --libs libusbredirparser-0.5) || die "building usbredir_camera failed"
      qemuArgs=(--qemu-arg=-chardev --qemu-arg="socket,id=ucam,path=$work/camera.sock"
        --qemu-arg=-device --qemu-arg=qemu-xhci --qemu-arg=-device
        --qemu-arg=usb-redir,chardev=ucam --camera-control "$work/camera-control.sock"
        --memory 1024M)  # the initramfs carries libcamera and udev
    else
      stagePrograms+=(notify_probe)
      [ -f "$tracer" ] || die "no $tracer: build the cross preset's syclop_alloc_trace"
      files+=(--file "$tracer:/usr/lib/libsyclop_alloc_trace.so")
      mkdir -p "$work"
      expectTriggers=$("$python" "$here/fault_phases.py" --frames "$frames" --out "$work/phase" |
        tail -n 1) || die "making the fault stage's frames failed"
      for f in "$work"/phase/*/*; do
        files+=(--file "$f:/board/phase/${f#"$work/phase/"}")
      done
      expectSteps=board,install,feed-normal,blank-1,blank-2,feed-after-bus,unbind,unplug-1
      expectSteps+=,unplug-2,bind,feed-after-camera,feed-noise,feed-damaged,feed-storm
      expectSteps+=,feed-after-storm,stop,watchdog,record
    fi
    ;;
esac
files+=(--file "$guest/$stage.sh:/board/$stage.sh")
progArgs=()
for p in "${stagePrograms[@]}"; do
  [ -x "$programs/$p" ] ||
    die "no $programs/$p: build the cross preset first (cmake --build --preset cross-arm64)"
  progArgs+=(--program "$programs/$p")
done

mkdir -p "$work"
libArgs=()
if [ "$stage" != probes ]; then
  # The libraries of the package's own syclopd go into the initramfs (Debian's arm64 builds, as
  # apt would install them from the package's Depends).
  rm -rf "$work/package"
  dpkg-deb -x "$package" "$work/package" || die "cannot unpack $package"
  libArgs=(--libs-for "$work/package/usr/bin/syclopd")
fi
t0=$(date +%s.%N)
timeout --foreground --kill-after=10 "$initramfsLimit" "$here/make-initramfs.sh" --cache "$cache" \
  --out "$work" "${modules[@]}" "${progArgs[@]}" "${libArgs[@]}" "${debArgs[@]}" "${files[@]}" ||
  die "making the initramfs failed or took over $initramfsLimit s (exit $?)"
t1=$(date +%s.%N)

rc=0
if [ "$stage" = libcamera ]; then
  # The USB camera serves the recorded frames; board.py tells it which (guest @@CAMERA lines).
  names=()
  while IFS=, read -r id _; do names+=("$(printf '%s/frame_%02d.pgm' "$frames" "$id")"); done \
    < <(tail -n +2 "$frames/truth.csv")
  rm -f "$work/camera.sock" "$work/camera-control.sock"
  "$work/bin/usbredir_camera" --socket "$work/camera.sock" \
    --control "$work/camera-control.sock" --seconds $((boardLimit + 60)) "${names[@]}" \
    >"$work/camera.log" 2>&1 &
  camera=$!
  trap 'kill "$camera" 2>/dev/null || true' EXIT
  for _ in $(seq 50); do [ -S "$work/camera.sock" ] && break; sleep 0.1; done
  [ -S "$work/camera.sock" ] || die "usbredir_camera did not listen (see $work/camera.log)"
fi
timeout --foreground --kill-after=10 $((boardLimit + 30)) "$python" "$here/board.py" \
  --kernel "$work/vmlinuz" --initrd "$work/initrd.cpio" --stage "$stage" --work "$work" \
  --expect-steps "$expectSteps" --expect-triggers "$expectTriggers" --timeout "$boardLimit" \
  "${qemuArgs[@]}" || rc=$?
[ -f "$work/report.json" ] || die "the board driver wrote no report (exit $rc)"

# The firmware stage's poses: the CAN log judged on the host from the DBC, against truth.csv;
# the fault stage's: every group by the phase it came in (check_faults.py).
poses="{}"
if { [ "$stage" = firmware ] || [ "$stage" = office ]; } && [ -f "$work/can.log" ]; then
  limits=()
  # The office drive: the host replay's figures (SyclopdReplay.OfficeDriveThroughBothDoorways:
  # worst 2.40 mm, 0.041 degrees, 31 of 35 tracked) about 2x, and no allocation in the loop.
  [ "$stage" = office ] && limits=(--regression-planar-mm 4.8 --regression-rms-mm 2.0
    --regression-angle-deg 0.08 --min-tracked 28 --syclopd-log "$work/syclopd.log")
  "$python" "$here/check_poses.py" --dbc "$root/board/can/syclop.dbc" --log "$work/can.log" \
    --truth "$frames/truth.csv" --triggers "$expectTriggers" --json "$work/poses.json" \
    "${limits[@]}" >"$work/poses.txt" || rc=1
  cat "$work/poses.txt"
  poses=$(cat "$work/poses.json")
elif [ "$stage" != probes ] && [ -f "$work/can.log" ] && [ -f "$work/syclopd.log" ]; then
  phases=()
  # The libcamera stage: its own phases, and libcamera's libraries and threads in the resident
  # memory (35.4 MB measured when the loop starts; the limit is about 2x).
  # The allocations are judged from the report syclopd gives once the camera is back: reopening
  # a libcamera camera allocates inside libcamera (configure, buffers, requests). Its frames are
  # the recorded ones unchanged: the firmware stage's accuracy (0.22 mm measured) is the limit.
  [ "$stage" = libcamera ] && phases=(--phases frame,unplug,replug --max-resident-kb 71000
    --steady-from-report --regression-planar-mm 0.45)
  "$python" "$here/check_faults.py" --dbc "$root/board/can/syclop.dbc" --log "$work/can.log" \
    --truth "$frames/truth.csv" --syclopd-log "$work/syclopd.log" --json "$work/poses.json" \
    "${phases[@]}" >"$work/poses.txt" || rc=1
  cat "$work/poses.txt"
  poses=$(cat "$work/poses.json")
fi

# The summary: the report's key figures, one JSON line, last.
"$python" - "$work/report.json" "$(cat "$work/kernel-version")" "$t0" "$t1" "$rc" \
  "$expectCanLines" "$poses" <<'EOF'
import json, re, sys
report = json.load(open(sys.argv[1]))
kernel, t0, t1, rc = sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
expect_can_lines, poses = int(sys.argv[6]), json.loads(sys.argv[7])

def stage_latency(stage):
    """p50 and p99 (ms) of one stage from syclopd's latency lines at its stop."""
    path = report["files"].get("syclopd.log")
    for line in open(path) if path else []:
        m = re.search(rf"latency {stage} +n \d+ .* p50 ([\d.]+) .* p99 ([\d.]+)", line)
        if m:
            return [float(m.group(1)), float(m.group(2))]
    return None

m = report["metrics"]
summary = {"stage": report["stage"], "triggers": report["triggers"]}
if report["stage"] == "faults":
    report["failures"] += poses.get("failures", ["the CAN log was not judged"])
    summary.update({
        "storm_edges": report.get("storm_edges"),
        "storm_s": report.get("storm_s"),
        "storm_groups": poses.get("storm_groups"),
        "valid": poses.get("valid"),
        "max_planar_mm": poses.get("max_planar_mm"),
        "max_angle_deg": poses.get("max_angle_deg"),
        "resume_frames_max": poses.get("resume_frames_max"),
        "loop_allocations": poses.get("loop_allocations"),
        "resident_kb_start_end": poses.get("resident_kb_start_end"),
        "watchdog_max_gap_ms": (m.get("notify_watchdog_max_gap_ms") or [None])[0],
        "watchdog_kicks": (m.get("notify_watchdog_kicks") or [None])[0],
        "phases": {k: v["reasons"] for k, v in poses.get("phases", {}).items()},
        "total_ms_p50_p99": stage_latency("total"),
    })
elif report["stage"] == "libcamera":
    report["failures"] += poses.get("failures", ["the CAN log was not judged"])
    path = report["files"].get("syclopd.log")
    daemon_log = open(path, encoding="utf-8", errors="replace").read() if path else ""
    pipeline = re.search(r'Pipeline handler "([^"]+)" matched', daemon_log)
    streaming = re.search(r"camera (\S+): streaming ([^,\s]+)", daemon_log)
    phases = poses.get("phases", {})
    lost = sum(v["reasons"].get("CameraLost", 0) for v in phases.values())
    summary.update({
        "pipeline": pipeline.group(1) if pipeline else None,
        "camera": streaming.group(1) if streaming else None,
        "stream": streaming.group(2) if streaming else None,
        "poses": poses.get("valid"),
        "frames": phases.get("frame", {}).get("phases"),
        "max_planar_mm": poses.get("max_planar_mm"),
        "rms_planar_mm": poses.get("rms_planar_mm"),
        "max_angle_deg": poses.get("max_angle_deg"),
        "camera_lost": lost,
        "recovered": bool(poses.get("resume_frames")) and not poses.get("failures"),
        "resume_frames_max": poses.get("resume_frames_max"),
        "loop_allocations_steady": poses.get("loop_allocations"),
        "loop_steps_steady": poses.get("loop_steps"),
        "loop_allocations_total": poses.get("loop_allocations_total"),
        "resident_kb_start_end": poses.get("resident_kb_start_end"),
        "localize_ms_p50_p99": stage_latency("localize"),
        "total_ms_p50_p99": stage_latency("total"),
        "boot_s": report.get("boot_s"),
    })
    if summary["pipeline"] != "uvcvideo":
        report["failures"].append(f"libcamera's pipeline: {summary['pipeline']}, uvcvideo expected")
    if lost == 0:
        report["failures"].append("no CameraLost group while the camera was unplugged")
elif report["stage"] in ("firmware", "office"):
    events = report.get("events_s", {})
    report["failures"] += poses.get("failures", ["the CAN log was not judged"])
    summary.update({
        "poses": poses.get("poses"),
        "valid": poses.get("valid"),
        "tracked": poses.get("tracked"),
        "loop_allocations": poses.get("loop_allocations"),
        "max_planar_mm": poses.get("max_planar_mm"),
        "rms_planar_mm": poses.get("rms_planar_mm"),
        "max_rz_deg": poses.get("max_rz_deg"),
        "latency_ms_p50": poses.get("latency_ms_p50"),
        "latency_ms_max": poses.get("latency_ms_max"),
        "localize_ms_p50_p99": stage_latency("localize"),
        "total_ms_p50_p99": stage_latency("total"),
        "boot_s": report.get("boot_s"),
        "first_pose_s": events.get("first-valid-pose"),
        "start_to_first_pose_s": round(events["first-valid-pose"] - events["syclopd-started"], 2)
        if "first-valid-pose" in events and "syclopd-started" in events else None,
    })
else:
    # candump -l lines: "(seconds.micros) iface ID#DATA" (or ID#R for a remote frame).
    candump = re.compile(r"^\(\d+\.\d{6}\) \S+ ([0-9A-F]{3}|[0-9A-F]{8})#([0-9A-F]{2})*(R\d?)?$")
    can_lines = 0
    if "can.log" in report["files"]:
        for n, line in enumerate(open(report["files"]["can.log"]), 1):
            if not candump.match(line.rstrip("\n")):
                report["failures"].append(f"can.log:{n}: not a candump -l line: {line.strip()}")
            can_lines += 1
    if can_lines != expect_can_lines:
        report["failures"].append(f"can.log holds {can_lines} frames, {expect_can_lines} expected")
    summary.update({
        "boot_s": report.get("boot_s"),
        "gpio_pulse_ms": m.get("gpio_pulse_ms", []),
        "v4l2_frames": (m.get("v4l2_frames") or [None])[0],
        "can_frames": (m.get("can_frames") or [None])[0],
        "can_log_lines": can_lines,
    })
summary.update({
    "pass": rc == 0 and not report["failures"],
    "kernel": kernel,
    "initramfs_s": round(t1 - t0, 1),
    "board_s": report.get("elapsed_s"),
    "failures": report["failures"],
})
print(json.dumps(summary))
sys.exit(0 if summary["pass"] else 1)
EOF
