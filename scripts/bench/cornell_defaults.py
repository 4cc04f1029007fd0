#!/usr/bin/env python3
"""The Cornell box at the project's defaults, side by side with Mitsuba 3.

    scripts/bench/run.sh cornell-defaults [--ref-spp 4096] [--spp 64,256,1024] [--repeats 2]

Writes examples/cornell-box.toml with only its camera, materials and objects (no meshing,
form-factor, solver or render settings: the defaults choose them) at 256×256, exports it with
`radiosity export-mitsuba`, renders a Mitsuba reference and a series of Mitsuba images, and
runs `radiosity render` in each render mode, the runs alternating (ours, Mitsuba, ours, ...)
and each timed `--repeats` times (the fastest kept). Every image is measured against the
reference: mean relative error |a − r| / (r + 0.01) over the pixels brighter than 2% of the
mean, the light excluded (scripts/bench/real_scenes/metrics.py), and its signed mean. The
reference's own noise counts in every row: quote it with the table. Outputs go to
target/bench/cornell-defaults/ (ignored by git).
"""
import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "target" / "bench" / "cornell-defaults"
BIN = ROOT / "target" / "release" / "radiosity"
sys.path.insert(0, str(ROOT / "scripts" / "bench" / "real_scenes"))


def defaults_scene(path: Path) -> None:
    """examples/cornell-box.toml without its settings sections, at 256 × 256."""
    keep, out = True, []
    for line in (ROOT / "examples" / "cornell-box.toml").read_text().splitlines():
        if line.startswith("["):
            keep = line.strip() not in ("[meshing]", "[form_factors]", "[solver]", "[render]")
        if keep:
            out.append(line)
    text = re.sub(r"resolution = \[\d+, \d+\]", "resolution = [256, 256]", "\n".join(out) + "\n")
    path.write_text(text)


def mitsuba_render(xml: Path, spp: int, out: Path, lamps: Path | None = None, seed: int | None = None) -> float:
    cmd = [sys.executable, str(ROOT / "scripts" / "bench" / "real_scenes" / "mitsuba_ref.py"), str(xml),
           "--spp", str(spp), "-o", str(out), "--seed", str(spp if seed is None else seed)]
    if lamps:
        cmd += ["--lamps", str(lamps)]
    r = subprocess.run(cmd, capture_output=True, text=True, check=True)
    m = re.search(r"render ([0-9.]+) s", r.stderr + r.stdout)
    return float(m.group(1))


def reference(xml: Path, spp: int, out: Path, lamps: Path, chunk: int = 2048) -> None:
    """The reference in chunks of `chunk` spp, each with its own seed and kept on disk, so an
    interrupted run resumes where it stopped; their mean is the reference."""
    import numpy as np
    from metrics import load, save

    parts = []
    for i in range(max(1, -(-spp // chunk))):
        n = min(chunk, spp - i * chunk)
        part = out.with_name(f"{out.stem}-part{i}-{n}.exr")
        if not part.exists():
            print(f"reference: chunk {i} ({n} spp) ...", flush=True)
            mitsuba_render(xml, n, part, lamps if i == 0 else None, seed=10_000 + i)
        parts.append((n, load(str(part))))
    save(str(out), sum(n * img for n, img in parts) / sum(n for n, _ in parts))


def ours(scene: Path, mode: str, out: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run([str(BIN), "render", str(scene), "--mode", mode, "-o", str(out), "-q"], check=True)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ref-spp", type=int, default=4096)
    ap.add_argument("--spp", default="64,256,1024", help="Mitsuba spp series")
    ap.add_argument("--modes", default="interpolate,direct", help="our render modes")
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args()
    import numpy as np
    from metrics import load

    OUT.mkdir(parents=True, exist_ok=True)
    scene = OUT / "cornell-defaults.toml"
    defaults_scene(scene)
    subprocess.run([str(BIN), "export-mitsuba", str(scene), "-o", str(OUT / "mitsuba")], check=True,
                   capture_output=True)
    xml = OUT / "mitsuba" / "scene.xml"
    ref_path, lamps_path = OUT / f"ref{args.ref_spp}.exr", OUT / "lamps.exr"
    if not ref_path.exists():
        reference(xml, args.ref_spp, ref_path, lamps_path)
    ref, lamps = load(str(ref_path)), load(str(lamps_path)).sum(axis=2) > 0
    grown = lamps.copy()
    grown[1:] |= lamps[:-1]
    grown[:-1] |= lamps[1:]
    grown[:, 1:] |= lamps[:, :-1]
    grown[:, :-1] |= lamps[:, 1:]
    rl = ref.mean(axis=2)
    used = ~grown & (rl > 0.02 * rl[~grown].mean())

    def measure(path: Path) -> tuple[float, float]:
        img = load(str(path))
        rel = (img - ref) / (ref + 0.01)
        return float(np.abs(rel)[used].mean()), float(rel[used].mean())

    jobs = [("ours", m) for m in args.modes.split(",") if m]
    mits = [("mitsuba", int(s)) for s in args.spp.split(",") if s]
    order = [j for pair in zip(jobs + [None] * len(mits), mits + [None] * len(jobs)) for j in pair if j]
    rows = []
    for kind, spec in order:
        times = []
        for rep in range(args.repeats):
            if kind == "ours":
                path = OUT / f"ours-{spec}.exr"
                times.append(ours(scene, spec, path))
            else:
                path = OUT / f"mitsuba{spec}.exr"
                times.append(mitsuba_render(xml, spec, path))
        mre, signed = measure(path)
        name = f"radiosity {spec} (defaults, 4 spp)" if kind == "ours" else f"Mitsuba 3, {spec} spp"
        rows.append((name, min(times), mre, signed))
        print(f"{name:36s} {min(times):8.2f} s  MRE {100 * mre:5.2f} %  signed {100 * signed:+5.2f} %", flush=True)
    print(f"\n| image | wall s (fastest of {args.repeats}) | MRE | signed |\n|---|---:|---:|---:|")
    for name, t, mre, signed in rows:
        print(f"| {name} | {t:.2f} | {100 * mre:.2f} % | {100 * signed:+.2f} % |")
    print(f"\nreference: Mitsuba 3, {args.ref_spp} spp; {int(used.sum())} pixels used; load {os.getloadavg()}")


if __name__ == "__main__":
    main()
