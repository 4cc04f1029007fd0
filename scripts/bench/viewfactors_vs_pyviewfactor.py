#!/usr/bin/env python3
"""Side by side: full view-factor matrix of an icosphere interior, obstruction off, by
`radiosity viewfactors` and by pyviewfactor 1.1.0, both judged against our exact
double-contour method on a random sample of pairs.

Setup:  python3 -m venv scripts/bench/.venv && scripts/bench/.venv/bin/pip install pyviewfactor==1.1.0 numpy
Run:    cargo build --release && scripts/bench/.venv/bin/python scripts/bench/viewfactors_vs_pyviewfactor.py [LEVELS...] [--reps N] [--also BIN]
(levels 3 and 4: 1,280 and 5,120 faces). Each repetition runs ours, then pyviewfactor, back to
back; the table gives medians over the repetitions (and the load average before and after).
--also BIN times another build of ours in the same repetitions (e.g. an older commit's binary).
Prints a Markdown table.
"""
import argparse
import os
import statistics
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


def ours(obj, out, extra, binary=BIN):
    t = time.perf_counter()
    subprocess.run([str(binary), "viewfactors", str(obj), "-o", str(out), "--no-obstruction", "-q", *extra], check=True)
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
    ap = argparse.ArgumentParser()
    ap.add_argument("levels", nargs="*", type=int, default=[3, 4])
    ap.add_argument("--reps", type=int, default=1, help="repetitions (medians are reported)")
    ap.add_argument("--also", type=Path, help="another radiosity binary, timed in the same repetitions")
    args = ap.parse_args()
    rng = np.random.default_rng(1)
    also = f" | {args.also.name} (s) | speed-up of {args.also.name}" if args.also else ""
    print(f"| faces | ours (s) | ours max rel. err | pyviewfactor (s) | pyviewfactor max rel. err | speed-up{also} | load before → after |")
    print("|---|---|---|---|---|---|" + ("---|---|" if args.also else "") + "---|")
    with tempfile.TemporaryDirectory() as d:
        for level in args.levels:
            v, f = icosphere(level)
            obj = Path(d) / f"ico{level}.obj"
            subprocess.run([sys.executable, str(ROOT / "scripts" / "icosphere.py"), str(level), str(obj)], check=True)
            _, exact = ours(obj, Path(d) / "exact.npy", ["--method", "exact"])
            load0 = os.getloadavg()[0]
            times_ours, times_pvf, times_also = [], [], []
            for rep in range(args.reps):
                t_ours, F_ours = ours(obj, Path(d) / "ours.npy", [])
                if args.also:
                    t_also, F_also = ours(obj, Path(d) / "also.npy", [], args.also)
                    times_also.append(t_also)
                t_pvf, F_pvf = pyvf(v, f)
                times_ours.append(t_ours)
                times_pvf.append(t_pvf)
                extra = f", {args.also.name} {t_also:.3f} s" if args.also else ""
                print(f"<!-- {len(f)} faces, rep {rep + 1}: ours {t_ours:.3f} s{extra}, pyviewfactor {t_pvf:.2f} s, load {os.getloadavg()[0]:.2f} -->")
            load1 = os.getloadavg()[0]
            t_ours, t_pvf = statistics.median(times_ours), statistics.median(times_pvf)
            n = len(f)
            pairs = [tuple(p) for p in rng.integers(0, n, size=(5000, 2)) if p[0] != p[1]]
            eo, ep = sample_error(F_ours, exact, pairs), sample_error(F_pvf, exact, pairs)
            extra = ""
            if args.also:
                t_also = statistics.median(times_also)
                ea = sample_error(F_also, exact, pairs)
                extra = f" | {t_also:.3f} (max rel. err {ea[2]:.1e}) | {t_pvf / t_also:.1f}×"
            print(f"| {n} | {t_ours:.3f} | {eo[2]:.1e} (median {eo[0]:.1e}) | {t_pvf:.2f} | {ep[2]:.1e} (median {ep[0]:.1e}) | {t_pvf / t_ours:.1f}×{extra} | {load0:.1f} → {load1:.1f} |")
    print(f"\nload average: {os.getloadavg()}")


if __name__ == "__main__":
    main()
