# Type stubs of the native module (src/*.rs); tests/python/test_stubs.py checks them against the
# module with mypy's stubtest.
import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "__version__",
    "Scene",
    "Prepared",
    "Solution",
    "ViewFactors",
    "Facets",
    "shard_rows",
    "view_factor_shard",
    "merge_view_factor_shards",
    "load",
    "schema",
    "view_factors",
    "thermal",
    "write_image",
    "parallel_rectangles",
    "perpendicular_rectangles",
]

_Progress = Callable[[str, int, int], object]
_PathLike = Union[str, "os.PathLike[str]"]
_ArrayLike = Union[Sequence[Any], npt.ArrayLike]

def load(path: _PathLike, *, allow_outside_files: bool = False) -> Scene: ...
def schema() -> str: ...
def parallel_rectangles(a: float, b: float, c: float) -> float: ...
def perpendicular_rectangles(l: float, w: float, h: float) -> float: ...
def write_image(
    path: _PathLike,
    rgb: npt.NDArray[np.float32],
    exposure: float = 0.0,
    tone_mapping: str = "clamp",
) -> None: ...
def view_factors(
    source: Union[_PathLike, Scene, Facets, Sequence[_ArrayLike]],
    *,
    names: Optional[Sequence[str]] = None,
    method: Optional[str] = None,
    obstruction: bool = True,
    element_size: Optional[float] = None,
    quadrature: Optional[float] = None,
    rays: Optional[int] = None,
    resolution: Optional[int] = None,
    visibility: Optional[str] = None,
    groups: bool = False,
    enforce: Sequence[str] = ...,
    progress: Optional[_Progress] = None,
    allow_outside_files: bool = False,
) -> ViewFactors: ...

def thermal(
    source: Union[_PathLike, Scene],
    *,
    facets: bool = False,
    script_f: bool = False,
    method: Optional[str] = None,
    obstruction: bool = True,
    element_size: Optional[float] = None,
    quadrature: Optional[float] = None,
    rays: Optional[int] = None,
    resolution: Optional[int] = None,
    visibility: Optional[str] = None,
    progress: Optional[_Progress] = None,
    allow_outside_files: bool = False,
) -> Dict[str, Any]: ...

@final
class Scene:
    def __init__(self) -> None: ...
    @staticmethod
    def from_toml(
        text: str,
        name: str = "<string>",
        base_dir: Optional[_PathLike] = None,
        *,
        allow_outside_files: bool = False,
    ) -> Scene: ...
    @staticmethod
    def cornell_box() -> Scene: ...
    def to_toml(self) -> str: ...
    def save(self, path: _PathLike) -> None: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def set_camera(
        self,
        eye: _ArrayLike,
        look_at: _ArrayLike,
        fov: float,
        resolution: _ArrayLike,
        up: Optional[_ArrayLike] = None,
    ) -> None: ...
    def add_material(
        self,
        name: str,
        reflectance: Union[float, _ArrayLike],
        emission: Optional[Union[float, _ArrayLike]] = None,
        radiance: Optional[Union[float, _ArrayLike]] = None,
        two_sided: Optional[bool] = None,
        emissivity: Optional[Union[float, _ArrayLike]] = None,
    ) -> None: ...
    def add_object(
        self,
        type: str,
        material: str,
        *,
        name: Optional[str] = None,
        transform: Optional[Dict[str, Any]] = None,
        element_size: Optional[float] = None,
        **shape: Any,
    ) -> None: ...
    def add_polygon(self, vertices: _ArrayLike, material: str, **kw: Any) -> None: ...
    def add_box(self, min: _ArrayLike, max: _ArrayLike, material: str, **kw: Any) -> None: ...
    def add_mesh(self, file: _PathLike, material: str, **kw: Any) -> None: ...
    def add_luminaire(
        self,
        file: _PathLike,
        position: _ArrayLike,
        *,
        aim: Optional[_ArrayLike] = None,
        rotation: Optional[float] = None,
        flux_scale: Optional[float] = None,
        name: Optional[str] = None,
        opening: Optional[Dict[str, Any]] = None,
    ) -> None: ...
    def add_grid(self, **kw: Any) -> None: ...
    def set_unit(self, unit: Optional[str]) -> None: ...
    def set_meshing(self, **kw: Any) -> None: ...
    def set_form_factors(self, **kw: Any) -> None: ...
    def set_solver(self, **kw: Any) -> None: ...
    def set_render(self, **kw: Any) -> None: ...
    def set_thermal(self, **kw: Any) -> None: ...
    @property
    def materials(self) -> Dict[str, Dict[str, Any]]: ...
    @property
    def object_names(self) -> List[str]: ...
    @property
    def bands(self) -> int: ...
    @property
    def is_complete(self) -> bool: ...
    def solve(
        self,
        method: Optional[str] = None,
        solver: Optional[str] = None,
        *,
        element_size: Optional[float] = None,
        tolerance: Optional[float] = None,
        max_iterations: Optional[int] = None,
        relaxation: Optional[float] = None,
        seed: Optional[int] = None,
        progress: Optional[_Progress] = None,
    ) -> Solution:
        """Solves a copy of the scene made when the call starts: the Scene may be changed
        meanwhile (another thread, the progress callback), which changes the next solve only."""
        ...
    def prepare(
        self,
        method: Optional[str] = None,
        *,
        element_size: Optional[float] = None,
        seed: Optional[int] = None,
        progress: Optional[_Progress] = None,
    ) -> Prepared:
        """Like solve, on a copy of the scene made when the call starts."""
        ...
    def _repr_png_(self) -> Optional[bytes]: ...

@final
class Prepared:
    def solve(
        self,
        solver: Optional[str] = None,
        *,
        tolerance: Optional[float] = None,
        max_iterations: Optional[int] = None,
        relaxation: Optional[float] = None,
        progress: Optional[_Progress] = None,
    ) -> Solution: ...
    @property
    def n_elements(self) -> int: ...
    @property
    def timings(self) -> Dict[str, float]: ...

@final
class Solution:
    @property
    def n_elements(self) -> int: ...
    @property
    def bands(self) -> int: ...
    @property
    def radiosity(self) -> npt.NDArray[np.float64]: ...
    @property
    def display_radiosity(self) -> npt.NDArray[np.float64]: ...
    @property
    def emission(self) -> npt.NDArray[np.float64]: ...
    @property
    def reflectance(self) -> npt.NDArray[np.float64]: ...
    @property
    def areas(self) -> npt.NDArray[np.float64]: ...
    @property
    def exposed(self) -> npt.NDArray[np.float64]: ...
    @property
    def normals(self) -> npt.NDArray[np.float64]: ...
    @property
    def centroids(self) -> npt.NDArray[np.float64]: ...
    @property
    def vertices(self) -> npt.NDArray[np.float64]: ...
    @property
    def corners(self) -> npt.NDArray[np.uint32]: ...
    @property
    def triangles(self) -> npt.NDArray[np.uint32]: ...
    @property
    def triangle_elements(self) -> npt.NDArray[np.uint32]: ...
    @property
    def vertex_colors(self) -> npt.NDArray[np.float64]: ...
    @property
    def element_objects(self) -> npt.NDArray[np.uint32]: ...
    @property
    def object_names(self) -> List[str]: ...
    @property
    def coupling(self) -> npt.NDArray[np.float32]: ...
    @property
    def symmetric(self) -> bool: ...
    def form_factors(self, sparse: bool = False, threshold: float = 0.0) -> Any: ...
    @property
    def history(self) -> Dict[str, npt.NDArray[Any]]: ...
    @property
    def iterations(self) -> int: ...
    @property
    def converged(self) -> bool: ...
    @property
    def solver(self) -> str: ...
    @property
    def method(self) -> str: ...
    @property
    def timings(self) -> Dict[str, float]: ...
    @property
    def form_factor_stats(self) -> Dict[str, float]: ...
    def illuminance(self, *, progress: Optional[_Progress] = None) -> Dict[str, Dict[str, Any]]: ...
    def render(
        self,
        width: Optional[int] = None,
        height: Optional[int] = None,
        *,
        samples_per_pixel: Optional[int] = None,
        mode: Optional[str] = None,
        progress: Optional[_Progress] = None,
    ) -> npt.NDArray[np.float32]: ...
    def save_image(
        self,
        path: _PathLike,
        width: Optional[int] = None,
        height: Optional[int] = None,
        *,
        samples_per_pixel: Optional[int] = None,
        mode: Optional[str] = None,
        exposure: Optional[float] = None,
        tone_mapping: Optional[str] = None,
        progress: Optional[_Progress] = None,
    ) -> None: ...
    def png(
        self,
        width: Optional[int] = None,
        height: Optional[int] = None,
        *,
        exposure: Optional[float] = None,
        tone_mapping: Optional[str] = None,
    ) -> bytes: ...
    def _repr_png_(self) -> bytes: ...

@final
class ViewFactors:
    @property
    def names(self) -> List[str]: ...
    @property
    def areas(self) -> npt.NDArray[np.float64]: ...
    @property
    def coupling(self) -> npt.NDArray[np.float32]: ...
    @property
    def matrix(self) -> npt.NDArray[np.float64]: ...
    def to_sparse(self, threshold: float = 0.0) -> Any: ...
    def summary(self) -> Dict[str, float]: ...
    @property
    def enforce_change(self) -> Optional[float]: ...
    @property
    def warnings(self) -> List[str]: ...
    @property
    def stats(self) -> Dict[str, float]: ...
    def save(self, path: _PathLike, threshold: float = 0.0) -> None: ...
    def __len__(self) -> int: ...

@final
class Facets:
    def __new__(
        cls,
        source: Union[_PathLike, Scene, Facets, Sequence[_ArrayLike]],
        *,
        names: Optional[Sequence[str]] = None,
        allow_outside_files: bool = False,
    ) -> Facets: ...
    @property
    def names(self) -> List[str]: ...
    @property
    def mesh_hash(self) -> str: ...
    @property
    def warnings(self) -> List[str]: ...
    def to_bytes(self) -> bytes: ...
    @staticmethod
    def from_bytes(data: bytes) -> Facets: ...
    def __reduce__(self) -> Any: ...
    def __len__(self) -> int: ...

def shard_rows(n: int, rows_per_task: int, method: Optional[str] = None) -> List[Tuple[int, int]]: ...
def view_factor_shard(
    facets: Facets,
    start: int,
    end: int,
    *,
    method: Optional[str] = None,
    obstruction: bool = True,
    element_size: Optional[float] = None,
    quadrature: Optional[float] = None,
    rays: Optional[int] = None,
    resolution: Optional[int] = None,
) -> bytes: ...
def merge_view_factor_shards(
    shards: Sequence[bytes], *, groups: bool = False, enforce: Sequence[str] = ...
) -> ViewFactors: ...
