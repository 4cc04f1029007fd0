"""Building a scene in code with the keys of the scene format: a room (an inward box), a
light polygon, two blocks (boxes with transforms), and a pyramid read from an OBJ file.

    python examples/python/modeling.py [OUTPUT_DIR] [--quick]

Every call is checked as it is made, with the messages a scene file would get.
"""

import pathlib
import sys

import numpy as np

import radiosity

here = pathlib.Path(__file__).resolve().parent
out = pathlib.Path(next((a for a in sys.argv[1:] if not a.startswith("--")), "."))
quick = "--quick" in sys.argv

scene = radiosity.Scene()
scene.set_camera(eye=[2.5, 1.6, 6.5], look_at=[2.5, 1.2, 2], fov=50, resolution=[320, 240])
scene.add_material("wall", reflectance=0.7)
scene.add_material("red", reflectance=[0.7, 0.15, 0.1])
scene.add_material("blue", reflectance=[0.1, 0.2, 0.7])
scene.add_material("lamp", reflectance=0.5, emission=[20.0, 18.0, 15.0])

# the room: a box whose faces point inward
scene.add_box(min=[0, 0, 0], max=[5, 3, 7], material="wall", inward=True, name="room")
# a ceiling light, counter-clockwise seen from below
scene.add_polygon(
    vertices=np.array([[2, 2.99, 2], [3, 2.99, 2], [3, 2.99, 3], [2, 2.99, 3]]),
    material="lamp",
    name="light",
)
# blocks placed by transforms: scale, then rotate, then translate
scene.add_box([0, 0, 0], [1, 1, 1], "red", name="cube", transform={"rotate": {"axis": [0, 1, 0], "degrees": 30}, "translate": [1, 0, 2]})
scene.add_box([-0.4, 0, -0.4], [0.4, 1, 0.4], "blue", name="pillar", transform={"scale": [1, 1.8, 1], "translate": [3.6, 0, 2.4]})
# an OBJ mesh, through the generic builder (the same keys as a [[objects]] table)
scene.add_object("mesh", "wall", name="pyramid", file=here / "data" / "pyramid.obj", transform={"scale": 0.8, "translate": [2.4, 0, 3.6]})
scene.set_meshing(element_size=0.6 if quick else 0.25)

print(scene, scene.object_names)
try:
    scene.add_box(min=[0, 0, 0], max=[1, 1, 1], material="wall", inwards=True)
except radiosity.SceneError as e:  # a typo gets the scene format's "did you mean"
    print(f"as expected: {e}")

solution = scene.solve(solver="gauss-seidel")
print(solution)
print(f"{solution.n_elements} elements, {len(solution.triangles)} triangles, {len(solution.vertices)} vertices")
solution.save_image(out / "modeling.png", width=160 if quick else None, tone_mapping="reinhard")
scene.save(out / "modeling.toml")  # the same scene as a file for `radiosity render`
print(f"wrote {out / 'modeling.png'} and {out / 'modeling.toml'}")
