#!/usr/bin/env python3
"""Brightness ratio and relative error of images against a reference (linear EXR/PFM).

    /work/real/venv/bin/python metrics.py REF.exr IMG.exr [IMG2.exr ...] [--lamps lamps.exr]
        [--floor 0.02] [--eps 0.01] [--json out.json] [--write-mask mask.pfm]

For each image: the mean ratio (mean of the image over the mean of the reference, per
channel and of the channel sum: the overall brightness ratio) and the mean relative error
|a - r| / (r + eps) over the pixels where the reference's channel mean exceeds --floor times
its mean, lamps excluded. Lamps are the pixels where --lamps (an image of the emitters seen
directly, from mitsuba_ref.py --lamps) is not black, grown by one pixel; without --lamps none
are excluded. The ratio is taken over the same non-lamp pixels (all of them, not only those
above the floor). A NaN in an image is counted and reported; the ratio then is NaN.
--write-mask writes the pixels used as a PFM (1 = used), for `radiosity compare --mask`.
"""
import argparse
import json
import os
import sys

import numpy as np


def load(path):
    import mitsuba as mi
    if mi.variant() is None:
        mi.set_variant("scalar_rgb")
    a = np.array(mi.Bitmap(path), dtype=np.float64)
    if a.ndim == 2:
        a = a[:, :, None]
    return a[:, :, :3]


def save(path, img):
    """Writes a linear RGB image (float32; EXR by the file's extension)."""
    import mitsuba as mi
    if mi.variant() is None:
        mi.set_variant("scalar_rgb")
    mi.Bitmap(np.ascontiguousarray(img, dtype=np.float32)).write(path)


def write_pfm(path, mask):
    h, w = mask.shape
    data = np.repeat(mask.astype(np.float32)[::-1, :, None], 3, axis=2)
    with open(path, "wb") as f:
        f.write(b"PF\n%d %d\n-1.0\n" % (w, h))
        f.write(data.astype("<f4").tobytes())


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("reference")
    ap.add_argument("images", nargs="+")
    ap.add_argument("--lamps")
    ap.add_argument("--floor", type=float, default=0.02)
    ap.add_argument("--eps", type=float, default=0.01)
    ap.add_argument("--json")
    ap.add_argument("--write-mask")
    args = ap.parse_args()

    ref = load(args.reference)
    h, w, _ = ref.shape
    lamp = np.zeros((h, w), bool)
    if args.lamps:
        l = load(args.lamps).sum(axis=2) > 0
        grown = l.copy()
        grown[1:, :] |= l[:-1, :]
        grown[:-1, :] |= l[1:, :]
        grown[:, 1:] |= l[:, :-1]
        grown[:, :-1] |= l[:, 1:]
        lamp = grown
    keep = ~lamp
    rl = ref.mean(axis=2)
    bright = keep & (rl > args.floor * rl[keep].mean())
    if args.write_mask:
        write_pfm(args.write_mask, bright)
    rows = []
    for path in args.images:
        img = load(path)
        if img.shape != ref.shape:
            sys.exit(f"{path}: size {img.shape[:2]} differs from the reference's {ref.shape[:2]}")
        nan = int(np.isnan(img).any(axis=2).sum())
        ratio_c = img[keep].mean(axis=0) / ref[keep].mean(axis=0)
        ratio = img[keep].sum() / ref[keep].sum()
        rel = np.abs(img - ref) / (ref + args.eps)
        mre = float(rel[bright].mean())
        signed = float(((img - ref) / (ref + args.eps))[bright].mean())
        row = dict(image=os.path.basename(path), ratio=float(ratio), ratio_rgb=[float(x) for x in ratio_c],
                   mre=mre, mean_signed_rel=signed, nan_pixels=nan, pixels_used=int(bright.sum()),
                   lamp_pixels=int(lamp.sum()), ref_mean=float(ref[keep].mean()), img_mean=float(img[keep].mean()))
        rows.append(row)
        print(f"{row['image']:40s} ratio {ratio:.4f} ({(ratio - 1) * 100:+.2f} %)  rgb "
              f"{', '.join('%.4f' % x for x in ratio_c)}  MRE {mre * 100:.2f} %  signed {signed * 100:+.2f} %  "
              f"NaN px {nan}  used {row['pixels_used']} px, lamps {row['lamp_pixels']} px")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(dict(reference=args.reference, floor=args.floor, eps=args.eps, rows=rows), f, indent=1)


if __name__ == "__main__":
    main()
