#!/usr/bin/env python3
"""Side-by-side check of our radiosity renderer against the Mitsuba 3 path tracer.

Exports examples/cornell-box.toml to Mitsuba 3 with `radiosity export-mitsuba` (scene.xml and
PLY meshes, so the path tracer sees exactly the scene our program reads), renders a
high-spp reference and a series of lower-spp images, runs `radiosity render` at several quality
levels, and measures every image against the reference (mean relative error, RMSE) and its wall
time. See docs/validation-mitsuba.md for the method and the results.

    bash scripts/validation/setup.sh
    scripts/validation/.venv/bin/python scripts/validation/mitsuba_cornell.py

Outputs go to scripts/validation/out/ (ignored by git): reference.npy / reference.exr, every
image as .npy, results.json and results.md; the side-by-side picture goes to
docs/images/cornell-vs-mitsuba.png.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
SCENE = ROOT / "examples" / "cornell-box.toml"
OUT = HERE / "out"
BINARY = ROOT / "target" / "release" / "radiosity"
PICTURE = ROOT / "docs" / "images" / "cornell-vs-mitsuba.png"

# Relative-error epsilon: |a - r| / (r + EPS), radiance units (W sr^-1 m^-2 per unit of the
# scene's emission; the light's radiance is (17, 12, 4)).
EPS = 0.01
# Pixels whose reference radiance (sum of the three channels) is below this are background
# (rays that leave past the box's open front) and are left out of every error.
MASK_THRESHOLD = 1e-4


def _set_llvm_path() -> None:
    """Point Dr.Jit at a libLLVM unless the caller already did."""
    if os.environ.get("DRJIT_LIBLLVM_PATH"):
        return
    recorded = HERE / ".venv" / "llvm_path"
    candidates = []
    if recorded.exists():
        candidates.append(recorded.read_text().strip())
    candidates += [
        "/usr/lib/llvm-19/lib/libLLVM-19.so",
        "/usr/lib/x86_64-linux-gnu/libLLVM-19.so",
        "/usr/lib/x86_64-linux-gnu/libLLVM-19.so.1",
    ]
    for c in candidates:
        if c and Path(c).exists():
            os.environ["DRJIT_LIBLLVM_PATH"] = c
            return


_set_llvm_path()

import numpy as np  # noqa: E402
import mitsuba as mi  # noqa: E402

VARIANT = None


def choose_variant(requested: str | None) -> str:
    global VARIANT
    order = [requested] if requested else ["llvm_ad_rgb", "scalar_rgb"]
    last = None
    for v in order:
        try:
            mi.set_variant(v)
            # Touch the JIT so that a missing libLLVM shows here, not mid-render.
            import drjit as dr

            dr.eval(mi.Float(1.0) + 1.0)
            VARIANT = v
            return v
        except Exception as e:  # pragma: no cover - depends on the machine
            last = e
            print(f"variant {v} unavailable: {e}", file=sys.stderr)
    raise SystemExit(f"no usable Mitsuba variant: {last}")


# ---------------------------------------------------------------------------------------------
# Scene


def export_scene(binary: Path, resolution: tuple[int, int]) -> Path:
    """The Mitsuba 3 scene of examples/cornell-box.toml as `radiosity export-mitsuba` writes it
    (scene.xml + binary PLY meshes under out/mitsuba-scene/); returns the XML's path."""
    folder = OUT / "mitsuba-scene"
    cmd = [str(binary), "export-mitsuba", str(SCENE), "-o", str(folder), "-q",
           "--resolution", f"{resolution[0]}x{resolution[1]}"]
    subprocess.run(cmd, check=True)
    return folder / "scene.xml"


def build_scene(xml: Path, max_depth: int, rr_depth: int):
    """Loads the exported scene; its `$max_depth` and `$rr_depth` parameters are set here (the
    sample count is given to every mi.render call)."""
    return mi.load_file(str(xml), max_depth=str(max_depth), rr_depth=str(rr_depth))


# ---------------------------------------------------------------------------------------------
# Rendering


def mitsuba_render(scene, spp: int, pass_spp: int, seed0: int = 0) -> np.ndarray:
    """Render `spp` samples per pixel as passes of at most `pass_spp` (equal passes, so the mean
    of the passes is exactly the box-filtered pixel average). Returns H x W x 3 float64, row 0 at
    the top."""
    import drjit as dr

    passes = max(1, math.ceil(spp / pass_spp))
    per = spp // passes
    assert per * passes == spp, f"spp {spp} must split into equal passes of <= {pass_spp}"
    acc = None
    for k in range(passes):
        img = mi.render(scene, spp=per, seed=seed0 + k)
        dr.eval(img)
        a = np.array(img, dtype=np.float64)
        acc = a if acc is None else acc + a
    return acc / passes


def read_pfm(path: Path) -> np.ndarray:
    with open(path, "rb") as f:
        kind = f.readline().strip()
        if kind not in (b"PF", b"Pf"):
            raise ValueError(f"{path}: not a PFM file")
        w, h = (int(x) for x in f.readline().split())
        scale = float(f.readline().strip())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    ch = 3 if kind == b"PF" else 1
    img = data.reshape(h, w, ch).astype(np.float64)
    return img[::-1].copy()  # PFM rows run bottom to top


def run_ours(binary: Path, scene: Path, resolution: tuple[int, int], args: list[str], out: Path) -> float:
    cmd = [str(binary), "render", str(scene), "-o", str(out), "--resolution", f"{resolution[0]}x{resolution[1]}", "-q", *args]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True)
    return time.perf_counter() - t0


# ---------------------------------------------------------------------------------------------
# Metrics


def metrics(img: np.ndarray, ref: np.ndarray, mask: np.ndarray) -> dict:
    a = img[mask]
    r = ref[mask]
    rel = np.abs(a - r) / (r + EPS)
    return {
        "mre": float(rel.mean()),
        "rmse": float(np.sqrt(np.mean((a - r) ** 2))),
        "mean_ratio": [float(x) for x in a.mean(axis=0) / r.mean(axis=0)],
    }


def emitter_mask(ref: np.ndarray) -> np.ndarray:
    """Pixels that see the light (reference above 0.5 in any channel), grown by one pixel. Their
    values are ~17 while the rest of the box is ~0.1, so the anti-aliasing of the light's edges
    alone sets the RMSE (and the mean level) of a whole image unless they are left out."""
    em = ref.max(axis=2) > 0.5
    grown = em.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            grown |= np.roll(np.roll(em, dy, axis=0), dx, axis=1)
    return grown


def all_metrics(img: np.ndarray, ref: np.ndarray, mask: np.ndarray, mask_noemit: np.ndarray) -> dict:
    m = metrics(img, ref, mask)
    n = metrics(img, ref, mask_noemit)
    return {**m, "mre_noemit": n["mre"], "rmse_noemit": n["rmse"], "mean_ratio_noemit": n["mean_ratio"]}


# Regions (pixel boxes at 256x256, rows from the top; scaled for other sizes) well inside flat
# areas, away from edges and shadows, for a direct look at levels.
REGIONS_256 = {
    "back wall, upper": (50, 70, 60, 196),  # (row0, row1, col0, col1)
    "back wall, right of tall block": (80, 110, 140, 196),
    "red wall (left)": (80, 180, 10, 35),
    "green wall (right)": (80, 180, 225, 248),
    "ceiling": (5, 25, 60, 196),
    "floor, front left": (240, 252, 60, 110),
    "light": (33, 38, 110, 145),
}


def region_means(img: np.ndarray) -> dict:
    h, w, _ = img.shape
    out = {}
    for name, (r0, r1, c0, c1) in REGIONS_256.items():
        sr, sc = h / 256, w / 256
        box = img[int(r0 * sr) : int(r1 * sr), int(c0 * sc) : int(c1 * sc)]
        out[name] = [float(x) for x in box.reshape(-1, 3).mean(axis=0)]
    return out


def crossing_time(points: list[tuple[float, float]], target: float) -> float | None:
    """Time at which the error reaches `target`, interpolating log(error) against log(time)
    between the measured points (error falls with time). None if it never gets there."""
    pts = sorted(points)
    for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
        if e0 > target >= e1:
            f = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0)))
    if pts and pts[0][1] <= target:
        return pts[0][0]  # already below at the first point: an upper bound
    return None


def value_at(points: list[tuple[float, float]], t: float) -> float | None:
    """Error at time `t`, interpolating log(error) against log(time); None outside the points."""
    pts = sorted(points)
    for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
        if t0 <= t <= t1:
            f = (math.log(t) - math.log(t0)) / (math.log(t1) - math.log(t0))
            return math.exp(math.log(e0) + f * (math.log(e1) - math.log(e0)))
    return None


def derive(rows: list[dict]) -> None:
    """For each of our runs: the Mitsuba time to the same MRE (and to the same RMSE without the
    light), the speed-ups those give, and Mitsuba's MRE in the same time."""
    m = [r for r in rows if r["kind"] == "mitsuba"]
    mre_pts = [(r["time_s"], r["mre"]) for r in m]
    rmse_pts = [(r["time_s"], r["rmse_noemit"]) for r in m]
    for r in rows:
        if r["kind"] != "ours":
            continue
        t_mre = crossing_time(mre_pts, r["mre"])
        t_rmse = crossing_time(rmse_pts, r["rmse_noemit"])
        r["mitsuba_s_same_mre"] = t_mre
        r["speedup_same_mre"] = t_mre / r["time_s"] if t_mre else None
        r["mitsuba_s_same_rmse_noemit"] = t_rmse
        r["speedup_same_rmse_noemit"] = t_rmse / r["time_s"] if t_rmse else None
        r["mitsuba_mre_same_time"] = value_at(mre_pts, r["time_s"])


def tables(rows: list[dict]) -> str:
    def f(x, fmt):
        return "n/a" if x is None else format(x, fmt)

    lines = [
        "| method | quality setting | time (s) | MRE | RMSE | MRE w/o light | RMSE w/o light | mean ratio R,G,B w/o light |",
        "|---|---|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['method']} | {r['setting']} | {r['time_s']:.2f} | {r['mre'] * 100:.2f} % | {r['rmse']:.4f} | "
            f"{r['mre_noemit'] * 100:.2f} % | {r['rmse_noemit']:.4f} | "
            + ", ".join(f"{x:.4f}" for x in r["mean_ratio_noemit"])
            + " |"
        )
    lines += [
        "",
        "| our run | time (s) | MRE | Mitsuba s to same MRE | speed-up (x) | Mitsuba MRE in same time | "
        "Mitsuba s to same RMSE w/o light | speed-up (x) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        if r["kind"] != "ours":
            continue
        mm = r.get("mitsuba_mre_same_time")
        lines.append(
            f"| {r['method']}, {r['setting']} | {r['time_s']:.2f} | {r['mre'] * 100:.2f} % | "
            f"{f(r['mitsuba_s_same_mre'], '.1f')} | {f(r['speedup_same_mre'], '.1f')} | "
            f"{'n/a' if mm is None else format(mm * 100, '.2f') + ' %'} | "
            f"{f(r['mitsuba_s_same_rmse_noemit'], '.1f')} | {f(r['speedup_same_rmse_noemit'], '.1f')} |"
        )
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------
# Picture


def tonemap(img: np.ndarray, exposure: float) -> np.ndarray:
    x = np.clip(img * exposure, 0.0, 1.0)
    srgb = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return (srgb * 255 + 0.5).astype(np.uint8)


def diff_image(img: np.ndarray, ref: np.ndarray, mask: np.ndarray, scale: float) -> np.ndarray:
    """Signed relative difference of luminance: red where `img` is brighter, blue where darker;
    full colour at +-scale."""
    lum = lambda x: 0.2126 * x[..., 0] + 0.7152 * x[..., 1] + 0.0722 * x[..., 2]
    d = (lum(img) - lum(ref)) / (lum(ref) + EPS)
    d = np.clip(d / scale, -1, 1)
    d[~mask] = 0
    out = np.zeros(img.shape, dtype=np.float64)
    out[..., 0] = np.where(d > 0, 1.0, 1.0 + d)
    out[..., 1] = 1.0 - np.abs(d)
    out[..., 2] = np.where(d < 0, 1.0, 1.0 - d)
    out[~mask] = 0.0
    return (out * 255 + 0.5).astype(np.uint8)


def save_picture(ours: np.ndarray, ref: np.ndarray, mask: np.ndarray, path: Path, diff_scale: float) -> None:
    from PIL import Image, ImageDraw

    exposure = 1.0
    gap = 4
    h, w, _ = ref.shape
    label_h = 16
    tiles = [tonemap(ours, exposure), tonemap(ref, exposure), diff_image(ours, ref, mask, diff_scale)]
    canvas = np.full((h + label_h, 3 * w + 2 * gap, 3), 255, dtype=np.uint8)
    for k, t in enumerate(tiles):
        canvas[label_h:, k * (w + gap) : k * (w + gap) + w] = t
    im = Image.fromarray(canvas)
    draw = ImageDraw.Draw(im)
    labels = ["radiosity (ours)", "Mitsuba 3 reference", f"luminance diff (+-{diff_scale:.0%})"]
    for k, s in enumerate(labels):
        draw.text((k * (w + gap) + 4, 2), s, fill=(0, 0, 0))
    path.parent.mkdir(parents=True, exist_ok=True)
    im.save(path)


# ---------------------------------------------------------------------------------------------


def loadavg() -> list[float]:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return []


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--resolution", default="256x256")
    p.add_argument("--ref-spp", type=int, default=16384, help="reference samples per pixel")
    p.add_argument("--spp", default="16,64,256,1024,4096", help="Mitsuba spp series (comma-separated)")
    p.add_argument("--pass-spp", type=int, default=256, help="largest spp of one mi.render call")
    p.add_argument("--max-depth", type=int, default=64)
    p.add_argument("--rr-depth", type=int, default=5, help="Russian roulette starts at this depth (Mitsuba's default)")
    p.add_argument("--no-rr-spp", type=int, default=1024,
                   help="also time this spp with Russian roulette off (rr_depth = max_depth); 0: skip")
    p.add_argument("--repeats", type=int, default=2, help="timed runs per setting; the fastest is kept")
    p.add_argument("--variant", default=None)
    p.add_argument("--binary", type=Path, default=BINARY)
    p.add_argument("--reuse-reference", action="store_true", help="load out/reference.npy instead of rendering it")
    p.add_argument("--ours", default="56,28,14,28@16,14@16",
                   help="interpolate-mode runs: element size in mm, optionally @spp (default spp: the scene's, 4)")
    p.add_argument("--gather-spp", type=int, default=16, help="spp of the gather-mode run at the default size (0: none)")
    p.add_argument("--jit-probe", action="store_true",
                   help="only time the first and second 16-spp render and print them as JSON (used with an empty "
                        "kernel cache to measure JIT compilation)")
    p.add_argument("--summarize", action="store_true", help="only rebuild out/results.md from out/results.json")
    args = p.parse_args()
    if args.summarize:
        result = json.loads((OUT / "results.json").read_text())
        derive(result["rows"])
        (OUT / "results.json").write_text(json.dumps(result, indent=1))
        text = tables(result["rows"])
        (OUT / "results.md").write_text(text)
        print(text)
        return

    res = tuple(int(x) for x in args.resolution.lower().split("x"))
    OUT.mkdir(parents=True, exist_ok=True)
    xml = export_scene(args.binary, res)
    if args.jit_probe:
        t0 = time.perf_counter()
        choose_variant(args.variant)
        sc = build_scene(xml, args.max_depth, args.rr_depth)
        t1 = time.perf_counter()
        mitsuba_render(sc, 16, args.pass_spp, seed0=7)
        t2 = time.perf_counter()
        mitsuba_render(sc, 16, args.pass_spp, seed0=8)
        t3 = time.perf_counter()
        print(json.dumps({"setup_s": t1 - t0, "first_16spp_s": t2 - t1, "second_16spp_s": t3 - t2}))
        return
    variant = choose_variant(args.variant)
    import drjit as dr

    # JIT compilation from an empty kernel cache (Dr.Jit caches compiled kernels under ~/.drjit,
    # so a second run of this script would otherwise hide it): a child process with its own HOME.
    import tempfile

    with tempfile.TemporaryDirectory() as home:
        env = dict(os.environ, HOME=home)
        child = subprocess.run([sys.executable, __file__, "--jit-probe", "--resolution", args.resolution,
                                "--max-depth", str(args.max_depth), "--rr-depth", str(args.rr_depth)],
                               env=env, capture_output=True, text=True)
        cold = json.loads(child.stdout.strip().splitlines()[-1]) if child.returncode == 0 else {"error": child.stderr[-500:]}
        cold["cache_files"] = len(list(Path(home, ".drjit").glob("*"))) if Path(home, ".drjit").exists() else 0

    info = {
        "variant": variant,
        "mitsuba": mi.__version__,
        "drjit": dr.__version__,
        "threads": dr.thread_count() if hasattr(dr, "thread_count") else None,
        "cpu_count": os.cpu_count(),
        "machine": platform.platform(),
        "llvm": os.environ.get("DRJIT_LIBLLVM_PATH"),
        "resolution": list(res),
        "max_depth": args.max_depth,
        "rr_depth": args.rr_depth,
        "eps": EPS,
        "mask_threshold": MASK_THRESHOLD,
        "load_start": loadavg(),
        "cold_jit": cold,
    }
    print(json.dumps(info, indent=1), flush=True)
    if not args.binary.exists():
        raise SystemExit(f"{args.binary} not found: run `cargo build --release` first")
    # Work on a private copy: others may rebuild target/release while this runs.
    import hashlib
    import shutil

    binary = OUT / "radiosity-under-test"
    shutil.copy2(args.binary, binary)
    info["binary_sha256"] = hashlib.sha256(binary.read_bytes()).hexdigest()
    try:
        info["git_head"] = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True,
                                          text=True).stdout.strip()
        info["git_dirty"] = bool(subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--", "crates"],
                                                capture_output=True, text=True).stdout.strip())
    except OSError:
        pass
    args.binary = binary

    # Scene construction and the first (JIT-compiling) render.
    t0 = time.perf_counter()
    scene = build_scene(xml, args.max_depth, args.rr_depth)
    info["scene_build_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    mitsuba_render(scene, 16, args.pass_spp, seed0=10_000_000)
    info["first_render_16spp_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    mitsuba_render(scene, 16, args.pass_spp, seed0=10_000_100)
    info["second_render_16spp_s"] = time.perf_counter() - t0
    # Warm every pass size the series uses so that no timed run compiles a kernel.
    spp_list = [int(s) for s in args.spp.split(",") if s]
    for pass_spp in sorted({min(s, args.pass_spp) for s in spp_list} - {16}):
        mitsuba_render(scene, pass_spp, args.pass_spp, seed0=10_000_200 + pass_spp)
    scene_norr = None
    if args.no_rr_spp:
        scene_norr = build_scene(xml, args.max_depth, args.max_depth)
        for pass_spp in sorted({16, min(args.no_rr_spp, args.pass_spp)}):
            mitsuba_render(scene_norr, pass_spp, args.pass_spp, seed0=10_000_500 + pass_spp)
    print(f"scene {info['scene_build_s']:.2f}s, first 16 spp {info['first_render_16spp_s']:.2f}s, "
          f"second {info['second_render_16spp_s']:.2f}s", flush=True)

    # Reference.
    ref_path = OUT / "reference.npy"
    if args.reuse_reference and ref_path.exists():
        ref = np.load(ref_path)
        meta = json.loads((OUT / "reference.json").read_text())
        info["reference"] = meta
        print(f"reused reference ({meta['spp']} spp)", flush=True)
    else:
        # Two independent halves: their mean is the reference, their difference its noise.
        half = args.ref_spp // 2
        la = loadavg()
        t0 = time.perf_counter()
        ref_a = mitsuba_render(scene, half, args.pass_spp, seed0=1_000_000)
        ref_b = mitsuba_render(scene, half, args.pass_spp, seed0=2_000_000)
        t_ref = time.perf_counter() - t0
        ref = 0.5 * (ref_a + ref_b)
        np.save(ref_path, ref)
        np.save(OUT / "reference_half_a.npy", ref_a)
        np.save(OUT / "reference_half_b.npy", ref_b)
        try:
            mi.Bitmap(ref.astype(np.float32)).write(str(OUT / "reference.exr"))
        except Exception as e:  # pragma: no cover
            print(f"could not write EXR: {e}", file=sys.stderr)
        meta = {"spp": 2 * half, "time_s": t_ref, "load": la}
        (OUT / "reference.json").write_text(json.dumps(meta))
        info["reference"] = meta
        print(f"reference {2 * half} spp in {t_ref:.1f}s", flush=True)

    mask = ref.sum(axis=2) > MASK_THRESHOLD
    mask_noemit = mask & ~emitter_mask(ref)
    info["mask_pixels"] = int(mask.sum())
    info["mask_noemit_pixels"] = int(mask_noemit.sum())
    info["total_pixels"] = int(mask.size)
    if (OUT / "reference_half_a.npy").exists():
        ra, rb = np.load(OUT / "reference_half_a.npy"), np.load(OUT / "reference_half_b.npy")
        # MRE between two independent halves of N/2 spp; the reference (N spp) has about half
        # that noise-vs-truth MRE (each half vs truth ~ 1/sqrt(2) of the half-vs-half figure,
        # the mean of both another 1/sqrt(2)).
        hh = all_metrics(ra, rb, mask, mask_noemit)
        info["reference_noise"] = {
            "half_vs_half_mre": hh["mre"],
            "est_reference_mre_vs_truth": hh["mre"] / 2,
            "half_vs_half_rmse": hh["rmse"],
            "est_reference_rmse_vs_truth": hh["rmse"] / 2,
            "half_vs_half_rmse_noemit": hh["rmse_noemit"],
            "est_reference_rmse_noemit_vs_truth": hh["rmse_noemit"] / 2,
        }

    # Orientation check: ours against the reference as rendered and mirrored.
    rows = []
    ours_default = OUT / "ours_probe.pfm"
    run_ours(args.binary, SCENE, res, [], ours_default)
    probe = read_pfm(ours_default)
    info["orientation"] = {
        "mre_as_rendered": metrics(probe, ref, mask)["mre"],
        "mre_mirrored": metrics(probe, ref[:, ::-1], mask[:, ::-1])["mre"],
        "red_left_in_reference": bool(ref[128, 5:20, 0].mean() > 3 * ref[128, 5:20, 1].mean()),
        "red_left_in_ours": bool(probe[128, 5:20, 0].mean() > 3 * probe[128, 5:20, 1].mean()),
    }
    print("orientation", info["orientation"], flush=True)

    # Timed runs, interleaved so that each comparison pair runs close together.
    mitsuba_jobs = [("mitsuba", s) for s in spp_list]
    ours_jobs = []
    for e in args.ours.split(","):
        if e:
            size, _, spp = e.partition("@")
            ours_jobs.append(("ours", ("interpolate", float(size), int(spp) if spp else None)))
    if args.gather_spp:
        ours_jobs.insert(min(2, len(ours_jobs)), ("ours", ("gather", 28.0, args.gather_spp)))
    jobs = []
    for k in range(max(len(mitsuba_jobs), len(ours_jobs))):
        if k < len(mitsuba_jobs):
            jobs.append(mitsuba_jobs[k])
        if k < len(ours_jobs):
            jobs.append(ours_jobs[k])
    if scene_norr is not None:
        jobs.append(("mitsuba_norr", args.no_rr_spp))

    images = {}
    for kind, spec in jobs:
        times, loads = [], []
        for rep in range(args.repeats):
            loads.append(loadavg())
            if kind in ("mitsuba", "mitsuba_norr"):
                sc = scene if kind == "mitsuba" else scene_norr
                t0 = time.perf_counter()
                img = mitsuba_render(sc, spec, args.pass_spp, seed0=100_000 * (rep + 1) + spec)
                times.append(time.perf_counter() - t0)
            else:
                mode, es, gspp = spec
                extra = ["--mode", mode, "--element-size", f"{es:g}"]
                if gspp:
                    extra += ["--spp", str(gspp)]
                out = OUT / f"ours_{mode}_{es:g}{'_' + str(gspp) + 'spp' if gspp else ''}.pfm"
                times.append(run_ours(args.binary, SCENE, res, extra, out))
                img = read_pfm(out)
            # Keep the first repeat's image (any would do: ours is deterministic).
            if rep == 0:
                first = img
        img = first
        if kind == "mitsuba":
            name, setting = "Mitsuba 3 path", f"{spec} spp"
            np.save(OUT / f"mitsuba_{spec}spp.npy", img)
        elif kind == "mitsuba_norr":
            name, setting = "Mitsuba 3 path", f"{spec} spp, no Russian roulette"
            np.save(OUT / f"mitsuba_{spec}spp_norr.npy", img)
        else:
            mode, es, gspp = spec
            name = f"radiosity {mode}"
            setting = f"element {es:g} mm" + (f", {gspp} spp" if gspp else ", 4 spp")
            np.save(OUT / f"ours_{mode}_{es:g}{'_' + str(gspp) + 'spp' if gspp else ''}.npy", img)
        images[(kind, spec)] = img
        m = all_metrics(img, ref, mask, mask_noemit)
        row = {"method": name, "kind": kind, "setting": setting, "spec": list(spec) if kind == "ours" else spec,
               "time_s": min(times), "times_s": times, "load": loads, **m}
        rows.append(row)
        print(f"{name:22s} {setting:32s} {row['time_s']:8.2f}s  MRE {m['mre']:.4f}  RMSE {m['rmse']:.5f}  "
              f"RMSE w/o light {m['rmse_noemit']:.5f}  mean ratio w/o light {np.round(m['mean_ratio_noemit'], 4)}  "
              f"load {loads[0]}", flush=True)

    info["load_end"] = loadavg()

    # 2 % MRE crossing.
    target = 0.02
    mpts = [(r["time_s"], r["mre"]) for r in rows if r["kind"] == "mitsuba"]
    opts = [r for r in rows if r["kind"] == "ours" and r["mre"] <= target]
    cross = {
        "target_mre": target,
        "mitsuba_s": crossing_time(mpts, target),
        "ours_fastest_below_s": min((r["time_s"] for r in opts), default=None),
        "ours_fastest_below_setting": min(opts, key=lambda r: r["time_s"])["setting"] if opts else None,
        "ours_best_mre": min(r["mre"] for r in rows if r["kind"] == "ours"),
    }
    # The reference's own noise adds to every measured MRE. For Mitsuba (noise against noise,
    # independent) the MRE against the truth is about sqrt(measured^2 - reference^2).
    ref_mre = info.get("reference_noise", {}).get("est_reference_mre_vs_truth")
    if ref_mre:
        corr = [(t, math.sqrt(max(e * e - ref_mre * ref_mre, 1e-12))) for t, e in mpts]
        cross["mitsuba_s_noise_corrected"] = crossing_time(corr, target)
        for r in rows:
            if r["kind"] == "mitsuba":
                r["mre_noise_corrected"] = math.sqrt(max(r["mre"] ** 2 - ref_mre**2, 0.0))
    derive(rows)
    info["crossing"] = cross

    # Levels per region.
    ours28 = images.get(("ours", ("interpolate", 28.0, None)), probe)
    info["regions"] = {"reference": region_means(ref), "ours_28": region_means(ours28)}

    save_picture(ours28, ref, mask, PICTURE, diff_scale=0.10)

    result = {"info": info, "rows": rows}
    (OUT / "results.json").write_text(json.dumps(result, indent=1))
    text = tables(rows)
    (OUT / "results.md").write_text(text)
    print(text)
    print(json.dumps({k: info[k] for k in ("crossing", "reference", "reference_noise", "regions", "load_end") if k in info}, indent=1))


if __name__ == "__main__":
    main()
