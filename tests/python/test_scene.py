"""Scenes: loading, building in code with the keys of the scene format, known answers."""

import numpy as np
import pytest

import radiosity
from conftest import closed_room

SOLVERS = ["direct", "jacobi", "gauss-seidel", "shooting"]
METHODS = ["analytic", "exact", "differential", "hemicube", "hemisphere", "monte-carlo"]


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("method", METHODS)
def test_every_solver_and_method_solves_the_equation(solver, method):
    s = closed_room(reflectance=0.5, emission=1.0, element_size=1.0)
    sol = s.solve(method=method, solver=solver, tolerance=1e-10)
    assert sol.solver == solver and sol.method == method
    F, B = sol.form_factors(), sol.radiosity
    np.testing.assert_allclose(sol.emission + sol.reflectance * (F @ B), B, rtol=1e-6)
    if method in ("analytic", "exact", "hemicube", "hemisphere"):
        # rows of F sum to 1 in a closed room, so B = E / (1 − ρ) = 2 everywhere (the
        # differential and Monte-Carlo methods overshoot for elements that touch: left out)
        tol = {"analytic": 2e-3, "exact": 2e-3}.get(method, 3e-2)
        np.testing.assert_allclose(B, 2.0, rtol=tol)


def test_load_matches_builtin_and_from_toml(root):
    path = root / "examples" / "cornell-box.toml"
    a = radiosity.load(path)
    b = radiosity.Scene.cornell_box()
    c = radiosity.Scene.from_toml(path.read_text(), name="x.toml")
    assert a.object_names == b.object_names == c.object_names
    assert len(a.object_names) == 16 and a.bands == 3
    assert a.to_toml() == path.read_text()
    ra = a.solve(element_size=150).radiosity
    rc = c.solve(element_size=150).radiosity
    np.testing.assert_array_equal(ra, rc)  # deterministic


def test_built_scene_round_trips_through_toml(tmp_path, room):
    path = tmp_path / "room.toml"
    room.save(path)
    again = radiosity.load(path)
    assert again.object_names == ["room"]
    np.testing.assert_array_equal(again.solve().radiosity, room.solve().radiosity)
    d = room.to_dict()
    assert d["objects"][0]["type"] == "box" and d["objects"][0]["inward"] is True
    assert room.materials["glow"]["reflectance"] == 0.5


def test_generic_add_object_equals_typed_helpers():
    def base():
        s = radiosity.Scene()
        s.set_camera(eye=[0, 0, 5], look_at=[0, 0, 0], fov=40, resolution=[8, 8])
        s.add_material("m", reflectance=[0.5, 0.4, 0.3], emission=1)
        return s

    a, b = base(), base()
    sq = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float32)
    a.add_polygon(sq, "m", name="p")
    a.add_box([0, 0, -2], [1, 1, -1], "m", transform={"rotate": {"axis": [0, 0, 1], "degrees": 10}})
    b.add_object("polygon", "m", name="p", vertices=sq.tolist())
    b.add_object("box", "m", min=(0, 0, -2), max=(1, 1, -1), transform={"rotate": {"axis": [0, 0, 1], "degrees": 10}})
    assert a.to_toml() == b.to_toml()
    assert a.object_names == ["p", "box1"]


def test_mesh_object_and_transform(root):
    obj = root / "examples" / "python" / "data" / "pyramid.obj"
    s = radiosity.Scene()
    s.set_camera(eye=[0, 1, 6], look_at=[0, 0.5, 0], fov=45, resolution=[8, 8])
    s.add_material("m", reflectance=0.5, emission=1.0)
    s.add_mesh(obj, "m", name="p", transform={"scale": 2})
    sol = s.solve(element_size=10)
    # base 4 × 4 (scaled by 2) and four triangular sides of base 4 and slant height sqrt(3² + 2²)
    area = 16 + 4 * 0.5 * 4 * np.sqrt(13)
    assert sol.areas.sum() == pytest.approx(area, rel=1e-9)
    # a convex object sees none of itself: B = E
    np.testing.assert_allclose(sol.radiosity, 1.0, rtol=1e-12)


def test_settings_sections_and_prepare(room):
    room.set_solver(method="jacobi", tolerance=1e-8)
    room.set_form_factors(visibility_rays=4, seed=3)
    assert room.solve().solver == "jacobi"
    room.set_solver(method=None)  # back to the default
    assert room.solve().solver == "gauss-seidel"
    prepared = room.prepare()
    results = {s: prepared.solve(solver=s, tolerance=1e-10).radiosity for s in SOLVERS}
    for s in SOLVERS:
        np.testing.assert_allclose(results[s], results["direct"], rtol=1e-6)
    assert prepared.n_elements == 6 * 16


def test_incomplete_scene_and_repr_png(room):
    s = radiosity.Scene()
    assert not s.is_complete and s._repr_png_() is None
    s.add_material("m", reflectance=0.5)  # checked without a camera
    with pytest.raises(radiosity.SceneError, match=r"missing required table `\[camera\]`"):
        s.solve()
    png = room._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert int.from_bytes(png[16:20], "big") == 16 and int.from_bytes(png[20:24], "big") == 12


def test_schema_is_the_documented_one(root):
    assert radiosity.schema() + "\n" == (root / "docs" / "scene.schema.json").read_text()
