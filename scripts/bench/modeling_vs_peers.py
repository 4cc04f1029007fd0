#!/usr/bin/env python3
"""Side by side: implicit meshing against scikit-image's marching_cubes on the same 360³ sphere
grid, and CSG against manifold3d (the C++ Manifold library) on the same two icospheres of
81,920 triangles each (written to .npy files by the Rust side, read by both).

Setup:  python3 -m venv scripts/bench/.venv-modeling
        scripts/bench/.venv-modeling/bin/pip install numpy scikit-image manifold3d
Run:    cargo build --release -p radiosity --example bench_modeling
        scripts/bench/.venv-modeling/bin/python scripts/bench/modeling_vs_peers.py [RUNS]
Prints medians of RUNS runs (default 5) and the ratios as a Markdown table.
"""
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
BIN = ROOT / "target" / "release" / "examples" / "bench_modeling"


def median_time(runs, f):
    times, out = [], None
    for _ in range(runs):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return float(np.median(times)), out


def ours(*args):
    out = subprocess.run([str(BIN), *map(str, args)], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def skimage_sphere(points, runs):
    from skimage.measure import marching_cubes

    # the same grid as the Rust side: |p| − 0.75 at points³ samples of [−1, 1]³, float64
    def sample():
        x = np.linspace(-1.0, 1.0, points)
        X, Y, Z = np.meshgrid(x, x, x, indexing="ij", sparse=True)
        return np.sqrt(X * X + Y * Y + Z * Z) - 0.75

    sample_t, vol = median_time(runs, sample)
    h = 2.0 / (points - 1)
    t, (verts, faces, _, _) = median_time(runs, lambda: marching_cubes(vol, level=0.0, spacing=(h, h, h)))
    return t, len(faces), len(verts), sample_t


def manifold3d_csg(folder, runs):
    import manifold3d as m3

    def load(name):
        pos = np.load(folder / f"{name}_pos.npy")
        tri = np.load(folder / f"{name}_tri.npy").astype(np.uint64)
        return pos, tri

    a, b = load("a"), load("b")
    out = {}
    for name, op in [("union", m3.OpType.Add), ("difference", m3.OpType.Subtract), ("intersection", m3.OpType.Intersect)]:
        # end to end, as on the Rust side: import both meshes (f64), the Boolean, export (f64)
        def run():
            ma = m3.Manifold(m3.Mesh64(vert_properties=a[0], tri_verts=a[1]))
            mb = m3.Manifold(m3.Mesh64(vert_properties=b[0], tri_verts=b[1]))
            r = m3.Manifold.batch_boolean([ma, mb], op)
            mesh = r.to_mesh64()
            return r, mesh

        t, (r, mesh) = median_time(runs, run)
        out[name] = {"s": t, "triangles": len(mesh.tri_verts), "volume": r.volume()}
    return out


def main():
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    load = os.getloadavg()[0]
    rows = []

    # implicit meshing
    points = 360
    sk_t, sk_tris, _, sk_sample = skimage_sphere(points, runs)
    r = ours("implicit", points, runs)
    rows.append(
        f"| marching cubes, {points}³ grid (meshing only) | {r['mesh_samples_s']:.3f} s ({r['triangles']:,} tri) | "
        f"{sk_t:.3f} s ({sk_tris:,} tri) | {sk_t / r['mesh_samples_s']:.2f}× |"
    )
    rows.append(
        f"| … sampling the field too (ours: a `dyn Fn` per point; numpy: vectorized) | {r['mesh_function_s']:.3f} s | "
        f"{sk_t + sk_sample:.3f} s | {(sk_t + sk_sample) / r['mesh_function_s']:.2f}× |"
    )

    # CSG
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        subprocess.run([str(BIN), "export", folder], check=True)
        mine = ours("csg", folder, runs)
        peer = manifold3d_csg(folder, runs)
    for op in ["union", "difference", "intersection"]:
        a, b = mine[op], peer[op]
        rows.append(
            f"| CSG {op}, 2 × {mine['input_triangles'][0]:,} tri | {a['s']:.3f} s ({a['triangles']:,} tri, V {a['volume']:.5f}) | "
            f"{b['s']:.3f} s ({b['triangles']:,} tri, V {b['volume']:.5f}) | {b['s'] / a['s']:.2f}× |"
        )

    print(f"of our CSG times, checking both inputs (weld, closedness, volume) takes {mine['input_checks_s']:.3f} s")
    print(f"load average {load:.1f} at the start, {os.getloadavg()[0]:.1f} at the end; medians of {runs} runs; threads {r['threads']}")
    print("| measured | radiosity | peer (scikit-image / manifold3d) | peer time ÷ ours |")
    print("|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
