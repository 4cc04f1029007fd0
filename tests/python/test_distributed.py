"""radiosity.distributed on a real LocalCluster of 2 worker processes: sharded view factors are
the single-process matrix bit for bit, also when a worker is killed mid-run; merges of
mismatched, overlapping or gappy shards are refused; a sweep of 4 variants equals 4 separate
solves; progress is Dask's progress bar. scripts/test.sh installs the extra `[distributed]` and
fails on a skipped test (RADIOSITY_NO_SKIPS), so CI runs them all; elsewhere they are skipped
where Dask is not installed. The message without Dask is tested always."""

import collections
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

import radiosity


def box(lo, hi, inward):
    """The six faces of a box as polygons (counter-clockwise seen from outside, or inside)."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    faces = [
        [[x0, y0, z0], [x0, y0, z1], [x0, y1, z1], [x0, y1, z0]],
        [[x1, y0, z0], [x1, y1, z0], [x1, y1, z1], [x1, y0, z1]],
        [[x0, y0, z0], [x1, y0, z0], [x1, y0, z1], [x0, y0, z1]],
        [[x0, y1, z0], [x0, y1, z1], [x1, y1, z1], [x1, y1, z0]],
        [[x0, y0, z0], [x0, y1, z0], [x1, y1, z0], [x1, y0, z0]],
        [[x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]],
    ]
    return [f[::-1] for f in faces] if inward else faces


def grid_room(k):
    """A room whose faces are cut into k × k facets, with a block in it: obstruction."""
    polygons = []
    for face in box([0, 0, 0], [4, 3, 5], inward=True):
        a, b, _, d = (np.array(p, float) for p in face)
        u, v = (b - a) / k, (d - a) / k
        for i in range(k):
            for j in range(k):
                o = a + i * u + j * v
                polygons.append([o, o + u, o + u + v, o + v])
    return polygons + box([1, 0, 1], [2, 1, 3], inward=False)


def test_without_dask_the_message_names_the_extra():
    code = "import sys; sys.modules['dask'] = None; import radiosity.distributed"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode != 0
    assert "ImportError" in run.stderr and "[distributed]" in run.stderr, run.stderr


def test_merges_of_bad_shard_sets_are_refused():
    facets = radiosity.Facets(grid_room(2))
    n = len(facets)
    shard = lambda a, b, **kw: radiosity._radiosity.view_factor_shard(facets, a, b, rays=4, **kw)  # noqa: E731
    merge = radiosity._radiosity.merge_view_factor_shards
    with pytest.raises(radiosity.InvalidArgument, match="shard 1: rows 5:9 overlap the rows of shard 0"):
        merge([shard(0, 6), shard(5, 9), shard(9, n)])
    with pytest.raises(radiosity.InvalidArgument, match="rows 6:9 are in no shard"):
        merge([shard(0, 6), shard(9, n)])
    with pytest.raises(radiosity.InvalidArgument, match="shard 1: the shard's settings differ"):
        merge([shard(0, 6), radiosity._radiosity.view_factor_shard(facets, 6, n, rays=16)])
    other = radiosity.Facets(grid_room(2)[:-1] + [box([1, 0, 1], [2, 1.5, 3], False)[-1]])
    with pytest.raises(radiosity.InvalidArgument, match="shard 1: the shard is of another mesh"):
        merge([shard(0, 6), radiosity._radiosity.view_factor_shard(other, 6, n, rays=4)])
    # and a whole set merges to the single run
    whole = radiosity.view_factors(facets, rays=4)
    merged = merge([shard(9, n), shard(0, 9)])
    np.testing.assert_array_equal(merged.coupling, whole.coupling)


def test_facets_pickle_bit_for_bit():
    import pickle

    facets = radiosity.Facets(grid_room(2))
    back = pickle.loads(pickle.dumps(facets))
    assert back.to_bytes() == facets.to_bytes() and back.mesh_hash == facets.mesh_hash


@pytest.fixture(scope="module")
def client():
    pytest.importorskip("scipy")
    pytest.importorskip("dask")
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0", worker_dashboard_address=":0"
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def same_csr(a, b):
    a, b = a.tocsr(), b.tocsr()
    assert a.shape == b.shape
    np.testing.assert_array_equal(a.indptr, b.indptr)
    np.testing.assert_array_equal(a.indices, b.indices)
    assert a.data.tobytes() == b.data.tobytes()


@pytest.mark.parametrize("method", ["analytic", "hemisphere"])
def test_sharded_equals_single_bit_for_bit(client, method):
    import radiosity.distributed as rd

    mesh = grid_room(2)
    rays = 16 if method == "analytic" else 256
    F = rd.viewfactors(mesh, client, rows_per_task=7, method=method, rays=rays, progress=False)
    single = radiosity.view_factors(mesh, method=method, rays=rays).to_sparse()
    same_csr(F, single)
    grouped = rd.viewfactors(mesh, client, rows_per_task=5, groups=True, enforce=["closure"], rays=rays, method=method, progress=False)
    same_csr(grouped, radiosity.view_factors(mesh, method=method, rays=rays, groups=True, enforce=["closure"]).to_sparse())


class KillFirstHolder:
    """A scheduler plugin (LocalCluster's scheduler runs in this process) that, when the first
    shard's result reaches a worker's memory, kills that worker's process outright (SIGKILL),
    there and then, in the scheduler's own thread: before any other transition, so the result
    is lost with the worker whatever the machine's load (no timing, no sleeps). It counts how
    many times each shard went to memory."""

    def __init__(self, scheduler, pids):
        self.scheduler, self.pids = scheduler, pids
        self.victim = None
        self.computed = collections.Counter()

    def transition(self, key, start, finish, *args, **kwargs):
        if finish != "memory" or not str(key).startswith("radiosity-shard-"):
            return
        self.computed[str(key)] += 1
        if self.victim is None:
            holders = self.scheduler.tasks[key].who_has or ()
            self.victim = next(iter(holders)).address
            os.kill(self.pids[self.victim], signal.SIGKILL)


def test_a_worker_killed_mid_run_still_gives_the_whole_matrix(client):
    import radiosity.distributed as rd

    mesh = grid_room(3)  # 60 facets, 15 tasks
    single = radiosity.view_factors(mesh, rays=16).to_sparse()
    client.wait_for_workers(2, timeout=120)
    scheduler = client.cluster.scheduler
    watch = KillFirstHolder(scheduler, client.run(os.getpid))
    scheduler.add_plugin(watch, name="kill-first-holder")
    try:
        F = rd.viewfactors(mesh, client, rows_per_task=4, rays=16, progress=False)
    finally:
        scheduler.remove_plugin(name="kill-first-holder")
    same_csr(F, single)
    tasks = len(radiosity._radiosity.shard_rows(len(radiosity.Facets(mesh)), 4, None))
    assert watch.victim is not None and watch.victim not in client.scheduler_info()["workers"]
    # every shard was computed, and the one lost with the worker was computed again
    assert len(watch.computed) == tasks
    assert sorted(watch.computed.values())[-1] == 2, watch.computed
    client.wait_for_workers(2, timeout=120)  # the nanny's new worker, for the tests after


def test_a_sweep_of_four_variants_equals_four_separate_solves(client):
    import radiosity.distributed as rd

    scene = radiosity.Scene.cornell_box()
    scene.set_meshing(element_size=150)
    variations = [
        {},
        {"materials": {"white": {"reflectance": 0.3}}},
        {"materials": {"light": {"radiance": [30, 20, 8]}}},
        {"camera": {"eye": [278, 273, -600], "look_at": [278, 273, 0], "fov": 50, "resolution": [24, 24]}},
    ]
    for v in variations:
        v["image"] = {"width": 24}
    results = rd.sweep(scene, variations, client, progress=False)
    assert len(results) == 4
    for v, r in zip(variations, results):
        alone = rd.solve_variant(scene, v)
        assert r["image"].tobytes() == alone["image"].tobytes()
        assert r["objects"].keys() == alone["objects"].keys()
        for name in r["objects"]:
            assert r["objects"][name].tobytes() == alone["objects"][name].tobytes()
    # a variant is the scene changed and solved: the darker walls give a darker image
    assert results[1]["image"].mean() < results[0]["image"].mean()
    # and the same as changing the scene by hand
    manual = radiosity.Scene.cornell_box()
    manual.set_meshing(element_size=150)
    manual.add_material("white", **{**manual.materials["white"], "reflectance": 0.3})
    assert manual.solve().render(width=24).tobytes() == results[1]["image"].tobytes()
    with pytest.raises(ValueError, match="variation 0: unknown key"):
        rd.sweep(scene, [{"colour": 1}], client, progress=False)


def test_progress_is_dask_s_progress_bar(client, capsys):
    import radiosity.distributed as rd

    mesh = grid_room(1)
    F = rd.viewfactors(mesh, client, rows_per_task=3, rays=4)
    same_csr(F, radiosity.view_factors(mesh, rays=4).to_sparse())
    shown = capsys.readouterr().out
    assert "100% Completed" in shown, shown
    scene = radiosity.Scene.cornell_box()
    scene.set_meshing(element_size=200)
    rd.sweep(scene, [{"image": None}], client)
    assert "100% Completed" in capsys.readouterr().out


class Recording:
    """A client that records the keys of the tasks submitted through it."""

    def __init__(self, client):
        self.client, self.keys = client, []

    def submit(self, *args, **kwargs):
        self.keys.append(kwargs["key"])
        return self.client.submit(*args, **kwargs)

    def __getattr__(self, name):
        return getattr(self.client, name)


def test_tasks_of_other_scenes_or_other_names_have_other_keys(client):
    """Pure tasks with equal keys share results in Dask: a key must name everything its result
    depends on (the facets' names and settings, not only the geometry's hash; the scene)."""
    import radiosity.distributed as rd

    mesh = grid_room(1)
    runs = []
    for names in (None, [f"f{k}" for k in range(len(mesh))]):
        facets = radiosity.Facets(mesh, names=names)
        runs.append(Recording(client))
        rd.viewfactors(facets, runs[-1], rows_per_task=4, rays=4, progress=False)
    assert radiosity.Facets(mesh).mesh_hash == radiosity.Facets(mesh, names=[f"f{k}" for k in range(len(mesh))]).mesh_hash
    assert set(runs[0].keys).isdisjoint(runs[1].keys)
    scenes = [radiosity.Scene.cornell_box() for _ in range(2)]
    scenes[1].add_material("white", **{**scenes[1].materials["white"], "reflectance": 0.3})
    sweeps = []
    for scene in scenes:
        scene.set_meshing(element_size=200)
        sweeps.append(Recording(client))
        rd.sweep(scene, [{"image": None}], sweeps[-1], progress=False)
    assert set(sweeps[0].keys).isdisjoint(sweeps[1].keys)
