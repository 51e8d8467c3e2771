#!/usr/bin/python3
"""Makes the frame folders of the emulated board's fault stage (guest/faults.sh) from the recorded
Table 4 frames: one folder per fed phase, each with its truth.csv and frames, in the layout
vivid_feed reads. The recorded frames are split over the phases in order; the noise phase gets
frames with no scene (seeded noise, flat grey) numbered from 901, and the damaged phase recorded
frames with a quarter of the image blacked out (someone standing in front of the mirror).

Usage: fault_phases.py --frames tests/data/frames/table4 --out DIR
Prints the number of triggers the stage asks for (the fed frames plus the unfed triggers of
faults.sh) as its last line. Only the Python standard library is used.
"""

import argparse
import os
import random
import shutil

# Phase -> how many recorded frames it plays, in the order faults.sh feeds them.
RECORDED = [("normal", 4), ("after-bus", 3), ("after-camera", 4), ("damaged", 2), ("storm", 1),
            ("after-storm", 7)]
# The triggers faults.sh sends with nothing fed (blank, bus-down, unplug: 2 each); the storm's
# edges are not triggers the host counts.
UNFED_TRIGGERS = 6


def read_pgm(path):
    with open(path, "rb") as f:
        data = f.read()
    fields, pos = [], 0
    while len(fields) < 4:  # magic, width, height, maxval (no comments in the recorded frames)
        while data[pos:pos + 1].isspace():
            pos += 1
        end = pos
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[pos:end])
        pos = end
    if fields[0] != b"P5" or fields[3] != b"255":
        raise SystemExit(f"{path}: not an 8-bit binary PGM")
    width, height = int(fields[1]), int(fields[2])
    pixels = bytearray(data[pos + 1:pos + 1 + width * height])
    if len(pixels) != width * height:
        raise SystemExit(f"{path}: truncated")
    return width, height, pixels


def write_pgm(path, width, height, pixels):
    with open(path, "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (width, height) + bytes(pixels))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frames", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()

    with open(os.path.join(args.frames, "truth.csv"), encoding="utf-8") as f:
        header = f.readline()
        rows = [line for line in f if line.strip()]
    if sum(n for _, n in RECORDED) != len(rows):
        raise SystemExit(f"{args.frames}: {len(rows)} frames, the phases take "
                         f"{sum(n for _, n in RECORDED)}")
    shutil.rmtree(args.out, ignore_errors=True)
    fed = 0
    for name, count in RECORDED:
        folder = os.path.join(args.out, name)
        os.makedirs(folder)
        taken, rows = rows[:count], rows[count:]
        with open(os.path.join(folder, "truth.csv"), "w", encoding="utf-8") as f:
            f.write(header + "".join(taken))
        for row in taken:
            image = "frame_%02d.pgm" % int(row.split(",")[0])
            source = os.path.join(args.frames, image)
            if name != "damaged":
                shutil.copyfile(source, os.path.join(folder, image))
                continue
            width, height, pixels = read_pgm(source)
            for y in range(height // 2):  # the top-left quarter, black
                pixels[y * width:y * width + width // 2] = bytes(width // 2)
            write_pgm(os.path.join(folder, image), width, height, pixels)
        fed += count
    width, height, _ = read_pgm(os.path.join(args.frames, "frame_01.pgm"))
    folder = os.path.join(args.out, "noise")
    os.makedirs(folder)
    noise = random.Random(901)
    write_pgm(os.path.join(folder, "frame_901.pgm"), width, height,
              bytearray(noise.getrandbits(8) for _ in range(width * height)))
    write_pgm(os.path.join(folder, "frame_902.pgm"), width, height,
              bytearray([128]) * (width * height))
    with open(os.path.join(folder, "truth.csv"), "w", encoding="utf-8") as f:
        f.write(header + "901,0,0,0,0,0,0\n902,0,0,0,0,0,0\n")
    fed += 2
    print(fed - 1 + UNFED_TRIGGERS)  # the storm's frame is fed but not triggered


if __name__ == "__main__":
    main()
