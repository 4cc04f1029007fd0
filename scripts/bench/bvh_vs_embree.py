#!/usr/bin/env python3
"""Side by side: any-hit (occluded) rays per second of our BVH and of Embree 4 (PyPI `embreex`)
on the same triangles, the same rays and the same thread count.

Setup:  scripts/bench/.venv/bin/pip install embreex   (numpy is already in the venv)
Run:    scripts/bench/.venv/bin/python scripts/bench/bvh_vs_embree.py [--dir DIR] [--level 8]
        [--rays 1000000] [--reps 5] [--no-build] [--md FILE]

For each scene (Cornell box, then icosphere) it runs our example
`cargo run --release -p radiosity --example bvh_rays -- DIR --scene S`, which writes the scene's
triangles and ray sets as .npy files and times our queries on them, and right after it times
Embree on the very same files, so that each ours/Embree pair runs back to back under about the
same machine load (os.getloadavg() is recorded before and after every pair).

Embree is driven through `EmbreeScene.run(origins, dirs, dists=tmax, query='OCCLUDED')`: one
`rtcOccluded1` per ray in a Cython loop (embreex 4.4 has no thread-count argument and no packet
or stream API). That loop releases the GIL (checked every case: a Python counting thread keeps
its idle speed while `run` works; the percentage is reported), hence:
* 1 thread: one `run` call over all rays.
* 2 threads: two Python threads, each running `run` on half of the rays of the same scene.
  As a cross-check, two forked processes doing the same against the scene committed before the
  fork (copy-on-write, one BVH in memory), released together by a barrier, timed by the slower
  half.
* The per-ray cost of the binding itself (Cython loop, RTCRayHit set-up, the call) is estimated
  with rays that miss the scene's bounding box, and reported separately; it is included in every
  Embree figure of the main table.
Every timing is the best of --reps repetitions of the whole ray set, as wall time; the process
CPU time of each repetition is kept too (rays per CPU-second, in the JSON and the second table).
"""
import argparse
import json
import multiprocessing as mp
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "target" / "release" / "examples" / "bvh_rays"

try:
    from embreex import rtcore_scene as rtcs
    from embreex.mesh_construction import TriangleMesh
except ImportError as e:  # pragma: no cover
    sys.exit(f"embreex is missing ({e}); run: scripts/bench/.venv/bin/pip install embreex")

# Scene shared with forked workers (set before forking).
_SCENE = None


def best_of(reps, fn):
    """Runs fn() reps times; returns (best wall s, best process-CPU s, all walls)."""
    walls, cpus = [], []
    for _ in range(reps):
        c0, t0 = time.process_time(), time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return min(walls), min(cpus), walls


def occluded(scene, o, d, t):
    # embreex 4.4 returns 0 for an occluded ray and -1 otherwise (older versions: the geomID).
    return scene.run(o, d, dists=t.copy(), query="OCCLUDED") != -1


def _worker(lo, hi, o, d, t, reps, barrier, queue):
    scene = _SCENE
    o, d, t = o[lo:hi], d[lo:hi], t[lo:hi]
    res = []
    for _ in range(reps):
        tt = t.copy()
        barrier.wait()
        c0, t0 = time.process_time(), time.perf_counter()
        scene.run(o, d, dists=tt, query="OCCLUDED")
        res.append((time.perf_counter() - t0, time.process_time() - c0))
    queue.put(res)


def two_processes(scene, o, d, t, reps):
    """Two forked processes, one half of the rays each; per rep the slower half's wall time."""
    global _SCENE
    _SCENE = scene
    ctx = mp.get_context("fork")
    barrier, queue = ctx.Barrier(2), ctx.Queue()
    n = len(t)
    procs = [
        ctx.Process(target=_worker, args=(lo, hi, o, d, t, reps, barrier, queue))
        for lo, hi in [(0, n // 2), (n // 2, n)]
    ]
    for p in procs:
        p.start()
    results = [queue.get() for _ in procs]
    for p in procs:
        p.join()
        if p.exitcode != 0:
            raise RuntimeError(f"embree worker exited with {p.exitcode}")
    a, b = results
    walls = [max(a[r][0], b[r][0]) for r in range(reps)]
    cpus = [a[r][1] + b[r][1] for r in range(reps)]
    return min(walls), min(cpus), walls


def two_threads(scene, o, d, t, reps):
    n = len(t)
    halves = [(o[:n // 2], d[:n // 2], t[:n // 2]), (o[n // 2:], d[n // 2:], t[n // 2:])]

    def once():
        th = [threading.Thread(target=occluded, args=(scene, *h)) for h in halves]
        for x in th:
            x.start()
        for x in th:
            x.join()

    return best_of(reps, once)


def gil_released(scene, o, d, t):
    """Progress of a pure-Python counting thread while `run` works, relative to its idle speed
    (about 1 when the GIL is released and a core is free, about 0 when `run` holds the GIL)."""
    count, stop = [0], [False]

    def counter():
        while not stop[0]:
            count[0] += 1

    th = threading.Thread(target=counter)
    th.start()
    time.sleep(0.05)
    a, t0 = count[0], time.perf_counter()
    time.sleep(0.2)
    idle = (count[0] - a) / (time.perf_counter() - t0)
    a, t0 = count[0], time.perf_counter()
    scene.run(o, d, dists=t.copy(), query="OCCLUDED")
    busy = (count[0] - a) / (time.perf_counter() - t0)
    stop[0] = True
    th.join()
    return busy / idle


def embree_case(case, ddir, reps):
    f = case["files"]
    v = np.ascontiguousarray(np.load(ddir / f["vertices"]), dtype=np.float32)
    tri = np.ascontiguousarray(np.load(ddir / f["faces"]), dtype=np.int32)
    o = np.ascontiguousarray(np.load(ddir / f["origins"]), dtype=np.float32)
    d = np.ascontiguousarray(np.load(ddir / f["dirs"]), dtype=np.float32)
    t = np.ascontiguousarray(np.load(ddir / f["tmax"]), dtype=np.float32)
    ours = np.load(ddir / f["ours"]).astype(bool)
    n = len(t)

    # Build: scene + mesh + commit (the commit happens on the first query; TBB uses all cores).
    builds = []
    for _ in range(3):
        t0 = time.perf_counter()
        scene = rtcs.EmbreeScene()
        TriangleMesh(scene, v, tri)
        scene.run(o[:1], d[:1], dists=t[:1].copy(), query="OCCLUDED")
        builds.append(time.perf_counter() - t0)

    emb = occluded(scene, o, d, t)
    disagree = np.flatnonzero(emb != ours)

    w1, c1, walls1 = best_of(reps, lambda: scene.run(o, d, dists=t.copy(), query="OCCLUDED"))
    wp, cp, wallsp = two_processes(scene, o, d, t, reps)
    wt, ct, wallst = two_threads(scene, o, d, t, reps)
    gil = gil_released(scene, o, d, t)

    # Binding overhead: the same number of rays, all missing the scene's bounding box.
    lo, hi = v.min(0), v.max(0)
    far_o = np.tile((hi + 10 * (hi - lo) + 1).astype(np.float32), (n, 1))
    far_d = np.tile(np.float32([1, 0, 0]), (n, 1))
    far_t = np.ones(n, np.float32)
    assert not occluded(scene, far_o, far_d, far_t).any()
    wo, _, _ = best_of(reps, lambda: scene.run(far_o, far_d, dists=far_t.copy(), query="OCCLUDED"))

    return {
        "build_s": min(builds),
        "occluded": int(emb.sum()),
        "occluded_fraction": float(emb.mean()),
        "disagreements": int(len(disagree)),
        "disagreement_examples": [int(i) for i in disagree[:10]],
        "ours_only": int((ours & ~emb).sum()),
        "embree_only": int((emb & ~ours).sum()),
        "run_1t": {"best_wall_s": w1, "rays_per_s": n / w1, "rays_per_cpu_s": n / c1, "walls_s": walls1},
        "run_2proc": {"best_wall_s": wp, "rays_per_s": n / wp, "rays_per_cpu_s": n / cp, "walls_s": wallsp},
        "run_2threads": {"best_wall_s": wt, "rays_per_s": n / wt, "rays_per_cpu_s": n / ct, "walls_s": wallst},
        "counter_progress_during_run": gil,
        "binding_overhead_s_per_ray": wo / n,
        "run_1t_minus_overhead_rays_per_s": n / max(w1 - wo, 1e-9),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dir", type=Path, default=Path("/tmp/bvh_vs_embree"))
    ap.add_argument("--level", type=int, default=8)
    ap.add_argument("--rays", type=int, default=1_000_000)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=1, help="repeat the whole ours/Embree sequence (median summary)")
    ap.add_argument("--no-build", action="store_true", help="do not run cargo build first")
    ap.add_argument("--md", type=Path, help="also write the Markdown tables to this file")
    a = ap.parse_args()
    a.dir.mkdir(parents=True, exist_ok=True)
    if not a.no_build:
        subprocess.run(
            ["cargo", "build", "--release", "-q", "-p", "radiosity", "--example", "bvh_rays"], cwd=ROOT, check=True
        )

    rows = []
    t_start = time.perf_counter()
    for rnd in range(1, a.rounds + 1):
        for scene_name in ["cornell", "icosphere"]:
            load_before = os.getloadavg()
            cmd = [str(EXAMPLE), str(a.dir), "--scene", scene_name, "--level", str(a.level)]
            cmd += ["--rays", str(a.rays), "--reps", str(a.reps)]
            print(f"round {rnd} $", " ".join(cmd), file=sys.stderr, flush=True)
            subprocess.run(cmd, check=True, stdout=sys.stderr)
            load_mid = os.getloadavg()
            ours = json.loads((a.dir / "ours.json").read_text())
            new = []
            for case in ours["cases"]:
                print(f"embree: {case['set']}", file=sys.stderr, flush=True)
                new.append({"round": rnd, "ours": case, "embree": embree_case(case, a.dir, a.reps)})
            load_after = os.getloadavg()
            for r in new:
                r["load"] = {"before": load_before, "between": load_mid, "after": load_after}
            rows += new

    m = lambda x: x["rays_per_s"] / 1e6  # noqa: E731
    c = lambda x: (x["rays_per_cpu_s"] or float("nan")) / 1e6  # noqa: E731
    for r in rows:
        o, e = r["ours"], r["embree"]
        r["ratios"] = {
            "batch_1t": m(o["batch_1t"]) / m(e["run_1t"]),
            "single_1t": m(o["single_1t"]) / m(e["run_1t"]),
            "batch_2t": m(o["batch_2t"]) / m(e["run_2threads"]),
            "scaling_ours": m(o["batch_2t"]) / m(o["batch_1t"]),
            "scaling_embree": m(e["run_2threads"]) / m(e["run_1t"]),
            "batch_1t_cpu": c(o["batch_1t"]) / c(e["run_1t"]),
        }

    out = []
    out.append(
        f"Rays per second (millions), best of {a.reps}, wall time; {a.rays:,} rays per set; "
        f"{os.cpu_count()} CPUs. Ratios are ours / Embree per thread."
    )
    out.append("")
    out.append(
        "| round | ray set | triangles | occluded ours / Embree | rays differing | ours single 1T | ours batch 1T "
        "| ours batch 2T | Embree 1T | Embree 2T | ratio 1T (batch) | ratio 1T (single) "
        "| ratio 2T | scaling ours / Embree | load 1-min before → after |"
    )
    out.append("|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|")
    ok = True
    for r in rows:
        o, e, q = r["ours"], r["embree"], r["ratios"]
        agree = abs(o["occluded_fraction"] - e["occluded_fraction"]) <= 1e-3
        ok &= agree
        out.append(
            f"| {r['round']} | {o['set']} | {o['triangles']:,} "
            f"| {o['occluded_fraction']:.4f} / {e['occluded_fraction']:.4f}{'' if agree else ' **MISMATCH**'} "
            f"| {e['disagreements']} ({e['ours_only']} ours only) "
            f"| {m(o['single_1t']):.2f} | {m(o['batch_1t']):.2f} | {m(o['batch_2t']):.2f} "
            f"| {m(e['run_1t']):.2f} | {m(e['run_2threads']):.2f} "
            f"| {q['batch_1t']:.2f} | {q['single_1t']:.2f} | {q['batch_2t']:.2f} "
            f"| {q['scaling_ours']:.2f} / {q['scaling_embree']:.2f} "
            f"| {r['load']['before'][0]:.2f} → {r['load']['after'][0]:.2f} |"
        )
    out.append("")
    out.append("Per CPU-second of the process (millions; the per-thread rate net of time the process was not running):")
    out.append("")
    out.append(
        "| round | ray set | ours single 1T | ours batch 1T | ours batch 2T (per thread) | Embree 1T "
        "| Embree 2T (per thread) | ratio batch 1T | Embree 2 procs (wall) | GIL check "
        "| Embree binding overhead (ns/ray) | Embree 1T less overhead | build ours 1T / 2T / Embree (s) |"
    )
    out.append("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    for r in rows:
        o, e = r["ours"], r["embree"]
        out.append(
            f"| {r['round']} | {o['set']} | {c(o['single_1t']):.2f} | {c(o['batch_1t']):.2f} "
            f"| {c(o['batch_2t']):.2f} | {c(e['run_1t']):.2f} | {c(e['run_2threads']):.2f} "
            f"| {r['ratios']['batch_1t_cpu']:.2f} | {e['run_2proc']['rays_per_s'] / 1e6:.2f} "
            f"| {100 * e['counter_progress_during_run']:.0f}% "
            f"| {e['binding_overhead_s_per_ray'] * 1e9:.0f} | {e['run_1t_minus_overhead_rays_per_s'] / 1e6:.2f} "
            f"| {o['build_1t']['best_wall_s']:.3f} / {o['build_2t']['best_wall_s']:.3f} / {e['build_s']:.3f} |"
        )
    if a.rounds > 1:
        out.append("")
        out.append(f"Median (min–max) over {a.rounds} rounds:")
        out.append("")
        keys = ["batch_1t", "single_1t", "batch_2t", "scaling_ours", "scaling_embree", "batch_1t_cpu"]
        out.append(
            "| ray set | ratio 1T (batch) | ratio 1T (single) | ratio 2T | scaling ours | scaling Embree "
            "| ratio 1T (batch, per CPU-s) |"
        )
        out.append("|---|---:|---:|---:|---:|---:|---:|")
        for name in dict.fromkeys(r["ours"]["set"] for r in rows):
            cells = []
            for k in keys:
                v = [r["ratios"][k] for r in rows if r["ours"]["set"] == name]
                cells.append(f"{np.median(v):.2f} ({min(v):.2f}–{max(v):.2f})")
            out.append(f"| {name} | " + " | ".join(cells) + " |")
    out.append("")
    out.append(f"Total run time {time.perf_counter() - t_start:.0f} s; occluded fractions agree within 1e-3: {ok}.")
    text = "\n".join(out)
    print(text)
    (a.dir / "comparison.json").write_text(json.dumps(rows, indent=2))
    if a.md:
        a.md.write_text(text + "\n")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
