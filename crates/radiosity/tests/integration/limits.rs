//! Bounds, overflow and work that cannot fit: counts and image sizes beyond their bounds are
//! refused with a located error, estimates cannot overflow, and work over the memory budget is
//! refused with its figure before anything is allocated (no test here allocates much: each
//! would take gigabytes, or hours, if the check came late).

#![allow(clippy::result_large_err)]

use radiosity::modeling::fit::{fit_bspline, FitOptions};
use radiosity::pipeline;
use radiosity::progress::Silent;
use radiosity::scene::{parse_str, Scene, SolverMethod};
use radiosity::{Error, SceneError};

/// Lines 1–8: a camera and two materials. Anything appended starts on line 9.
const HEAD: &str = r#"[camera]
eye = [0.5, 0.5, 3]
look_at = [0.5, 0.5, 0]
fov = 45
resolution = [16, 16]
[materials]
white = { reflectance = 0.5 }
lamp = { reflectance = 0.5, emission = 10 }
"#;

/// A lamp above a floor.
const OBJECTS: &str = r#"
[[objects]]
name = "floor"
type = "polygon"
material = "white"
vertices = [[0, 0, 0], [1, 0, 0], [1, 0, -1], [0, 0, -1]]
[[objects]]
name = "lamp"
type = "polygon"
material = "lamp"
vertices = [[0, 1, 0], [0, 1, -1], [1, 1, -1], [1, 1, 0]]
"#;

fn parse(text: &str) -> Result<Scene, SceneError> {
    parse_str(text, "test.toml", None)
}

/// The error of `text`, which must be at the line of `needle` and contain every one of `words`.
#[track_caller]
fn fails_at(text: &str, needle: &str, words: &[&str]) -> SceneError {
    let e = match parse(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    };
    let line = text[..text.find(needle).unwrap()].matches('\n').count() + 1;
    assert_eq!(e.line, line, "{e}");
    let shown = e.to_string();
    for w in words {
        assert!(shown.contains(w), "`{w}` is not in: {shown}");
    }
    e
}

#[test]
fn counts_beyond_their_bounds_are_refused_where_they_are_given() {
    for (section, key, max) in [
        ("form_factors", "visibility_rays", "65536"),
        ("form_factors", "monte_carlo_samples", "65536"),
        ("form_factors", "hemisphere_rays", "16777216"),
        ("render", "samples_per_pixel", "65536"),
        ("render", "gather_rays", "65536"),
        ("render", "edge_samples", "65536"),
        ("hierarchical", "visibility_rays", "4096"),
    ] {
        let text = format!("{HEAD}[{section}]\n{key} = 4294967295\n{OBJECTS}");
        fails_at(&text, key, &[key, "4294967295", max, "hint"]);
    }
    let text = format!("{HEAD}[form_factors]\nhemicube_resolution = 8192\n{OBJECTS}");
    fails_at(&text, "hemicube_resolution", &["2048"]);
    // within the bounds, the counts are taken as given
    let text = format!("{HEAD}[form_factors]\nvisibility_rays = 65536\n[render]\nedge_samples = 0\n{OBJECTS}");
    let s = parse(&text).unwrap();
    assert_eq!((s.form_factors.visibility_rays, s.render.edge_samples), (65536, 0));
}

#[test]
fn image_sizes_beyond_the_bound_are_refused_in_the_file_and_in_the_renderer() {
    let text = format!("{HEAD}{OBJECTS}").replace("[16, 16]", "[4294967295, 4294967295]");
    fails_at(&text, "resolution", &["4294967295", "16384"]);
    let text = format!("{HEAD}{OBJECTS}").replace("[16, 16]", "[16, 65536]");
    fails_at(&text, "resolution", &["height", "16384"]);
    // a camera made in code is checked by the renderer itself, before any image is allocated
    let mut s = parse(&format!("{HEAD}{OBJECTS}")).unwrap();
    let mut solved = pipeline::solve_scene(&s, &Silent).unwrap();
    s.camera.width = 100_000;
    s.camera.height = 100_000;
    let e = pipeline::render_solved(&s, &mut solved, &Silent)
        .unwrap_err()
        .to_string();
    assert!(e.contains("100000 × 100000") && e.contains("16384"), "{e}");
}

#[test]
fn a_mesh_that_cannot_fit_is_refused_before_it_is_made() {
    // 6e10 elements, and 1e20: the estimate is a float and cannot wrap
    for (size, count) in [("1e-5", "6.0e10"), ("1e-10", "6.0e20")] {
        let text = format!(
            "{HEAD}[[objects]]\nname = \"big\"\ntype = \"box\"\nmaterial = \"white\"\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n\
             element_size = {size}\n"
        );
        let s = parse(&text).unwrap();
        let e = pipeline::solve_scene(&s, &Silent).map(|_| ()).unwrap_err();
        let shown = e.to_string();
        assert!(
            matches!(e, Error::Object { ref object, .. } if object == "big"),
            "{shown}"
        );
        assert!(shown.contains(count) && shown.contains("element_size"), "{shown}");
    }
}

#[test]
fn the_dense_matrix_is_checked_against_the_budget_before_it_is_allocated() {
    let mut s =
        parse(&format!("{HEAD}{OBJECTS}").replace("[materials]", "[meshing]\nelement_size = 0.01\n[materials]"))
            .unwrap();
    s.solver.method = SolverMethod::GaussSeidel;
    s.solver.memory_budget_mib = 64;
    let e = pipeline::solve_scene(&s, &Silent).map(|_| ()).unwrap_err().to_string();
    assert!(
        e.contains("20000 elements need a 1526 MiB") && e.contains("memory budget of 64 MiB"),
        "{e}"
    );
}

#[test]
fn auto_counts_the_elements_a_many_sided_polygon_makes() {
    // a 9,000-gon of diameter 1 at element size 0.05: its fan has chords across the whole disc,
    // so it makes millions of elements, far past a dense matrix: auto chooses hierarchical
    let ring: Vec<String> = (0..9000)
        .map(|k| {
            let a = k as f64 / 9000.0 * std::f64::consts::TAU;
            format!("[{:.9}, 0, {:.9}]", 0.5 + 0.5 * a.cos(), -0.5 - 0.5 * a.sin())
        })
        .collect();
    let text = format!(
        "{HEAD}[meshing]\nelement_size = 0.05\n[[objects]]\nname = \"disc\"\ntype = \"polygon\"\n\
         material = \"white\"\nvertices = [{}]\n",
        ring.join(", ")
    );
    let s = parse(&text).unwrap();
    let surfaces = pipeline::surfaces(&s).unwrap();
    let c = pipeline::choose(&s, &surfaces);
    assert_eq!(c.method, SolverMethod::Hierarchical, "{}", c.reason);
}

#[test]
fn tessellation_that_cannot_fit_is_refused_with_its_figure() {
    for (object, extra) in [
        ("type = \"sphere\"\nradius = 1", "tolerance = 1e-12"),
        (
            "type = \"heightfield\"\nx_range = [0, 1]\ny_range = [0, 1]\nz = \"0.1 * sin(20 * x) * cos(20 * y)\"",
            "tolerance = 1e-9",
        ),
    ] {
        let text = format!("{HEAD}[[objects]]\nname = \"shape\"\nmaterial = \"white\"\n{object}\n{extra}\n");
        let s = parse(&text).unwrap();
        let e = pipeline::surfaces(&s).map(|_| ()).unwrap_err().to_string();
        let refused = e.contains("grid of") || e.contains("samples in one direction");
        assert!(e.contains("shape") && refused && e.contains("tolerance"), "{e}");
    }
}

#[test]
fn a_fit_of_many_points_to_many_control_points_runs_in_a_band() {
    // 60,000 points to 5,000 control points: a dense system of 4.8 GiB, refused before; the
    // banded one takes about 1 MiB
    let m = 60_000;
    let points: Vec<glam::DVec3> = (0..m)
        .map(|i| {
            let t = i as f64 / m as f64;
            glam::DVec3::new(t, (6.0 * t).sin(), 0.0)
        })
        .collect();
    let options = FitOptions {
        control_points: Some(5000),
        ..Default::default()
    };
    let f = fit_bspline(&points, &options).unwrap();
    assert_eq!(f.control_points, 5000);
    assert!(f.max < 1e-6, "{}", f.max);
}

#[test]
fn huge_coordinates_are_refused_at_the_object_that_gives_them() {
    let text = format!("{HEAD}{OBJECTS}transform = {{ scale = 1e300 }}\n");
    fails_at(&text, "scale = 1e300", &["lamp", "1e300", "scale"]);
    let text = format!("{HEAD}{OBJECTS}").replace("[0, 1, -1], [1, 1, -1]", "[0, 1, -1e300], [1, 1, -1]");
    fails_at(&text, "-1e300", &["lamp", "vertex 1"]);
}

#[test]
fn a_non_finite_value_is_blamed_on_the_input_that_made_it() {
    // an emission past the file's bound (as a program may set it) overflows the power: the
    // error names the lamp and its emission, not the form-factor method or the solver
    let mut s = parse(&format!("{HEAD}{OBJECTS}")).unwrap();
    let lamp = s.materials.iter().position(|m| m.name == "lamp").unwrap();
    s.materials[lamp].emission = vec![f64::MAX];
    let e = pipeline::solve_scene(&s, &Silent).map(|_| ()).unwrap_err();
    let shown = e.to_string();
    assert!(
        matches!(e, Error::Object { ref object, .. } if object == "lamp"),
        "{shown}"
    );
    assert!(shown.contains("emits") && shown.contains("emission"), "{shown}");
}

#[test]
fn a_face_with_too_many_corners_is_refused_at_import() {
    // 5,000 corners would make 4,998 triangles and a 25-million-pair matrix of one face
    use radiosity::io::model::{read_model_bytes, ModelFormat};
    let n = 5000;
    let mut obj = String::new();
    for k in 0..n {
        let a = k as f64 / n as f64 * std::f64::consts::TAU;
        obj += &format!("v {} 0 {}\n", a.cos(), a.sin());
    }
    obj += &format!("f {}\n", (1..=n).map(|i| i.to_string()).collect::<Vec<_>>().join(" "));
    let here = std::path::Path::new(".");
    let e = read_model_bytes(
        obj.as_bytes(),
        ModelFormat::Obj,
        std::path::Path::new("big.obj"),
        here,
        radiosity::io::model::ReferencedFiles::InModelFolder,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("big.obj") && e.contains("face 1 has 5000 corners") && e.contains("4096"),
        "{e}"
    );
}

/// Keeps the messages, and asks every stage to stop at once.
#[derive(Default)]
struct Stopped(std::sync::Mutex<Vec<String>>);

impl radiosity::progress::Progress for Stopped {
    fn message(&self, text: &str) {
        self.0.lock().unwrap().push(text.to_string());
    }
    fn cancelled(&self) -> bool {
        true
    }
}

#[test]
fn a_long_hierarchical_solve_is_announced_with_its_counts_and_time() {
    // a box at element size 0.00166: 6 × 603² = 2,181,654 leaves
    let text = format!(
        "{HEAD}[[objects]]\nname = \"big\"\ntype = \"box\"\nmaterial = \"white\"\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n\
         inward = true\nelement_size = 0.00166\n"
    );
    let s = parse(&text).unwrap();
    let p = Stopped::default();
    let _ = pipeline::solve_scene(&s, &p);
    let said = p.0.lock().unwrap().join("\n");
    assert!(
        said.contains("warning: hierarchical radiosity down to about 2,181,654 elements")
            && said.contains("expected about")
            && said.contains("(an estimate"),
        "{said}"
    );
}
