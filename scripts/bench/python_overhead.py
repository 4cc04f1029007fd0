"""The cost of the Python face: the Cornell box end to end (load, form factors, solve, render
512×512, write PNG) by `radiosity render` and by the Python package, side by side, alternating,
median of N runs each; and what reading the arrays costs (views, no copy).

    bash scripts/test.sh            # builds target/release/radiosity and target/python-venv
    target/python-venv/bin/python scripts/bench/python_overhead.py [N]
"""

import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import radiosity

root = pathlib.Path(__file__).resolve().parents[2]
cli = root / "target" / "release" / "radiosity"
scene_file = root / "examples" / "cornell-box.toml"
n = int(sys.argv[1]) if len(sys.argv) > 1 else 5

with tempfile.TemporaryDirectory() as d:
    out = pathlib.Path(d)
    cli_s, py_s = [], []
    for _ in range(n):
        t = time.perf_counter()
        subprocess.run([cli, "render", scene_file, "-o", out / "cli.png", "--quiet"], check=True)
        cli_s.append(time.perf_counter() - t)
        t = time.perf_counter()
        radiosity.load(scene_file).solve().save_image(out / "py.png")
        py_s.append(time.perf_counter() - t)
    same = (out / "cli.png").read_bytes() == (out / "py.png").read_bytes()

sol = radiosity.load(scene_file).solve()
t = time.perf_counter()
for _ in range(1000):
    sol.coupling
view_us = (time.perf_counter() - t) / 1000 * 1e6
t = time.perf_counter()
for _ in range(20):
    np.array(sol.coupling)
copy_us = (time.perf_counter() - t) / 20 * 1e6

cm, pm = statistics.median(cli_s), statistics.median(py_s)
print(f"Cornell box end to end, median of {n}: CLI {cm:.3f} s, Python {pm:.3f} s, Python/CLI {pm / cm:.3f}")
print(f"same PNG bytes: {same}")
print(f"Solution.coupling ({sol.n_elements}² float32, {sol.coupling.nbytes / 2**20:.1f} MiB): "
      f"view {view_us:.1f} µs, a copy {copy_us:.0f} µs")
