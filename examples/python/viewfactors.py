"""View factors for engineers: between polygons given as arrays, checked against Howell's
closed forms, and between the faces of a mesh, grouped and made reciprocal and closed.

    python examples/python/viewfactors.py [OUTPUT_DIR]
"""

import pathlib
import sys

import numpy as np

import radiosity
from radiosity.closed_form import parallel_rectangles, perpendicular_rectangles

here = pathlib.Path(__file__).resolve().parent
out = pathlib.Path(next((a for a in sys.argv[1:] if not a.startswith("--")), "."))

# two directly opposed unit squares 1 apart (facing each other), and a perpendicular one
bottom = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
top = np.array([[0, 0, 1], [0, 1, 1], [1, 1, 1], [1, 0, 1]], float)
side = np.array([[0, 0, 0], [0, 1, 0], [0, 1, 1], [0, 0, 1]], float)
vf = radiosity.view_factors([bottom, top, side], names=["bottom", "top", "side"])
F = vf.matrix
print(vf, vf.names)
print(np.array2string(F, precision=5))
print(f"F(bottom→top) = {F[0, 1]:.6f}, Howell C-11: {parallel_rectangles(1, 1, 1):.6f}")
print(f"F(bottom→side) = {F[0, 2]:.6f}, Howell C-14: {perpendicular_rectangles(1, 1, 1):.6f}")

# the faces of a mesh: the inside of a pyramid (faces pointing in), a closed enclosure, so
# every row sums to 1; `groups=True` sums faces by OBJ group (sides, base)
mesh = here / "data" / "pyramid-interior.obj"
faces = radiosity.view_factors(mesh)
print(faces, faces.summary())
groups = radiosity.view_factors(mesh, groups=True)
print(groups.names, np.array2string(groups.matrix, precision=4))

# a closed room: the six faces of an inward box, summed by object and made exact
room = radiosity.Scene()
room.add_material("wall", reflectance=0.5)
room.add_box(min=[0, 0, 0], max=[4, 3, 5], material="wall", inward=True, name="room")
room.add_box(min=[1, 0.5, 1], max=[2, 1.5, 2], material="wall", name="crate")
room.set_camera(eye=[2, 1.5, 4.9], look_at=[2, 1.5, 0], fov=60, resolution=[8, 8])
by_object = radiosity.view_factors(room, groups=True, enforce=["reciprocity", "closure"])
print(by_object.names, np.array2string(by_object.matrix, precision=4))
print(f"largest change made by enforcing: {by_object.enforce_change:.2e}")

# sparse, for large meshes (scipy is optional)
try:
    S = faces.to_sparse(threshold=1e-9)
    print(f"sparse: {S.nnz} of {S.shape[0] * S.shape[1]} entries")
except ImportError as e:
    print(e)
faces.save(out / "pyramid-F.npz")
print(f"wrote {out / 'pyramid-F.npz'}")
