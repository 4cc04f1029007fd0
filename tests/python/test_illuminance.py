"""Calculation grids from Python: the illuminance at each point as numpy arrays, with a known
answer (a point source over a plane, E = I cos³θ / h²), the split and the statistics."""

import numpy as np
import pytest

import radiosity


def downlight(path, i0=1000.0):
    """An isotropic IES file of i0 cd (LM-63-2002, one plane, γ every 10°)."""
    angles = " ".join(str(a) for a in range(0, 181, 10))
    values = " ".join(str(i0) for _ in range(19))
    path.write_text(
        "IESNA:LM-63-2002\n[TEST] isotropic\nTILT=NONE\n"
        f"1 -1 1 19 1 1 2 0 0 0\n1 1 0\n{angles}\n0\n{values}\n"
    )


def floor_scene(tmp_path, reflectance, opening=None):
    downlight(tmp_path / "iso.ies")
    s = radiosity.Scene.from_toml('[camera]\neye = [0, 8, 8]\nlook_at = [0, 0, 0]\nfov = 50\nresolution = [8, 8]\n',
                                  base_dir=str(tmp_path))
    s.set_unit("m")
    s.add_material("floor", reflectance=reflectance)
    s.add_polygon([[-5, 0, 5], [5, 0, 5], [5, 0, -5], [-5, 0, -5]], "floor", name="floor")
    s.add_box([-5, 3.9, -5], [5, 4.0, 5], "floor", name="ceiling")
    s.add_luminaire("iso.ies", [0, 3.8, 0], flux_scale=1.0, name="lamp", opening=opening)
    s.add_grid(name="desk", height=0.8, extent=[[-4, -4], [4, 4]], spacing=1.0)
    s.add_grid(name="floor points", surface="floor", spacing=2.5)
    s.set_meshing(element_size=1.0)
    s.set_solver(method="gauss-seidel")
    return s


def test_grids_as_numpy_arrays_with_a_known_answer(tmp_path):
    sol = floor_scene(tmp_path, 0.0).solve()
    grids = sol.illuminance()
    assert list(grids) == ["desk", "floor points"]
    g = grids["desk"]
    assert g["kind"] == "work plane" and g["shape"] == (8, 8)
    assert g["points"].shape == (64, 3) and g["eh"].dtype == np.float64
    x, z = g["points"][:, 0], g["points"][:, 2]
    h = 3.0
    cos = h / np.sqrt(x * x + z * z + h * h)
    np.testing.assert_allclose(g["eh_direct"], 1000.0 * cos**3 / h**2, rtol=1e-3)
    # ρ = 0: nothing reflects
    assert np.all(g["eh_indirect"] == 0) and np.all(g["ev_indirect"] == 0)
    st = g["statistics"]["horizontal"]
    assert st["mean"] == pytest.approx(g["eh"].mean())
    assert st["u0"] == pytest.approx(g["eh"].min() / g["eh"].mean())
    assert st["min_over_max"] == pytest.approx(g["eh"].min() / g["eh"].max())
    assert grids["floor points"]["shape"] is None and len(grids["floor points"]["eh"]) == 16


def test_the_split_sums_to_the_total(tmp_path):
    g = floor_scene(tmp_path, 0.5).solve().illuminance()["desk"]
    np.testing.assert_array_equal(g["eh"], g["eh_direct"] + g["eh_indirect"])
    np.testing.assert_array_equal(g["ev"], g["ev_direct"] + g["ev_indirect"])
    assert np.all(g["eh_indirect"] > 0)


def test_bad_grids_are_refused_with_their_place(tmp_path):
    s = floor_scene(tmp_path, 0.5)
    with pytest.raises(radiosity.SceneError) as e:
        s.add_grid(height=0.8, extent=[[0, 0], [1, 1]], spacing=0)
    assert "spacing of 0" in str(e.value)
    with pytest.raises(radiosity.SceneError) as e:
        s.add_grid(surface="flor")
    assert "did you mean `floor`" in str(e.value)
    s.add_grid(name="high", height=10, extent=[[0, 0], [1, 1]])
    with pytest.raises(radiosity.SceneError) as e:
        s.solve().illuminance()
    assert "outside the scene" in str(e.value)


def test_an_area_luminaire_from_python_and_its_bad_opening(tmp_path):
    s = floor_scene(tmp_path, 0.0)
    point = s.solve().illuminance()["desk"]["eh_direct"]
    # a 10 cm disk 3 m above the desk (30 times its size): the point's light within 0.1%
    area = floor_scene(tmp_path, 0.0, opening={"shape": "disk", "diameter": 0.1}).solve().illuminance()["desk"]
    np.testing.assert_allclose(area["eh_direct"], point, rtol=1e-3)
    assert not np.array_equal(area["eh_direct"], point)
    with pytest.raises(radiosity.SceneError) as e:
        s.add_luminaire("iso.ies", [0, 3.8, 0], opening={"shape": "disk", "diameter": 0.2, "width": 0.1})
    assert "has no `width`" in str(e.value)
