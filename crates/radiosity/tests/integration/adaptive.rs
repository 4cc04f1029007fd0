//! Adaptive subdivision for the dense solvers: it cuts where the light changes (shadow edges),
//! brings a coarse mesh closer to a fine one for a fraction of the elements, gives every dense
//! solver the same answer, and leaves no cracks at its T-junctions.

use radiosity::pipeline;
use radiosity::progress::Silent;
use radiosity::render::Image;
use radiosity::scene::{Scene, SolverMethod};

fn cornell(element_size: f64, levels: u32, method: SolverMethod) -> Scene {
    let mut s = radiosity::scene::cornell_box();
    s.element_size = Some(element_size);
    for o in &mut s.objects {
        o.element_size = None;
    }
    s.adaptive.levels = levels;
    s.adaptive.threshold = 0.1;
    s.solver.method = method;
    s.solver.tolerance = 1e-7;
    s.camera.width = 96;
    s.camera.height = 96;
    s.render.samples_per_pixel = 4;
    s
}

fn render(s: &Scene) -> (pipeline::Solved, Image) {
    let mut solved = pipeline::solve_scene(s, &Silent).unwrap();
    let image = pipeline::render_solved(s, &mut solved, &Silent).unwrap();
    (solved, image)
}

/// Root mean square difference over the pixels, relative to the reference's mean: large local
/// errors (a smeared shadow edge) weigh more than a small error spread everywhere.
fn difference(a: &Image, reference: &Image) -> f64 {
    let mean = reference.rgb.iter().map(|&v| v as f64).sum::<f64>() / reference.rgb.len() as f64;
    let ms = a
        .rgb
        .iter()
        .zip(&reference.rgb)
        .map(|(x, y)| ((x - y) as f64).powi(2))
        .sum::<f64>()
        / a.rgb.len() as f64;
    ms.sqrt() / mean
}

/// Against a fine uniform mesh (20 mm, 5,060 elements): one level of cutting from 56 mm brings
/// the image closer than a uniform mesh with at least as many elements. (Measured with
/// `radiosity compare` against a 14 mm mesh at 128×128: 56 mm + 1 level, 1,535 elements, RMSE
/// 0.0026 and MRE 2.4%; uniform 40 mm, 1,322 elements, 0.0036 and 2.6%; 28 mm + 1 level, 3,658
/// elements, 0.0010 and 0.69%, as good as uniform 22 mm with 4,196.)
#[test]
fn adaptive_subdivision_beats_a_uniform_mesh_of_as_many_elements() {
    let (_, fine_img) = render(&cornell(20.0, 0, SolverMethod::GaussSeidel));
    let (coarse, coarse_img) = render(&cornell(56.0, 0, SolverMethod::GaussSeidel));
    let (adaptive, adaptive_img) = render(&cornell(56.0, 1, SolverMethod::GaussSeidel));
    let size = 56.0 * (coarse.elements.len() as f64 / adaptive.elements.len() as f64).sqrt();
    let (uniform, uniform_img) = render(&cornell(size, 0, SolverMethod::GaussSeidel));
    let (e0, e1, e2) = (
        difference(&coarse_img, &fine_img),
        difference(&adaptive_img, &fine_img),
        difference(&uniform_img, &fine_img),
    );
    eprintln!(
        "difference to the 20 mm mesh: 56 mm {e0:.4} ({} elements), 56 mm + 1 level {e1:.4} ({}), uniform {size:.1} mm {e2:.4} ({})",
        coarse.elements.len(),
        adaptive.elements.len(),
        uniform.elements.len()
    );
    assert!(adaptive.elements.len() > coarse.elements.len(), "nothing was cut");
    assert!(
        adaptive.elements.len() < 4 * coarse.elements.len() * 3 / 4,
        "the cut is not selective"
    );
    assert!(uniform.elements.len() >= adaptive.elements.len() * 9 / 10);
    assert!(
        e1 < e0 * 0.7,
        "adaptive {e1} is not much closer than the coarse mesh {e0}"
    );
    assert!(
        e1 < e2,
        "adaptive {e1} is no closer than a uniform mesh of as many elements {e2}"
    );
    assert!(adaptive.solution.converged);
}

/// T-junctions: every hanging vertex shows the value its edge interpolates (no cracks), over
/// two levels of cutting.
#[test]
fn no_cracks_at_the_t_junctions() {
    let adaptive = pipeline::solve_scene(&cornell(112.0, 2, SolverMethod::GaussSeidel), &Silent).unwrap();
    assert!(!adaptive.elements.hanging.is_empty());
    let display = adaptive.solution.display_radiosity(&adaptive.elements);
    let v = radiosity::mesh::vertex_values(&adaptive.elements, &display, &adaptive.form_factors.exposed);
    for &[h, a, b] in &adaptive.elements.hanging {
        for k in 0..3 {
            let (h, a, b) = (v[h as usize * 3 + k], v[a as usize * 3 + k], v[b as usize * 3 + k]);
            assert!((h - 0.5 * (a + b)).abs() <= 1e-12 * (a.abs() + b.abs() + 1.0));
        }
    }
}

#[test]
fn every_dense_solver_refines_the_same_way() {
    let reference = pipeline::solve_scene(&cornell(112.0, 1, SolverMethod::Direct), &Silent).unwrap();
    let rb = reference.solution.display_radiosity(&reference.elements);
    let scale = rb.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for method in [SolverMethod::Jacobi, SolverMethod::GaussSeidel, SolverMethod::Shooting] {
        let s = pipeline::solve_scene(&cornell(112.0, 1, method), &Silent).unwrap();
        assert_eq!(s.elements.len(), reference.elements.len(), "{method:?} cut differently");
        let b = s.solution.display_radiosity(&s.elements);
        let worst = b.iter().zip(&rb).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / scale;
        assert!(worst < 1e-4, "{method:?}: worst difference {worst}");
    }
}

#[test]
fn adaptive_settings_are_checked() {
    let text =
        radiosity::scene::CORNELL_BOX_TOML.replace("element_size = 28.0", "element_size = 28.0\nadaptive_levels = 9");
    let e = radiosity::scene::parse_str(&text, "cornell.toml", None).unwrap_err();
    assert!(e.to_string().contains("adaptive_levels") && e.line > 0, "{e}");
    let text = radiosity::scene::CORNELL_BOX_TOML
        .replace("element_size = 28.0", "element_size = 28.0\nadaptive_threshold = -1");
    let e = radiosity::scene::parse_str(&text, "cornell.toml", None).unwrap_err();
    assert!(e.to_string().contains("adaptive_threshold"), "{e}");
    let text = radiosity::scene::CORNELL_BOX_TOML.replace(
        "element_size = 28.0",
        "element_size = 28.0\nadaptive_levels = 2\nadaptive_threshold = 0.2",
    );
    let s = radiosity::scene::parse_str(&text, "cornell.toml", None).unwrap();
    assert_eq!((s.adaptive.levels, s.adaptive.threshold), (2, 0.2));
}
