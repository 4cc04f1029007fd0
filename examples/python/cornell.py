"""The Cornell box by radiosity, from Python: load, solve with a progress bar, render.

    python examples/python/cornell.py [OUTPUT_DIR] [--quick]

Writes cornell.png (sRGB) and cornell.pfm (linear radiance) and prints what the solve cost.
"""

import pathlib
import sys
from typing import Any, Optional

import numpy as np

import radiosity

here = pathlib.Path(__file__).resolve().parent
out = pathlib.Path(next((a for a in sys.argv[1:] if not a.startswith("--")), "."))
quick = "--quick" in sys.argv  # the test suite's setting: coarse elements, a small image

scene = radiosity.load(here.parent / "cornell-box.toml")
progress: Optional[Any] = None
try:
    from radiosity.progress import TqdmProgress

    progress = TqdmProgress(leave=False)
except ImportError:  # tqdm is optional
    progress = None

solution = scene.solve(element_size=80 if quick else None, progress=progress)
print(solution)
print(f"form factors: {solution.timings['form_factors']:.3f} s, solve: {solution.timings['solve']:.3f} s")

# element radiosity per band, as numpy arrays (views, no copy)
B, A = solution.radiosity, solution.areas
light = solution.object_names.index("light")
on_light = solution.element_objects == light
print(f"mean radiosity of the walls (RGB): {np.average(B[~on_light], axis=0, weights=A[~on_light]).round(3)}")

# the convergence history
h = solution.history
print(f"residual after each sweep: {np.array2string(h['residual'][:6], precision=2)} ...")

# a float32 (H, W, 3) render of linear radiance, then files
image = solution.render(width=128 if quick else None)
print(f"image {image.shape} {image.dtype}, mean {image.mean():.3f}")
radiosity.write_image(out / "cornell.pfm", image)
solution.save_image(out / "cornell.png", width=128 if quick else None)
print(f"wrote {out / 'cornell.png'} and {out / 'cornell.pfm'}")
