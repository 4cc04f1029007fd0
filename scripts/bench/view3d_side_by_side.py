#!/usr/bin/env python3
"""View3D and `radiosity viewfactors` side by side on one furnished room (.vs3).

Builds View3D 4.0 from its source with the system C compiler into target/view3d/ (the source:
--view3d-src, else a clone of https://github.com/jasondegraw/View3D into target/view3d/src),
generates a closed room with furniture as a .vs3 file of about --facets facets (walls, floor and
ceiling cut into square cells; tables and cabinets as boxes standing 1 cm off the floor, every
face radiating, encl=1), then runs both programs on it alternately (--repeats each), and
compares both matrices, read from the same View3D output format, with a fine reference (ours
at --reference-quadrature). Prints the median times, their ratio, and each program's largest and
RMS difference from the reference.

    python3 scripts/bench/view3d_side_by_side.py --facets 5000 --repeats 3 --quadrature 1.2 --reference-quadrature 3

Only the Python standard library; the radiosity binary is target/release/radiosity (built with
`cargo build --release -p radiosity-cli` if missing).
"""

import argparse
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
WORK = ROOT / "target" / "view3d"


def build_view3d(src: Path | None) -> Path:
    exe = WORK / "View3D"
    if exe.exists():
        return exe
    WORK.mkdir(parents=True, exist_ok=True)
    if src is None:
        src = WORK / "src"
        if not src.exists():
            subprocess.run(["git", "clone", "--depth", "1", "https://github.com/jasondegraw/View3D", str(src)], check=True)
    c_files = sorted(str(p) for p in (src / "src").glob("*.c") if p.name != "viewht.c")
    cc = os.environ.get("CC", "cc")
    subprocess.run([cc, "-O2", "-w", "-o", str(exe), *c_files, "-lm"], check=True)
    return exe


def build_ours() -> Path:
    exe = ROOT / "target" / "release" / "radiosity"
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release", "-p", "radiosity-cli"], cwd=ROOT, check=True)
    return exe


class Vs3:
    """A .vs3 file being written: vertices and quads."""

    def __init__(self):
        self.vertices = []
        self.surfaces = []

    def rect(self, origin, u, v, cell, name):
        """A rectangle origin + [0,1]u + [0,1]v cut into cells, facing u × v."""
        nu = max(1, math.ceil(math.dist((0, 0, 0), u) / cell))
        nv = max(1, math.ceil(math.dist((0, 0, 0), v) / cell))
        point = lambda i, j: tuple(origin[k] + u[k] * i / nu + v[k] * j / nv for k in range(3))
        for i in range(nu):
            for j in range(nv):
                first = len(self.vertices) + 1
                self.vertices += [point(i, j), point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)]
                self.surfaces.append((first, first + 1, first + 2, first + 3, f"{name}-{i}-{j}"))

    def box(self, lo, hi, cell, name, inward=False):
        """The six faces of a box, facing out (or in)."""
        size = [hi[k] - lo[k] for k in range(3)]
        for a in range(3):
            b, c = (a + 1) % 3, (a + 2) % 3
            for s in (-1, 1):
                outward = s if not inward else -s
                origin = list(lo)
                if s > 0:
                    origin[a] = hi[a]
                eb = [0.0] * 3
                ec = [0.0] * 3
                eb[b] = size[b]
                ec[c] = size[c]
                u, v = (eb, ec) if outward > 0 else (ec, eb)
                self.rect(origin, u, v, cell, f"{name}{'xyz'[a]}{'-+'[s > 0]}")

    def text(self, title):
        lines = [f"T {title}", "C encl=1", "F 3"]
        lines += [f"V {k + 1} {x:.6g} {y:.6g} {z:.6g}" for k, (x, y, z) in enumerate(self.vertices)]
        lines += [f"S {k + 1} {a} {b} {c} {d} 0 0 0.9 {n}" for k, (a, b, c, d, n) in enumerate(self.surfaces)]
        return "\n".join(lines + ["End of data", ""])


def furnished_room(facets: int) -> Vs3:
    """A 6 × 4 × 3 m room, four tables and two cabinets, about `facets` quads."""
    room = ((0, 0, 0), (6, 4, 3))
    tables = [((0.6 + 2.6 * i, 0.5 + 2.0 * j, 0.72), (2.2 + 2.6 * i, 1.3 + 2.0 * j, 0.76)) for i in range(2) for j in range(2)]
    cabinets = [((5.3, 0.2, 0.01), (5.8, 1.2, 1.8)), ((0.2, 3.4, 0.01), (1.4, 3.9, 1.8))]
    boxes = tables + cabinets
    area = lambda lo, hi: 2 * sum((hi[a] - lo[a]) * (hi[(a + 1) % 3] - lo[(a + 1) % 3]) for a in range(3))
    total = area(*room) + sum(area(*b) for b in boxes)
    cell = math.sqrt(total / facets)
    vs3 = Vs3()
    vs3.box(*room, cell, "room", inward=True)
    for k, b in enumerate(boxes):
        vs3.box(*b, cell, f"f{k}")
    return vs3


def read_view3d_output(path: Path):
    lines = path.read_text().split("\n")
    n = int(lines[0].split()[5])
    return [[float(x) for x in lines[2 + i].split()] for i in range(n)]


def compare(a, ref):
    diffs = [abs(x - y) for ra, rr in zip(a, ref) for x, y in zip(ra, rr)]
    return max(diffs), math.sqrt(sum(d * d for d in diffs) / len(diffs))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--facets", type=int, default=5000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--quadrature", type=float, default=3.0, help="ours: radiosity viewfactors --quadrature (3, the default: within 1e-4)")
    p.add_argument("--reference-quadrature", type=float, default=8.0)
    p.add_argument("--view3d-src", type=Path)
    a = p.parse_args()
    view3d, ours = build_view3d(a.view3d_src), build_ours()
    out = WORK / f"room-{a.facets}"
    out.mkdir(parents=True, exist_ok=True)
    vs3 = furnished_room(a.facets)
    room = out / "room.vs3"
    room.write_text(vs3.text(f"a furnished room of {len(vs3.surfaces)} facets"))
    print(f"{room}: {len(vs3.surfaces)} facets", file=sys.stderr)
    runs = {
        "View3D 4.0": [str(view3d), str(room), str(out / "view3d.out")],
        "radiosity": [str(ours), "viewfactors", str(room), "-o", str(out / "ours.out"), "--format", "view3d", "-q", "--quadrature", str(a.quadrature)],
    }
    times = {k: [] for k in runs}
    for r in range(a.repeats):
        for name, cmd in (runs.items() if r % 2 == 0 else reversed(runs.items())):
            t = time.perf_counter()
            subprocess.run(cmd, cwd=out, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            times[name].append(time.perf_counter() - t)
            print(f"  {name}: {times[name][-1]:.2f} s", file=sys.stderr)
    ref_cmd = runs["radiosity"][:4] + [str(out / "reference.out"), "--format", "view3d", "-q", "--quadrature", str(a.reference_quadrature)]
    t = time.perf_counter()
    subprocess.run(ref_cmd, cwd=out, check=True)
    print(f"  reference (--quadrature {a.reference_quadrature}): {time.perf_counter() - t:.1f} s", file=sys.stderr)
    ref = read_view3d_output(out / "reference.out")
    print(f"| program | median time (s), {a.repeats} runs | largest |F − F_ref| | RMS |F − F_ref| |")
    print("|---|---|---|---|")
    for name, file in (("View3D 4.0", "view3d.out"), ("radiosity", "ours.out")):
        worst, rms = compare(read_view3d_output(out / file), ref)
        print(f"| {name} | {statistics.median(times[name]):.2f} | {worst:.2e} | {rms:.2e} |")
    ratio = statistics.median(times["View3D 4.0"]) / statistics.median(times["radiosity"])
    print(f"\nradiosity is {ratio:.1f}× faster (medians); reference: radiosity --quadrature {a.reference_quadrature}")
    print(f"threads: {os.cpu_count()} available to radiosity; View3D runs on one")


if __name__ == "__main__":
    main()
