#!/usr/bin/env python3
"""Side-by-side image of a reference, an image and their signed error map.

    /work/real/venv/bin/python errmap.py REF.exr IMG.exr OUT.png

Writes OUT.png: the reference, the image (both tone-mapped alike: linear / (2.5 x the
reference's mean), gamma 2.2) and the relative error of the image's luminance against the
reference's, each blurred over 5 x 5 pixels so that the reference's own noise does not hide
the bias: red where the image is too bright, blue where too dark, full colour at 10 %; pixels
darker than 2 % of the reference's mean are grey. Prints the mean blurred error of the top,
middle and bottom thirds of the image.
"""
import sys

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from PIL import Image

from metrics import load

BLUR = 5
FULL = 0.10


def blur(x):
    p = np.pad(x, BLUR // 2, mode="edge")
    return sliding_window_view(p, (BLUR, BLUR)).mean((2, 3))


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    ref, img = load(sys.argv[1]), load(sys.argv[2])
    if ref.shape != img.shape:
        sys.exit(f"error: {sys.argv[2]} is {img.shape[1]}x{img.shape[0]}, the reference {ref.shape[1]}x{ref.shape[0]}")

    def tone(x):
        s = np.clip(x / (ref.mean() * 2.5), 0, 1) ** (1 / 2.2)
        return (s * 255).astype(np.uint8)

    lr, la = ref.mean(2), img.mean(2)
    err = (blur(la) - blur(lr)) / (blur(lr) + 0.01 * lr.mean())
    mask = lr > 0.02 * lr.mean()
    t = np.clip(err / FULL, -1, 1)
    emap = np.zeros(lr.shape + (3,), np.uint8)
    emap[..., 0] = (255 * np.clip(t, 0, 1)).astype(np.uint8)
    emap[..., 2] = (255 * np.clip(-t, 0, 1)).astype(np.uint8)
    emap[~mask] = 40
    Image.fromarray(np.concatenate([tone(ref), tone(img), emap], 1)).save(sys.argv[3])
    h = lr.shape[0]
    for name, rows in [("top", np.s_[: h // 3]), ("middle", np.s_[h // 3 : 2 * h // 3]), ("bottom", np.s_[2 * h // 3 :])]:
        m = mask[rows]
        print(f"{name}: mean blurred error {100 * err[rows][m].mean():+.2f} %")


if __name__ == "__main__":
    main()
