//! Known answers of the local pass: continuity across elements, the cells' mean.

use super::*;
use crate::pipeline::{self, surface_emission, Solved};
use crate::progress::Silent;
use crate::render::{corner_weights, Lookup};
use crate::scene;

/// A floor meeting a wall, lit through a shelf that shadows the floor.
const SCENE: &str = r#"
[camera]
eye = [0.5, 2, -1]
look_at = [0.5, 0, 0.5]
fov = 50
resolution = [8, 8]
[materials]
white = { reflectance = 0.7 }
light = { reflectance = 0, emission = 5 }
[[objects]]
type = "polygon"
material = "white"
vertices = [[0, 0, 0], [0, 0, 1], [1, 0, 1], [1, 0, 0]]
[[objects]]
type = "polygon"
material = "white"
vertices = [[0, 0, 0], [0, 1, 0], [0, 1, 1], [0, 0, 1]]
[[objects]]
type = "polygon"
material = "white"
vertices = [[0.4, 0.4, 0.4], [0.4, 0.4, 0.6], [0.6, 0.4, 0.6], [0.6, 0.4, 0.4]]
[[objects]]
type = "polygon"
material = "light"
vertices = [[0.3, 1, 0.3], [0.7, 1, 0.3], [0.7, 1, 0.7], [0.3, 1, 0.7]]
[meshing]
element_size = 0.1
[render]
mode = "direct"
"#;

fn solved() -> (scene::Scene, Solved) {
    let s = scene::parse_str(SCENE, "local.toml", None).unwrap();
    let solved = pipeline::solve_scene(&s, &Silent).unwrap();
    (s, solved)
}

/// The pass of a solved scene, with its lookup and the direct light.
fn pass(s: &scene::Scene, solved: &Solved) -> (LocalPass, DirectLight) {
    let el = &solved.elements;
    let display = solved.solution.display_radiosity(el);
    let h = solved.solution.indirect_irradiance(el, &solved.form_factors).unwrap();
    let reflected: Vec<f64> = display.iter().zip(&el.emission).map(|(b, e)| b - e).collect();
    let lookup = Lookup::new(el, &solved.surfaces, &display, &solved.form_factors.exposed);
    let light = DirectLight::new(&solved.surfaces, &surface_emission(s, &solved.surfaces));
    let pass = LocalPass::new(
        el,
        &h,
        &reflected,
        &solved.form_factors.exposed,
        (&lookup.bvh, &lookup.prim_element, &lookup.two_sided_surface),
        &light,
        solved.surfaces.diagonal,
    );
    (pass, light)
}

/// Along an edge two elements share, the value is the same from both (only the edge's two
/// vertices count, each with its near elements): no seams, near light taken per point.
#[test]
fn the_pass_is_continuous_across_the_edges_of_elements() {
    let (s, solved) = solved();
    let el = &solved.elements;
    let (pass, _) = pass(&s, &solved);
    assert!(!pass.near.is_empty(), "the wall and the floor are near each other");
    let mut edges: std::collections::HashMap<(u32, u32), Vec<usize>> = Default::default();
    for e in 0..el.len() {
        let c = el.corners[e];
        let n = if el.is_triangle(e) { 3 } else { 4 };
        for k in 0..n {
            let (a, b) = (c[k], c[(k + 1) % n]);
            edges.entry((a.min(b), a.max(b))).or_default().push(e);
        }
    }
    let mut scratch = LocalScratch::default();
    let (mut checked, mut with_near) = (0, 0);
    for (&(a, b), es) in edges.iter().filter(|(_, es)| es.len() == 2) {
        let m = 0.5 * (el.vertices[a as usize] + el.vertices[b as usize]);
        let mut value = |e: usize| {
            let n = el.normal[e];
            let x = m + n * 1e-9;
            pass.irradiance(el, &pass.far, (e, x, n), &corner_weights(el, e, m), &mut scratch)
        };
        let (u, v) = (value(es[0]), value(es[1]));
        for c in 0..3 {
            assert!(
                (u[c] - v[c]).abs() <= 1e-9 * u[c].abs().max(1e-12),
                "edge {a}-{b}: {u:?} against {v:?}"
            );
        }
        checked += 1;
        let near = |v: u32| pass.start[v as usize + 1] > pass.start[v as usize];
        with_near += usize::from(near(a) || near(b));
    }
    assert!(
        checked > 100 && with_near > 20,
        "{checked} edges, {with_near} with near elements"
    );
}

/// A near element with a shadow's edge on it is taken cell by cell, and its cells keep the
/// element's mean reflected light (area-weighted), their differences being those of the
/// reflected direct light.
#[test]
fn the_cells_of_a_shadowed_element_keep_its_mean() {
    let (s, solved) = solved();
    let el = &solved.elements;
    let (pass, _) = pass(&s, &solved);
    let cut: Vec<usize> = (0..el.len()).filter(|&j| pass.cell_at[j] != u32::MAX).collect();
    assert!(
        !cut.is_empty(),
        "the shelf's shadow falls on floor elements near the wall"
    );
    let k = CELLS as f64;
    for &j in &cut {
        let q = el.quad(j);
        let values = &pass.cell_values[pass.cell_at[j] as usize..][..CELLS * CELLS];
        let (mut sum, mut area) = (0.0, 0.0);
        for a in 0..CELLS {
            for b in 0..CELLS {
                let (_, jac) = bilinear(&q, (a as f64 + 0.5) / k, (b as f64 + 0.5) / k);
                sum += jac * values[a * CELLS + b];
                area += jac;
            }
        }
        let r = pass.reflected[j];
        if values.iter().all(|&v| v > 0.0) {
            assert!(
                (sum / area - r).abs() <= 1e-9 * r,
                "element {j}: mean {} against {r}",
                sum / area
            );
        }
        let (lo, hi) = values
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
        assert!(hi - lo > VARIES * r, "element {j} is cut although its light is even");
    }
}

/// In a closed furnace every element reflects the same R and the faces a point sees fill its
/// whole view, so the far radiance gathered at every vertex is R itself, whatever share of the
/// view its near elements take (the gather leaves them out and divides by what they leave).
#[test]
fn the_gathered_far_radiance_of_a_furnace_is_its_reflected_light() {
    let s = crate::testing::furnace(0.5, 1.0, 0.125);
    let mut solved = pipeline::solve_scene(&s, &Silent).unwrap();
    solved.solution.radiosity.iter_mut().for_each(|b| *b = 2.0);
    let el = &solved.elements;
    let (pass, _) = pass(&s, &solved);
    let r = 2.0 - el.emission[0];
    assert!(
        el.vertices.len() as u64 * el.len() as u64 <= GATHER_PAIRS,
        "the furnace is gathered"
    );
    let with_near = (0..el.vertices.len())
        .filter(|&v| pass.start[v + 1] > pass.start[v])
        .count();
    assert!(with_near > 50, "{with_near} vertices with near elements");
    for (v, &far) in pass.far.iter().enumerate() {
        assert!(
            (far - r).abs() <= 1e-6 * r,
            "vertex {v}: far radiance {far} against {r}"
        );
    }
}
