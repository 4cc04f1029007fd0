"""View factors: closed forms, meshes, scenes, groups, sparse and files."""

import numpy as np
import pytest

import radiosity
from radiosity.closed_form import parallel_rectangles, perpendicular_rectangles

BOTTOM = [[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0]]
TOP = [[0, 0, 0.5], [0, 1, 0.5], [2, 1, 0.5], [2, 0, 0.5]]
SIDE = [[0, 0, 0], [0, 1, 0], [0, 1, 3], [0, 0, 3]]


@pytest.mark.parametrize("method", ["analytic", "exact"])
def test_closed_forms(method):
    vf = radiosity.view_factors([BOTTOM, TOP, SIDE], names=["b", "t", "s"], method=method, obstruction=False)
    F = vf.matrix
    assert vf.names == ["b", "t", "s"] and F.shape == (3, 3)
    assert F[0, 1] == pytest.approx(parallel_rectangles(2, 1, 0.5), abs=1e-4)
    # bottom (2 wide across the shared edge of length 1) to side (3 high)
    assert F[0, 2] == pytest.approx(perpendicular_rectangles(1, 2, 3), abs=1e-4)
    np.testing.assert_allclose(vf.areas, [2, 2, 3])
    # reciprocity A_a F_ab = A_b F_ba
    G = vf.coupling.astype(np.float64)
    np.testing.assert_allclose(G, G.T, rtol=1e-6, atol=1e-9)


def test_enclosure_mesh_rows_sum_to_one(root):
    mesh = root / "examples" / "python" / "data" / "pyramid-interior.obj"
    vf = radiosity.view_factors(mesh)
    assert len(vf) == 5 and vf.names[0].startswith("sides/")
    np.testing.assert_allclose(vf.matrix.sum(axis=1), 1.0, atol=1e-4)
    s = vf.summary()
    assert abs(s["row_sum_mean"] - 1) < 1e-4 and s["rows"] == 5
    groups = radiosity.view_factors(mesh, groups=True)
    assert groups.names == ["sides", "base"]
    # the base sees only the sides; four triangles of base 2 and slant height √(1 + 1.5²)
    F = groups.matrix
    assert F[1, 1] == 0 and F[1, 0] == pytest.approx(1, abs=1e-4)
    a = groups.areas
    assert a[0] * F[0, 1] == pytest.approx(a[1] * F[1, 0], rel=1e-4)
    assert a[0] == pytest.approx(4 * np.sqrt(1 + 1.5**2), rel=1e-9) and a[1] == pytest.approx(4)


def test_scene_source_and_enforce(room):
    vf = radiosity.view_factors(room, groups=True, enforce=["reciprocity", "closure"])
    assert vf.names == ["room"] and vf.matrix[0, 0] == pytest.approx(1, abs=1e-6)
    assert vf.enforce_change is not None and vf.enforce_change < 1e-3
    with pytest.raises(radiosity.InvalidArgument, match="unknown value \"closed\""):
        radiosity.view_factors(room, enforce=["closed"])


def test_sparse_and_files(root, tmp_path):
    sparse = pytest.importorskip("scipy.sparse")
    mesh = root / "examples" / "python" / "data" / "pyramid-interior.obj"
    vf = radiosity.view_factors(mesh)
    S = vf.to_sparse()
    np.testing.assert_array_equal(S.toarray(), vf.matrix)
    vf.save(tmp_path / "F.npz")
    np.testing.assert_allclose(sparse.load_npz(tmp_path / "F.npz").toarray(), vf.matrix, rtol=1e-7)
    vf.save(tmp_path / "F.npy")
    np.testing.assert_array_equal(np.load(tmp_path / "F.npy"), vf.matrix)
    vf.save(tmp_path / "F.csv")
    assert (tmp_path / "F.csv").read_text().splitlines()[0].startswith("from\\to,sides/0")


def test_bad_polygons():
    with pytest.raises(radiosity.InvalidArgument, match="polygon 1 needs at least 3"):
        radiosity.view_factors([BOTTOM, [[0, 0, 0], [1, 0, 0]]])
    with pytest.raises(radiosity.InvalidArgument, match="2 names for 3 faces"):
        radiosity.view_factors([BOTTOM, TOP, SIDE], names=["a", "b"])



@pytest.mark.parametrize("visibility", ["clip", "rays"])
def test_visibility_keyword(visibility):
    # obstruction only lowers a factor, with either visibility (the core's obstructed known
    # answers are in tests/integration/obstructed.rs); a choice that does not apply is refused
    F = radiosity.view_factors([BOTTOM, TOP, SIDE], visibility=visibility).matrix
    assert 0 < F[0, 1] <= parallel_rectangles(2, 1, 0.5) + 1e-4
    assert 0 < F[0, 2] <= perpendicular_rectangles(1, 2, 3) + 1e-4
    with pytest.raises(radiosity.InvalidArgument, match="visibility"):
        radiosity.view_factors([BOTTOM, TOP], method="hemicube", visibility=visibility)
    with pytest.raises(radiosity.InvalidArgument, match="rays"):
        radiosity.view_factors([BOTTOM, TOP], visibility="clip", rays=64)
