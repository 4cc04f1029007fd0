#!/usr/bin/env python3
"""Builds the FlightHelmet-in-a-room and Sponza scene files of issue 20 from the glTF models.

    python3 make_scenes.py helmet --gltf /work/real/models/FlightHelmet/FlightHelmet.gltf \\
        --out /work/real/scenes/helmet [--parts 0,1,2,3,4,5] [--materials plain|file] [--name NAME]
    python3 make_scenes.py sponza --gltf /work/real/models/Sponza/Sponza.gltf \\
        --out /work/real/scenes/sponza [--materials plain|file]

helmet: FlightHelmet (Khronos glTF-Sample-Models, CC0; 6 nodes, 94,722 triangles) standing on
the floor of a white room (2 x 2 x 2 m, walls rho = 0.8, inward box) lit by a 0.6 x 0.6 m
ceiling light (emission 20, facing down, 1 cm below the ceiling). Each glTF node becomes its
own mesh object: with --materials plain (the default) every part is written as an OBJ file
(meshes/<node>.obj, node transforms applied) with one plain material (rho = 0.7); with
--materials file each part is a one-node copy of the glTF (meshes/<node>.gltf, beside a link
to the .bin) whose own materials are used (`materials = "file"`); textures the download lacks
are dropped from the copy, leaving the material's factor. --parts picks nodes by index
(0 Hose, 1 RubberWood, 2 GlassPlastic, 3 MetalParts, 4 LeatherParts, 5 Lenses). The scene
writes <out>/<name>.toml (name: helmet-<parts>) so that many part sets share one meshes/.

sponza: the Sponza atrium (Khronos glTF-Sample-Models 2.0/Sponza, 103 primitives, 262,267
triangles, node scale 0.008, so metres) as one mesh object of the glTF (its primitives are
parts), with a sky light under the open roof: a one-sided emitting rectangle (emission 10,
rho = 0) facing down, just above the model's highest point, covering its whole footprint;
light reaches the inside only through the roof opening. --materials plain gives every face
rho = 0.65; --materials file uses the model's (base colour factor x texture mean).
The camera stands in the atrium looking along its length.
"""
import argparse
import json
import os
import struct
from pathlib import Path

COMP = {5120: ("b", 1), 5121: ("B", 1), 5122: ("h", 2), 5123: ("H", 2), 5125: ("I", 4), 5126: ("f", 4)}
NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def read_accessor(g, binary, index):
    a = g["accessors"][index]
    view = g["bufferViews"][a["bufferView"]]
    fmt, size = COMP[a["componentType"]]
    n = NCOMP[a["type"]]
    stride = view.get("byteStride", size * n)
    base = view.get("byteOffset", 0) + a.get("byteOffset", 0)
    out = []
    for i in range(a["count"]):
        vals = struct.unpack_from("<" + fmt * n, binary, base + i * stride)
        out.append(vals if n > 1 else vals[0])
    return out


def mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def node_matrix(n):
    if "matrix" in n:
        m = n["matrix"]
        return [[m[c * 4 + r] for c in range(4)] for r in range(4)]
    t = n.get("translation", [0, 0, 0])
    q = n.get("rotation", [0, 0, 0, 1])
    s = n.get("scale", [1, 1, 1])
    x, y, z, w = q
    r = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    return [[r[i][0] * s[0], r[i][1] * s[1], r[i][2] * s[2], t[i]] for i in range(3)] + [[0, 0, 0, 1]]


def det3(m):
    return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))


def world_nodes(g):
    """(node index, world matrix) for the default scene's nodes that have a mesh."""
    out = []
    ident = [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]

    def walk(i, parent):
        m = mat_mul(parent, node_matrix(g["nodes"][i]))
        if "mesh" in g["nodes"][i]:
            out.append((i, m))
        for c in g["nodes"][i].get("children", []):
            walk(c, m)
    for i in g["scenes"][g.get("scene", 0)]["nodes"]:
        walk(i, ident)
    return out


def write_obj(g, binary, node, m, path):
    mesh = g["meshes"][g["nodes"][node]["mesh"]]
    flip = det3(m) < 0
    lines = [f"# node {node} `{g['nodes'][node].get('name', '')}` of the glTF, world coordinates"]
    base = 1
    ntri = 0
    for p in mesh["primitives"]:
        assert p.get("mode", 4) == 4, "only triangle lists"
        pos = read_accessor(g, binary, p["attributes"]["POSITION"])
        idx = read_accessor(g, binary, p["indices"]) if "indices" in p else list(range(len(pos)))
        for v in pos:
            w = [sum(m[r][c] * (list(v) + [1.0])[c] for c in range(4)) for r in range(3)]
            lines.append("v %.7g %.7g %.7g" % tuple(w))
        for t in range(0, len(idx) - 2, 3):
            a, b, c = idx[t] + base, idx[t + 1] + base, idx[t + 2] + base
            lines.append(f"f {a} {c} {b}" if flip else f"f {a} {b} {c}")
            ntri += 1
        base += len(pos)
    path.write_text("\n".join(lines) + "\n")
    return ntri


def bounds(g, nodes):
    lo, hi = [1e30] * 3, [-1e30] * 3
    for i, m in nodes:
        for p in g["meshes"][g["nodes"][i]["mesh"]]["primitives"]:
            a = g["accessors"][p["attributes"]["POSITION"]]
            for cx in (a["min"][0], a["max"][0]):
                for cy in (a["min"][1], a["max"][1]):
                    for cz in (a["min"][2], a["max"][2]):
                        w = [sum(m[r][c] * [cx, cy, cz, 1.0][c] for c in range(4)) for r in range(3)]
                        lo = [min(x, y) for x, y in zip(lo, w)]
                        hi = [max(x, y) for x, y in zip(hi, w)]
    return lo, hi


def helmet(args):
    gltf = Path(args.gltf).resolve()
    g = json.loads(gltf.read_text())
    binary = (gltf.parent / g["buffers"][0]["uri"]).read_bytes()
    nodes = world_nodes(g)
    parts = [int(p) for p in args.parts.split(",")] if args.parts else [i for i, _ in nodes]
    out = Path(args.out)
    (out / "meshes").mkdir(parents=True, exist_ok=True)
    name = args.name or ("helmet-" + "".join(str(p) for p in parts) + ("-file" if args.materials == "file" else ""))
    lines = [f"# FlightHelmet (Khronos glTF-Sample-Models, CC0) in a white room; parts {parts}; "
             f"written by scripts/bench/real_scenes/make_scenes.py", "version = 1", "",
             "[camera]", "eye = [0.35, 0.7, 0.9]", "look_at = [0, 0.36, 0]", "fov = 45",
             "resolution = [320, 240]", "", "[materials]",
             "wall = { reflectance = 0.8 }", "light = { reflectance = 0, emission = 20 }",
             "helmet = { reflectance = 0.7 }", "",
             "[[objects]]", 'name = "room"', 'type = "box"', 'material = "wall"',
             "min = [-1, 0, -1]", "max = [1, 2, 1]", "inward = true", "",
             "# the ceiling light, facing down (counter-clockwise seen from below)",
             "[[objects]]", 'name = "light"', 'type = "polygon"', 'material = "light"',
             "vertices = [[-0.3, 1.99, -0.3], [0.3, 1.99, -0.3], [0.3, 1.99, 0.3], [-0.3, 1.99, 0.3]]"]
    total = 0
    for i, m in nodes:
        if i not in parts:
            continue
        nname = g["nodes"][i].get("name", f"node{i}")
        if args.materials == "plain":
            f = out / "meshes" / f"{nname}.obj"
            if not f.exists():
                write_obj(g, binary, i, m, f)
            rel = f"meshes/{nname}.obj"
            extra = []
        else:
            one = json.loads(json.dumps(g))
            one["scenes"] = [{"nodes": [i]}]
            one["scene"] = 0
            one["buffers"][0]["uri"] = os.path.relpath(gltf.parent / g["buffers"][0]["uri"], out / "meshes")
            dropped = []
            for im in one.get("images", []):
                src = gltf.parent / im["uri"]
                if src.exists():
                    im["uri"] = os.path.relpath(src, out / "meshes")
                else:
                    dropped.append(im["uri"])
            missing = {k for k, im in enumerate(one.get("images", [])) if im["uri"] in dropped}
            bad_tex = {k for k, t in enumerate(one.get("textures", [])) if t.get("source") in missing}
            for mat in one.get("materials", []):
                pbr = mat.get("pbrMetallicRoughness", {})
                for key in ("baseColorTexture", "metallicRoughnessTexture"):
                    if key in pbr and pbr[key]["index"] in bad_tex:
                        del pbr[key]
                for key in ("normalTexture", "occlusionTexture", "emissiveTexture"):
                    if key in mat and mat[key]["index"] in bad_tex:
                        del mat[key]
            if dropped and i == parts[0]:
                print(f"textures absent, dropped from the copies: {', '.join(sorted(set(dropped)))}")
            f = out / "meshes" / f"{nname}.gltf"
            f.write_text(json.dumps(one))
            rel = f"meshes/{nname}.gltf"
            extra = ['materials = "file"']
        mesh = g["meshes"][g["nodes"][i]["mesh"]]
        ntri = sum(g["accessors"][p["indices"]]["count"] // 3 for p in mesh["primitives"])
        total += ntri
        lines += ["", "[[objects]]", f'name = "{nname}"', 'type = "mesh"', 'material = "helmet"',
                  f'file = "{rel}"'] + extra
    lines[0] += f"; {total} helmet triangles"
    path = out / f"{name}.toml"
    path.write_text("\n".join(lines) + "\n")
    print(f"wrote {path}: parts {parts}, {total} triangles")


def sponza(args):
    gltf = Path(args.gltf).resolve()
    g = json.loads(gltf.read_text())
    nodes = world_nodes(g)
    lo, hi = bounds(g, nodes)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ntri = sum(g["accessors"][p["indices"]]["count"] // 3 for i, _ in nodes
               for p in g["meshes"][g["nodes"][i]["mesh"]]["primitives"])
    y = hi[1] + 0.05
    x0, x1, z0, z1 = lo[0] - 0.1, hi[0] + 0.1, lo[2] - 0.1, hi[2] + 0.1
    cx = (lo[0] + hi[0]) / 2
    cz = (lo[2] + hi[2]) / 2
    rel = os.path.relpath(gltf, out)
    mat = "stone = { reflectance = 0.65 }" if args.materials == "plain" else "stone = { reflectance = 0.5 }"
    lines = [f"# Sponza (Khronos glTF-Sample-Models 2.0/Sponza), {ntri} triangles, sky light under the open roof;"
             f" written by scripts/bench/real_scenes/make_scenes.py", "version = 1", "",
             "[camera]", f"eye = [{hi[0] * 0.625:.3f}, 1.6, {cz:.3f}]", f"look_at = [{lo[0] * 0.33:.3f}, 4.5, {cz:.3f}]",
             "fov = 60", "resolution = [320, 240]", "", "[materials]", mat,
             "sky = { reflectance = 0, emission = 10 }", "",
             "[[objects]]", 'name = "sponza"', 'type = "mesh"', 'material = "stone"', f'file = "{rel}"']
    if args.materials == "file":
        lines.append('materials = "file"')
    lines += ["", f"# the sky: one-sided, facing down (counter-clockwise seen from below), at y = {y:.3f}",
              "[[objects]]", 'name = "sky"', 'type = "polygon"', 'material = "sky"',
              f"vertices = [[{x0:.3f}, {y:.3f}, {z0:.3f}], [{x1:.3f}, {y:.3f}, {z0:.3f}], "
              f"[{x1:.3f}, {y:.3f}, {z1:.3f}], [{x0:.3f}, {y:.3f}, {z1:.3f}]]"]
    name = args.name or f"sponza-{args.materials}"
    path = out / f"{name}.toml"
    path.write_text("\n".join(lines) + "\n")
    print(f"wrote {path}: {ntri} triangles, bounds {[round(v, 3) for v in lo]} .. {[round(v, 3) for v in hi]}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    h = sub.add_parser("helmet")
    h.add_argument("--gltf", required=True)
    h.add_argument("--out", required=True)
    h.add_argument("--parts", default=None)
    h.add_argument("--materials", choices=["plain", "file"], default="plain")
    h.add_argument("--name", default=None)
    s = sub.add_parser("sponza")
    s.add_argument("--gltf", required=True)
    s.add_argument("--out", required=True)
    s.add_argument("--materials", choices=["plain", "file"], default="plain")
    s.add_argument("--name", default=None)
    args = ap.parse_args()
    helmet(args) if args.what == "helmet" else sponza(args)


if __name__ == "__main__":
    main()
