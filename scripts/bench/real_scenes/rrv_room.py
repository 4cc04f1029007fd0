#!/usr/bin/env python3
"""Converts an rrv scene (kdudka/rrv, scene/*.xml) into a radiosity scene: one OBJ file
per placed object (world coordinates) and a scene TOML that names them as `mesh` objects.

    python3 rrv_room.py --rrv /work/.mirror/kdudka+rrv/repo --xml scene/room3.xml \\
        --out /work/real/scenes/rrv-room3 [--albedo-scale 0.5] [--name room3]

--rrv is a bare git directory (the snapshot of github:kdudka/rrv) or a checkout; the XML
and rrv's built-in shapes are read from it. The issue's "radiosity room with a teapot and
spherical lamps, walls rho = 0.9, three spheres of 360 emitting triangles each" is
scene/room3.xml.

The geometry is rrv's own, computed as rrv computes it (src/*Entity.cpp,
src/TransformMatrix.cpp, src/XMLBodyReader.cpp):
  * cuboid: unit cube about the origin, 6 quads = 12 triangles, faces outward;
  * barrel: radius 0.5, height 1, 20 sides plus both caps = 80 triangles;
  * globe: radius 0.5, 20 x 10 quads, the pole quads down to one triangle = 360 triangles;
  * teapot: rrv's table (3,752 triangles, y and z swapped, winding reversed);
  * triangleset: <triangle> and <trianglenext> (a strip, as rrv reads it).
Transforms are rrv's row-vector 4x4 matrices: each nested <translate>/<rotate>/<scale>
applies before its parents; rrv's rotate() turns about x, then y, then z by the axis
components times the angle, and its y rotation turns the opposite way to the right-hand
rule (x' = x cos - z sin). That matters: with it, all six walls of room3 face into the room
(this script checks the orientation of every object and prints it).

Materials: rrv's `reflectivity` becomes `reflectance` (capped at 0.99 since radiosity needs
rho < 1: room3's bulb barrels have 1,1,0.8) and `emission` becomes `emission` (exitance,
the E of B = E + rho F B, as in rrv). Missing colours are 0, as in rrv. All surfaces are
one-sided, front counter-clockwise, as rrv's normals ((b-a) x (c-a)) are.

--albedo-scale multiplies every reflectance (not the emission), for the albedo dependence.

Licence: rrv is GPL-3.0-or-later (Copyright (C) 2007 David Barina, Kamil Dudka, Jakub Filak,
Lukas Hefka). This script contains no rrv code and no rrv data: it reads both from the
snapshot at run time, and its output (the room's geometry and colours) is derived from rrv's
GPL-licensed files, so keep that output out of this repository.
"""
import argparse
import math
import re
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path


def read_rrv(rrv: Path, path: str) -> str:
    if (rrv / path).exists():
        return (rrv / path).read_text()
    return subprocess.run(["git", "--git-dir", str(rrv), "show", f"HEAD:{path}"],
                          check=True, capture_output=True, text=True).stdout


# ---------------------------------------------------------------- rrv's matrices (row vectors)

def identity():
    return [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]


def mul(a, b):
    return [[sum(a[i][n] * b[n][j] for n in range(4)) for j in range(4)] for i in range(4)]


def from_left(matrix, mm):
    """TransformMatrix::mulMatrixFromLeft: matrix = mm * matrix (mm applies first)."""
    return mul(mm, matrix)


def op_translate(matrix, d):
    mm = identity()
    mm[3][0], mm[3][1], mm[3][2] = d
    return from_left(matrix, mm)


def op_scale(matrix, d):
    mm = identity()
    mm[0][0], mm[1][1], mm[2][2] = d
    return from_left(matrix, mm)


def op_rotate(matrix, angle, d):
    angle = math.radians(angle)
    size = math.sqrt(sum(c * c for c in d))
    vx, vy, vz = (c * angle / size for c in d) if size else (0.0, 0.0, 0.0)
    mm = identity()
    s, c = math.sin(vx), math.cos(vx)
    mm[1][1], mm[1][2], mm[2][1], mm[2][2] = c, s, -s, c
    matrix = from_left(matrix, mm)
    mm = identity()
    s, c = math.sin(vy), math.cos(vy)
    mm[0][0], mm[0][2], mm[2][0], mm[2][2] = c, s, -s, c
    matrix = from_left(matrix, mm)
    mm = identity()
    s, c = math.sin(vz), math.cos(vz)
    mm[0][0], mm[0][1], mm[1][0], mm[1][1] = c, s, -s, c
    return from_left(matrix, mm)


def apply(m, v):
    x, y, z = v
    out = [m[0][k] * x + m[1][k] * y + m[2][k] * z + m[3][k] for k in range(4)]
    w = out[3] if out[3] != 0 else 1.0
    return (out[0] / w, out[1] / w, out[2] / w)


# ---------------------------------------------------------------- rrv's shapes (unit size)

def quad_pair(v):
    return [(v[0], v[1], v[2]), (v[0], v[2], v[3])]


def cuboid():
    h = 0.5
    planes = [
        [(-h, -h, -h), (-h, -h, h), (-h, h, h), (-h, h, -h)],
        [(h, -h, -h), (h, h, -h), (h, h, h), (h, -h, h)],
        [(-h, -h, -h), (h, -h, -h), (h, -h, h), (-h, -h, h)],
        [(-h, h, -h), (-h, h, h), (h, h, h), (h, h, -h)],
        [(-h, -h, -h), (-h, h, -h), (h, h, -h), (h, -h, -h)],
        [(-h, -h, h), (h, -h, h), (h, h, h), (-h, h, h)],
    ]
    return [t for p in planes for t in quad_pair(p)]


def f32(x):
    import struct
    return struct.unpack("f", struct.pack("f", x))[0]


def barrel():
    n, r = 20, 0.5
    tris = []
    v = [None, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), None]
    for i in range(n + 1):
        v[3] = v[2]
        v[0] = v[1]
        a = f32(2 * math.pi / n * i)
        x, z = f32(r * math.cos(a)), f32(r * math.sin(a))
        v[2] = (x, -0.5, z)
        v[1] = (x, 0.5, z)
        if i:
            tris += [(v[0], v[1], v[2]), (v[0], v[2], v[3])]
            # BarrelEntity::addBaseTriangles
            for j in (0, 2):
                t = [None, None, None]
                for k in range(j, j + 2):
                    t[k - j] = v[2 * j + 1 - k]
                    t[k + 1 - j] = (0.0, v[k][1], 0.0)
                tris.append(tuple(t))
    return tris


def globe():
    n, r = 20, 0.5
    tris = []
    last = [None] * (n + 3)
    this = (0.0, 0.0, 0.0)
    for j in range(n // 2 + 1):
        a = f32(2 * math.pi / n * j)
        x0, z0 = f32(r * math.cos(a)), f32(r * math.sin(a))
        for i in range(n + 3):
            b = f32(2 * math.pi / n * i)
            now = (f32(z0 * math.cos(b)), x0, f32(z0 * math.sin(b)))
            if j == 0:
                last[i] = (0.0, r, 0.0)
            elif i == 0:
                this = now
            else:
                v = [now, this, last[i - 1], last[i]]
                if j == n // 2:
                    v[0] = (0.0, v[0][1], 0.0)
                    v[1] = (0.0, v[1][1], 0.0)
                if i != n + 2 and i != 1:
                    if v[0] != v[1]:
                        tris.append((v[0], v[1], v[2]))
                    if v[2] != v[3]:
                        tris.append((v[0], v[2], v[3]))
                last[i - 1] = this
                this = now
    return tris


def teapot(rrv: Path):
    src = read_rrv(rrv, "src/TeapotEntityDef.cpp")
    vpart = src[src.index("teapot_v["):src.index("teapot_t[")]
    tpart = src[src.index("teapot_t["):]
    num = r"(-?[0-9.]+(?:[eE][-+]?[0-9]+)?)"
    verts = [tuple(float(c) for c in m) for m in re.findall(rf"Vertex\({num},\s*{num},\s*{num}\)", vpart)]
    faces = [tuple(int(c) for c in m) for m in re.findall(r"\{\s*(\d+)\s*,\s*(\d+)\s*,\s*(\d+)\s*\}", tpart)]
    assert len(verts) == 1976 and len(faces) == 3752, (len(verts), len(faces))
    tris = []
    for f in faces:
        t = []
        for k in range(3):
            x, y, z = verts[f[2 - k]]
            t.append((x, z, y))
        tris.append(tuple(t))
    return tris


def triangleset(node):
    def vert(e):
        return tuple(float(e.get(a, "0")) for a in ("x", "y", "z"))
    tris, t, swap, count = [], None, False, 0
    for child in node:
        if child.tag == "triangle":
            vs = [vert(v) for v in child.findall("vertex")[:3]]
            t = list(vs)
            swap = False
        elif child.tag == "trianglenext":
            if count >= 1:
                lv = vert(child.find("vertex"))
                swap = not swap
                if swap:
                    t[0], t[1] = t[1], lv
                else:
                    t[0], t[2] = t[2], lv
        else:
            continue
        count += 1
        tris.append(tuple(t))
    return tris


# ---------------------------------------------------------------- scene

def colour(node, key):
    s = node.get(key)
    if s is None:
        return (0.0, 0.0, 0.0)
    return tuple(float(c) for c in s.split(","))


def vec(node, angle=False):
    return tuple(float(node.get(k, "0")) for k in ("dx", "dy", "dz"))


def normal(t):
    a, b, c = t
    u = [b[i] - a[i] for i in range(3)]
    v = [c[i] - a[i] for i in range(3)]
    return (u[1] * v[2] - v[1] * u[2], u[2] * v[0] - v[2] * u[0], u[0] * v[1] - v[0] * u[1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rrv", type=Path, default=Path("/work/.mirror/kdudka+rrv/repo"))
    ap.add_argument("--xml", default="scene/room3.xml")
    ap.add_argument("--out", type=Path, required=True, help="folder for scene.toml and meshes/")
    ap.add_argument("--albedo-scale", type=float, default=1.0)
    ap.add_argument("--eye", default="-9,2,9.5")
    ap.add_argument("--look-at", default="-1,-4,-4")
    ap.add_argument("--fov", type=float, default=70)
    ap.add_argument("--resolution", default="320x240")
    args = ap.parse_args()

    text = read_rrv(args.rrv, args.xml)
    root = ET.fromstring(text.split("?>", 1)[-1] if text.startswith("<?xml") else text)
    defs = {d.get("name"): d for d in root.find("head").findall("objectdef")}
    teapot_tris = None
    shapes = {"cuboid": cuboid(), "barrel": barrel(), "globe": globe()}

    placed = []  # (name, material key, triangles in world space)
    counters = {}

    def walk(node, m):
        nonlocal teapot_tris
        for child in node:
            if child.tag == "object":
                name = child.get("name")
                for prim in defs[name]:
                    if prim.tag == "teapot":
                        if teapot_tris is None:
                            teapot_tris = teapot(args.rrv)
                        local = teapot_tris
                    elif prim.tag == "triangleset":
                        local = triangleset(prim)
                    else:
                        local = shapes[prim.tag]
                    # a triangle of a triangleset may carry its own colours; room3's do not
                    refl = colour(prim, "reflectivity")
                    emis = colour(prim, "emission")
                    k = counters.get(name, 0)
                    counters[name] = k + 1
                    world = [tuple(apply(m, v) for v in t) for t in local]
                    placed.append((f"{name}{k}" if len(defs[name]) == 1 else f"{name}{k}-{prim.tag}",
                                   (refl, emis), world))
            elif child.tag == "translate":
                walk(child, op_translate(m, vec(child)))
            elif child.tag == "scale":
                walk(child, op_scale(m, vec(child)))
            elif child.tag == "rotate":
                walk(child, op_rotate(m, float(child.get("angle", "0")), vec(child)))
            elif child.tag == "shear":
                walk(child, m)  # rrv: "TODO: Implement" (identity)

    walk(root.find("body"), identity())

    out = args.out
    (out / "meshes").mkdir(parents=True, exist_ok=True)
    materials = {}
    lo = [min(v[i] for _, _, w in placed for t in w for v in t) for i in range(3)]
    hi = [max(v[i] for _, _, w in placed for t in w for v in t) for i in range(3)]
    centre = [(lo[i] + hi[i]) / 2 for i in range(3)]
    objects = []
    total = 0
    for name, (refl, emis), world in placed:
        key = (refl, emis)
        if key not in materials:
            materials[key] = f"m{len(materials)}"
        # orientation report: mean of normal . (centroid - object centre), area weighted
        oc = [sum(v[i] for t in world for v in t) / (3 * len(world)) for i in range(3)]
        outward = 0.0
        for t in world:
            nrm = normal(t)
            cen = [sum(v[i] for v in t) / 3 for i in range(3)]
            outward += sum(nrm[i] * (cen[i] - oc[i]) for i in range(3))
        room_in = sum(normal(t)[i] * (centre[i] - t[0][i]) for t in world for i in range(3))
        with open(out / "meshes" / f"{name}.obj", "w") as f:
            f.write(f"# {name}: from rrv {args.xml} (GPL-3.0-or-later), converted by rrv_room.py\n")
            for t in world:
                for v in t:
                    f.write("v %.7g %.7g %.7g\n" % v)
            for i in range(len(world)):
                f.write(f"f {3 * i + 1} {3 * i + 2} {3 * i + 3}\n")
        total += len(world)
        objects.append((name, materials[key], len(world), outward, room_in))

    w, h = (int(c) for c in args.resolution.split("x"))
    lines = [f"# rrv {args.xml} converted by scripts/bench/real_scenes/rrv_room.py"
             f" (albedo scale {args.albedo_scale}); {total} triangles", "version = 1", "",
             "[camera]", f"eye = [{args.eye}]", f"look_at = [{args.look_at}]",
             f"fov = {args.fov:g}", f"resolution = [{w}, {h}]", "", "[materials]"]
    for (refl, emis), mname in materials.items():
        r = [min(0.99, c * args.albedo_scale) for c in refl]
        entry = f"reflectance = [{', '.join('%.6g' % c for c in r)}]"
        if any(emis):
            entry += f", emission = [{', '.join('%.6g' % c for c in emis)}]"
        lines.append(f"{mname} = {{ {entry} }}  # rrv reflectivity {refl}, emission {emis}")
    for name, mname, n, outward, room_in in objects:
        lines += ["", "[[objects]]", f'name = "{name}"', 'type = "mesh"', f'material = "{mname}"',
                  f'file = "meshes/{name}.obj"']
        print(f"{name:28s} {n:5d} triangles  material {mname}  "
              f"{'outward' if outward > 0 else 'inward '} (to the room's centre: {'front' if room_in > 0 else 'back'})")
    (out / "scene.toml").write_text("\n".join(lines) + "\n")
    print(f"{len(objects)} objects, {total} triangles, bounds {lo} .. {hi}; wrote {out / 'scene.toml'}")


if __name__ == "__main__":
    main()
