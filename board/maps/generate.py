#!/usr/bin/python3
"""Generates the committed maps board/maps/paper-lab/, board/maps/calib-box/ and
board/maps/office-floor/.

Usage:   /usr/bin/python3 board/maps/generate.py [OUTPUT_DIR [MAP...]]
         (default OUTPUT_DIR: the folder of this script; the output is deterministic, so running
         it on an unchanged script reproduces the committed files byte for byte; MAP names
         the maps to make, default all; office-floor is not committed (6 MB): the build makes
         it with `generate.py BUILD_DIR office-floor`)

Only the Python standard library is used. Everything a person may want to change is in the
tables at the top: the blocks of paper-lab (BLOCKS), its landmark targets (LANDMARKS), the clutter
motifs (MOTIF_*), and the calibration box (BOX_*). See board/maps/README.md for the design.

Conventions (shared/spec/SPEC.md): millimetres; world x along the 3.5 m side of the floor, y along
the 2 m side, z up, origin at a floor corner. A material's grey albedo is the mean of its Kd.

paper-lab (SPEC §7): the 3500 x 2000 mm floor is free; five blocks 1250 mm high stand around it,
their front faces on its edges. Every face that looks at the floor is covered with isolated black
motifs on white (discs, rings, bars, triangles, diamonds; varied sizes), which never touch each
other. Twelve landmarks, four on each of three blocks, are the centres of 2x2 black/white checker
targets kept clear of motifs: an X-junction stays an X-junction under any smooth mapping, so its
image is exactly the projection of the landmark point, and the only X-junctions in the scene are
the twelve landmarks. Motifs and targets lie 1 mm in front of their face (a ray tracer cannot
order coplanar surfaces); landmarks.csv gives the target centres on that front plane and the
size of the targets' squares.

calib-box (SPEC §6): the calibration box in the cone frame (origin at the mirror apex, z up the
axis). Its four inner faces carry a checkerboard whose band of rows is computed here from the
nominal sensor (board/sensors/syclop-paper.toml values below) by back-projecting the mirror's
image, so that the pattern fills everything the mirror sees. One black square holds a white disc,
the reference mark. pattern.toml describes the geometry for the calibration program.

office-floor (issue 13, the building-scale reference): a 12 x 8 m floor: a corridor along x, three
rooms south of it and two north, doorways 1 m wide, 100 mm walls 2.5 m high (OFFICE_WALLS, as
measured faces). Landmark targets (squares OFFICE_SQUARE_W x OFFICE_SQUARE_H) stand on every wall
face that looks at the floor, about every OFFICE_SPACING mm (OFFICE_CORRIDOR_SPACING in the
corridor; +-OFFICE_JITTER at random), kept
OFFICE_CLEAR mm from corners, jambs and other walls, at random heights in OFFICE_HEIGHT_RANGE;
black motifs fill the rest of each face up to OFFICE_MOTIF_HEIGHT.
"""

import math
import os
import random
import sys

# --------------------------------------------------------------------------------------------
# paper-lab

FLOOR_X, FLOOR_Y = 3500.0, 2000.0
BLOCK_HEIGHT = 1250.0
ROOM = (-700.0, 4200.0, -800.0, 2800.0)  # grey walls around everything: no ray leaves the map
WALL_HEIGHT = 2000.0

# name: (x0, x1, y0, y1); the five widths along the floor edge differ (1400 to 1900 mm).
BLOCKS = {
    "B1": (100.0, 1500.0, -450.0, 0.0),  # south-west, face y = 0
    "B2": (1700.0, 3300.0, -400.0, 0.0),  # south-east, face y = 0
    "B3": (3500.0, 3950.0, 200.0, 1650.0),  # east, face x = 3500
    "B4": (450.0, 2350.0, 2000.0, 2450.0),  # north, face y = 2000
    "B5": (-450.0, 0.0, 250.0, 1650.0),  # west, face x = 0
}

# Landmark targets: (id, block, face, u, z, flip). u is the horizontal position along the face
# as seen from the floor (mm from the face's left end), z the height of the centre; flip
# swaps which diagonal is black. Chosen so that from the Table 4 trajectory and the random
# floor poses all twelve are seen at elevations of about -6 to +3 degrees (image radius about
# 85 to 240 px, where the azimuthal resolution is 1.5 to 4 px per degree), spread around the
# sensor, and never close to each other in the image.
LANDMARKS = [
    (1, "B3", "W", 230.0, 545.0, False),
    (2, "B3", "W", 560.0, 495.0, True),
    (3, "B3", "W", 890.0, 585.0, False),
    (4, "B3", "W", 1220.0, 515.0, True),
    (5, "B4", "S", 250.0, 520.0, True),
    (6, "B4", "S", 650.0, 575.0, False),
    (7, "B4", "S", 1100.0, 495.0, True),
    (8, "B4", "S", 1550.0, 550.0, False),
    (9, "B1", "N", 200.0, 500.0, False),
    (10, "B1", "N", 530.0, 565.0, True),
    (11, "B1", "N", 860.0, 525.0, False),
    (12, "B1", "N", 1190.0, 590.0, True),
]
TARGET_SQUARE_W, TARGET_SQUARE_H = 130.0, 60.0  # each of the four squares
TARGET_CLEARANCE = 40.0  # white margin around a target that no motif enters

FRONT = 1.0  # mm: motifs and targets in front of their face
MOTIF_SEED = 20240611
MOTIF_GAP = 20.0  # white between two motifs, mm
MOTIF_EDGE = 20.0  # white along a face's edges
MOTIF_ATTEMPTS = 6000  # placement tries per face; more tries, denser faces
DISC_SEGMENTS = 24

ALBEDO = {"white": 0.88, "black": 0.06, "floor": 0.35, "wall": 0.6}

# --------------------------------------------------------------------------------------------
# calib-box

# The nominal sensor (SPEC §2; board/sensors/syclop-paper.toml).
SENSOR = dict(au=1015.75, av=1011.16, u0=384.06, v0=287.79, k1=-2.292e-7, crx=0.200, cry=0.503,
              ct=(1.814, -0.866, 210.88), R=72.0, H=60.0, width=768, height=576)
BOX_HALF = 120.0  # inner faces (the pattern's plane) at x, y = +-120 mm from the axis
BOX_SQUARE = 10.0
BOX_COLUMNS = 22  # per face, centred: 10 mm of plain face is left at each vertical corner
BOX_Z_MIN, BOX_Z_MAX = -80.0, 120.0  # extent of the box's faces
BOX_BAND_MARGIN = 5.0  # mm of pattern beyond what the nominal sensor sees, above and below
# The mark's square: the face, a column (moved by one if needed to land on a black square) and,
# set from the computed band, the row in its middle.
BOX_REFERENCE = dict(face="east", column=10, diameter=6.0)
BOX_ALBEDO = {"pattern_white": 0.88, "pattern_black": 0.06, "box": 0.5, "mark": 0.88}


class Mesh:
    def __init__(self):
        self.vertices = []
        self.groups = {}  # material -> list of faces (tuples of 1-based vertex indices)

    def vertex(self, p):
        self.vertices.append(p)
        return len(self.vertices)

    def polygon(self, material, points):
        """A convex polygon, written as quads and triangles (fan from the first point)."""
        idx = [self.vertex(p) for p in points]
        faces = self.groups.setdefault(material, [])
        if len(idx) <= 4:
            faces.append(tuple(idx))
        else:
            for k in range(1, len(idx) - 1):
                faces.append((idx[0], idx[k], idx[k + 1]))

    def ring(self, material, outer, inner):
        """The band between two closed convex outlines of the same vertex count."""
        n = len(outer)
        o = [self.vertex(p) for p in outer]
        i = [self.vertex(p) for p in inner]
        faces = self.groups.setdefault(material, [])
        for k in range(n):
            faces.append((o[k], o[(k + 1) % n], i[(k + 1) % n], i[k]))

    def triangle_count(self):
        return sum((len(f) - 2) for faces in self.groups.values() for f in faces)


def fmt(v):
    s = "%.3f" % v
    return "0.000" if s == "-0.000" else s


def write_obj(path, mesh, title, mtl="scene.mtl"):
    with open(path, "w", newline="\n") as f:
        f.write("# %s\n# Generated by board/maps/generate.py; edit that script, not this file.\n"
                % title)
        f.write("# %d vertices, %d triangles; mm, world frame.\n"
                % (len(mesh.vertices), mesh.triangle_count()))
        f.write("mtllib %s\n" % mtl)
        for p in mesh.vertices:
            f.write("v %s %s %s\n" % (fmt(p[0]), fmt(p[1]), fmt(p[2])))
        for material in sorted(mesh.groups):
            f.write("usemtl %s\n" % material)
            for face in mesh.groups[material]:
                f.write("f %s\n" % " ".join(str(i) for i in face))


def write_mtl(path, albedo, title):
    with open(path, "w", newline="\n") as f:
        f.write("# %s\n# Generated by board/maps/generate.py. Grey albedo = mean of Kd.\n" % title)
        for name in sorted(albedo):
            a = albedo[name]
            f.write("newmtl %s\nKd %.3f %.3f %.3f\n" % (name, a, a, a))


# --------------------------------------------------------------------------------------------
# paper-lab geometry


def block_faces(name):
    """The block's vertical faces, by the direction of their outward normal (N, S, E, W):
    letter -> (origin, u direction, outward normal, width). u runs left to right for a viewer
    facing the face from outside, from the origin at its left end."""
    x0, x1, y0, y1 = BLOCKS[name]
    return {
        "S": ((x0, y0), (1.0, 0.0), (0.0, -1.0), x1 - x0),
        "N": ((x1, y1), (-1.0, 0.0), (0.0, 1.0), x1 - x0),
        "E": ((x1, y0), (0.0, 1.0), (1.0, 0.0), y1 - y0),
        "W": ((x0, y1), (0.0, -1.0), (-1.0, 0.0), y1 - y0),
    }


def back_face(name):
    """The face turned away from the floor, which nothing sees: left plain."""
    x0, x1, y0, y1 = BLOCKS[name]
    if y1 <= 0.0:
        return "S"
    if y0 >= FLOOR_Y:
        return "N"
    return "W" if x1 <= 0.0 else "E"


def on_face(face, u, z, front=FRONT):
    (ox, oy), (ux, uy), (nx, ny), _ = face
    return (ox + u * ux + front * nx, oy + u * uy + front * ny, z)


def landmark_point(lm):
    _, block, letter, u, z, _ = lm
    return on_face(block_faces(block)[letter], u, z)


def add_target(mesh, face, u, z, flip, w=TARGET_SQUARE_W, h=TARGET_SQUARE_H):
    for (du, dz, black) in ((-1, 1, True), (1, 1, False), (-1, -1, False), (1, -1, True)):
        black = black != flip
        us = sorted((u, u + du * w))
        zs = sorted((z, z + dz * h))
        mesh.polygon("black" if black else "white",
                     [on_face(face, us[0], zs[0]), on_face(face, us[1], zs[0]),
                      on_face(face, us[1], zs[1]), on_face(face, us[0], zs[1])])


def regular(cx, cz, r, n, phase):
    return [(cx + r * math.cos(phase + 2 * math.pi * k / n),
             cz + r * math.sin(phase + 2 * math.pi * k / n)) for k in range(n)]


def random_motif(rng):
    """A motif in face coordinates centred at the origin: (kind, outline(s), bounding radius)."""
    kind = rng.choice(["disc", "disc", "ring", "bar", "bar", "triangle", "diamond"])
    size = math.exp(rng.uniform(math.log(35.0), math.log(180.0)))  # log-uniform, mm
    phase = rng.uniform(0, 2 * math.pi)
    if kind == "disc":
        return kind, [regular(0, 0, size * 0.5, DISC_SEGMENTS, phase)], size * 0.5
    if kind == "ring":
        r = max(size, 60.0) * 0.5
        return kind, [regular(0, 0, r, DISC_SEGMENTS, phase),
                      regular(0, 0, r * rng.uniform(0.45, 0.7), DISC_SEGMENTS, phase)], r
    if kind == "bar":
        length, width = size * rng.uniform(1.4, 2.6), max(18.0, size * rng.uniform(0.15, 0.35))
        c, s = math.cos(phase), math.sin(phase)
        pts = [(a * c - b * s, a * s + b * c) for a, b in
               ((-length / 2, -width / 2), (length / 2, -width / 2), (length / 2, width / 2),
                (-length / 2, width / 2))]
        return kind, [pts], math.hypot(length, width) / 2
    if kind == "triangle":
        return kind, [regular(0, 0, size * 0.55, 3, phase)], size * 0.55
    return kind, [regular(0, 0, size * 0.5, 4, phase)], size * 0.5  # diamond


def clearance_to_rect(cu, cz, rect):
    u0, u1, z0, z1 = rect
    du = max(u0 - cu, 0.0, cu - u1)
    dz = max(z0 - cz, 0.0, cz - z1)
    return math.hypot(du, dz)


MOTIF_BUCKET = 500.0  # mm: more than two motifs' largest radii and the gap


def add_motifs(mesh, face, width, height, reserved, rng, attempts=MOTIF_ATTEMPTS):
    placed = {}  # bucket (i, j) -> [(u, z, radius)]: only neighbouring buckets can be too close
    count = 0
    for _ in range(attempts):
        kind, outlines, radius = random_motif(rng)
        cu = rng.uniform(MOTIF_EDGE + radius, width - MOTIF_EDGE - radius)
        cz = rng.uniform(MOTIF_EDGE + radius, height - MOTIF_EDGE - radius)
        bi, bj = int(cu // MOTIF_BUCKET), int(cz // MOTIF_BUCKET)
        if any(math.hypot(cu - u, cz - z) < radius + r + MOTIF_GAP
               for di in (-1, 0, 1) for dj in (-1, 0, 1)
               for u, z, r in placed.get((bi + di, bj + dj), ())):
            continue
        if any(clearance_to_rect(cu, cz, rect) < radius for rect in reserved):
            continue
        placed.setdefault((bi, bj), []).append((cu, cz, radius))
        count += 1
        moved = [[on_face(face, cu + a, cz + b) for a, b in o] for o in outlines]
        if kind == "ring":
            mesh.ring("black", moved[0], moved[1])
        else:
            mesh.polygon("black", moved[0])
    return count


def box(mesh, material, x0, x1, y0, y1, z1):
    c = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    for k in range(4):
        (ax, ay), (bx, by) = c[k], c[(k + 1) % 4]
        mesh.polygon(material, [(ax, ay, 0.0), (bx, by, 0.0), (bx, by, z1), (ax, ay, z1)])
    mesh.polygon(material, [(x, y, z1) for x, y in c])


def paper_lab(out_dir):
    mesh = Mesh()
    rx0, rx1, ry0, ry1 = ROOM
    mesh.polygon("floor", [(rx0, ry0, 0.0), (rx1, ry0, 0.0), (rx1, ry1, 0.0), (rx0, ry1, 0.0)])
    corners = [(rx0, ry0), (rx1, ry0), (rx1, ry1), (rx0, ry1)]
    for k in range(4):
        (ax, ay), (bx, by) = corners[k], corners[(k + 1) % 4]
        mesh.polygon("wall", [(ax, ay, 0.0), (bx, by, 0.0), (bx, by, WALL_HEIGHT),
                              (ax, ay, WALL_HEIGHT)])
    rng = random.Random(MOTIF_SEED)
    report = []
    for name in sorted(BLOCKS):
        x0, x1, y0, y1 = BLOCKS[name]
        box(mesh, "white", x0, x1, y0, y1, BLOCK_HEIGHT)
        for letter, face in sorted(block_faces(name).items()):
            if letter == back_face(name):
                continue
            reserved = []
            for lm in LANDMARKS:
                if lm[1] == name and lm[2] == letter:
                    u, z = lm[3], lm[4]
                    add_target(mesh, face, u, z, lm[5])
                    reserved.append((u - TARGET_SQUARE_W - TARGET_CLEARANCE,
                                     u + TARGET_SQUARE_W + TARGET_CLEARANCE,
                                     z - TARGET_SQUARE_H - TARGET_CLEARANCE,
                                     z + TARGET_SQUARE_H + TARGET_CLEARANCE))
            n = add_motifs(mesh, face, face[3], BLOCK_HEIGHT, reserved, rng)
            report.append("%s.%s: %d motifs" % (name, letter, n))
    os.makedirs(out_dir, exist_ok=True)
    write_obj(os.path.join(out_dir, "scene.obj"), mesh,
              "paper-lab: the paper's environment (SPEC §7): 3.5 x 2 m floor, five blocks.")
    write_mtl(os.path.join(out_dir, "scene.mtl"), ALBEDO, "paper-lab materials")
    with open(os.path.join(out_dir, "landmarks.csv"), "w", newline="\n") as f:
        # With each target's square size, so that its printed target can be made from the map.
        f.write("id,x,y,z,square_w,square_h\n")
        for lm in LANDMARKS:
            p = landmark_point(lm)
            f.write("%d,%s,%s,%s,%s,%s\n" % (lm[0], fmt(p[0]), fmt(p[1]), fmt(p[2]),
                                             fmt(TARGET_SQUARE_W), fmt(TARGET_SQUARE_H)))
    return mesh, report


# --------------------------------------------------------------------------------------------
# calib-box geometry


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return ((1, 0, 0), (0, c, -s), (0, s, c))


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return ((c, 0, s), (0, 1, 0), (-s, 0, c))


def mat_mul(a, b):
    return tuple(tuple(sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3))
                 for i in range(3))


def mat_vec(a, v):
    return tuple(sum(a[i][k] * v[k] for k in range(3)) for i in range(3))


def transpose(a):
    return tuple(tuple(a[j][i] for j in range(3)) for i in range(3))


def back_project(s, u, v):
    """SPEC §4 for the nominal sensor: pixel -> (mirror point, reflected direction) in the cone
    frame, or None when the camera ray misses the mirror."""
    du, dv = u - s["u0"], v - s["v0"]
    rd = math.hypot(du, dv)
    ru = rd
    for _ in range(50):
        ru -= (ru * (1 + s["k1"] * ru * ru) - rd) / (1 + 3 * s["k1"] * ru * ru)
    scale = ru / rd if rd > 0 else 1.0
    ray_k = (du * scale / s["au"], dv * scale / s["av"], 1.0)
    rot = mat_mul(rot_y(math.radians(s["cry"])), rot_x(math.radians(s["crx"])))
    rt = transpose(rot)
    d = mat_vec(rt, ray_k)
    n = math.sqrt(sum(c * c for c in d))
    d = tuple(c / n for c in d)
    o = tuple(-c for c in mat_vec(rt, s["ct"]))
    k2 = (s["R"] / s["H"]) ** 2
    qa = d[0] ** 2 + d[1] ** 2 - k2 * d[2] ** 2
    qb = 2 * (o[0] * d[0] + o[1] * d[1] - k2 * o[2] * d[2])
    qc = o[0] ** 2 + o[1] ** 2 - k2 * o[2] ** 2
    disc = qb * qb - 4 * qa * qc
    if disc < 0:
        return None
    for t in sorted(((-qb - math.sqrt(disc)) / (2 * qa), (-qb + math.sqrt(disc)) / (2 * qa))):
        p = tuple(o[i] + t * d[i] for i in range(3))
        if t > 0 and 0 < p[2] <= s["H"]:
            nrm = (p[0], p[1], -k2 * p[2])
            nn = math.sqrt(sum(c * c for c in nrm))
            nrm = tuple(c / nn for c in nrm)
            dn = sum(d[i] * nrm[i] for i in range(3))
            return p, tuple(d[i] - 2 * dn * nrm[i] for i in range(3))
    return None


def visible_band(s, half):
    """Lowest and highest z at which the mirror's rays meet the box's inner faces (x, y = +-half),
    over the whole image: the rays from pixels next to the image of the apex go lowest, those
    from just inside the rim highest."""
    zs = []
    for j in range(0, s["height"], 2):
        for i in range(0, s["width"], 2):
            hit = back_project(s, float(i), float(j))
            if hit is None:
                continue
            p, d = hit
            # Leave through the nearer of the faces the ray heads for.
            ts = [(half * (1 if d[k] > 0 else -1) - p[k]) / d[k] for k in (0, 1) if d[k] != 0]
            t = min(t for t in ts if t > 0)
            zs.append(p[2] + t * d[2])
    return min(zs), max(zs)


def calib_box(out_dir):
    zlo, zhi = visible_band(SENSOR, BOX_HALF)
    sq = BOX_SQUARE
    z0 = math.floor((zlo - BOX_BAND_MARGIN) / sq) * sq
    rows = int(math.ceil((zhi + BOX_BAND_MARGIN - z0) / sq))
    width = BOX_COLUMNS * sq
    reference = dict(BOX_REFERENCE)
    reference["row"] = int(round((0.5 * (zlo + zhi) - z0) / sq - 0.5))
    reference["column"] += (reference["column"] + reference["row"]) % 2  # a black square
    h = BOX_HALF
    # Inner faces seen from the axis, left to right: origin of column 0 / row 0, column direction.
    faces = [
        ("east", (h, -width / 2, z0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0)),
        ("north", (width / 2, h, z0), (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
        ("west", (-h, width / 2, z0), (0.0, -1.0, 0.0), (1.0, 0.0, 0.0)),
        ("south", (-width / 2, -h, z0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    ]
    mesh = Mesh()

    def at(face, a, b, front=0.0):
        _, o, c, n = face
        return (o[0] + a * c[0] + front * n[0], o[1] + a * c[1] + front * n[1], o[2] + b)

    for face in faces:
        margin = h - width / 2  # plain face at each vertical corner
        top = z0 + rows * sq
        # The face around the pattern (coplanar with it, not overlapping).
        for a0, a1, b0, b1 in ((-margin, 0.0, BOX_Z_MIN - z0, BOX_Z_MAX - z0),
                               (width, width + margin, BOX_Z_MIN - z0, BOX_Z_MAX - z0),
                               (0.0, width, BOX_Z_MIN - z0, 0.0),
                               (0.0, width, top - z0, BOX_Z_MAX - z0)):
            mesh.polygon("box", [at(face, a0, b0), at(face, a1, b0), at(face, a1, b1),
                                 at(face, a0, b1)])
        for c in range(BOX_COLUMNS):
            for r in range(rows):
                mat = "pattern_black" if (c + r) % 2 == 0 else "pattern_white"
                a0, b0 = c * sq, r * sq
                mesh.polygon(mat, [at(face, a0, b0), at(face, a0 + sq, b0),
                                   at(face, a0 + sq, b0 + sq), at(face, a0, b0 + sq)])
        if face[0] == reference["face"]:
            c, r = reference["column"], reference["row"]
            centre = ((c + 0.5) * sq, (r + 0.5) * sq)
            pts = regular(centre[0], centre[1], reference["diameter"] / 2, DISC_SEGMENTS, 0.0)
            mesh.polygon("mark", [at(face, a, b, front=0.2) for a, b in pts])
    os.makedirs(out_dir, exist_ok=True)
    write_obj(os.path.join(out_dir, "scene.obj"), mesh,
              "calib-box: the calibration box of SPEC §6, cone frame (apex at the origin, z up).")
    write_mtl(os.path.join(out_dir, "scene.mtl"), BOX_ALBEDO, "calib-box materials")
    with open(os.path.join(out_dir, "landmarks.csv"), "w", newline="\n") as f:
        # The map format needs landmarks; for the box they are the corners around the mark.
        f.write("id,x,y,z\n")
        face = next(f_ for f_ in faces if f_[0] == reference["face"])
        c, r = reference["column"], reference["row"]
        for k, (dc, dr) in enumerate(((0, 0), (1, 0), (1, 1), (0, 1))):
            p = at(face, (c + dc) * sq, (r + dr) * sq)
            f.write("%d,%s,%s,%s\n" % (k + 1, fmt(p[0]), fmt(p[1]), fmt(p[2])))
    write_pattern(os.path.join(out_dir, "pattern.toml"), faces, z0, rows, reference, zlo, zhi)
    return mesh, zlo, zhi, z0, rows


def write_pattern(path, faces, z0, rows, reference, zlo, zhi):
    def vec(v):
        return "[%s]" % ", ".join(fmt(c) for c in v)

    with open(path, "w", newline="\n") as f:
        f.write("""# Calibration box pattern (SPEC §6), in the box frame: mm, origin where the mirror apex sits
# when the box is mounted as designed, z up the cone axis (so the box frame is the cone frame
# for a perfect mounting). Generated by board/maps/generate.py with scene.obj; edit the script.
#
# Each inner face carries a checkerboard of `columns` x `rows` squares of side `square`. On a
# face, the corner (c, r), c = 0..columns, r = 0..rows, is at
#     origin + c * square * column_direction + r * square * row_direction,
# and square (c, r) (its corner (c, r) at the lower left, seen from the axis) is black when
# (c + r) %% 2 == black_parity. The X-corners are the corners with 0 < c < columns, 0 < r < rows.
# The faces are listed counter-clockwise seen from above, and column_direction runs
# counter-clockwise too (right to left seen from the axis), so that the columns go on from face
# to face around the box. Vertical edges project as radial lines, horizontal ones
# as closed curves around the image centre.
#
# The reference mark is a white disc centred in one black square: it fixes which face and which
# column are which in the image.
#
# The band of rows covers z = %s .. %s mm, what the nominal sensor sees of the faces, with
# %s mm to spare above and below.

[pattern]
square = %s
columns = %d
rows = %d
black_parity = 0
""" % (fmt(zlo), fmt(zhi), fmt(BOX_BAND_MARGIN), fmt(BOX_SQUARE), BOX_COLUMNS, rows))
        for name, origin, cdir, normal in faces:
            f.write("""
[[face]]
name = "%s"
origin = %s
column_direction = %s
row_direction = [0.000, 0.000, 1.000]
normal = %s  # towards the axis
""" % (name, vec(origin), vec(cdir), vec(normal)))
        f.write("""
[reference]
face = "%s"
column = %d
row = %d
shape = "disc"
diameter = %s
colour = "white"
""" % (reference["face"], reference["column"], reference["row"], fmt(reference["diameter"])))


# --------------------------------------------------------------------------------------------
# office-floor

OFFICE_X, OFFICE_Y, OFFICE_WALL_H, OFFICE_WALL_T = 12000, 8000, 2500, 100
OFFICE_SPACING, OFFICE_CORRIDOR_SPACING, OFFICE_CLEAR = 700, 300, 300
OFFICE_JITTER, OFFICE_HEIGHT_RANGE = 100, (440, 620)
# Larger squares than paper-lab's: a building's targets are seen from farther, and obliquely
# down a corridor (an A3 sheet holds the 400 x 180 mm target).
OFFICE_SQUARE_W, OFFICE_SQUARE_H = 200.0, 90.0
OFFICE_SEED = 20261223
# Motifs cover each face from the floor to OFFICE_MOTIF_HEIGHT (what the mirror sees of a wall
# from the floor, with a margin), as densely as paper-lab's (its 6000 tries on ~2 m2 faces).
OFFICE_MOTIF_HEIGHT = 1200
OFFICE_MOTIF_ATTEMPTS_PER_M2 = 2000
# Walls as measured faces: (x1, y1, x2, y2); walking from the first point to the second, the
# room is on the left and the wall's body (OFFICE_WALL_T) on the right. Doors are the gaps.
OFFICE_WALLS = [
    # the outer walls' inner faces, counter-clockwise
    ((0, 0, OFFICE_X, 0), "south outer wall"),
    ((OFFICE_X, 0, OFFICE_X, OFFICE_Y), "east outer wall"),
    ((OFFICE_X, OFFICE_Y, 0, OFFICE_Y), "north outer wall"),
    ((0, OFFICE_Y, 0, 0), "west outer wall"),
    # the corridor's south wall (y 3500 .. 3600), doors to rooms S1, S2, S3
    ((OFFICE_X, 3500, 10500, 3500), "corridor south wall, east of door S3"),
    ((9500, 3500, 6500, 3500), "corridor south wall, doors S3 .. S2"),
    ((5500, 3500, 2500, 3500), "corridor south wall, doors S2 .. S1"),
    ((1500, 3500, 0, 3500), "corridor south wall, west of door S1"),
    # the corridor's north wall (y 4900 .. 5000), doors to rooms N1, N2
    ((0, 5000, 2500, 5000), "corridor north wall, west of door N1"),
    ((3500, 5000, 8500, 5000), "corridor north wall, doors N1 .. N2"),
    ((9500, 5000, OFFICE_X, 5000), "corridor north wall, east of door N2"),
    # walls between rooms
    ((4000, 0, 4000, 3500), "between S1 and S2"),
    ((8000, 0, 8000, 3500), "between S2 and S3"),
    ((6000, 5000, 6000, OFFICE_Y), "between N1 and N2"),
]


def office_faces():
    """Every wall face that looks at the floor: (a, b) with the floor on the left of a -> b. The
    outer walls have one (their measured face); the inner walls two, the back one
    OFFICE_WALL_T to the right of the measured one and walked the other way."""
    faces = []
    for (x1, y1, x2, y2), name in OFFICE_WALLS:
        faces.append(((x1, y1), (x2, y2), name))
        if "outer" in name:
            continue
        length = math.hypot(x2 - x1, y2 - y1)
        rx, ry = (y2 - y1) / length * OFFICE_WALL_T, -(x2 - x1) / length * OFFICE_WALL_T
        faces.append(((x2 + rx, y2 + ry), (x1 + rx, y1 + ry), name + " (back face)"))
    return faces


def segment_distance(px, py, a, b):
    """The distance (mm) from point p to the segment a-b."""
    (ax, ay), (bx, by) = a, b
    dx, dy = bx - ax, by - ay
    t = max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy)))
    return math.hypot(px - ax - t * dx, py - ay - t * dy)


def office_face(a, b):
    """The face a -> b (floor on its left) in block_faces' form: the viewer on the floor has b on
    their left, so u runs from b towards a; the normal points at the floor."""
    (ax, ay), (bx, by) = a, b
    length = math.hypot(bx - ax, by - ay)
    return ((bx, by), ((ax - bx) / length, (ay - by) / length),
            (-(by - ay) / length, (bx - ax) / length), length)


def office_floor(out_dir):
    mesh = Mesh()
    t = OFFICE_WALL_T
    mesh.polygon("floor", [(-t, -t, 0.0), (OFFICE_X + t, -t, 0.0), (OFFICE_X + t, OFFICE_Y + t, 0.0),
                           (-t, OFFICE_Y + t, 0.0)])
    for (x1, y1, x2, y2), _ in OFFICE_WALLS:
        # The wall's body: the measured face and the one OFFICE_WALL_T to its right.
        length = math.hypot(x2 - x1, y2 - y1)
        rx, ry = (y2 - y1) / length * t, -(x2 - x1) / length * t
        c = [(x1, y1), (x2, y2), (x2 + rx, y2 + ry), (x1 + rx, y1 + ry)]
        for k in range(4):
            (ax, ay), (bx, by) = c[k], c[(k + 1) % 4]
            mesh.polygon("white", [(ax, ay, 0.0), (bx, by, 0.0), (bx, by, OFFICE_WALL_H),
                                   (ax, ay, OFFICE_WALL_H)])
        mesh.polygon("white", [(x, y, OFFICE_WALL_H) for x, y in c])
    rng = random.Random(OFFICE_SEED)
    faces = office_faces()
    landmarks = []
    motifs = 0
    for a, b, name in faces:
        face = office_face(a, b)
        length = face[3]
        usable = length - 2 * OFFICE_CLEAR
        reserved = []
        if usable >= 0:
            # Denser along the corridor: its walls are seen obliquely from nearly everywhere.
            spacing = OFFICE_CORRIDOR_SPACING if name.startswith("corridor") else OFFICE_SPACING
            count = int(usable // spacing) + 1
            gap = usable / (count - 1) if count > 1 else 0
            for k in range(count):
                # Irregular, as people place them: a regular row aliases (the pose shifted by
                # one spacing fits nearly as well).
                jitter = rng.uniform(-OFFICE_JITTER, OFFICE_JITTER) if 0 < k < count - 1 else 0
                u = round(OFFICE_CLEAR + (k * gap + jitter if count > 1 else usable / 2))
                # Not where another wall meets this face (any face of a wall of another name).
                x, y, _ = on_face(face, u, 0.0, 0.0)
                wall = name.split(" (")[0]
                if any(segment_distance(x, y, c, d) < OFFICE_CLEAR
                       for c, d, other in faces if other.split(" (")[0] != wall):
                    continue
                z = round(rng.uniform(*OFFICE_HEIGHT_RANGE))
                add_target(mesh, face, u, z, len(landmarks) % 2 == 1, OFFICE_SQUARE_W,
                           OFFICE_SQUARE_H)
                landmarks.append(on_face(face, u, z))
                reserved.append((u - OFFICE_SQUARE_W - TARGET_CLEARANCE,
                                 u + OFFICE_SQUARE_W + TARGET_CLEARANCE,
                                 z - OFFICE_SQUARE_H - TARGET_CLEARANCE,
                                 z + OFFICE_SQUARE_H + TARGET_CLEARANCE))
        attempts = int(OFFICE_MOTIF_ATTEMPTS_PER_M2 * length * OFFICE_MOTIF_HEIGHT / 1e6)
        motifs += add_motifs(mesh, face, length, OFFICE_MOTIF_HEIGHT, reserved, rng, attempts)
    os.makedirs(out_dir, exist_ok=True)
    write_obj(os.path.join(out_dir, "scene.obj"), mesh,
              "office-floor: a 12 x 8 m office floor, a corridor and five rooms (issue 13).")
    write_mtl(os.path.join(out_dir, "scene.mtl"), ALBEDO, "office-floor materials")
    with open(os.path.join(out_dir, "landmarks.csv"), "w", newline="\n") as f:
        f.write("id,x,y,z,square_w,square_h\n")
        for i, p in enumerate(landmarks, 1):
            f.write("%d,%s,%s,%s,%s,%s\n" % (i, fmt(p[0]), fmt(p[1]), fmt(p[2]),
                                             fmt(OFFICE_SQUARE_W), fmt(OFFICE_SQUARE_H)))
    return mesh, len(landmarks), motifs


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    wanted = sys.argv[2:] or ["paper-lab", "calib-box", "office-floor"]
    if "office-floor" in wanted:
        mesh, landmarks, motifs = office_floor(os.path.join(out, "office-floor"))
        print("office-floor: %d vertices, %d triangles, %d landmarks, %d motifs"
              % (len(mesh.vertices), mesh.triangle_count(), landmarks, motifs))
    if "paper-lab" not in wanted:
        return
    mesh, report = paper_lab(os.path.join(out, "paper-lab"))
    print("paper-lab: %d vertices, %d triangles" % (len(mesh.vertices), mesh.triangle_count()))
    for line in report:
        print("  " + line)
    mesh, zlo, zhi, z0, rows = calib_box(os.path.join(out, "calib-box"))
    print("calib-box: %d triangles; mirror sees z = %.1f .. %.1f; pattern z = %.0f .. %.0f"
          % (mesh.triangle_count(), zlo, zhi, z0, z0 + rows * BOX_SQUARE))


if __name__ == "__main__":
    main()
