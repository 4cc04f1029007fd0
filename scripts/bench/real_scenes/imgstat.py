#!/usr/bin/env python3
"""NaN / Inf pixel counts and the mean of linear images (EXR, PFM): the NaN check.

    /work/real/venv/bin/python imgstat.py a.exr [b.exr ...]
"""
import sys

import numpy as np
import mitsuba as mi

mi.set_variant("scalar_rgb")
for path in sys.argv[1:]:
    a = np.array(mi.Bitmap(path), dtype=np.float64)[:, :, :3]
    nan = np.isnan(a).any(axis=2)
    inf = np.isinf(a).any(axis=2)
    fin = a[~(nan | inf)]
    mean = fin.mean() if fin.size else float("nan")
    print(f"{path}: {a.shape[1]}x{a.shape[0]}, NaN pixels {int(nan.sum())} ({nan.mean() * 100:.1f} %), "
          f"Inf pixels {int(inf.sum())}, mean of the finite values {mean:.6g}")
