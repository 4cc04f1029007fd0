"""radiosity: a validated radiosity engine, with numpy arrays.

>>> import radiosity
>>> scene = radiosity.Scene.cornell_box()
>>> solution = scene.solve(solver="gauss-seidel")
>>> image = solution.render(width=256)          # float32 (H, W, 3), linear radiance
>>> solution.save_image("cornell.png")

See docs/python.md for the whole API, and docs/distributed.md for `radiosity.distributed`
(view factors and scene sweeps on a Dask cluster: `pip install "./crates/radiosity-py[distributed]"`).
"""

from . import closed_form, errors, progress
from ._radiosity import (
    Facets,
    Prepared,
    Scene,
    Solution,
    ViewFactors,
    __version__,
    load,
    schema,
    thermal,
    view_factors,
    write_image,
)
from .errors import (
    Cancelled,
    FileError,
    InvalidArgument,
    ObjectError,
    RadiosityError,
    RadiosityWarning,
    SceneError,
    SolverError,
)

__all__ = [
    "Scene",
    "Prepared",
    "Solution",
    "ViewFactors",
    "Facets",
    "load",
    "schema",
    "view_factors",
    "thermal",
    "write_image",
    "closed_form",
    "errors",
    "progress",
    "RadiosityError",
    "SceneError",
    "ObjectError",
    "SolverError",
    "FileError",
    "InvalidArgument",
    "Cancelled",
    "RadiosityWarning",
    "__version__",
]
