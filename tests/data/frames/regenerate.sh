#!/usr/bin/env bash
# Regenerates the recorded frames of tests/data/frames/ and their truth.csv files: table4/ (the
# 21 positions of the paper's Table 4, SPEC §7) and random/ (20 poses over the free floor), all
# rendered from board/maps/paper-lab with the built `syclop render`.
#
# Usage: tests/data/frames/regenerate.sh [SYCLOP]   (default: build/host-release/app/syclop)
#
# Every frame: supersampling 4 x 4, optics blur 0.7 px, noise 2 grey levels, 8-bit PGM; noise
# seed = frame number for table4/, 100 + frame number for random/. The test
# RecordedFrames.* (tests/hal/sim) re-renders them with the same settings.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
syclop=${1:-$root/build/host-release/app/syclop}
[ -x "$syclop" ] || { echo "regenerate.sh: no syclop binary at $syclop (build it first)" >&2; exit 2; }
sensor=$root/board/sensors/syclop-paper.toml
map=$root/board/maps/paper-lab

mkdir -p "$here/table4" "$here/random"
# The poses. table4: Table 4's theoretical positions (shared/paper/table4.csv, theory_x/theory_y),
# the height descending linearly from 513.9 to 509.2 mm, rx = ry = 0, rz = 106 degrees.
# random: drawn with a fixed seed over the free floor, rz in [0, 360), |rx|, |ry| <= 1 degree,
# kept only where all twelve landmarks are usable (see usable() below).
/usr/bin/python3 - "$syclop" "$sensor" "$root" "$here" <<'PY'
import math, os, random, subprocess, sys
syclop, sensor, root, here = sys.argv[1:5]
sys.dont_write_bytecode = True  # no __pycache__ left in board/maps/
sys.path.insert(0, os.path.join(root, "board", "maps"))
import generate as g  # the map's own tables: landmark faces and target sizes

TABLE4 = [(953.51, 901.37), (1001.18, 916.44), (1048.86, 931.50), (1096.53, 946.57),
          (1144.21, 961.64), (1191.88, 976.71), (1239.56, 991.78), (1287.24, 1006.85),
          (1334.91, 1021.91), (1382.59, 1036.98), (1430.26, 1052.05), (1477.94, 1067.12),
          (1525.61, 1082.19), (1573.29, 1097.26), (1620.96, 1112.33), (1668.64, 1127.39),
          (1716.31, 1142.46), (1763.99, 1157.53), (1811.67, 1172.60), (1859.34, 1187.67),
          (1907.02, 1202.74)]

def probes():
    """Per landmark: its point, then the ends of its target's squares along the face and up."""
    pts = []
    for lm in g.LANDMARKS:
        face = g.block_faces(lm[1])[lm[2]]
        u, z = lm[3], lm[4]
        pts.append([g.on_face(face, u, z),
                    g.on_face(face, u - g.TARGET_SQUARE_W, z), g.on_face(face, u + g.TARGET_SQUARE_W, z),
                    g.on_face(face, u, z - g.TARGET_SQUARE_H), g.on_face(face, u, z + g.TARGET_SQUARE_H)])
    return pts

PROBES = probes()
U0, V0 = 384.06, 287.79

def usable(pose):
    """All twelve landmarks seen 80..245 px from the image centre (clear of the apex and the
    rim), at least 25 px apart, and each target's squares at least 6 px long in the image in
    both directions, so that its X-corner is measurable."""
    text = "".join("%.3f %.3f %.3f\n" % p for probe in PROBES for p in probe)
    lines = subprocess.run([syclop, "project", "--exact", "--sensor", sensor, "--pose", pose],
                           input=text, capture_output=True, text=True,
                           check=True).stdout.splitlines()
    px = [None if l == "invalid" else tuple(map(float, l.split())) for l in lines]
    centres = []
    for i in range(len(PROBES)):
        c, ends = px[5 * i], [e for e in px[5 * i + 1:5 * i + 5] if e is not None]
        if c is None or not 80 <= math.hypot(c[0] - U0, c[1] - V0) <= 245:
            return False
        # An end the mirror does not show is farther than any: only the shown ones can fail.
        if ends and min(math.hypot(e[0] - c[0], e[1] - c[1]) for e in ends) < 6:
            return False
        centres.append(c)
    return all(math.hypot(a[0] - b[0], a[1] - b[1]) >= 25
               for i, a in enumerate(centres) for b in centres[i + 1:])

def write(path, rows):
    with open(path, "w", newline="\n") as f:
        f.write("frame,x,y,z,rx,ry,rz\n")
        for k, r in enumerate(rows):
            f.write("%d,%s\n" % (k + 1, ",".join(r)))

table4 = [("%.2f" % x, "%.2f" % y, "%.3f" % (513.9 - (513.9 - 509.2) * k / 20), "0", "0", "106")
          for k, (x, y) in enumerate(TABLE4)]
for k, r in enumerate(table4):
    if not usable(",".join(r)):
        sys.exit("regenerate.sh: Table 4 position %d does not see all landmarks" % (k + 1))
write(os.path.join(here, "table4", "truth.csv"), table4)

rng = random.Random(20240613)
poses = []
for attempt in range(5000):
    if len(poses) == 20:
        break
    x, y = rng.uniform(400, 2600), rng.uniform(350, 1650)
    r = ("%.2f" % x, "%.2f" % y, "%.3f" % rng.uniform(509, 514), "%.3f" % rng.uniform(-1, 1),
         "%.3f" % rng.uniform(-1, 1), "%.3f" % rng.uniform(0, 360))
    if any(math.hypot(x - float(p[0]), y - float(p[1])) < 200 for p in poses):
        continue  # spread them out
    if usable(",".join(r)):
        poses.append(r)
if len(poses) < 20:
    sys.exit("regenerate.sh: found only %d usable random poses" % len(poses))
write(os.path.join(here, "random", "truth.csv"), poses)
PY

for set in table4 random; do
  base=0
  [ "$set" = random ] && base=100
  tail -n +2 "$here/$set/truth.csv" | while IFS=, read -r frame x y z rx ry rz; do
    "$syclop" render --sensor "$sensor" --map "$map" --pose "$x,$y,$z,$rx,$ry,$rz" \
      --supersample 4 --blur 0.7 --noise 2 --seed $((base + frame)) \
      -o "$here/$set/$(printf 'frame_%02d.pgm' "$frame")"
  done
  echo "regenerate.sh: $set: $(tail -n +2 "$here/$set/truth.csv" | wc -l) frames"
done
