//! The scene file format (docs/scene-format.md): loading, defaults, and one test per kind of bad
//! input, each checking the line and column the error points at, its message and its hint.

#![allow(clippy::result_large_err)]

use glam::DVec3;
use radiosity::scene::{load, parse_str, Scene, Shape};
use radiosity::SceneError;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

// ------------------------------------------------------------------------------------------------
// Helpers

/// Lines 1–8: a camera and two materials. Anything appended starts on line 9.
const HEAD: &str = r#"[camera]
eye = [0, 1, 5]
look_at = [0, 1, 0]
fov = 45
resolution = [64, 48]
[materials]
white = { reflectance = [0.5, 0.5, 0.5] }
lamp = { reflectance = 0.5, emission = [10, 10, 10] }
"#;

/// A unit square facing +y.
const QUAD: &str = r#"
[[objects]]
type = "polygon"
material = "white"
vertices = [[0, 0, 0], [1, 0, 0], [1, 0, -1], [0, 0, -1]]
"#;

fn parse(text: &str) -> Result<Scene, SceneError> {
    parse_str(text, "test.toml", None)
}

fn fail(text: &str) -> SceneError {
    match parse(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    }
}

/// 1-based line and column (in characters) of the first occurrence of `needle` in `text`.
fn pos(text: &str, needle: &str) -> (usize, usize) {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` is not in the text"));
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().unwrap().chars().count() + 1;
    (line, column)
}

/// Asserts the error is at `needle`'s first occurrence and its message contains `message`.
#[track_caller]
fn assert_at(e: &SceneError, text: &str, needle: &str, message: &str) {
    assert_eq!((e.line, e.column), pos(text, needle), "error at the wrong place: {e}");
    assert!(
        e.message.contains(message),
        "message {:?} does not contain {message:?}",
        e.message
    );
    assert!(e.hint.is_some(), "no hint: {e}");
    assert_eq!(e.file, "test.toml");
    let span = e.span.clone().expect("a span");
    assert!(span.start <= span.end && span.end <= text.len());
}

#[track_caller]
fn assert_hint(e: &SceneError, part: &str) {
    let hint = e.hint.as_deref().unwrap_or_default();
    assert!(hint.contains(part), "hint {hint:?} does not contain {part:?}");
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

// ------------------------------------------------------------------------------------------------
// Scenes that load

#[test]
fn cornell_box_example_loads() {
    let path = repo_root().join("examples/cornell-box.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let scene = parse_str(&text, "cornell-box.toml", None).unwrap();
    assert_eq!(scene.objects.len(), 16);
    assert_eq!(scene.materials.len(), 4);
    assert_eq!(scene.bands, 3);
    // materials in name order
    let names: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["green", "light", "red", "white"]);
    let light = &scene.materials[1];
    assert_eq!(light.reflectance, vec![0.78; 3]);
    for (e, l) in light.emission.iter().zip([17.0, 12.0, 4.0]) {
        assert!((e - PI * l).abs() < 1e-12, "{e} vs π·{l}");
    }
    assert_eq!(scene.materials[3].emission, vec![0.0; 3]);
    assert_eq!(scene.materials[3].reflectance, vec![0.725, 0.71, 0.68]);
    assert!(!light.two_sided);
    let lamp = &scene.objects[0];
    assert_eq!(lamp.name, "light");
    assert_eq!(lamp.material, 1);
    assert!(matches!(&lamp.shape, Shape::Polygon { vertices } if vertices.len() == 4));
    assert_eq!(scene.objects[4].name, "right-wall");
    assert_eq!(scene.objects[4].material, 0);
    assert_eq!(scene.camera.eye, v(278.0, 273.0, -800.0));
    assert_eq!(scene.camera.fov_y_deg, 39.3077);
    assert_eq!((scene.camera.width, scene.camera.height), (512, 512));
    assert_eq!(scene.element_size, Some(28.0));
    assert_eq!(scene.form_factors.visibility_rays, 16);
    assert_eq!(scene.solver.tolerance, 1e-6);
    assert_eq!(scene.solver.max_iterations, None);
    // the built-in copy is the same scene
    assert_eq!(radiosity::scene::cornell_box(), scene);
}

#[test]
fn load_reads_a_file_and_resolves_meshes_beside_it() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mesh-scene.toml");
    let scene = load(&path).unwrap();
    assert_eq!(scene.bands, 1);
    assert!(scene.materials[0].two_sided);
    let tile = &scene.objects[0];
    assert_eq!(tile.name, "tile");
    let Shape::Mesh {
        source,
        positions,
        triangles,
        ..
    } = &tile.shape
    else {
        panic!("not a mesh: {:?}", tile.shape)
    };
    assert!(source.ends_with("quad.obj"));
    assert_eq!(positions.len(), 4);
    assert_eq!(triangles.len(), 2);
    assert_eq!(positions[2], v(1.0, 0.0, -1.0));
    // scale 2, then translate +y
    assert_eq!(tile.transform.transform_point3(positions[2]), v(2.0, 1.0, -2.0));
}

#[test]
fn minimal_scene_gets_the_documented_defaults() {
    let text = format!(
        "{HEAD}{QUAD}
[[objects]]
type = \"box\"
material = \"lamp\"
min = [0, 0, 0]
max = [1, 2, 3]
"
    );
    let s = parse(&text).unwrap();
    assert_eq!(s.camera.up, DVec3::Y);
    assert_eq!(s.element_size, None);
    assert_eq!(s.form_factors, Default::default());
    assert_eq!(s.solver, Default::default());
    assert_eq!(s.render, Default::default());
    assert_eq!(s.objects[0].name, "polygon0");
    assert_eq!(s.objects[1].name, "box1");
    assert_eq!(s.objects[0].transform, glam::DAffine3::IDENTITY);
    assert_eq!(s.objects[0].element_size, None);
    assert_eq!(
        s.objects[1].shape,
        Shape::Box {
            min: DVec3::ZERO,
            max: v(1.0, 2.0, 3.0),
            inward: false
        }
    );
    // materials: lamp before white; a scalar reflectance broadcasts to the scene's 3 bands
    assert_eq!(s.materials[0].name, "lamp");
    assert_eq!(s.materials[0].reflectance, vec![0.5; 3]);
    assert_eq!(s.materials[0].emission, vec![10.0; 3]);
    assert_eq!(s.objects[1].material, 0);
    assert_eq!(s.objects[0].material, 1);
}

#[test]
fn documented_example_loads() {
    let doc = std::fs::read_to_string(repo_root().join("docs/scene-format.md")).unwrap();
    let example = doc
        .split("```toml\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("docs/scene-format.md starts with a TOML example");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("plant.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let chair = radiosity::io::export::ExportMesh {
        mesh: radiosity::modeling::trimesh::TriMesh::new(
            vec![v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)],
            vec![[0, 1, 2]],
        ),
        colors: None,
        groups: vec![("seat".into(), 0..1)],
    };
    radiosity::io::export::write_mesh(&dir.path().join("chair.glb"), &chair).unwrap();
    let s = parse_str(example, "example.toml", Some(dir.path())).unwrap();
    let names: Vec<&str> = s.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["room", "lamp", "box2", "plant", "chair"]);
    // the chair takes the file's (default, white) material
    assert_eq!(s.materials[s.objects[4].material].name, "chair/default");
    assert_eq!(s.bands, 3);
}

#[test]
fn settings_are_read() {
    let text = format!(
        "{HEAD}{QUAD}
[meshing]
element_size = 0.25
[form_factors]
method = \"differential\"
visibility_rays = 4
seed = 7
[solver]
method = \"shooting\"
tolerance = 1e-4
max_iterations = 50
memory_budget_mib = 16
[render]
mode = \"gather\"
samples_per_pixel = 9
exposure = -1.5
tone_mapping = \"aces\"
gather_rays = 32
edge_samples = 0
"
    );
    let s = parse(&text).unwrap();
    use radiosity::scene::{FormFactorMethod, RenderMode, SolverMethod, ToneMapping};
    assert_eq!(s.element_size, Some(0.25));
    assert_eq!(s.form_factors.method, FormFactorMethod::Differential);
    assert_eq!((s.form_factors.visibility_rays, s.form_factors.seed), (4, 7));
    assert_eq!(s.solver.method, SolverMethod::Shooting);
    assert_eq!(s.solver.tolerance, 1e-4);
    assert_eq!(s.solver.max_iterations, Some(50));
    assert_eq!(s.solver.memory_budget_mib, 16);
    assert_eq!(s.render.mode, RenderMode::Gather);
    assert_eq!(s.render.samples_per_pixel, 9);
    assert_eq!(s.render.exposure, -1.5);
    assert_eq!(s.render.tone_mapping, ToneMapping::Aces);
    assert_eq!(s.render.gather_rays, 32);
    assert_eq!(s.render.edge_samples, 0);
    // a negative count is refused where it stands
    let bad = text.replace("edge_samples = 0", "edge_samples = -4");
    let e = parse(&bad).unwrap_err().to_string();
    assert!(e.contains("edge_samples") || e.contains("-4"), "{e}");
    assert!(
        e.contains(&format!(
            ":{}:",
            bad.lines().position(|l| l.starts_with("edge_samples")).unwrap() + 1
        )),
        "{e}"
    );
}

#[test]
fn transform_is_scale_then_rotate_then_translate() {
    let text = format!(
        "{HEAD}{QUAD}transform = {{ scale = 2, rotate = {{ axis = [0, 0, 5], degrees = 90 }}, \
         translate = [1, 0, 0] }}\nelement_size = 0.5\nname = \"tile\"\n"
    );
    let s = parse(&text).unwrap();
    let o = &s.objects[0];
    assert_eq!(o.name, "tile");
    assert_eq!(o.element_size, Some(0.5));
    // (1, 0, 0) → scale → (2, 0, 0) → 90° about +z → (0, 2, 0) → translate → (1, 2, 0)
    let p = o.transform.transform_point3(v(1.0, 0.0, 0.0));
    assert!((p - v(1.0, 2.0, 0.0)).length() < 1e-12, "{p}");
    let text = format!("{HEAD}{QUAD}transform = {{ scale = [1, 2, 3] }}\n");
    let o = &parse(&text).unwrap().objects[0];
    assert_eq!(o.transform.transform_point3(DVec3::ONE), v(1.0, 2.0, 3.0));
}

#[test]
fn radiance_becomes_exitance_and_scalars_broadcast() {
    let text = r#"
[camera]
eye = [0, 1, 5]
look_at = [0, 1, 0]
fov = 45
resolution = [8, 8]
[materials]
a = { reflectance = [0.1, 0.2], radiance = 2 }
b = { reflectance = 0.3, emission = [1, 2] }
c = { reflectance = 0.4 }
"#;
    let s = parse(text).unwrap();
    assert_eq!(s.bands, 2);
    assert_eq!(s.materials[0].emission, vec![2.0 * PI; 2]);
    assert_eq!(s.materials[1].reflectance, vec![0.3, 0.3]);
    assert_eq!(s.materials[1].emission, vec![1.0, 2.0]);
    assert_eq!(s.materials[2].emission, vec![0.0, 0.0]);
    assert!(s.objects.is_empty());
}

#[test]
fn one_band_when_every_value_is_a_number() {
    let text = format!(
        "{}{QUAD}",
        HEAD.replace("[0.5, 0.5, 0.5]", "0.5").replace("[10, 10, 10]", "10")
    );
    let s = parse(&text).unwrap();
    assert_eq!(s.bands, 1);
    assert_eq!(s.materials[0].emission, vec![10.0]);
}

#[test]
fn nearly_planar_polygons_are_accepted() {
    use radiosity::geometry::polygon::{bounding_diagonal, planarity_deviation};
    // planar up to rounding: kept exactly as given
    let text = format!("{HEAD}{}", QUAD.replace("[1, 0, -1]", "[1, 1e-10, -1]"));
    let s = parse(&text).unwrap();
    let Shape::Polygon { vertices } = &s.objects[0].shape else {
        panic!("not a polygon")
    };
    assert_eq!(vertices[2], v(1.0, 1e-10, -1.0));
    // slightly bent (within 0.25% of its size): kept as given, meshed as a bilinear patch
    let text = format!("{HEAD}{}", QUAD.replace("[1, 0, -1]", "[1, 0.004, -1]"));
    let s = parse(&text).unwrap();
    let Shape::Polygon { vertices } = &s.objects[0].shape else {
        panic!("not a polygon")
    };
    assert_eq!(vertices[2], v(1.0, 0.004, -1.0));
    // the measured Cornell box's left wall is 0.8 mm off its plane, and loads
    let box_ = radiosity::scene::cornell_box();
    let wall = box_.objects.iter().find(|o| o.name == "left-wall").unwrap();
    let Shape::Polygon { vertices } = &wall.shape else {
        panic!("not a polygon")
    };
    let d = planarity_deviation(vertices) / bounding_diagonal(vertices);
    assert!(d > 1e-3 && d < radiosity::geometry::polygon::PLANARITY_TOLERANCE);
}

// ------------------------------------------------------------------------------------------------
// TOML and type errors

#[test]
fn syntax_error_has_line_and_column() {
    let text = "[camera]\neye = [0, 1, 5\nfov = 45\n";
    let e = fail(text);
    assert_eq!((e.line, e.column), (3, 1), "{e}");
    assert!(e.message.starts_with("TOML syntax error"), "{e}");
    assert_hint(&e, "TOML syntax");
    assert_eq!(e.source_text.as_deref(), Some(text));
}

#[test]
fn duplicate_key_is_a_syntax_error() {
    let text = format!("{HEAD}fov = 50\n").replace("[materials]\n", "fov = 50\n[materials]\n");
    let e = fail(&text);
    assert_eq!((e.line, e.column), (6, 1), "{e}");
    assert!(e.message.contains("duplicate key"), "{e}");
    assert_hint(&e, "only once");
}

#[test]
fn wrong_type_names_the_key() {
    let text = HEAD.replace("fov = 45", "fov = \"wide\"");
    let e = fail(&text);
    assert_at(&e, &text, "\"wide\"", "wrong type for `camera.fov`");
    assert!(e.message.contains("expected a number"), "{e}");
    assert_hint(&e, "fov = 45");
}

#[test]
fn wrong_type_inside_a_band_list() {
    let text = HEAD.replace("[0.5, 0.5, 0.5]", "[0.5, \"x\", 0.5]");
    let e = fail(&text);
    assert_at(&e, &text, "\"x\"", "`materials.white.reflectance[1]`");
    let text = HEAD.replace("[0.5, 0.5, 0.5]", "true");
    let e = fail(&text);
    assert_at(&e, &text, "true", "a number or a list of numbers");
}

#[test]
fn wrong_array_length() {
    let text = HEAD.replace("eye = [0, 1, 5]", "eye = [0, 1]");
    let e = fail(&text);
    assert_at(&e, &text, "[0, 1]", "wrong number of values in `camera.eye`");
    assert!(e.message.contains("found 2"), "{e}");
}

#[test]
fn negative_count_is_invalid() {
    let text = format!("{HEAD}{QUAD}[render]\nsamples_per_pixel = -4\n");
    let e = fail(&text);
    assert_at(&e, &text, "-4", "invalid value for `render.samples_per_pixel`");
}

#[test]
fn missing_required_key() {
    let text = HEAD.replace("fov = 45\n", "");
    let e = fail(&text);
    assert_eq!((e.line, e.column), (1, 1), "{e}");
    assert_at(&e, &text, "[camera]", "missing required key `fov` in `camera`");
    assert_hint(&e, "fov = 45");
}

#[test]
fn missing_camera_table() {
    let text = "[materials]\nwhite = { reflectance = 0.5 }\n";
    let e = fail(text);
    assert!(e.message.contains("missing required table `[camera]`"), "{e}");
    assert_hint(&e, "[camera]");
    assert_eq!(e.line, 1);
}

#[test]
fn missing_key_in_an_object() {
    let text = format!("{HEAD}{}", QUAD.replace("material = \"white\"\n", ""));
    let e = fail(&text);
    assert_at(
        &e,
        &text,
        "[[objects]]",
        "missing required key `material` in `objects[0]`",
    );
}

#[test]
fn unknown_key_suggests_the_right_one() {
    let text = HEAD.replace("fov = 45", "fvo = 45");
    let e = fail(&text);
    assert_eq!((e.line, e.column), (4, 1), "{e}");
    assert_at(&e, &text, "fvo", "unknown key `fvo` in `camera`");
    assert_hint(&e, "did you mean `fov`?");
}

#[test]
fn unknown_material_key_suggests_the_right_one() {
    let text = HEAD.replace("white = { reflectance", "white = { reflectence");
    let e = fail(&text);
    assert_at(
        &e,
        &text,
        "reflectence",
        "unknown key `reflectence` in `materials.white`",
    );
    assert_hint(&e, "did you mean `reflectance`?");
}

#[test]
fn unknown_object_key_suggests_the_right_one() {
    let text = format!("{HEAD}{QUAD}elemnt_size = 0.1\n");
    let e = fail(&text);
    assert_at(&e, &text, "elemnt_size", "unknown key `elemnt_size` in `objects[0]`");
    assert_hint(&e, "did you mean `element_size`?");
}

#[test]
fn unknown_top_level_table_suggests_the_right_one() {
    let text = format!("{HEAD}{QUAD}[rendr]\nmode = \"gather\"\n");
    let e = fail(&text);
    assert_at(&e, &text, "rendr", "unknown top-level key `rendr`");
    assert_hint(&e, "did you mean `render`?");
}

#[test]
fn unknown_object_type_suggests_the_right_one() {
    let text = format!("{HEAD}{}", QUAD.replace("\"polygon\"", "\"polgon\""));
    let e = fail(&text);
    assert_at(
        &e,
        &text,
        "\"polgon\"",
        "unknown value \"polgon\" for `objects[0].type`",
    );
    assert_hint(&e, "did you mean `polygon`?");
}

#[test]
fn unknown_solver_method_suggests_the_right_one() {
    let text = format!("{HEAD}{QUAD}[solver]\nmethod = \"gauss_seidel\"\n");
    let e = fail(&text);
    assert_at(
        &e,
        &text,
        "\"gauss_seidel\"",
        "unknown value \"gauss_seidel\" for `solver.method`",
    );
    assert_hint(&e, "did you mean `gauss-seidel`?");
}

#[test]
fn version_other_than_1() {
    let text = format!("version = 2\n{HEAD}{QUAD}");
    let e = fail(&text);
    assert_at(&e, &text, "2", "unsupported scene format version 2");
    assert_hint(&e, "version = 1");
}

#[test]
fn non_finite_numbers_are_rejected() {
    let text = HEAD.replace("[0.5, 0.5, 0.5]", "[0.5, nan, 0.5]");
    let e = fail(&text);
    assert_at(
        &e,
        &text,
        "nan",
        "`materials.white.reflectance[1]` is not a finite number",
    );
    let text = HEAD.replace("eye = [0, 1, 5]", "eye = [0, 1, -inf]");
    let e = fail(&text);
    assert_at(&e, &text, "-inf", "`camera.eye[2]` is not a finite number");
    let text = format!("{HEAD}{QUAD}[render]\nexposure = +inf\n");
    let e = fail(&text);
    assert_at(&e, &text, "+inf", "`render.exposure` is not a finite number");
}

// ------------------------------------------------------------------------------------------------
// Materials

#[test]
fn reflectance_outside_zero_one() {
    let text = HEAD.replace("[0.5, 0.5, 0.5]", "[0.5, 1.2, 0.5]");
    let e = fail(&text);
    assert_at(
        &e,
        &text,
        "1.2",
        "reflectance 1.2 of material `white` (band 1) is outside [0, 1)",
    );
    let text = HEAD.replace("[0.5, 0.5, 0.5]", "[0.5, 0.5, -0.1]");
    let e = fail(&text);
    assert_at(&e, &text, "-0.1", "outside [0, 1)");
    // 1 itself is out: it would make I − ρF singular for a closed room
    let text = HEAD.replace("reflectance = 0.5,", "reflectance = 1,");
    let e = fail(&text);
    assert_at(
        &e,
        &text,
        "1, emission",
        "reflectance 1 of material `lamp` is outside [0, 1)",
    );
}

#[test]
fn negative_emission() {
    let text = HEAD.replace("emission = [10, 10, 10]", "emission = [10, -1, 10]");
    let e = fail(&text);
    assert_at(&e, &text, "-1", "emission -1 of material `lamp` (band 1) is negative");
}

#[test]
fn negative_radiance() {
    let text = HEAD.replace("emission = [10, 10, 10]", "radiance = -3");
    let e = fail(&text);
    assert_at(&e, &text, "-3", "radiance -3 of material `lamp` is negative");
}

#[test]
fn emission_and_radiance_together() {
    let text = HEAD.replace("emission = [10, 10, 10]", "emission = 1, radiance = 2");
    let e = fail(&text);
    assert_at(&e, &text, "radiance", "gives both `emission` and `radiance`");
    assert_hint(&e, "E = π·L");
}

#[test]
fn band_count_mismatch() {
    let text = HEAD.replace("emission = [10, 10, 10]", "emission = [10, 10]");
    let e = fail(&text);
    assert_at(&e, &text, "[10, 10]", "has 2 values, but the scene has 3 bands");
    assert!(e.message.contains("`materials.white.reflectance` has 3"), "{e}");
}

#[test]
fn empty_band_list() {
    let text = HEAD.replace("emission = [10, 10, 10]", "emission = []");
    let e = fail(&text);
    assert_at(&e, &text, "[]", "is an empty list");
}

// ------------------------------------------------------------------------------------------------
// Objects

#[test]
fn polygon_with_too_few_vertices() {
    let text = format!("{HEAD}{}", QUAD.replace(", [1, 0, -1], [0, 0, -1]", ""));
    let e = fail(&text);
    assert_at(
        &e,
        &text,
        "[[0, 0, 0], [1, 0, 0]]",
        "has 2 vertices; a polygon needs at least 3",
    );
}

#[test]
fn polygon_with_zero_area() {
    let text = format!(
        "{HEAD}{}",
        QUAD.replace("[1, 0, -1], [0, 0, -1]", "[2, 0, 0], [3, 0, 0]")
    );
    let e = fail(&text);
    assert_at(&e, &text, "[[0, 0, 0],", "has zero area");
}

#[test]
fn non_planar_polygon_reports_its_deviation() {
    let text = format!("{HEAD}{}", QUAD.replace("[1, 0, -1]", "[1, 0.4, -1]"));
    let e = fail(&text);
    // the bent corner is 0.1 from the mean plane (the others alternate ±0.1)
    assert_at(&e, &text, "[1, 0.4, -1]", "is not planar");
    assert!(e.message.contains("lies 0.09"), "{e}");
    assert!(e.message.contains("tolerance"), "{e}");
}

#[test]
fn unknown_material_suggests_the_right_one() {
    let text = format!("{HEAD}{}", QUAD.replace("\"white\"", "\"whit\""));
    let e = fail(&text);
    assert_at(
        &e,
        &text,
        "\"whit\"",
        "object `polygon0` uses the unknown material `whit`",
    );
    assert_hint(&e, "did you mean `white`?");
}

#[test]
fn shape_key_of_another_type() {
    let text = format!("{HEAD}{QUAD}file = \"x.obj\"\n");
    let e = fail(&text);
    assert_at(&e, &text, "file", "`file` is not a key of a polygon object");
    assert_hint(&e, "type = \"mesh\"");
}

#[test]
fn missing_shape_key() {
    let text = format!("{HEAD}\n[[objects]]\ntype = \"box\"\nmaterial = \"white\"\nmin = [0, 0, 0]\n");
    let e = fail(&text);
    assert_at(&e, &text, "[[objects]]", "(type = \"box\") has no `max`");
    assert_hint(&e, "max = [1, 1, 1]");
}

#[test]
fn box_with_min_not_below_max() {
    let text = format!("{HEAD}\n[[objects]]\ntype = \"box\"\nmaterial = \"white\"\nmin = [0, 2, 0]\nmax = [1, 2, 1]\n");
    let e = fail(&text);
    assert_at(&e, &text, "2, 1]", "min.y = 2 is not less than max.y = 2");
}

#[test]
fn element_size_must_be_positive() {
    let text = format!("{HEAD}{QUAD}element_size = -1\n");
    let e = fail(&text);
    assert_at(&e, &text, "-1\n", "`objects[0].element_size` must be a positive length");
    let text = format!("{HEAD}{QUAD}[meshing]\nelement_size = 0\n");
    let e = fail(&text);
    assert_at(&e, &text, "0\n", "`meshing.element_size` must be a positive length");
}

#[test]
fn zero_scale() {
    let text = format!("{HEAD}{QUAD}transform = {{ scale = [1, 0, 1] }}\n");
    let e = fail(&text);
    assert_at(&e, &text, "0, 1] }", "has a zero scale factor");
    let text = format!("{HEAD}{QUAD}transform = {{ scale = 0 }}\n");
    let e = fail(&text);
    assert_at(&e, &text, "0 }", "has a zero scale factor");
}

#[test]
fn zero_rotation_axis() {
    let text = format!("{HEAD}{QUAD}[objects.transform.rotate]\naxis = [0, 0, 0]\ndegrees = 30\n");
    let e = fail(&text);
    assert_at(&e, &text, "[0, 0, 0]\n", "has a zero rotation axis");
}

// ------------------------------------------------------------------------------------------------
// Camera and settings

#[test]
fn camera_looking_along_up() {
    // looking straight down with the default up = +y
    let text = HEAD.replace("look_at = [0, 1, 0]", "look_at = [0, -4, 5]");
    let e = fail(&text);
    assert_at(&e, &text, "[camera]", "is parallel to the view direction");
    assert_hint(&e, "defaults to [0, 1, 0]");
    let text = HEAD.replace("fov = 45", "up = [0, 0, -2]\nfov = 45");
    let e = fail(&text);
    assert_at(&e, &text, "[0, 0, -2]", "camera `up` [0, 0, -2] is parallel");
}

#[test]
fn camera_eye_equals_look_at() {
    let text = HEAD.replace("look_at = [0, 1, 0]", "look_at = [0, 1, 5]");
    let e = fail(&text);
    assert_at(&e, &text, "[0, 1, 5]\nfov", "is the same point as `eye`");
}

#[test]
fn fov_outside_0_180() {
    for bad in ["0", "180", "-10", "200.5"] {
        let text = HEAD.replace("fov = 45", &format!("fov = {bad}"));
        let e = fail(&text);
        assert_at(&e, &text, &format!("{bad}\n"), "is outside (0, 180)");
    }
}

#[test]
fn zero_resolution() {
    let text = HEAD.replace("[64, 48]", "[64, 0]");
    let e = fail(&text);
    assert_at(&e, &text, "0]\n[materials]", "has a zero height");
}

#[test]
fn zero_visibility_rays() {
    let text = format!("{HEAD}{QUAD}[form_factors]\nvisibility_rays = 0\n");
    let e = fail(&text);
    assert_at(&e, &text, "0\n", "`form_factors.visibility_rays` must be at least 1");
}

#[test]
fn zero_samples_per_pixel() {
    let text = format!("{HEAD}{QUAD}[render]\nsamples_per_pixel = 0\n");
    let e = fail(&text);
    assert_at(&e, &text, "0\n", "`render.samples_per_pixel` must be at least 1");
}

#[test]
fn solver_tolerance_must_be_positive() {
    for bad in ["0.0", "-1e-6"] {
        let text = format!("{HEAD}{QUAD}[solver]\ntolerance = {bad}\n");
        let e = fail(&text);
        assert_at(&e, &text, &format!("{bad}\n"), "solver `tolerance` must be positive");
    }
}

// ------------------------------------------------------------------------------------------------
// Meshes

fn mesh_scene(file: &str) -> String {
    format!("{HEAD}\n[[objects]]\nname = \"m\"\ntype = \"mesh\"\nmaterial = \"white\"\nfile = \"{file}\"\n")
}

#[test]
fn mesh_loads_from_an_obj_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("tri.obj"),
        "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\no b\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf 5 6 7\n",
    )
    .unwrap();
    let text = mesh_scene("tri.obj");
    let s = parse_str(&text, "test.toml", Some(dir.path())).unwrap();
    // the file's two objects become two scene objects, named after them
    let names: Vec<&str> = s.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["m/a", "m/b"]);
    let Shape::Mesh {
        source,
        positions,
        triangles,
        ..
    } = &s.objects[0].shape
    else {
        panic!("not a mesh")
    };
    assert_eq!(source, &dir.path().join("tri.obj"));
    assert_eq!(positions.len(), 4);
    assert_eq!(triangles.len(), 2);
    for t in triangles {
        for &i in t {
            assert!((i as usize) < positions.len());
        }
    }
    // the second object's triangle refers to its own vertices
    let Shape::Mesh {
        positions, triangles, ..
    } = &s.objects[1].shape
    else {
        panic!("not a mesh")
    };
    let corners: Vec<DVec3> = triangles[0].iter().map(|&i| positions[i as usize]).collect();
    assert_eq!(corners, [v(5.0, 5.0, 5.0), v(6.0, 5.0, 5.0), v(5.0, 6.0, 5.0)]);
    // an absolute path works without a base folder
    let abs = dir.path().join("tri.obj");
    let text = mesh_scene(&abs.display().to_string().replace('\\', "/"));
    parse(&text).unwrap();
}

#[test]
fn mesh_vertices_are_shared_whatever_their_normals() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("quad.obj"),
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nvn 0 0.1 1\n\
         f 1/1/1 2/2/1 3/3/1\nf -4/4/2 -2/3/2 -1/4/2\n",
    )
    .unwrap();
    let text = mesh_scene("quad.obj");
    let s = parse_str(&text, "test.toml", Some(dir.path())).unwrap();
    let Shape::Mesh {
        positions, triangles, ..
    } = &s.objects[0].shape
    else {
        panic!("not a mesh")
    };
    assert_eq!(positions.len(), 4);
    assert_eq!(triangles.len(), 2);
    let corners: Vec<DVec3> = triangles[1].iter().map(|&i| positions[i as usize]).collect();
    assert_eq!(corners, [DVec3::ZERO, v(1.0, 1.0, 0.0), v(0.0, 1.0, 0.0)]);
}

#[test]
fn missing_obj_file() {
    let dir = tempfile::tempdir().unwrap();
    let text = mesh_scene("nowhere.obj");
    let e = parse_str(&text, "test.toml", Some(dir.path())).unwrap_err();
    assert_at(&e, &text, "\"nowhere.obj\"", "cannot read mesh file");
    assert!(e.message.contains("nowhere.obj"), "{e}");
    assert_hint(&e, "the scene file's folder");
}

#[test]
fn malformed_obj_names_its_line() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let text = mesh_scene("bad-position.obj");
    let e = parse_str(&text, "test.toml", Some(&data)).unwrap_err();
    assert_at(
        &e,
        &text,
        "\"bad-position.obj\"",
        "bad-position.obj` (object `m`): line 4",
    );
    assert!(e.message.contains("position parse error"), "{e}");
}

#[test]
fn obj_face_index_out_of_range_names_its_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("oob.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n",
    )
    .unwrap();
    let text = mesh_scene("oob.obj");
    let e = parse_str(&text, "test.toml", Some(dir.path())).unwrap_err();
    assert_at(&e, &text, "\"oob.obj\"", "oob.obj` (object `m`): line 5");
}

#[test]
fn obj_without_triangles() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("empty.obj"), "# nothing\nv 0 0 0\nv 1 0 0\nl 1 2\n").unwrap();
    let text = mesh_scene("empty.obj");
    let e = parse_str(&text, "test.toml", Some(dir.path())).unwrap_err();
    assert_at(&e, &text, "\"empty.obj\"", "the file has no triangles");
}

// ------------------------------------------------------------------------------------------------
// Files, messages and the schema

#[test]
fn missing_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("absent.toml");
    let e = load(&path).unwrap_err();
    assert_eq!((e.line, e.column, e.span.clone()), (0, 0, None));
    assert!(e.file.ends_with("absent.toml"));
    assert!(e.message.contains("cannot read scene file"), "{e}");
    assert_hint(&e, "check the path");
}

#[test]
fn errors_display_file_line_column_and_hint() {
    let text = HEAD.replace("fov = 45", "fvo = 45");
    let e = fail(&text);
    assert_eq!(
        e.to_string(),
        "test.toml:4:1: unknown key `fvo` in `camera`\n  hint: did you mean `fov`? The keys \
         allowed in `camera` are `eye`, `look_at`, `up`, `fov`, `resolution`"
    );
}

#[test]
fn schema_file_is_up_to_date() {
    let path = repo_root().join("docs/scene.schema.json");
    let expected = format!("{}\n", radiosity::scene::json_schema());
    if std::env::var_os("UPDATE_SCHEMA").is_some() {
        std::fs::write(&path, &expected).unwrap();
        return;
    }
    let actual = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        actual == expected,
        "docs/scene.schema.json is out of date with the scene types (scene/format/); \
         regenerate it with `UPDATE_SCHEMA=1 cargo test -p radiosity --test integration scene_format::` \
         (or `UPDATE_SCHEMA=1 cargo test`) and commit the result"
    );
}
