"""radiosity.distributed: view-factor matrices and scene sweeps on a Dask cluster.

Needs Dask (``pip install "./crates/radiosity-py[distributed]"``: dask, distributed, scipy).

>>> from dask.distributed import Client, LocalCluster
>>> import radiosity.distributed as rd
>>> client = Client(LocalCluster(n_workers=2, threads_per_worker=1))
>>> F = rd.viewfactors("city.obj", client, rows_per_task=512)     # scipy.sparse CSR
>>> results = rd.sweep(scene, [{"materials": {"wall": {"reflectance": 0.5}}}], client)

Every task is pure: a shard of rows depends only on the facets, the options and its rows (the
random streams are keyed by element indices), so Dask may run it again anywhere. A worker lost
mid-run loses only the results it held; the scheduler runs those tasks again on the workers
left, and the merge checks that every row is there exactly once. The result is bit for bit the
single-process ``radiosity.view_factors(...)``. See docs/distributed.md.
"""

from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence

try:
    import dask  # type: ignore[import-not-found, unused-ignore]  # noqa: F401
    from dask import distributed as _distributed  # type: ignore[import-not-found, unused-ignore]
except ImportError as _error:  # pragma: no cover - exercised without dask
    raise ImportError(
        "radiosity.distributed needs Dask: install the extra with "
        "`pip install \"./crates/radiosity-py[distributed]\"` (or `pip install dask distributed`)"
        f" ({_error})"
    ) from _error

import numpy as np

from . import _radiosity
from . import errors as _radiosity_errors
from ._radiosity import Facets, Scene

__all__ = ["viewfactors", "shards", "sweep", "solve_variant", "Facets"]

# the options of a shard, as radiosity.view_factors names them
_SHARD_OPTIONS = ("method", "obstruction", "element_size", "quadrature", "rays", "resolution")


def _shard(facets: Facets, start: int, end: int, options: Dict[str, Any]) -> bytes:
    """One shard's bytes (a pure function of its arguments)."""
    return _radiosity.view_factor_shard(facets, start, end, **options)


def _show(futures: List[Any], progress: bool) -> None:
    if progress and futures:
        _distributed.progress(futures)


def shards(
    mesh: Any,
    client: Any,
    rows_per_task: int = 256,
    *,
    names: Optional[Sequence[str]] = None,
    allow_outside_files: bool = False,
    progress: bool = True,
    **options: Any,
) -> List[bytes]:
    """The shards' bytes of the view-factor matrix of ``mesh`` (a mesh file, a scene or .toml,
    polygons, or ``Facets``), computed as Dask tasks of about ``rows_per_task`` rows each (of
    about equal work). The facets are read here once and sent to the cluster once.
    ``options``: ``method``, ``obstruction``, ``element_size``, ``quadrature``, ``rays``,
    ``resolution``, as for ``radiosity.view_factors``."""
    unknown = sorted(set(options) - set(_SHARD_OPTIONS))
    if unknown:
        raise TypeError(
            f"unknown option(s) {', '.join(unknown)}; the options are {', '.join(_SHARD_OPTIONS)}"
        )
    facets = mesh if isinstance(mesh, Facets) else Facets(mesh, names=names, allow_outside_files=allow_outside_files)
    ranges = _radiosity.shard_rows(len(facets), rows_per_task, options.get("method"))
    # the facets go to the cluster once, as the bytes of a task whose result every worker fetches
    # once; unlike client.scatter's data, the scheduler can make it again if workers are lost.
    # The keys hold a token of those bytes (geometry, names, groups and the scene's settings, not
    # only the mesh hash of the geometry): equal keys must mean equal results
    data = facets.to_bytes()
    token = dask.base.tokenize(data)
    loaded = client.submit(Facets.from_bytes, data, key=f"radiosity-facets-{token}", pure=True)
    futures = [
        client.submit(
            _shard,
            loaded,
            start,
            end,
            dict(options),
            key=f"radiosity-shard-{token}-{start}-{end}-{_token(options)}",
            pure=True,
        )
        for start, end in ranges
    ]
    _show(futures, progress)
    return client.gather(futures)


def _token(options: Mapping[str, Any]) -> str:
    return dask.base.tokenize(sorted(options.items()))


def viewfactors(
    mesh: Any,
    client: Any,
    rows_per_task: int = 256,
    *,
    names: Optional[Sequence[str]] = None,
    groups: bool = False,
    enforce: Sequence[str] = (),
    threshold: float = 0.0,
    allow_outside_files: bool = False,
    progress: bool = True,
    **options: Any,
) -> Any:
    """The view-factor matrix F of ``mesh`` as a ``scipy.sparse`` CSR array, its rows computed
    as Dask tasks (see ``shards``), merged here (checked: one mesh, one set of options, every
    row once), then ``groups`` and ``enforce`` ("reciprocity", "closure") as in
    ``radiosity.view_factors``; entries at or below ``threshold`` are dropped. Bit for bit the
    single-process result."""
    parts = shards(
        mesh,
        client,
        rows_per_task,
        names=names,
        allow_outside_files=allow_outside_files,
        progress=progress,
        **options,
    )
    merged = _radiosity.merge_view_factor_shards(parts, groups=groups, enforce=list(enforce))
    return merged.to_sparse(threshold)


def _apply(scene: Scene, variant: Mapping[str, Any]) -> Dict[str, Any]:
    """Applies a variant's scene changes to ``scene``; returns its ``solve`` and ``render``
    keywords."""
    known = {"materials", "camera", "meshing", "form_factors", "solver", "render", "solve", "image"}
    unknown = sorted(set(variant) - known)
    if unknown:
        raise ValueError(
            f"unknown key(s) {', '.join(unknown)} in a variation; the keys are {', '.join(sorted(known))}"
        )
    for name, material in variant.get("materials", {}).items():
        current = dict(scene.materials.get(name, {}))
        current.update(material)
        scene.add_material(name, **current)
    if "camera" in variant:
        scene.set_camera(**variant["camera"])
    for section in ("meshing", "form_factors", "solver", "render"):
        if section in variant:
            getattr(scene, f"set_{section}")(**variant[section])
    return {"solve": dict(variant.get("solve", {})), "image": variant.get("image", {})}


def solve_variant(scene: Scene, variant: Mapping[str, Any]) -> Dict[str, Any]:
    """Solves (and renders) one variant of ``scene`` in this process: what each task of ``sweep``
    runs. Returns ``{"image": float32 (H, W, 3) or None, "objects": {name: mean radiosity per
    band, area-weighted}, "iterations": int}``."""
    scene = _copy(scene)
    calls = _apply(scene, variant)
    solution = scene.solve(**calls["solve"])
    image = None if calls["image"] is None else solution.render(**calls["image"])
    objects: Dict[str, np.ndarray] = {}
    owner = solution.element_objects
    area = solution.areas * solution.exposed
    b = solution.radiosity
    for k, name in enumerate(solution.object_names):
        mask = owner == k
        total = area[mask].sum()
        objects[name] = (b[mask] * area[mask, None]).sum(axis=0) / total if total > 0 else np.zeros(b.shape[1])
    return {"image": image, "objects": objects, "iterations": solution.iterations}


def _copy(scene: Scene) -> Scene:
    import pickle

    return pickle.loads(pickle.dumps(scene))


def sweep(
    scene: Scene,
    variations: Sequence[Mapping[str, Any]],
    client: Any,
    *,
    progress: bool = True,
) -> List[Dict[str, Any]]:
    """Solves and renders each variant of ``scene`` as a Dask task; results in the order of
    ``variations`` (each as ``solve_variant`` returns it). A variant is a dict of changes:
    ``materials`` ({name: {reflectance, emission, ...}}, merged into the scene's material),
    ``camera`` (``set_camera`` keywords), ``meshing``/``form_factors``/``solver``/``render``
    (``set_*`` keywords), ``solve`` (``scene.solve`` keywords), ``image`` (``render`` keywords,
    or None for no image). The scene is sent once; tasks are pure."""
    for k, variant in enumerate(variations):
        # the keys are checked here, before any task runs
        try:
            _apply(_copy(scene), variant)
        except (ValueError, TypeError, _radiosity_errors.RadiosityError) as e:
            raise ValueError(f"variation {k}: {e}") from e
    # the scene goes to the cluster once, as a task (its pickle is its text), made again if lost
    token = dask.base.tokenize(scene.to_toml())
    loaded = client.submit(_copy, scene, key=f"radiosity-scene-{token}", pure=True)
    futures = [
        client.submit(solve_variant, loaded, variant, key=f"radiosity-variant-{token}-{k}-{dask.base.tokenize(variant)}", pure=True)
        for k, variant in enumerate(variations)
    ]
    _show(futures, progress)
    return client.gather(futures)
