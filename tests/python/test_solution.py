"""Solutions: numpy arrays without copies, geometry, form factors, history, renders."""

import numpy as np
import pytest

import radiosity


def test_arrays_are_read_only_views(cornell_solution):
    sol = cornell_solution
    n, b = sol.n_elements, sol.bands
    for name, shape, dtype in [
        ("radiosity", (n, b), np.float64),
        ("emission", (n, b), np.float64),
        ("reflectance", (n, b), np.float64),
        ("areas", (n,), np.float64),
        ("normals", (n, 3), np.float64),
        ("centroids", (n, 3), np.float64),
        ("corners", (n, 4), np.uint32),
        ("coupling", (n, n), np.float32),
        ("element_objects", (n,), np.uint32),
    ]:
        a = getattr(sol, name)
        assert a.shape == shape and a.dtype == dtype, name
        assert not a.flags.owndata and not a.flags.writeable, name
        assert a.base is not None, name
    with pytest.raises(ValueError):
        sol.radiosity[0, 0] = 1.0
    # two views share the same memory
    assert np.shares_memory(sol.radiosity, sol.radiosity)
    assert sol.vertices.shape[1] == 3 and sol.vertex_colors.shape == (len(sol.vertices), b)


def test_views_outlive_the_solution():
    arr = radiosity.Scene.cornell_box().solve(element_size=200).radiosity
    total = float(arr.sum())
    import gc

    gc.collect()
    assert float(arr.sum()) == total and total > 0


def test_geometry_is_consistent(cornell_solution):
    sol = cornell_solution
    v, t = sol.vertices, sol.triangles
    cross = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    tri_area = 0.5 * np.linalg.norm(cross, axis=1)
    per_element = np.bincount(sol.triangle_elements, weights=tri_area, minlength=sol.n_elements)
    np.testing.assert_allclose(per_element, sol.areas, rtol=1e-6)
    # triangles face the way of their element's normal (counter-clockwise seen from the front)
    facing = np.einsum("ij,ij->i", cross, sol.normals[sol.triangle_elements])
    assert (facing > 0).all()
    np.testing.assert_allclose(np.linalg.norm(sol.normals, axis=1), 1.0, rtol=1e-12)
    # the light emits; the walls do not
    light = sol.object_names.index("light")
    assert (sol.emission[sol.element_objects == light] > 0).all()
    assert (sol.emission[sol.element_objects != light] == 0).all()


def test_radiosity_satisfies_the_equation(cornell_solution):
    sol = cornell_solution
    F = sol.form_factors()
    B, E, rho = sol.radiosity, sol.emission, sol.reflectance
    residual = np.abs(E + rho * (F @ B) - B).max() / B.max()
    assert residual < 1e-5
    # reciprocity of a pair method, from the coupling view: A_i F_ij = A_j F_ji
    G = sol.coupling.astype(np.float64)
    np.testing.assert_array_equal(G, G.T)
    assert sol.symmetric


def test_sparse_form_factors_match_dense(cornell_solution):
    scipy_sparse = pytest.importorskip("scipy.sparse")
    dense = cornell_solution.form_factors()
    S = cornell_solution.form_factors(sparse=True)
    assert scipy_sparse.issparse(S) and S.shape == dense.shape
    np.testing.assert_array_equal(S.toarray(), dense)
    T = cornell_solution.form_factors(sparse=True, threshold=1e-3)
    assert T.nnz == int((np.abs(dense) > 1e-3).sum())


def test_history_converges(cornell_solution):
    h = cornell_solution.history
    assert set(h) == {"iteration", "elapsed", "residual", "unshot"}
    assert len(h["residual"]) == cornell_solution.iterations
    assert cornell_solution.converged and h["residual"][-1] < 1e-6 < h["residual"][0]
    assert (np.diff(h["elapsed"]) >= 0).all()


def test_render_array_and_png(cornell_solution, tmp_path):
    img = cornell_solution.render(width=40)
    assert img.shape == (40, 40, 3) and img.dtype == np.float32 and img.flags.c_contiguous
    assert img.min() >= 0 and 0.05 < img.mean() < 1.0
    # the left wall is red, the right wall green
    left, right = img[20, 2], img[20, 37]
    assert left[0] > 2 * left[1] and right[1] > 2 * right[0]
    assert cornell_solution.render(30, 20).shape == (20, 30, 3)
    # deterministic
    np.testing.assert_array_equal(img, cornell_solution.render(width=40))
    cornell_solution.save_image(tmp_path / "c.png", 40)
    png = (tmp_path / "c.png").read_bytes()
    assert png == cornell_solution.png(40)
    assert cornell_solution._repr_png_()[:4] == b"\x89PNG"
    # the linear file holds the rendered array
    radiosity.write_image(tmp_path / "c.pfm", img)
    raw = (tmp_path / "c.pfm").read_bytes()
    header_end = raw.index(b"-1.0\n") + 5
    pfm = np.frombuffer(raw[header_end:], dtype="<f4").reshape(40, 40, 3)[::-1]
    np.testing.assert_array_equal(pfm, img)


def test_gather_mode_renders(cornell_solution):
    a = cornell_solution.render(width=24, mode="gather", samples_per_pixel=1)
    b = cornell_solution.render(width=24)
    assert a.shape == b.shape and abs(a.mean() - b.mean()) < 0.25 * b.mean()
