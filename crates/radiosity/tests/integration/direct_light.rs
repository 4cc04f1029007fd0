//! The direct render mode: exact direct light per pixel plus the solver's indirect irradiance,
//! with known answers (a furnace, a lone reflector) over every solver.

use radiosity::pipeline;
use radiosity::progress::Silent;
use radiosity::scene::{self, Scene, SolverMethod};

const SOLVERS: [SolverMethod; 5] = [
    SolverMethod::GaussSeidel,
    SolverMethod::Jacobi,
    SolverMethod::Shooting,
    SolverMethod::Direct,
    SolverMethod::Hierarchical,
];

/// A closed unit box whose walls all emit `e` and reflect `rho`, seen from inside.
fn furnace(rho: f64, e: f64) -> Scene {
    let text = format!(
        r#"
[camera]
eye = [0.5, 0.5, 0.1]
look_at = [0.5, 0.5, 1]
fov = 70
resolution = [12, 12]
[materials.wall]
reflectance = {rho}
emission = {e}
[[objects]]
type = "box"
min = [0, 0, 0]
max = [1, 1, 1]
inward = true
material = "wall"
[meshing]
element_size = 0.125
[render]
mode = "direct"
"#
    );
    scene::parse_str(&text, "furnace.toml", None).unwrap()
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
