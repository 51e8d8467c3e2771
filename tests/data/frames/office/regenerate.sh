#!/usr/bin/env bash
# Regenerates the office-floor frames (issue 13) and their truth.csv files: drive/ (a drive from
# room S1 through its door, along the corridor and through door N1 into room N1, 140 mm a frame)
# and random/ (four poses in each of the five rooms and the corridor), rendered from the
# office-floor map that board/maps/generate.py makes, with the built `syclop render`.
#
# Usage: tests/data/frames/office/regenerate.sh [SYCLOP]   (default: build/host-release/app/syclop)
#
# Every frame: supersampling 4 x 4, optics blur 0.7 px, noise 2 grey levels, 8-bit PNG; noise
# seed = 1000 + frame number for drive/, 2000 + frame number for random/.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../../.." && pwd)
syclop=${1:-$root/build/host-release/app/syclop}
[ -x "$syclop" ] || { echo "regenerate.sh: no syclop binary at $syclop (build it first)" >&2; exit 2; }
sensor=$root/board/sensors/syclop-paper.toml
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
/usr/bin/python3 -B "$root/board/maps/generate.py" "$work" office-floor
map=$work/office-floor

mkdir -p "$here/drive" "$here/random"
/usr/bin/python3 - "$here" <<'PY'
import math, os, random, sys
here = sys.argv[1]

def write(path, rows):
    with open(path, "w", newline="\n") as f:
        f.write("frame,x,y,z,rx,ry,rz\n")
        for k, r in enumerate(rows):
            f.write("%d,%s\n" % (k + 1, ",".join(r)))

# The drive: straight legs between waypoints, a frame every 140 mm (within the localizer's
# 150 mm tracking step), the sensor level at the base height, heading along the leg with a
# slow sway of +-10 degrees.
WAYPOINTS = [(2000, 2300), (2000, 4250), (3000, 4250), (3000, 5900)]
STEP = 140.0
drive = []
for (ax, ay), (bx, by) in zip(WAYPOINTS, WAYPOINTS[1:]):
    length = math.hypot(bx - ax, by - ay)
    heading = math.degrees(math.atan2(by - ay, bx - ax))
    n = int(math.ceil(length / STEP))
    for k in range(n):
        s = k / n
        rz = (heading + 10 * math.sin(len(drive) / 4.0)) % 360
        drive.append(("%.2f" % (ax + s * (bx - ax)), "%.2f" % (ay + s * (by - ay)), "511.500",
                      "0", "0", "%.3f" % rz))
bx, by = WAYPOINTS[-1]
drive.append(("%.2f" % bx, "%.2f" % by, "511.500", "0", "0", "90.000"))
write(os.path.join(here, "drive", "truth.csv"), drive)

# Random poses: four per room and corridor, 400 mm from the walls and 300 mm from each other,
# z 509..514 mm, |rx|, |ry| <= 1 degree, rz in [0, 360).
ROOMS = [  # x0, x1, y0, y1 of the free floor (mm)
    (0, 4000, 0, 3500), (4100, 8000, 0, 3500), (8100, 12000, 0, 3500),  # S1, S2, S3
    (0, 12000, 3600, 4900),                                              # corridor
    (0, 6000, 5000, 8000), (6100, 12000, 5000, 8000)]                    # N1, N2
rng = random.Random(20261223)
poses = []
for x0, x1, y0, y1 in ROOMS:
    mine = []
    while len(mine) < 4:
        x, y = rng.uniform(x0 + 400, x1 - 400), rng.uniform(y0 + 400, y1 - 400)
        if any(math.hypot(x - p[0], y - p[1]) < 300 for p in mine):
            continue
        mine.append((x, y))
        poses.append(("%.2f" % x, "%.2f" % y, "%.3f" % rng.uniform(509, 514),
                      "%.3f" % rng.uniform(-1, 1), "%.3f" % rng.uniform(-1, 1),
                      "%.3f" % rng.uniform(0, 360)))
write(os.path.join(here, "random", "truth.csv"), poses)
PY

for set in drive random; do
  base=1000
  [ "$set" = random ] && base=2000
  rm -f "$here/$set"/frame_*.png
  tail -n +2 "$here/$set/truth.csv" | while IFS=, read -r frame x y z rx ry rz; do
    echo "$frame $x,$y,$z,$rx,$ry,$rz"
  done | xargs -P 2 -L 1 sh -c '"$0" render --sensor "$1" --map "$2" --pose "$6" \
      --supersample 4 --blur 0.7 --noise 2 --seed $(($3 + $5)) \
      -o "$4/frame_$(printf %02d "$5").png" > /dev/null' \
      "$syclop" "$sensor" "$map" "$base" "$here/$set"
  echo "regenerate.sh: $set: $(tail -n +2 "$here/$set/truth.csv" | wc -l) frames"
done
