#!/usr/bin/env python3
"""The city of `radiosity generate city` (obstructed everywhere): its view-factor matrix in one
process and on a Dask LocalCluster of 1 and of 2 workers (one thread each, RAYON_NUM_THREADS=1,
so workers are the only parallelism), alternating runs, medians, the speed-up, per-worker peak
memory, and a check that every distributed matrix is bit for bit the single-process one.

Needs the Python package with the [distributed] extra in target/python-venv
(scripts/bench/run.sh viewfactors-city installs it). Run:
    target/python-venv/bin/python scripts/bench/viewfactors_city.py 2000 [FACETS...] [--reps 3]
        [--rows-per-task 64] [--rays R]     # R: rays per pair; default: the default accuracy
        [--no-single]                       # skip the one-process run (the 20k city: about 50 min
                                            # of one core each run); the 1- and 2-worker matrices
                                            # are then checked against each other
Prints a Markdown table. At default accuracy 20,000 facets take hours on 2 cores: measure
small cities and extrapolate (the work grows with facets²; the per-shard costs are printed).
"""
import argparse
import os

os.environ["RAYON_NUM_THREADS"] = "1"  # before the package starts its thread pool

import resource  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import radiosity  # noqa: E402
import radiosity.distributed as rd  # noqa: E402
from dask.distributed import Client, LocalCluster  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
BIN = ROOT / "target" / "release" / "radiosity"


def peak_kib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("facets", nargs="*", type=int, default=[2000])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--rows-per-task", type=int, default=64)
    ap.add_argument("--rays", type=int, default=None)
    ap.add_argument("--no-single", action="store_true")
    a = ap.parse_args()
    options = {} if a.rays is None else {"rays": a.rays}
    print("| facets | tasks | 1 process (s) | 1 worker (s) | 2 workers (s) | speed-up 2/1 | peak per worker (MiB) | non-zeros | identical |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for target in a.facets:
            mesh = Path(tmp) / f"city{target}.obj"
            subprocess.run([str(BIN), "generate", "city", "--facets", str(target), "-o", str(mesh)], check=True, capture_output=True)
            facets = radiosity.Facets(mesh)
            tasks = len(radiosity._radiosity.shard_rows(len(facets), a.rows_per_task, options.get("method")))
            clusters = {}
            for workers in (1, 2):
                cluster = LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                    worker_dashboard_address=":0",
                    env={"RAYON_NUM_THREADS": "1"},
                )
                clusters[workers] = (cluster, Client(cluster))
            times = {"single": [], 1: [], 2: []}
            reference = None
            identical = True
            for _ in range(a.reps):
                # alternating: one process, then 1 worker, then 2 workers, every repetition
                if not a.no_single:
                    t = time.perf_counter()
                    reference = radiosity.view_factors(facets, **options).to_sparse()
                    times["single"].append(time.perf_counter() - t)
                for workers in (1, 2):
                    client = clusters[workers][1]
                    t = time.perf_counter()
                    F = rd.viewfactors(facets, client, rows_per_task=a.rows_per_task, progress=False, **options)
                    times[workers].append(time.perf_counter() - t)
                    print(f"  {len(facets)} facets, {workers} worker(s): {times[workers][-1]:.1f} s", flush=True)
                    if reference is None:
                        reference = F
                        continue
                    identical &= (
                        np.array_equal(F.indptr, reference.indptr)
                        and np.array_equal(F.indices, reference.indices)
                        and F.data.tobytes() == reference.data.tobytes()
                    )
            peak = max(max(c.run(peak_kib).values()) for _, c in clusters.values()) / 1024
            for cluster, client in clusters.values():
                client.close()
                cluster.close()
            m = {k: statistics.median(v) if v else float("nan") for k, v in times.items()}
            print(
                f"| {len(facets)} | {tasks} | {'not run' if a.no_single else format(m['single'], '.2f')} | {m[1]:.2f} | {m[2]:.2f} | {m[1] / m[2]:.2f} "
                f"| {peak:.0f} | {reference.nnz} | {'yes' if identical else 'NO'} |"
            )
    print(f"\n{a.reps} repetitions, medians; options {options or 'default'}; load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
