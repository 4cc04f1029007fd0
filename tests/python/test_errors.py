"""Errors are Python exceptions with the messages of the CLI."""

import errno
import os
import pathlib
import subprocess

import pytest

import radiosity

BAD = """[camera]
eye = [0, 0, 5]
look_at = [0, 0, 0]
fov = 40
resolution = [8, 8]

[materials]
white = { reflectance = 0.5 }

[[objects]]
type = "box"
material = "whte"
min = [0, 0, 0]
max = [1, 1, 1]
"""


def test_scene_error_has_location_and_hint():
    with pytest.raises(radiosity.SceneError) as info:
        radiosity.Scene.from_toml(BAD, name="bad.toml")
    e = info.value
    assert isinstance(e, ValueError) and isinstance(e, radiosity.RadiosityError)
    assert (e.file, e.line, e.column) == ("bad.toml", 12, 12)
    assert e.message == "object `box0` uses the unknown material `whte`"
    assert "did you mean `white`?" in e.hint
    assert str(e).splitlines()[0] == "bad.toml:12:12: object `box0` uses the unknown material `whte`"
    assert e.source_text == BAD and BAD[e.span[0] : e.span[1]] == '"whte"'


def cli():
    exe = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", pathlib.Path(__file__).parents[2] / "target"))
    exe = exe / "release" / "radiosity"
    if not exe.exists():
        pytest.skip("the CLI is not built (cargo build --release)")
    return exe


def test_same_message_as_the_cli(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(BAD)
    with pytest.raises(radiosity.SceneError) as info:
        radiosity.load(path)
    run = subprocess.run([cli(), "render", path, "-o", tmp_path / "x.png"], capture_output=True, text=True)
    assert run.returncode == 1 and not (tmp_path / "x.png").exists()
    first, hint = str(info.value).splitlines()
    assert run.stderr.splitlines()[0] == "error: " + first
    assert info.value.hint in " ".join(run.stderr.split())


def test_missing_file_is_a_scene_error(tmp_path):
    with pytest.raises(radiosity.SceneError, match="cannot read scene file") as info:
        radiosity.load(tmp_path / "nope.toml")
    assert info.value.line == 0 and "check the path" in info.value.hint


def test_builder_errors_name_the_key_and_leave_the_scene_unchanged(room):
    before = room.to_toml()
    with pytest.raises(radiosity.SceneError, match=r"unknown key `inwards`") as info:
        room.add_box([0, 0, 0], [1, 1, 1], "glow", inwards=True)
    assert "did you mean `inward`?" in info.value.hint
    with pytest.raises(radiosity.SceneError, match="reflectance 1.5 of material `hot` is outside"):
        room.add_material("hot", reflectance=1.5)
    with pytest.raises(radiosity.SceneError, match="unknown value"):
        room.add_object("spheroid", "glow")
    with pytest.raises(radiosity.SceneError, match="has no `radius`"):
        room.add_object("sphere", "glow")
    with pytest.raises(radiosity.SceneError, match="has zero area"):
        room.add_polygon([[0, 0, 0], [1, 0, 0], [2, 0, 0]], "glow")
    with pytest.raises(TypeError, match="cannot use a value of type object"):
        room.add_box(object(), [1, 1, 1], "glow")
    assert room.to_toml() == before
    assert room.object_names == ["room"]


def test_solve_overrides_are_validated(room):
    with pytest.raises(radiosity.SceneError, match="did you mean `jacobi`"):
        room.solve(solver="jacobbi")
    with pytest.raises(radiosity.SceneError, match="tolerance` must be positive"):
        room.solve(tolerance=-1)
    with pytest.raises(radiosity.SceneError, match="must be a positive length"):
        room.solve(element_size=0)


def test_other_errors(room, tmp_path):
    sol = room.solve()
    with pytest.raises(radiosity.InvalidArgument, match="cannot tell the image format"):
        sol.save_image(tmp_path / "x.jpg")
    with pytest.raises(radiosity.InvalidArgument, match=r"unknown value \"gathr\""):
        sol.render(mode="gathr")
    with pytest.raises(radiosity.FileError) as info:
        sol.save_image(tmp_path / "no" / "such" / "dir.png")
    assert isinstance(info.value, OSError)
    with pytest.raises(radiosity.FileError):
        radiosity.view_factors(tmp_path / "missing.obj")
    with pytest.raises(radiosity.InvalidArgument, match="does not apply to hemicube"):
        radiosity.view_factors(tmp_path / "missing.obj", method="hemicube", obstruction=False)
    # 600 elements: the form factors (1.4 MiB) fit in 2 MiB, the direct solver's LU does not
    room.set_solver(method="direct", memory_budget_mib=2)
    big = room.prepare(element_size=0.2)
    with pytest.raises(radiosity.SolverError, match="the direct solver needs about") as info:
        big.solve()
    assert "gauss-seidel" in info.value.hint
    with pytest.raises(radiosity.InvalidArgument, match="over the memory budget of 2 MiB"):
        room.prepare(element_size=0.1)


def test_file_error_carries_the_systems_error(tmp_path):
    missing = tmp_path / "missing.obj"
    with pytest.raises(radiosity.FileError) as info:
        radiosity.view_factors(missing)
    e = info.value
    assert isinstance(e, OSError)
    assert e.errno == errno.ENOENT
    assert e.strerror == os.strerror(errno.ENOENT)
    assert e.filename == str(missing)
    assert str(missing) in str(e) and e.strerror in str(e) and "[Errno None]" not in str(e)
    assert "cannot read" in e.message
    # a file that was read but is wrong: no system error, the message alone
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 zebra\nf 1 2 3\n")
    with pytest.raises(radiosity.FileError) as info:
        radiosity.view_factors(bad)
    assert info.value.errno is None and info.value.strerror is None
    assert info.value.filename == str(bad)
    assert str(info.value).startswith(str(bad)) and "line 3" in str(info.value)


TRIANGLE_OBJ = "mtllib ../outside.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl lamp\nf 1 2 3\n"


def test_models_name_files_outside_their_folder_only_when_allowed(tmp_path):
    (tmp_path / "outside.mtl").write_text("newmtl lamp\nKd 0.5 0.5 0.5\nKe 1 1 1\n")
    model = tmp_path / "model"
    model.mkdir()
    (model / "m.obj").write_text(TRIANGLE_OBJ)
    with pytest.raises(radiosity.FileError, match="climbs out of the model's folder") as info:
        radiosity.view_factors(model / "m.obj")
    assert "allow_outside_files=True" in str(info.value)
    vf = radiosity.view_factors(model / "m.obj", allow_outside_files=True)
    assert vf.matrix.shape == (1, 1)
    scene = tmp_path / "s.toml"
    scene.write_text(
        "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 40\nresolution = [8, 8]\n"
        '[materials]\ng = { reflectance = 0.5 }\n[[objects]]\ntype = "mesh"\nmaterial = "g"\n'
        'file = "model/m.obj"\n'
    )
    with pytest.raises(radiosity.SceneError, match="climbs out") as info:
        radiosity.load(scene)
    assert info.value.line == 11
    s = radiosity.load(scene, allow_outside_files=True)
    # the choice stays with the scene as it is changed
    s.set_meshing(element_size=0.5)
    text = scene.read_text()
    with pytest.raises(radiosity.SceneError, match="climbs out"):
        radiosity.Scene.from_toml(text, base_dir=tmp_path)
    radiosity.Scene.from_toml(text, base_dir=tmp_path, allow_outside_files=True).set_meshing(element_size=0.5)


def test_sizes_and_counts_past_their_bounds(room):
    # the core's bounds (16384 pixels a side, 65536 samples), as in the CLI and scene files
    sol = room.solve()
    with pytest.raises(radiosity.InvalidArgument, match="outside 1 to 16384"):
        sol.render(65536, 65536)
    with pytest.raises(radiosity.InvalidArgument, match="more than 65536"):
        sol.render(8, 8, samples_per_pixel=4294967295)
    with pytest.raises(radiosity.SceneError, match="more than 65536"):
        room.set_form_factors(visibility_rays=4294967295)
    with pytest.raises(radiosity.InvalidArgument, match="more than 65536"):
        radiosity.view_factors(room, rays=4294967295)


CUBE_OBJ = (
    "o cube\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n"
    "f 1 5 7 3\nf 2 4 8 6\nf 1 2 6 5\nf 3 7 8 4\nf 1 3 4 2\nf 5 6 8 7\n"
)


def mesh_scene(file):
    return (
        "[camera]\neye = [0.5, 0.5, 3]\nlook_at = [0.5, 0.5, 0.5]\nfov = 40\nresolution = [8, 8]\n"
        "[materials]\ng = { reflectance = 0.5, emission = 1 }\n[meshing]\nelement_size = 1\n"
        f'[[objects]]\ntype = "mesh"\nmaterial = "g"\nfile = "{file}"\n'
    )


def test_writers_refuse_to_replace_an_input_and_write_nothing(tmp_path):
    model = tmp_path / "m.obj"
    model.write_text("mtllib m.mtl\n" + CUBE_OBJ)
    (tmp_path / "m.mtl").write_text("newmtl a\nKd 0.5 0.5 0.5\n")
    scene_file = tmp_path / "s.toml"
    scene_file.write_text(mesh_scene("m.obj"))
    scene = radiosity.load(scene_file)
    solution = scene.solve()
    factors = radiosity.view_factors(model)
    scene_factors = radiosity.view_factors(scene_file)
    hard = tmp_path / "hard.obj"
    os.link(model, hard)
    for write, path, input_ in [
        (solution.save_image, scene_file, scene_file),
        (solution.save_image, model, model),
        (solution.save_image, tmp_path / "m.mtl", tmp_path / "m.mtl"),
        (factors.save, model, model),
        (factors.save, hard, model),
        (factors.save, tmp_path / "m.mtl", tmp_path / "m.mtl"),
        (scene_factors.save, tmp_path / "." / "m.obj", model),
        (radiosity.view_factors(scene).save, scene_file, scene_file),
        (scene.save, model, model),
    ]:
        with pytest.raises(ValueError, match="would replace the input") as info:
            write(path)
        assert isinstance(info.value, radiosity.InvalidArgument)
        assert str(path) in str(info.value), info.value
        if path != input_:
            assert str(input_) in str(info.value), info.value
    assert model.read_text() == "mtllib m.mtl\n" + CUBE_OBJ
    assert (tmp_path / "m.mtl").read_text().startswith("newmtl a")
    assert scene_file.read_text() == mesh_scene("m.obj")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hard.obj", "m.mtl", "m.obj", "s.toml"]
    # the scene may be saved back to its own file; other outputs are written
    scene.save(scene_file)
    factors.save(tmp_path / "f.csv")
    solution.save_image(tmp_path / "x.png")
    assert (tmp_path / "f.csv").exists() and (tmp_path / "x.png").exists()


def test_a_mesh_part_of_zero_area_is_skipped_with_a_warning(tmp_path):
    sliver = "o sliver\nv 0 0 3\nv 1 0 3\nv 2 0 3\nf 9 10 11\n"
    (tmp_path / "m.obj").write_text(CUBE_OBJ + sliver)
    (tmp_path / "s.toml").write_text(mesh_scene("m.obj"))
    scene = radiosity.load(tmp_path / "s.toml")
    with pytest.warns(radiosity.RadiosityWarning, match=r"/sliver` \(from `.*m\.obj`\).*the part is skipped"):
        scene.solve()
    factors = radiosity.view_factors(scene)
    assert any("sliver" in w and "skipped" in w for w in factors.warnings), factors.warnings
    # the sliver alone: nothing to solve
    (tmp_path / "m.obj").write_text("o sliver\nv 0 0 3\nv 1 0 3\nv 2 0 3\nf 1 2 3\n")
    with pytest.raises(radiosity.ObjectError, match="gives no surface"):
        radiosity.load(tmp_path / "s.toml").solve()
