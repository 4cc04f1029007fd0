#!/usr/bin/env python3
"""Renders the Mitsuba 3 scene that `radiosity export-mitsuba SCENE -o DIR` wrote.

    DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so \\
    /work/real/venv/bin/python mitsuba_ref.py DIR/scene.xml --spp 512 -o ref.exr [--lamps lamps.exr]

Writes the linear RGB image (EXR). --lamps also writes an image of what the camera sees of
the emitters directly (max_depth = 1: emitted radiance only, 16 spp): the lamp mask of
metrics.py (a pixel counts as lamp where it is not black). --variant picks the Mitsuba
variant (default: llvm_ad_rgb, else scalar_rgb). Prints the wall time of the render.
"""
import argparse
import os
import sys
import time


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--spp", type=int, default=512)
    ap.add_argument("--max-depth", type=int, default=64)
    ap.add_argument("--rr-depth", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--lamps", default=None)
    ap.add_argument("--variant", default=None)
    args = ap.parse_args()

    if "DRJIT_LIBLLVM_PATH" not in os.environ and os.path.exists("/usr/lib/x86_64-linux-gnu/libLLVM-19.so"):
        os.environ["DRJIT_LIBLLVM_PATH"] = "/usr/lib/x86_64-linux-gnu/libLLVM-19.so"
    import mitsuba as mi
    for v in ([args.variant] if args.variant else ["llvm_ad_rgb", "scalar_rgb"]):
        try:
            mi.set_variant(v)
            break
        except Exception as e:  # noqa: BLE001
            print(f"variant {v} unavailable: {e}", file=sys.stderr)
    print(f"variant {mi.variant()}", file=sys.stderr)

    t0 = time.time()
    scene = mi.load_file(args.scene, max_depth=str(args.max_depth), rr_depth=str(args.rr_depth))
    t1 = time.time()
    img = mi.render(scene, spp=args.spp, seed=args.seed)
    mi.Bitmap(img).write(args.output)
    t2 = time.time()
    print(f"mitsuba: load {t1 - t0:.1f} s, render {t2 - t1:.1f} s ({args.spp} spp, max_depth {args.max_depth}, "
          f"rr_depth {args.rr_depth}) -> {args.output}")
    if args.lamps:
        scene = mi.load_file(args.scene, max_depth="1", rr_depth="1")
        mi.Bitmap(mi.render(scene, spp=16, seed=args.seed)).write(args.lamps)
        print(f"lamps (max_depth 1, 16 spp) -> {args.lamps}")


if __name__ == "__main__":
    main()
