//! Photometric luminaires lighting hierarchical radiosity, with known answers: the CIE 171:2006
//! point source over a plane through the hierarchy's leaves (each leaf's first shot against the
//! formula's mean over the leaf, the lone floor's radiosity ρE exactly), a shadow's edge refined
//! down to the element size, a lit room against the dense Gauss–Seidel solution (received flux
//! and each surface's mean illuminance), and the same result bit for bit on one thread and three.
//! The integrating-sphere case over both solvers is in photometry.rs
//! (`interreflections_in_a_closed_room_of_one_reflectance`).

use crate::photometry::{close, emitter_scene, plane_scene, rotational_ies, write};
use radiosity::pipeline::{self, Solved};
use radiosity::progress::Silent;
use radiosity::scene::{self, SolverMethod};
use radiosity::testing::photometry::Distribution;

fn solve(s: &scene::Scene, method: SolverMethod) -> Solved {
    let mut s = s.clone();
    s.solver.method = method;
    pipeline::solve_scene(&s, &Silent).unwrap_or_else(|e| panic!("{e}"))
}

/// CIE 171:2006 test case 1 through the hierarchy: every leaf's first shot is within 0.1% of
/// the mean of E = I cos³θ / h² over the leaf (a 40 × 40 midpoint rule), the leaves together
/// receive what the dense elements do (0.1%), and the lone floor's radiosity is ρE (10⁻⁹).
#[test]
fn hierarchical_leaves_take_the_point_sources_light_over_their_own_area() {
    let dir = tempfile::tempdir().unwrap();
    let h = 3.0;
    for (d, i0) in [(Distribution::Isotropic, 1000.0), (Distribution::CosPower(2), 2500.0)] {
        write(dir.path(), "source.ies", &rotational_ies(0.5, |v| d.at(v, i0)));
        let s = plane_scene(dir.path(), "source.ies", h, "");
        let exact = |x: f64, z: f64| {
            let cos = h / (x * x + h * h + z * z).sqrt();
            d.at(cos.acos().to_degrees(), i0) * cos.powi(3) / (h * h)
        };
        let solved = solve(&s, SolverMethod::Hierarchical);
        let el = &solved.elements;
        assert_eq!(el.first_shot.len(), el.len());
        for i in 0..el.len() {
            let (lo, hi, mean) = crate::photometry::mean_over_floor_element(el, i, &exact);
            assert!(
                close(el.first_shot[i], mean, 1e-3),
                "{d:?} leaf {i} ({lo} to {hi}): {} vs {mean}",
                el.first_shot[i]
            );
            let want = 0.5 * el.first_shot[i];
            assert!(close(solved.solution.radiosity[i], want, 1e-9), "{d:?} leaf {i}");
        }
        let dense = solve(&s, SolverMethod::GaussSeidel);
        let received = |s: &Solved| -> f64 {
            (0..s.elements.len())
                .map(|i| s.elements.first_shot[i] * s.elements.area[i])
                .sum()
        };
        let (a, b) = (received(&solved), received(&dense));
        assert!(close(a, b, 1e-3), "{d:?}: {a} lm on the leaves, {b} on the elements");
    }
}

/// A slab between a point source and the floor: the leaves its shadow's edge crosses are split
/// down to the element size (0.5 m), the leaves under its middle get no light and the leaves
/// beyond its shadow do.
#[test]
fn a_luminaires_shadow_edge_refines_the_leaves_it_crosses() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "iso.ies", &rotational_ies(5.0, |_| 100.0));
    let block = r#"
[[objects]]
name = "shade"
type = "box"
material = "floor"
min = [-1, 1.5, -1]
max = [1, 1.6, 1]
"#;
    let s = plane_scene(dir.path(), "iso.ies", 3.0, block);
    let solved = solve(&s, SolverMethod::Hierarchical);
    let el = &solved.elements;
    // the shadow of the slab's top face (the larger): the square of half-side 3 / (3 − 1.6)
    let edge = 3.0 / 1.4;
    let mut crossed = 0;
    for i in 0..el.len() {
        if el.normal[i].y < 0.9 || el.centroid[i].y.abs() > 1e-9 {
            continue;
        }
        let q = el.quad(i);
        let (lo, hi) = (
            q.iter().fold(glam::DVec3::INFINITY, |a, b| a.min(*b)),
            q.iter().fold(glam::DVec3::NEG_INFINITY, |a, b| a.max(*b)),
        );
        let size = (hi - lo).length();
        let across = |a: f64, b: f64| (a < edge && b > edge) || (a < -edge && b > -edge);
        let within = |a: f64, b: f64| a < edge && b > -edge;
        let on_edge = (across(lo.x, hi.x) && within(lo.z, hi.z)) || (across(lo.z, hi.z) && within(lo.x, hi.x));
        if on_edge {
            crossed += 1;
            assert!(
                size <= 0.5 * 2f64.sqrt() * (1.0 + 1e-9),
                "leaf {i} across the edge is {size} m"
            );
        }
        if hi.x.abs().max(lo.x.abs()) < 1.9 && hi.z.abs().max(lo.z.abs()) < 1.9 {
            assert_eq!(el.first_shot[i], 0.0, "leaf {i} under the slab");
        }
        if lo.x > 2.2 || hi.x < -2.2 || lo.z > 2.2 || hi.z < -2.2 {
            assert!(el.first_shot[i] > 0.0, "leaf {i} beyond the shadow");
        }
    }
    assert!(crossed >= 16, "{crossed} leaves on the edge");
}

/// A room (ρ = 0.5) with a dark panel and a table (ρ = 0.3), lit by a cos downlight aimed off
/// the vertical: the hierarchical solution (tolerance 0.02) against the dense Gauss–Seidel one
/// over the 0.5 m elements. The flux the first shot puts on the surfaces agrees within 0.5% and
/// is the luminaire's whole flux within 0.1% (the dense elements' 3 × 3 rule errs by +1.1% on
/// the floor, at the table's shadow, where the leaves are integrated adaptively: 0.43% apart in
/// all); Σ A·B agrees within 1% (measured 0.54%), and each object's mean illuminance B/ρ within
/// 1% (measured: room 0.57%, panel 0.30%, table 0.31%; at the default tolerance 0.05 the panel,
/// lit only by reflected light, is 3.0% off).
#[test]
fn a_lit_room_solved_hierarchically_agrees_with_the_dense_solution() {
    let dir = tempfile::tempdir().unwrap();
    let d = Distribution::CosPower(1);
    write(dir.path(), "down.ies", &rotational_ies(1.0, |g| d.at(g, 800.0)));
    let text = emitter_scene("m", 1.0, "emission = 0", false)
        + r#"
[materials.table]
reflectance = 0.3
[[objects]]
name = "table"
type = "box"
material = "table"
min = [-1.2, 0.7, -0.8]
max = [1.0, 0.75, 0.9]
[[luminaires]]
file = "down.ies"
position = [0.4, 2.2, -0.3]
aim = [0.1, -1, 0.05]
"#;
    let mut s = scene::parse_str(&text, "room.toml", Some(dir.path())).unwrap_or_else(|e| panic!("{e}"));
    s.solver.tolerance = 1e-6;
    s.hierarchical.tolerance = 0.02;
    let (dense, hier) = (
        solve(&s, SolverMethod::GaussSeidel),
        solve(&s, SolverMethod::Hierarchical),
    );
    let flux = |s: &Solved| -> f64 {
        (0..s.elements.len())
            .map(|i| s.elements.first_shot[i] * s.elements.area[i])
            .sum()
    };
    let (fd, fh) = (flux(&dense), flux(&hier));
    assert!(close(fh, fd, 5e-3), "received {fh} lm hierarchically, {fd} lm dense");
    assert!(close(fh, d.flux(800.0), 1e-3), "{fh} lm of {}", d.flux(800.0));
    // per object: Σ A·B, Σ A·B/ρ and Σ A (exposed areas)
    let means = |s: &Solved| {
        let n = s.surfaces.objects.len();
        let (mut ab, mut e, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for i in 0..s.elements.len() {
            let k = s.surfaces.surfaces[s.elements.surface[i] as usize].object;
            let (area, b) = (s.form_factors.area[i], s.solution.radiosity[i]);
            ab[k] += area * b;
            e[k] += area * b / s.elements.reflectance[i];
            a[k] += area;
        }
        (ab, e, a)
    };
    let ((abd, ed, ad), (abh, eh, ah)) = (means(&dense), means(&hier));
    let (pd, ph) = (abd.iter().sum::<f64>(), abh.iter().sum::<f64>());
    assert!(close(ph, pd, 1e-2), "Σ A·B {ph} hierarchically, {pd} dense");
    let mut worst = 0.0f64;
    for k in 0..abd.len() {
        let (ed, eh) = (ed[k] / ad[k], eh[k] / ah[k]);
        let err = (eh - ed).abs() / ed;
        worst = worst.max(err);
        assert!(
            err <= 0.01,
            "{}: {eh} lx hierarchically, {ed} lx dense",
            dense.surfaces.objects[k]
        );
    }
    eprintln!(
        "worst object: {:.2}% (flux {fh} vs {fd} lm, Σ A·B {ph} vs {pd})",
        100.0 * worst
    );
}

/// The same hierarchical solution, bit for bit, on one thread and on three, for a point and a
/// disk luminaire together.
#[test]
fn a_lit_hierarchical_solve_is_the_same_on_any_number_of_threads() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "iso.ies", &rotational_ies(5.0, |_| 100.0));
    let text = emitter_scene("m", 1.0, "emission = 0", false)
        + r#"
[[luminaires]]
file = "iso.ies"
position = [0.4, 1.6, -0.3]
[[luminaires]]
file = "iso.ies"
position = [-1.5, 2.0, 1.0]
opening = { shape = "disk", diameter = 0.6 }
"#;
    let mut s = scene::parse_str(&text, "room.toml", Some(dir.path())).unwrap_or_else(|e| panic!("{e}"));
    s.hierarchical.tolerance = 0.1;
    let run = |n: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
        pool.install(|| solve(&s, SolverMethod::Hierarchical))
    };
    let (one, three) = (run(1), run(3));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&one.solution.radiosity), bits(&three.solution.radiosity));
    assert_eq!(bits(&one.elements.first_shot), bits(&three.elements.first_shot));
    assert_eq!(one.elements.vertices, three.elements.vertices);
    assert_eq!(one.hierarchy.unwrap().links, three.hierarchy.unwrap().links);
    assert!(one.elements.first_shot.iter().any(|&e| e > 0.0));
}
