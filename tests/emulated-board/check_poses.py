#!/usr/bin/python3
"""Judges the CAN log of the emulated board's firmware stage on the host, from the DBC alone
(an implementation independent of hal's C++ codec): every frame's E2E header (CRC-8 SAE J1850
over the message's E2EDataId and bytes 1..7, alive counter +1 mod 16 per message), the groups
(Status .. Quality with one FrameTag), exactly one triggered group per trigger, and each pose
against truth.csv within the localization targets.

Usage: check_poses.py --dbc board/can/syclop.dbc --log can.log --truth DIR/truth.csv
                      --triggers N [--json OUT] [--regression-planar-mm MM]
                      [--regression-rms-mm MM] [--regression-angle-deg DEG]
                      [--min-tracked N] [--syclopd-log LOG]
The regression limits default to the firmware stage's (Table 4); --min-tracked asks that many
groups with Source Tracked; --syclopd-log asks the allocation tracer's line there to count 0
allocations on the loop thread.
Prints one line per triggered group, then a JSON summary as the last line; exit 0 on pass.
Only the Python standard library is used.
"""

import argparse
import json
import math
import re
import sys

# The localization issue's targets (the same as tests/app/syclopd/test_replay.cpp).
MAX_PLANAR_MM = 5.0
MAX_PLANAR_RMS_MM = 2.0
MAX_Z_MM = 5.0
MAX_ANGLE_DEG = 0.1
# The firmware stage's regression limits, about 2x what the board measures on Table 4 (README:
# worst 0.22 mm, RMS 0.08 mm; the angles round to the CAN signals' 0.01 deg), so that a loss of
# accuracy fails here too; another stage gives its own.
REGRESSION_PLANAR_MM = 0.45
REGRESSION_PLANAR_RMS_MM = 0.17
REGRESSION_ANGLE_DEG = 0.02
# Status.Reason codes of groups sent by the cycle deadline rather than for a trigger.
UNTRIGGERED = {"Starting", "NoFrame"}


class Signal:
    def __init__(self, name, start, size, signed, factor):
        self.name, self.start, self.size, self.signed, self.factor = (
            name, start, size, signed, factor)
        self.invalid = None  # the raw value the DBC names "Invalid", if any

    def raw(self, data):
        word = int.from_bytes(data, "little")  # every signal is Intel (@1)
        value = (word >> self.start) & ((1 << self.size) - 1)
        if self.signed and value >= 1 << (self.size - 1):
            value -= 1 << self.size
        return value


def load_dbc(path):
    """Messages by CAN ID: {id: {"name", "signals": {name: Signal}, "data_id", "values"}}."""
    messages, current = {}, None
    bo = re.compile(r"^BO_ (\d+) (\w+): (\d+) \w+")
    sg = re.compile(r"^\s+SG_ (\w+) : (\d+)\|(\d+)@([01])([+-]) \(([^,]+),([^)]+)\)")
    for n, line in enumerate(open(path, encoding="utf-8"), 1):
        if m := bo.match(line):
            current = {"name": m.group(2), "signals": {}, "data_id": None, "values": {}}
            messages[int(m.group(1))] = current
        elif m := sg.match(line):
            if m.group(4) != "1" or float(m.group(7)) != 0:
                sys.exit(f"{path}:{n}: only Intel signals without offset are expected")
            s = Signal(m.group(1), int(m.group(2)), int(m.group(3)), m.group(5) == "-",
                       float(m.group(6)))
            current["signals"][s.name] = s
        elif m := re.match(r'^BA_ "E2EDataId" BO_ (\d+) (\d+);', line):
            messages[int(m.group(1))]["data_id"] = int(m.group(2))
        elif m := re.match(r"^VAL_ (\d+) (\w+) (.*);", line):
            pairs = re.findall(r'(-?\d+) "([^"]*)"', m.group(3))
            table = {int(k): v for k, v in pairs}
            signal = messages[int(m.group(1))]["signals"][m.group(2)]
            signal.invalid = next((k for k, v in table.items() if v == "Invalid"), None)
            messages[int(m.group(1))]["values"][m.group(2)] = table
    for mid, msg in messages.items():
        if msg["data_id"] is None:
            sys.exit(f"{path}: message {msg['name']} ({mid:#x}) has no E2EDataId")
    return messages


def crc8_j1850(data):
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def read_truth(path):
    rows = []
    with open(path, encoding="utf-8") as f:
        header = f.readline().strip().split(",")
        for line in f:
            if line.strip():
                rows.append(dict(zip(header, map(float, line.strip().split(",")))))
    return rows


def wrap_deg(a):
    return (a + 180.0) % 360.0 - 180.0


# The fault stage's phase markers (probes/can_raw.hpp): ID and kinds.
MARKER_ID = 0x7F0
MARKER_KINDS = {1: "frame", 2: "blank", 3: "noise", 4: "damaged", 5: "storm", 6: "bus-down",
                7: "bus-up", 8: "unplug", 9: "replug"}


def read_log(dbc, path, failures):
    """The candump -l log as events in bus order: syclopd's groups ({"kind": "group", "line",
    "tag", "t", "messages", the physical signals, "Reason" by name}) and the fault stage's phase
    markers ({"kind": "marker", "line", "marker", "frame"}). Every message's CRC and alive counter
    (+1 mod 16; a gap is allowed only across a bus-up marker, as a receiver resynchronises at the
    BusRecovered group) and every group's frame tag are checked; what fails goes into
    `failures`."""
    reasons = next(m for m in dbc.values() if m["name"] == "SYCLOP_Status")["values"]["Reason"]
    counters = {}
    events, group = [], None
    frame_re = re.compile(r"^\((\d+\.\d{6})\) (\S+) ([0-9A-F]{3})#((?:[0-9A-F]{2}){0,8})$")
    for n, line in enumerate(open(path, encoding="utf-8"), 1):
        m = frame_re.match(line.rstrip("\n"))
        mid = int(m.group(3), 16) if m else None
        data = bytes.fromhex(m.group(4)) if m else b""
        if mid == MARKER_ID and len(data) == 4:
            events.append({"kind": "marker", "line": n,
                           "marker": MARKER_KINDS.get(data[0], f"unknown {data[0]}"),
                           "frame": data[2] | data[3] << 8})
            if events[-1]["marker"] == "bus-up":
                counters.clear()  # messages were lost while it was down: resynchronise
            continue
        if not m or len(data) != 8:
            failures.append(f"can.log:{n}: not an 8-byte standard candump -l frame: {line.strip()}")
            continue
        msg = dbc.get(mid)
        if msg is None:
            failures.append(f"can.log:{n}: ID {mid:#x} is not in the DBC")
            continue
        did = msg["data_id"]
        if crc8_j1850(bytes([did & 0xFF, did >> 8]) + data[1:]) != data[0]:
            failures.append(f"can.log:{n}: {msg['name']}: CRC {data[0]:#04x} is wrong")
            continue
        sig = {name: s.raw(data) for name, s in msg["signals"].items()}
        last = counters.get(mid)
        if last is not None and sig["Counter"] != (last + 1) % 16:
            failures.append(f"can.log:{n}: {msg['name']}: alive counter {sig['Counter']} "
                            f"after {last}")
        counters[mid] = sig["Counter"]
        phys = {}
        for name, s in msg["signals"].items():
            phys[name] = None if sig[name] == s.invalid else round(sig[name] * s.factor, 6)
        if msg["name"] == "SYCLOP_Status":
            group = {"kind": "group", "line": n, "tag": sig["FrameTag"], "t": float(m.group(1)),
                     "messages": 0}
        if group is None:
            continue  # the log began inside a group
        if sig["FrameTag"] != group["tag"]:
            failures.append(f"can.log:{n}: {msg['name']} has frame tag {sig['FrameTag']}, its "
                            f"group (line {group['line']}) {group['tag']}")
        group.update(phys)
        group["messages"] += 1
        if msg["name"] == "SYCLOP_Quality":
            group["Reason"] = reasons.get(int(group["Reason"]), "?")
            events.append(group)
            group = None
    return events


def pose_error(g, t):
    """A group's pose against a truth row: planar and z error (mm), |rx|, |ry|, |rz| (deg)."""
    d = math.hypot(g["X"] - t["x"], g["Y"] - t["y"])
    dz = abs(g["Z"] - t["z"])
    dr = [abs(wrap_deg(g[a] - t[b])) for a, b in (("Rx", "rx"), ("Ry", "ry"), ("Rz", "rz"))]
    return d, dz, dr


def loop_allocations(daemon_log, so_far=False):
    """The loop thread's allocations and steps from the LD_PRELOAD tracer's line in syclopd's log
    (tests/support/alloc_trace.cpp): at the loop's end, or `so_far` (its report on SIGUSR1);
    (None, None) when the log has none."""
    traced = re.search(r"syclop_alloc_trace: loop thread: (\d+) allocations over (\d+) steps " +
                       (r"so far" if so_far else r"\("), daemon_log)
    return (int(traced.group(1)), int(traced.group(2))) if traced else (None, None)


def finish(program, summary, json_path):
    """Prints the summary's failures on stderr and the summary as the last line (also into
    json_path when given); the exit status: 0 when nothing failed."""
    line = json.dumps(summary)
    if json_path:
        with open(json_path, "w", encoding="utf-8") as f:
            f.write(line + "\n")
    for failure in summary["failures"]:
        print(f"{program}: {failure}", file=sys.stderr)
    print(line)
    return 0 if not summary["failures"] else 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--log", required=True)
    ap.add_argument("--truth", required=True)
    ap.add_argument("--triggers", type=int, required=True)
    ap.add_argument("--json", help="also write the summary here")
    ap.add_argument("--regression-planar-mm", type=float, default=REGRESSION_PLANAR_MM)
    ap.add_argument("--regression-rms-mm", type=float, default=REGRESSION_PLANAR_RMS_MM)
    ap.add_argument("--regression-angle-deg", type=float, default=REGRESSION_ANGLE_DEG)
    ap.add_argument("--min-tracked", type=int, default=0,
                    help="groups with Source Tracked needed")
    ap.add_argument("--syclopd-log", help="judge the allocation tracer's count in this log")
    args = ap.parse_args()

    dbc = load_dbc(args.dbc)
    status = [m for m in dbc.values() if m["name"] == "SYCLOP_Status"]
    if len(status) != 1 or "Reason" not in status[0]["values"]:
        sys.exit(f"{args.dbc}: no SYCLOP_Status message with a value table for Reason")
    truth = read_truth(args.truth)
    failures = []
    groups = [e for e in read_log(dbc, args.log, failures) if e["kind"] == "group"]
    frames = sum(g["messages"] for g in groups)

    triggered = [g for g in groups if g["Reason"] not in UNTRIGGERED and g["Reason"] != "Stopping"]
    if len(triggered) != args.triggers:
        failures.append(f"{len(triggered)} triggered groups for {args.triggers} triggers")
    if args.triggers != len(truth):
        failures.append(f"{args.triggers} triggers for the {len(truth)} frames of truth.csv")
    sources = status[0]["values"].get("Source", {})
    planar, latency, valid, tracked = [], [], 0, 0
    worst_rz = 0.0
    for k, (g, t) in enumerate(zip(triggered, truth)):
        frame = int(t["frame"])
        if g["Reason"] != "Ok" or g["Valid"] != 1:
            failures.append(f"frame {frame}: group not valid ({g['Reason']})")
            print(f"frame {frame:3d}: {g['Reason']}")
            continue
        valid += 1
        source = sources.get(int(g["Source"]), "?") if g.get("Source") is not None else "?"
        tracked += source == "Tracked"
        d, dz, dr = pose_error(g, t)
        planar.append(d)
        worst_rz = max(worst_rz, dr[2])
        if g["Latency"] is not None:
            latency.append(g["Latency"])
        print(f"frame {frame:3d}: x {g['X']:8.1f} y {g['Y']:8.1f} rz {g['Rz']:7.2f} | "
              f"planar {d:4.1f} mm, z {dz:4.1f} mm, rz {dr[2]:5.2f} deg, "
              f"latency {g['Latency']} ms, {int(g['Inliers'])} inliers, {source}")
        if d > MAX_PLANAR_MM or dz > MAX_Z_MM or max(dr) > MAX_ANGLE_DEG:
            failures.append(f"frame {frame}: planar {d:.1f} mm, z {dz:.1f} mm, angles "
                            f"{dr[0]:.2f}/{dr[1]:.2f}/{dr[2]:.2f} deg: beyond the targets")
    rms = math.sqrt(sum(d * d for d in planar) / len(planar)) if planar else None
    if rms is not None and rms > MAX_PLANAR_RMS_MM:
        failures.append(f"planar RMS {rms:.2f} mm is above {MAX_PLANAR_RMS_MM} mm")
    if planar and (max(planar) > args.regression_planar_mm or rms > args.regression_rms_mm or
                   worst_rz > args.regression_angle_deg):
        failures.append(f"worst planar {max(planar):.2f} mm, RMS {rms:.2f} mm, rz {worst_rz:.3f} "
                        f"deg: above the regression limits {args.regression_planar_mm} mm, "
                        f"{args.regression_rms_mm} mm, {args.regression_angle_deg} deg")
    if tracked < args.min_tracked:
        failures.append(f"{tracked} groups tracked, {args.min_tracked} needed")
    allocations = None
    if args.syclopd_log:
        log = open(args.syclopd_log, encoding="utf-8", errors="replace").read()
        allocations, steps = loop_allocations(log)
        if allocations is None:
            failures.append("syclopd's log has no allocation count from the tracer")
        elif allocations != 0:
            failures.append(f"the loop thread allocated {allocations} times over {steps} steps")
    latency.sort()
    summary = {
        "can_frames": frames,
        "groups": len(groups),
        "poses": len(triggered),
        "valid": valid,
        "tracked": tracked,
        "loop_allocations": allocations,
        "max_planar_mm": round(max(planar), 2) if planar else None,
        "rms_planar_mm": round(rms, 2) if rms is not None else None,
        "max_rz_deg": round(worst_rz, 3),
        "latency_ms_p50": latency[len(latency) // 2] if latency else None,
        "latency_ms_max": latency[-1] if latency else None,
        "failures": failures,
    }
    return finish("check_poses", summary, args.json)


if __name__ == "__main__":
    sys.exit(main())
