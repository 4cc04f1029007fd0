#!/usr/bin/env python3
"""The city of `radiosity generate city` at the default accuracy (analytic, exact clipping,
obstructed), where the whole matrix takes hours on 2 cores: a measured sample of its shards on a
Dask LocalCluster of 1 and of 2 workers (one thread each, RAYON_NUM_THREADS=1), alternating,
medians, and from them the whole matrix's time and memory, labelled as projections.

Rows are independent, so the sample's per-shard costs are what a whole run is made of:
- the fixed set-up of a shard (elements, BVH and burial masks of all n facets), measured as the
  time of an empty shard (the last row: no pairs on and right of the diagonal);
- the cost of a pair of facets, from K shards spread evenly over the balanced layout
  (`shard_rows`, about P pairs each): (their time - K set-ups) / their pairs;
- the peak resident memory of each worker process (resource.getrusage in the worker);
- the mesh sent to the cluster (Facets.to_bytes) and the result bytes per pair.
The whole run of n(n-1)/2 pairs in shards of R rows is then projected as
    1 worker:  shards(R) x set-up + pairs x cost per pair
    2 workers: that / the sample's measured speed-up (K shards on 1 worker against on 2),
and a power law t = a n^b fitted to the projections (log-log least squares) extrapolates to
other sizes, e.g. 100k facets.

Needs the Python package with the [distributed] extra in target/python-venv
(scripts/bench/run.sh viewfactors-city-sample installs it). Run:
    target/python-venv/bin/python scripts/bench/viewfactors_city_sample.py 10000 20000 40000
        [--sample K] [--pairs P] [--rows-per-task R] [--reps N] [--extrapolate 100000]
Prints Markdown tables.
"""
import argparse
import os

os.environ["RAYON_NUM_THREADS"] = "1"  # before the package starts its thread pool

import logging  # noqa: E402
import math  # noqa: E402
import resource  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import radiosity  # noqa: E402
from dask.distributed import Client, LocalCluster  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
BIN = ROOT / "target" / "release" / "radiosity"
MIB = 1024 * 1024


def timed_shard(facets, start, end):
    """One shard at the default accuracy, in a worker: (wall seconds, its bytes, the worker's
    peak KiB, CPU seconds of the worker process: the core's one thread and Dask's own)."""
    t, cpu = time.perf_counter(), time.process_time()
    data = radiosity._radiosity.view_factor_shard(facets, start, end)
    wall, cpu = time.perf_counter() - t, time.process_time() - cpu
    return wall, len(data), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, cpu


def pairs(n, start, end):
    """The pairs of rows start:end on and right of the diagonal (the pair methods' shard)."""
    return sum(n - 1 - a for a in range(start, end))


def fit(ns, values):
    """a, b of values = a n^b (log-log least squares)."""
    b, log_a = np.polyfit(np.log(ns), np.log(values), 1)
    return math.exp(log_a), b


def measure(n_target, tmp, a):
    mesh = Path(tmp) / f"city{n_target}.obj"
    subprocess.run([str(BIN), "generate", "city", "--facets", str(n_target), "-o", str(mesh)], check=True, capture_output=True)
    facets = radiosity.Facets(mesh)
    n = len(facets)
    layout = radiosity._radiosity.shard_rows(n, max(1, round(2 * a.pairs / n)), None)
    k = min(a.sample, len(layout))
    sample = [layout[round(i * (len(layout) - 1) / max(1, k - 1))] for i in range(k)]
    sample_pairs = sum(pairs(n, s, e) for s, e in sample)
    loads, walls, costs, cpus, setups, peaks, sizes = [], {1: [], 2: []}, [], [], [], {}, []
    clusters = {}
    for workers in (1, 2):
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
            worker_dashboard_address=":0", env={"RAYON_NUM_THREADS": "1"}, silence_logs=logging.ERROR,
        )
        client = Client(cluster)
        loaded = client.submit(radiosity.Facets.from_bytes, facets.to_bytes(), pure=True)
        for w in client.scheduler_info()["workers"]:  # the facets on every worker, and the set-up
            setups.append(client.submit(timed_shard, loaded, n - 1, n, workers=[w], pure=False).result())
        clusters[workers] = (cluster, client, loaded)
    for _ in range(a.reps):
        for workers in (1, 2):  # alternating
            _, client, loaded = clusters[workers]
            loads.append(os.getloadavg()[0])
            t = time.perf_counter()
            done = client.gather([client.submit(timed_shard, loaded, s, e, pure=False) for s, e in sample])
            walls[workers].append(time.perf_counter() - t)
            if workers == 1:
                costs.append(sum(d[0] for d in done))
                cpus.append(sum(d[3] for d in done))
            sizes.append(sum(d[1] for d in done))
    for workers, (cluster, client, _) in clusters.items():
        peaks[workers] = max(client.run(lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss).values()) / 1024
        client.close()
        cluster.close()
    loads.append(os.getloadavg()[0])
    setup = statistics.median(s[0] for s in setups)
    setup_cpu = statistics.median(s[3] for s in setups)
    per_pair = (statistics.median(costs) - k * setup) / sample_pairs
    per_pair_cpu = (statistics.median(cpus) - k * setup_cpu) / sample_pairs
    total_pairs = n * (n - 1) // 2
    shards = len(radiosity._radiosity.shard_rows(n, a.rows_per_task, None))
    one = shards * setup + total_pairs * per_pair
    one_cpu = shards * setup_cpu + total_pairs * per_pair_cpu
    speedup = statistics.median(walls[1]) / statistics.median(walls[2])
    return {
        "n": n, "layout": len(layout), "k": k, "pairs_per_shard": sample_pairs / k, "setup": setup,
        "per_pair_us": per_pair * 1e6, "wall1": statistics.median(walls[1]), "wall2": statistics.median(walls[2]),
        "speedup": speedup, "one": one, "one_cpu": one_cpu, "setup_cpu": setup_cpu, "per_pair_cpu_us": per_pair_cpu * 1e6, "two": one / speedup, "peak1": peaks[1], "peak2": peaks[2],
        "mesh_mib": len(facets.to_bytes()) / MIB, "bytes_per_pair": statistics.median(sizes) / sample_pairs,
        "matrix_mib": statistics.median(sizes) / sample_pairs * total_pairs / MIB, "shards": shards,
        "shard_s": one / shards, "load": (min(loads), max(loads)),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("facets", nargs="*", type=int, default=[10000, 20000, 40000])
    ap.add_argument("--sample", type=int, default=8, help="shards timed per city (K)")
    ap.add_argument("--pairs", type=int, default=200000, help="pairs per sampled shard (P)")
    ap.add_argument("--rows-per-task", type=int, default=512, help="shard size of the projected whole run (R)")
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--extrapolate", type=int, nargs="*", default=[100000])
    a = ap.parse_args()
    logging.getLogger("distributed").setLevel(logging.ERROR)
    print("Measured (a sample of the shards; default accuracy; wall, and CPU of the worker process):\n")
    print("| facets | sampled shards | pairs each | set-up per shard, wall / CPU (s) | per pair, wall / CPU (µs) | sample on 1 worker (s) | on 2 workers (s) | speed-up | peak RSS per worker, 1 / 2 workers (MiB) | mesh sent (MiB) | result bytes per pair | load average |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|", flush=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in a.facets:
            r = measure(n, tmp, a)
            rows.append(r)
            print(
                f"| {r['n']} | {r['k']} of {r['layout']} | {r['pairs_per_shard']:,.0f} | {r['setup']:.2f} / {r['setup_cpu']:.2f} "
                f"| {r['per_pair_us']:.1f} / {r['per_pair_cpu_us']:.1f} | {r['wall1']:.1f} | {r['wall2']:.1f} | {r['speedup']:.2f} "
                f"| {r['peak1']:.0f} / {r['peak2']:.0f} | {r['mesh_mib']:.2f} | {r['bytes_per_pair']:.2f} "
                f"| {r['load'][0]:.1f}–{r['load'][1]:.1f} |",
                flush=True,
            )
    print(f"\nProjected whole matrix (shards of {a.rows_per_task} rows; estimates from the sample, not measured):\n")
    print("| facets | shards | per shard (s) | 1 worker (h) | 2 workers (h) | CPU, one core alone (h) | result held by the workers (MiB) |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['n']} | {r['shards']} | {r['shard_s']:.0f} | {r['one'] / 3600:.2f} | {r['two'] / 3600:.2f} "
            f"| {r['one_cpu'] / 3600:.2f} | {r['matrix_mib']:.0f} |"
        )
    if len(rows) >= 2:
        ns = [r["n"] for r in rows]
        t_a, t_b = fit(ns, [r["one"] for r in rows])
        c_a, c_b = fit(ns, [r["one_cpu"] for r in rows])
        m_a, m_b = fit(ns, [r["peak1"] for r in rows])
        z_a, z_b = fit(ns, [r["matrix_mib"] for r in rows])
        speedup = statistics.median(r["speedup"] for r in rows)
        print(f"\nFitted: time on 1 worker = {t_a:.3g} n^{t_b:.2f} s (CPU {c_a:.3g} n^{c_b:.2f} s); peak RSS per worker = {m_a:.3g} n^{m_b:.2f} MiB; "
              f"result = {z_a:.3g} n^{z_b:.2f} MiB\n")
        for n in a.extrapolate:
            one = t_a * n**t_b
            print(f"Estimate (extrapolated, not measured) at {n} facets: {one / 3600:.1f} h on 1 worker, "
                  f"{one / speedup / 3600:.1f} h on 2 (speed-up {speedup:.2f}), {c_a * n**c_b / 3600:.1f} h of CPU; peak RSS per worker "
                  f"{m_a * n**m_b:.0f} MiB plus its share of the result ({z_a * n**z_b:.0f} MiB in all)")


if __name__ == "__main__":
    main()
