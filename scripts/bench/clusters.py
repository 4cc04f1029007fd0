#!/usr/bin/env python3
"""Clusters against root pairs: the same scene solved by hierarchical radiosity with
`hierarchical.clusters = true` and `false`, alternating, at the default tolerance (0.05).

Scenes: a room (4 x 3 x 5 m, rho 0.8) with a ceiling lamp, and on its floor either a ball of
S x 2S facets ("ball S") or a K x K field of small cubes ("cubes K"), at element size 1 m, so
that every facet is a root patch.

    python3 scripts/bench/clusters.py [--bin target/release/radiosity] [ball:32 ball:64 cubes:24 cubes:48]

Prints, per scene and setting, the roots, pairs examined, links and the links stage's seconds
(the last of `--repeat` runs; the counts repeat exactly).
"""
import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

HEAD = """[camera]
eye = [2, 1.5, 4.6]
look_at = [2, 1.2, 0]
fov = 60
resolution = [32, 24]
[materials]
wall = {{ reflectance = 0.8 }}
light = {{ reflectance = 0.8, emission = 10 }}
[meshing]
element_size = 1.0
[solver]
method = "hierarchical"
[hierarchical]
clusters = {clusters}
[[objects]]
name = "room"
type = "box"
material = "wall"
min = [0, 0, 0]
max = [4, 3, 5]
inward = true
[[objects]]
name = "lamp"
type = "polygon"
material = "light"
vertices = [[1.5, 2.99, 2], [2.5, 2.99, 2], [2.5, 2.99, 3], [1.5, 2.99, 3]]
"""


def scene(kind: str, n: int, clusters: bool) -> str:
    text = HEAD.format(clusters=str(clusters).lower())
    if kind == "ball":
        text += (
            '[[objects]]\nname = "ball"\ntype = "sphere"\nmaterial = "wall"\nradius = 0.6\n'
            f"segments = [{n}, {2 * n}]\ntransform = {{ translate = [2, 0.8, 2.5] }}\n"
        )
    else:
        s = 3.0 / n
        for i in range(n):
            for j in range(n):
                x, z = 0.5 + i * s, 1 + j * s
                text += (
                    f'[[objects]]\nname = "cube{i}_{j}"\ntype = "box"\nmaterial = "wall"\n'
                    f"min = [{x:.4f}, 0, {z:.4f}]\nmax = [{x + 0.6 * s:.4f}, {0.6 * s:.4f}, {z + 0.6 * s:.4f}]\n"
                )
    return text


def run(binary: str, path: Path) -> dict:
    out = subprocess.run([binary, "render", str(path), "-o", str(path.with_suffix(".png"))],
                         capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(out.stderr)
    err = out.stderr
    last = [l for l in err.splitlines() if l.startswith("hierarchical pass")][-1]
    pairs = int(re.search(r"so far (\d+) pairs", last).group(1))
    m = re.search(r"links\s+([\d.]+)s\s+(\d+) links, \d+ nodes \((\d+) roots\)", err)
    return {"seconds": float(m.group(1)), "links": int(m.group(2)), "roots": int(m.group(3)), "pairs": pairs}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default="target/release/radiosity")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("scenes", nargs="*", default=["ball:32", "ball:64", "cubes:24", "cubes:48"])
    args = ap.parse_args()
    print("| scene | roots | clusters | pairs examined | links | links stage (s) |")
    print("|---|---:|---|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as d:
        for spec in args.scenes:
            kind, n = spec.split(":")
            for _ in range(args.repeat):
                rows = {}
                for clusters in (True, False):
                    p = Path(d) / f"{kind}{n}-{clusters}.toml"
                    p.write_text(scene(kind, int(n), clusters))
                    rows[clusters] = run(args.bin, p)
            for clusters in (True, False):
                r = rows[clusters]
                print(f"| {kind} {n} | {r['roots']} | {str(clusters).lower()} | {r['pairs']:,} | {r['links']:,} | {r['seconds']:.1f} |")


if __name__ == "__main__":
    main()
