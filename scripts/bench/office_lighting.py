#!/usr/bin/env python3
"""The office goal of the illuminance report (docs/performance.md, "Illuminance report"):
`radiosity illuminance examples/office-lighting.toml -o DIR --threads 2` (10 m × 8 m, 12 IES
downlights, a 0.25 m work plane: the full report), the median wall time of --runs runs, and
beside it the accuracy: the work plane's Em, Emin and U0 against a reference solved with
elements half as large (0.25 m instead of 0.5 m).

    scripts/bench/run.sh office-lighting [--runs 5] [--threads 2]
"""

import argparse
import json
import pathlib
import statistics
import subprocess
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = ROOT / "target" / "release" / "radiosity"
SCENE = ROOT / "examples" / "office-lighting.toml"


def report(scene, out, threads):
    t = time.perf_counter()
    subprocess.run([str(BIN), "illuminance", str(scene), "-o", str(out), "--quiet", "--threads", str(threads)],
                   check=True, stdout=subprocess.DEVNULL)
    seconds = time.perf_counter() - t
    grids = json.loads((out / "grids.json").read_text())["grids"]
    return seconds, grids[0]["statistics"]["horizontal"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        fine = tmp / "office-fine.toml"
        fine.write_text(SCENE.read_text().replace("element_size = 0.5", "element_size = 0.25")
                        .replace('file = "luminaires/', f'file = "{SCENE.parent}/luminaires/'))
        times = []
        for k in range(a.runs):
            seconds, ours = report(SCENE, tmp / f"report-{k}", a.threads)
            times.append(seconds)
        ref_seconds, ref = report(fine, tmp / "reference", a.threads)
    print(f"office report, {a.threads} threads: median {statistics.median(times):.2f} s of {a.runs} "
          f"(min {min(times):.2f}, max {max(times):.2f}); reference (0.25 m elements) {ref_seconds:.2f} s")
    for key, label in [("mean", "Em"), ("min", "Emin"), ("u0", "U0")]:
        print(f"  {label:5} {ours[key]:9.3f}  reference {ref[key]:9.3f}  ({100 * (ours[key] / ref[key] - 1):+.2f}%)")


if __name__ == "__main__":
    main()
