//! The direct render mode: exact direct light per pixel plus the solver's indirect irradiance,
//! with known answers (a furnace, a lone reflector) over every solver.

use radiosity::pipeline;
use radiosity::progress::Silent;
use radiosity::scene::{self, RenderSettings, Scene, SolverMethod};

const SOLVERS: [SolverMethod; 5] = [
    SolverMethod::GaussSeidel,
    SolverMethod::Jacobi,
    SolverMethod::Shooting,
    SolverMethod::Direct,
    SolverMethod::Hierarchical,
];

/// The shared furnace at the element size these tests use.
fn furnace(rho: f64, e: f64) -> Scene {
    radiosity::testing::furnace(rho, e, 0.125)
}

/// In a closed furnace the direct light at every point is E (the other walls fill its view)
/// and the indirect irradiance ρE / (1 − ρ), so every pixel shows E / (1 − ρ) / π.
#[test]
fn the_direct_mode_shows_a_furnace_as_e_over_one_minus_rho() {
    let (rho, e) = (0.5, 1.0);
    let expect = e / (1.0 - rho) / std::f64::consts::PI;
    for method in SOLVERS {
        let mut s = furnace(rho, e);
        s.solver.method = method;
        s.solver.tolerance = 1e-9;
        let mut solved = pipeline::solve_scene(&s, &Silent).unwrap();
        let image = pipeline::render_solved(&s, &mut solved, &Silent).unwrap();
        let worst = image
            .rgb
            .iter()
            .map(|&v| (v as f64 - expect).abs() / expect)
            .fold(0.0, f64::max);
        // the dense matrices' rows sum to one within a few 1e-3, the hierarchical leaves are
        // scaled to one (closure); the direct light is exact
        assert!(worst < 0.01, "{method:?}: worst pixel {:.3}% off", 100.0 * worst);
    }
}

/// A square light over one floor quad and nothing else: the floor's only light is direct, so
/// its irradiance from reflected light is zero, exactly, with every solver (the light reflects
/// nothing and the floor does not see itself): the direct light is not counted twice.
#[test]
fn a_lone_reflector_gets_no_indirect_light() {
    let text = r#"
[camera]
eye = [0.5, 2, -1]
look_at = [0.5, 0, 0.5]
fov = 50
resolution = [16, 16]
[materials]
floor = { reflectance = 0.7 }
light = { reflectance = 0, emission = 5 }
[[objects]]
type = "polygon"
material = "floor"
vertices = [[0, 0, 0], [0, 0, 1], [1, 0, 1], [1, 0, 0]]
[[objects]]
type = "polygon"
material = "light"
vertices = [[0.3, 1, 0.3], [0.7, 1, 0.3], [0.7, 1, 0.7], [0.3, 1, 0.7]]
[meshing]
element_size = 0.1
[render]
mode = "direct"
"#;
    for method in SOLVERS {
        let mut s = scene::parse_str(text, "lone.toml", None).unwrap();
        s.solver.method = method;
        s.solver.tolerance = 1e-9;
        let mut solved = pipeline::solve_scene(&s, &Silent).unwrap();
        let h = solved
            .solution
            .indirect_irradiance(&solved.elements, &solved.form_factors)
            .expect("every solver gives the indirect irradiance");
        let el = &solved.elements;
        assert_eq!(h.len(), el.len() * el.bands);
        // the floor's elements (the light receives the floor's light, but reflects none of it)
        let worst = (0..h.len())
            .filter(|&k| el.reflectance[k] > 0.0)
            .map(|k| h[k].abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{method:?}: indirect irradiance {worst}");
        let image = pipeline::render_solved(&s, &mut solved, &Silent).unwrap();
        assert!(image.rgb.iter().any(|&v| v > 0.0), "{method:?}: the floor is lit");
    }
}

/// An emitting square seen head on fills a known share of one column of pixels (its edge lies
/// at 0.3 of their width): with the edge samples those pixels average that share of its
/// radiance, far closer than the first 4 samples alone can.
#[test]
fn the_edge_samples_reach_the_coverage_of_a_known_edge() {
    // camera at the origin looking down −z, fov 90° and a square image: the plane z = −1 spans
    // x ∈ [−1, 1] over the 8 pixel columns, so column 3 spans [−0.25, 0] and an edge at
    // −0.25 + 0.3 × 0.25 leaves 0.7 of it covered
    let edge_x = -0.25 + 0.3 * 0.25;
    let text = format!(
        r#"
[camera]
eye = [0, 0, 0]
look_at = [0, 0, -1]
fov = 90
resolution = [8, 8]
[materials]
light = {{ reflectance = 0, emission = 3.141592653589793 }}
[[objects]]
type = "polygon"
material = "light"
vertices = [[{edge_x}, -3, -1], [3, -3, -1], [3, 3, -1], [{edge_x}, 3, -1]]
[render]
mode = "direct"
"#
    );
    let coverage = 0.7;
    let column = |edge_samples: u32| {
        let mut s = scene::parse_str(&text, "edge.toml", None).unwrap();
        s.render.edge_samples = edge_samples;
        let mut solved = pipeline::solve_scene(&s, &Silent).unwrap();
        let image = pipeline::render_solved(&s, &mut solved, &Silent).unwrap();
        // the emitter's radiance is E / π = 1; the pixels right of the edge are fully covered
        assert!((image.get(5, 4, 0) - 1.0).abs() < 1e-6);
        let errors: Vec<f64> = (0..8).map(|y| (image.get(3, y, 0) as f64 - coverage).abs()).collect();
        errors.iter().sum::<f64>() / 8.0
    };
    let (without, with) = (column(0), column(64));
    assert!(with < 0.03, "mean coverage error with edge samples {with}");
    assert!(with < without, "edge samples {with} against none {without}");
}

/// A sphere of 16 facets around (22.5° between them) under a square light, in the direct mode: across the middle
/// row the luminance of neighbouring pixels changes smoothly with the crease angle's smooth
/// shading, and jumps at the facets' edges without it (`crease_angle = 0`).
#[test]
fn a_sphere_has_no_facets_with_smooth_shading() {
    let text = r#"
[camera]
eye = [0, 0, 4]
look_at = [0, 0, 0]
fov = 36
resolution = [64, 64]
[materials]
white = { reflectance = 0.8 }
light = { reflectance = 0, radiance = 10 }
[[objects]]
type = "sphere"
radius = 1
segments = 16
material = "white"
[[objects]]
type = "polygon"
material = "light"
vertices = [[-2, 2.5, 0], [2, 2.5, 0], [2, 2.5, 4], [-2, 2.5, 4]]
[meshing]
element_size = 10
[render]
mode = "direct"
"#;
    // the largest step between neighbouring pixels of the middle row over the sphere's inner
    // half (its silhouette excluded), relative to the row's mean there
    let steps = |crease: f64| {
        let mut s = scene::parse_str(text, "sphere.toml", None).unwrap();
        s.render.crease_angle = crease;
        let mut solved = pipeline::solve_scene(&s, &Silent).unwrap();
        let image = pipeline::render_solved(&s, &mut solved, &Silent).unwrap();
        let w = image.width as usize;
        let y = image.height as usize / 2;
        let lum: Vec<f64> = (w * 3 / 10..w * 7 / 10)
            .map(|x| (0..3).map(|c| image.get(x as u32, y as u32, c) as f64).sum::<f64>())
            .collect();
        let mean = lum.iter().sum::<f64>() / lum.len() as f64;
        assert!(mean > 0.0, "the sphere is lit");
        lum.windows(2).map(|p| (p[1] - p[0]).abs() / mean).fold(0.0, f64::max)
    };
    let (smooth, flat) = (steps(RenderSettings::default().crease_angle), steps(0.0));
    assert!(flat > 0.08, "flat facets show steps: largest {flat:.4}");
    assert!(
        smooth < 0.03,
        "smooth shading: largest step {smooth:.4} (flat {flat:.4})"
    );
    assert!(smooth < 0.3 * flat, "smooth {smooth:.4} vs flat {flat:.4}");
}

const CAMERA_AND_SPHERE: &str = r#"[camera]
eye = [0, 0, 4]
look_at = [0, 0, 0]
fov = 36
resolution = [8, 8]
[materials]
white = { reflectance = 0.8 }
[[objects]]
type = "sphere"
radius = 1
material = "white"
"#;

/// `render.crease_angle` outside [0, 180] is refused with its line.
#[test]
fn a_crease_angle_outside_0_to_180_is_refused_with_its_line() {
    for bad in ["-5", "181", "nan"] {
        let text = format!("[render]\ncrease_angle = {bad}\n{CAMERA_AND_SPHERE}");
        let e = scene::parse_str(&text, "bad.toml", None).unwrap_err().to_string();
        assert!(e.contains("crease_angle") && e.contains("bad.toml:2"), "{bad}: {e}");
    }
    let text = format!("[render]\ncrease_angle = 0\n{CAMERA_AND_SPHERE}");
    let s = scene::parse_str(&text, "ok.toml", None).unwrap();
    assert_eq!(s.render.crease_angle, 0.0);
}
