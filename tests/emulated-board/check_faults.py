#!/usr/bin/python3
"""Judges the CAN log of the emulated board's fault stage on the host: the bus as check_poses.py
reads it (E2E header of every message, groups by frame tag), split into phases by the markers the
stage put on the bus (probes/can_raw.hpp), and every group judged by what syclopd was shown:
  - a valid pose is never wrong or stale: in a phase showing a recorded frame (also damaged, or
    under a trigger storm) it is within the localization targets of that frame's truth, and in
    any other phase (no feed, noise, bus down, camera unplugged) there is none;
  - each fault is reported with its reason: no feed and noise frames as a content failure
    (TooFewPoints, NoMatch, ...), the unplugged camera as CameraLost, the bus's return as one
    BusRecovered group (and the bus going down in syclopd's log);
  - after each fault valid poses resume within RESUME_FRAMES frames, and every recorded frame
    after that gets one.
Usage: check_faults.py --dbc board/can/syclop.dbc --log can.log --truth DIR/truth.csv
                       --syclopd-log syclopd.log [--json OUT] [--phases KIND,...]
  --phases  the phase kinds the stage must have (default: all of the fault stage's; the
            libcamera stage has frame, unplug and replug)
Prints one line per phase, then a JSON summary as the last line; exit 0 on pass.
Only the Python standard library is used.
"""

import argparse
import math
import re
import sys

from check_poses import (MAX_ANGLE_DEG, MAX_PLANAR_MM, MAX_Z_MM, REGRESSION_ANGLE_DEG,
                         UNTRIGGERED, finish, load_dbc, pose_error, read_log, read_truth)
from check_poses import loop_allocations as allocations_in

# Recorded frames after a fault until the first valid pose, at most (the stage's stated figure).
RESUME_FRAMES = 2
# The reasons a frame with no usable scene in it may carry.
CONTENT_REASONS = {"TooFewPoints", "NoMatch", "Ambiguous", "Diverged", "HighRms", "OutOfRange"}
# Phases whose frame has a truth, and what each other phase allows as reasons.
WITH_TRUTH = {"frame", "damaged", "storm"}
ALLOWED = {
    "blank": CONTENT_REASONS,
    "noise": CONTENT_REASONS,
    "damaged": CONTENT_REASONS | {"Ok"},
    "storm": CONTENT_REASONS | {"Ok", "Overrun"},
    "unplug": {"CameraLost", "TriggerTimeout"},
    # After the bus or the camera is back, before the next recorded frame is shown: vivid's test
    # pattern (its feed has stopped) or the camera still being reopened.
    "bus-down": CONTENT_REASONS,
    "bus-up": CONTENT_REASONS | {"BusRecovered"},
    "replug": CONTENT_REASONS | {"CameraLost", "TriggerTimeout", "BusRecovered"},
}
FAULTS = {"blank", "noise", "damaged", "storm", "bus-down", "unplug"}
# Regression limits, about 2x what the stage measures (tests/emulated-board/README.md): worst
# planar 0.32 mm (damaged frames included), 113 valid poses under the 2 s storm, resident
# 14.3 MB when the loop starts and no growth by the end.
REGRESSION_PLANAR_MM = 0.65
MIN_STORM_VALID = 50
MAX_RESIDENT_KB = 28600
MAX_RESIDENT_GROWTH_KB = 512


def phases(events, failures):
    """Markers with the triggered groups that followed each (groups before the first marker are
    syclopd's start-up: only untriggered ones are expected there)."""
    out = []
    for e in events:
        if e["kind"] == "marker":
            out.append({**e, "groups": []})
        elif e["Reason"] in UNTRIGGERED or e["Reason"] == "Stopping":
            continue
        elif not out:
            failures.append(f"can.log:{e['line']}: a {e['Reason']} group before the first marker")
        else:
            out[-1]["groups"].append(e)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--log", required=True)
    ap.add_argument("--truth", required=True)
    ap.add_argument("--syclopd-log", required=True)
    ap.add_argument("--json", help="also write the summary here")
    ap.add_argument("--regression-planar-mm", type=float, default=REGRESSION_PLANAR_MM,
                    help="the worst valid pose's planar error, at most (about 2x the measured)")
    ap.add_argument("--max-resident-kb", type=int, default=MAX_RESIDENT_KB,
                    help="syclopd's resident memory when its loop starts, at most")
    ap.add_argument("--steady-from-report", action="store_true",
                    help="judge the loop thread's allocations from its first report (SIGUSR1) to "
                         "its end: the libcamera stage's camera reopen before it allocates")
    ap.add_argument("--phases", default="frame,blank,noise,damaged,storm,bus-down,bus-up,unplug,"
                    "replug", help="the phase kinds that must be there")
    args = ap.parse_args()

    dbc = load_dbc(args.dbc)
    truth = {int(t["frame"]): t for t in read_truth(args.truth)}
    failures = []
    events = read_log(dbc, args.log, failures)
    daemon_log = open(args.syclopd_log, encoding="utf-8", errors="replace").read()
    planar, worst_angle = [], 0.0
    per_kind = {}
    resume = {}  # fault phase (by line) -> recorded frames until the first valid pose
    pending = []  # faults not yet followed by a valid pose on a recorded frame
    storm_groups = 0
    for ph in phases(events, failures):
        kind, frame, groups = ph["marker"], ph["frame"], ph["groups"]
        where = f"phase {kind}{f' frame {frame}' if frame else ''} (can.log:{ph['line']})"
        stats = per_kind.setdefault(kind, {"phases": 0, "groups": 0, "valid": 0, "reasons": {}})
        stats["phases"] += 1
        stats["groups"] += len(groups)
        valid = [g for g in groups if g["Reason"] == "Ok" and g["Valid"] == 1]
        stats["valid"] += len(valid)
        for g in groups:
            stats["reasons"][g["Reason"]] = stats["reasons"].get(g["Reason"], 0) + 1
            if (g["Reason"] == "Ok") != (g["Valid"] == 1):
                failures.append(f"{where}: can.log:{g['line']}: Valid {g['Valid']} with reason "
                                f"{g['Reason']}")
        if kind in WITH_TRUTH:
            if frame not in truth:
                failures.append(f"{where}: no truth for frame {frame}")
                continue
            for g in valid:
                d, dz, dr = pose_error(g, truth[frame])
                planar.append(d)
                worst_angle = max(worst_angle, *dr)
                if d > MAX_PLANAR_MM or dz > MAX_Z_MM or max(dr) > MAX_ANGLE_DEG:
                    failures.append(f"{where}: can.log:{g['line']}: a valid pose {d:.1f} mm, z "
                                    f"{dz:.1f} mm, {max(dr):.2f} deg from its frame's truth "
                                    "(wrong or stale)")
        elif valid:
            failures.append(f"{where}: {len(valid)} valid poses with no scene to see "
                            f"(can.log:{valid[0]['line']})")
        allowed = ALLOWED.get(kind, {"Ok"})
        if kind == "frame" and pending:  # recovering: the fault's own reasons, for a while
            allowed = allowed.union(*(ALLOWED.get(p["fault"], set()) for p in pending))
        for g in groups:
            if g["Reason"] not in allowed:
                failures.append(f"{where}: can.log:{g['line']}: reason {g['Reason']}, expected one "
                                f"of {', '.join(sorted(allowed))}")
        if kind in ("blank", "noise", "unplug") and not groups:
            failures.append(f"{where}: no group reported the fault")
        if kind == "unplug" and not any(g["Reason"] == "CameraLost" for g in groups):
            failures.append(f"{where}: no CameraLost group")
        if kind == "storm":
            storm_groups += len(groups)
            if len(valid) < MIN_STORM_VALID:
                failures.append(f"{where}: {len(valid)} valid poses under the storm, at least "
                                f"{MIN_STORM_VALID} expected")
        if kind in FAULTS:
            pending.append({"fault": kind, "line": ph["line"], "frames": 0})
        if kind == "frame":
            for p in pending:
                p["frames"] += 1
            if valid:
                for p in pending:
                    resume[f"{p['fault']}@{p['line']}"] = p["frames"]
                pending = []
            elif not pending:
                failures.append(f"{where}: no valid pose, and no fault before it")
        print(f"check_faults: {where}: {len(groups)} groups, {len(valid)} valid, reasons "
              f"{sorted({g['Reason'] for g in groups})}")
    for p in pending:
        failures.append(f"the {p['fault']} fault (can.log:{p['line']}) was never followed by a "
                        "valid pose")
    slow = {k: n for k, n in resume.items() if n > RESUME_FRAMES}
    if slow:
        failures.append(f"valid poses resumed after more than {RESUME_FRAMES} frames: {slow}")
    recovered = per_kind.get("bus-up", {}).get("reasons", {}).get("BusRecovered", 0)
    if "bus-up" in per_kind and recovered != 1:
        failures.append(f"{recovered} BusRecovered groups after the bus came back, 1 expected")
    if "bus-down" in per_kind and "CAN bus down" not in daemon_log:
        failures.append("syclopd's log does not say the bus went down")
    for kind in args.phases.split(","):
        if kind not in per_kind:
            failures.append(f"no {kind} phase in the log")
    # The loop thread's allocations (the LD_PRELOAD tracer's line at the loop's end) and the
    # resident memory syclopd logs when its loop starts and in each report.
    loop_allocations, loop_steps = allocations_in(daemon_log)
    total_allocations = loop_allocations
    if args.steady_from_report and loop_allocations is not None:
        so_far, so_far_steps = allocations_in(daemon_log, so_far=True)
        if so_far is None:
            failures.append("syclopd's log has no report of the loop's allocations so far")
        else:
            loop_allocations -= so_far
            loop_steps -= so_far_steps
    if loop_allocations is None:
        failures.append("syclopd's log has no allocation count from the tracer")
    elif loop_allocations != 0:
        failures.append(f"the loop thread allocated {loop_allocations} times over "
                        f"{loop_steps} steps")
    started = re.search(r"running: .*resident (\d+) kB", daemon_log)
    reports = re.findall(r"memory: resident (\d+) kB, peak (\d+) kB", daemon_log)
    resident = [int(started.group(1)) if started else None,
                int(reports[-1][0]) if reports else None]
    if None in resident:
        failures.append("syclopd's log does not give its resident memory at start and end")
    elif (resident[0] > args.max_resident_kb or
          resident[1] - resident[0] > MAX_RESIDENT_GROWTH_KB):
        failures.append(f"resident {resident[0]} kB at start, {resident[1]} kB at the end: above "
                        f"{args.max_resident_kb} kB or grown by more than "
                        f"{MAX_RESIDENT_GROWTH_KB} kB")
    if planar and (max(planar) > args.regression_planar_mm or
                   worst_angle > REGRESSION_ANGLE_DEG):
        failures.append(f"worst valid pose {max(planar):.2f} mm, {worst_angle:.3f} deg from truth: "
                        f"above the regression limits {args.regression_planar_mm} mm, "
                        f"{REGRESSION_ANGLE_DEG} deg")
    rms = math.sqrt(sum(d * d for d in planar) / len(planar)) if planar else None
    summary = {
        "phases": {k: v for k, v in per_kind.items()},
        "valid": sum(v["valid"] for v in per_kind.values()),
        "max_planar_mm": round(max(planar), 2) if planar else None,
        "rms_planar_mm": round(rms, 2) if rms is not None else None,
        "max_angle_deg": round(worst_angle, 3),
        "storm_groups": storm_groups,
        "resume_frames_max": max(resume.values()) if resume else None,
        "resume_frames": resume,
        "loop_allocations": loop_allocations,
        "loop_steps": loop_steps,
        "loop_allocations_total": total_allocations,
        "resident_kb_start_end": resident,
        "failures": failures,
    }
    return finish("check_faults", summary, args.json)


if __name__ == "__main__":
    sys.exit(main())
