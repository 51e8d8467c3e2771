#!/usr/bin/env bash
# The emulated arm64 board test: makes the kernel and initramfs from Debian's arm64 packages,
# boots them under qemu-system-aarch64 and runs one stage inside; exit 0 on pass, and the last
# line printed is a JSON summary.
#
# Usage: tests/emulated-board/run.sh [STAGE] [--programs DIR] [--work DIR]
#   STAGE           probes (default): the kernel interfaces, proved with the probe programs
#                   firmware: syclopd end to end (written once app/syclopd exists)
#   --programs DIR  the cross-arm64 build's tests/emulated-board folder (default: the preset's)
#   --work DIR      initramfs, console log and report (default: build/board/run-STAGE)
# Downloads are cached in build/board/cache (or $SYCLOP_BOARD_CACHE). Each step has a time
# limit; the whole run stops itself with a clear message when one runs out.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)

stage=probes
programs="$root/build/cross-arm64/tests/emulated-board"
work=""
while [ $# -gt 0 ]; do
  case $1 in
    probes | firmware) stage=$1; shift ;;
    --programs) programs=$2; shift 2 ;;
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

# Each stage names its programs, its guest script, the steps that must pass and the triggers it
# takes. A new stage adds a block here and guest/STAGE.sh.
files=(--file "$here/guest/init:/init" --file "$here/guest/lib.sh:/board/lib.sh")
modules=(--module vivid --module vcan --module can-raw)
case $stage in
  probes)
    stagePrograms=(v4l2_loopback_probe gpio_edge_probe can_probe)
    expectSteps=board,v4l2,gpio,can,can-record
    expectTriggers=3
    expectCanLines=16
    ;;
  firmware)
    # To come with app/syclopd: syclopd and its board config (board/config/emulated-board.toml),
    # the recorded Table 4 frames fed to vivid's output, one trigger per frame, the CAN log decoded
    # on the host with board/can/syclop.dbc against truth.csv.
    die "stage 'firmware' is not written yet: it needs app/syclopd"
    ;;
esac
files+=(--file "$here/guest/$stage.sh:/board/$stage.sh")
progArgs=()
for p in "${stagePrograms[@]}"; do
  [ -x "$programs/$p" ] ||
    die "no $programs/$p: build the cross preset first (cmake --build --preset cross-arm64)"
  progArgs+=(--program "$programs/$p")
done

mkdir -p "$work"
t0=$(date +%s.%N)
timeout --foreground --kill-after=10 "$initramfsLimit" "$here/make-initramfs.sh" --cache "$cache" \
  --out "$work" "${modules[@]}" "${progArgs[@]}" "${files[@]}" ||
  die "making the initramfs failed or took over $initramfsLimit s (exit $?)"
t1=$(date +%s.%N)

rc=0
timeout --foreground --kill-after=10 $((boardLimit + 30)) "$python" "$here/board.py" \
  --kernel "$work/vmlinuz" --initrd "$work/initrd.cpio" --stage "$stage" --work "$work" \
  --expect-steps "$expectSteps" --expect-triggers "$expectTriggers" --timeout "$boardLimit" ||
  rc=$?
[ -f "$work/report.json" ] || die "the board driver wrote no report (exit $rc)"

# The summary: the report's key figures, one JSON line, last.
"$python" - "$work/report.json" "$(cat "$work/kernel-version")" "$t0" "$t1" "$rc" \
  "$expectCanLines" <<'EOF'
import json, re, sys
report = json.load(open(sys.argv[1]))
kernel, t0, t1, rc = sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
expect_can_lines = int(sys.argv[6])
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
m = report["metrics"]
summary = {
    "stage": report["stage"],
    "pass": rc == 0 and not report["failures"],
    "kernel": kernel,
    "boot_s": report.get("boot_s"),
    "triggers": report["triggers"],
    "gpio_pulse_ms": m.get("gpio_pulse_ms", []),
    "v4l2_frames": (m.get("v4l2_frames") or [None])[0],
    "can_frames": (m.get("can_frames") or [None])[0],
    "can_log_lines": can_lines,
    "initramfs_s": round(t1 - t0, 1),
    "board_s": report.get("elapsed_s"),
    "failures": report["failures"],
}
print(json.dumps(summary))
sys.exit(0 if summary["pass"] else 1)
EOF
