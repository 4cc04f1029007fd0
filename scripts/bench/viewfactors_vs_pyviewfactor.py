#!/usr/bin/env python3
"""Side by side: full view-factor matrix of an icosphere interior, obstruction off, by
`radiosity viewfactors` and by pyviewfactor 1.1.0, both judged against our exact
double-contour method on a random sample of pairs.

Setup:  python3 -m venv scripts/bench/.venv && scripts/bench/.venv/bin/pip install pyviewfactor==1.1.0 numpy
Run:    cargo build --release && scripts/bench/.venv/bin/python scripts/bench/viewfactors_vs_pyviewfactor.py [LEVELS...]
(levels 3 and 4: 1,280 and 5,120 faces). Prints a Markdown table.
"""
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
BIN = ROOT / "target" / "release" / "radiosity"
sys.path.insert(0, str(ROOT / "scripts"))
from icosphere import icosphere  # noqa: E402


def ours(obj, out, extra):
    t = time.perf_counter()
    subprocess.run([str(BIN), "viewfactors", str(obj), "-o", str(out), "--no-obstruction", "-q", *extra], check=True)
    return time.perf_counter() - t, np.load(out)


def pyvf(v, f):
    import pyvista as pv
    import pyviewfactor as pvf

    faces = np.hstack([[3, a, c, b] for a, b, c in f])  # inward, as in our OBJ
    mesh = pv.PolyData(np.array(v), faces)
    pvf.compute_viewfactor_matrix(pv.PolyData(np.array(v[:3]), np.array([3, 0, 1, 2])), skip_obstruction=True)  # JIT warm-up
    t = time.perf_counter()
    F = pvf.compute_viewfactor_matrix(mesh, skip_obstruction=True)
    return time.perf_counter() - t, F.T  # pyviewfactor's F[i, j] is F(j -> i)


def sample_error(F, exact, pairs):
    e = np.array([abs(F[i, j] - exact[i, j]) / exact[i, j] for i, j in pairs if exact[i, j] > 0])
    return np.median(e), np.percentile(e, 99), e.max()


def main():
    levels = [int(x) for x in sys.argv[1:]] or [3, 4]
    rng = np.random.default_rng(1)
    print("| faces | ours (s) | ours max rel. err | pyviewfactor (s) | pyviewfactor max rel. err | speed-up |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as d:
        for level in levels:
            v, f = icosphere(level)
            obj = Path(d) / f"ico{level}.obj"
            subprocess.run([sys.executable, str(ROOT / "scripts" / "icosphere.py"), str(level), str(obj)], check=True)
            _, exact = ours(obj, Path(d) / "exact.npy", ["--method", "exact"])
            t_ours, F_ours = ours(obj, Path(d) / "ours.npy", [])
            t_pvf, F_pvf = pyvf(v, f)
            n = len(f)
            pairs = [tuple(p) for p in rng.integers(0, n, size=(5000, 2)) if p[0] != p[1]]
            eo, ep = sample_error(F_ours, exact, pairs), sample_error(F_pvf, exact, pairs)
            print(f"| {n} | {t_ours:.3f} | {eo[2]:.1e} (median {eo[0]:.1e}) | {t_pvf:.2f} | {ep[2]:.1e} (median {ep[0]:.1e}) | {t_pvf / t_ours:.1f}× |")
    print(f"\nload average: {os.getloadavg()}")


if __name__ == "__main__":
    main()
