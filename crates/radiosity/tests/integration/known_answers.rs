//! Tests with known answers: furnace, closure, reciprocity, closed-form view factors, solver
//! agreement and energy balance, over every solver and form-factor method.

use glam::{DAffine3, DVec3};
use radiosity::formfactor::{self, analytic::point_to_polygon, FormFactors};
use radiosity::mesh::Elements;
use radiosity::modeling::Surfaces;
use radiosity::progress::Silent;
use radiosity::scene::*;
use radiosity::solve;

const SOLVERS: [SolverMethod; 4] = [
    SolverMethod::Direct,
    SolverMethod::Jacobi,
    SolverMethod::GaussSeidel,
    SolverMethod::Shooting,
];

fn material(name: &str, rho: f64, e: f64) -> Material {
    Material {
        name: name.into(),
        reflectance: vec![rho; 3],
        emission: vec![e; 3],
        two_sided: false,
    }
}

fn scene(materials: Vec<Material>, objects: Vec<Object>, element_size: f64, method: FormFactorMethod) -> Scene {
    Scene {
        camera: Camera {
            eye: DVec3::new(0.5, 0.5, -3.0),
            look_at: DVec3::new(0.5, 0.5, 0.5),
            up: DVec3::Y,
            fov_y_deg: 40.0,
            width: 32,
            height: 32,
        },
        bands: 3,
        materials,
        objects,
        element_size: Some(element_size),
        form_factors: FormFactorSettings {
            method,
            ..Default::default()
        },
        solver: SolverSettings {
            tolerance: 1e-9,
            ..Default::default()
        },
        hierarchical: Default::default(),
        adaptive: Default::default(),
        render: RenderSettings::default(),
        thermal: Default::default(),
        photometric: Default::default(),
    }
}

fn prepare(s: &Scene) -> (Surfaces, Elements, FormFactors) {
    let surfaces = radiosity::pipeline::surfaces(s).unwrap();
    let el = radiosity::pipeline::elements(s, &surfaces).unwrap();
    let ff = formfactor::compute(&el, &surfaces, &s.form_factors, 4096, &Silent).unwrap();
    (surfaces, el, ff)
}

fn closed_cube(size: f64, method: FormFactorMethod, rho: f64, e: f64) -> Scene {
    let obj = Object {
        name: "room".into(),
        material: 0,
        shape: Shape::Box {
            min: DVec3::ZERO,
            max: DVec3::ONE,
            inward: true,
        },
        transform: DAffine3::IDENTITY,
        element_size: None,
    };
    scene(vec![material("wall", rho, e)], vec![obj], size, method)
}

#[test]
fn furnace_every_solver_gives_e_over_one_minus_rho() {
    let (rho, e) = (0.6, 2.0);
    let s = closed_cube(0.25, FormFactorMethod::Analytic, rho, e);
    let (_, el, ff) = prepare(&s);
    for method in SOLVERS {
        let settings = SolverSettings {
            method,
            tolerance: 1e-9,
            ..Default::default()
        };
        let sol = solve::solve(&el, &ff, &settings, &Silent).unwrap();
        let b = sol.display_radiosity(&el);
        let expect = e / (1.0 - rho);
        for (k, v) in b.iter().enumerate() {
            assert!(
                (v - expect).abs() / expect < 5e-3,
                "{method:?}: element {} band {}: {v} vs {expect}",
                k / 3,
                k % 3
            );
        }
    }
}

#[test]
fn closed_box_rows_sum_to_one_and_reciprocity_holds() {
    for (method, tol) in [
        (FormFactorMethod::Analytic, 0.01),
        (FormFactorMethod::Differential, 0.3),
    ] {
        let s = closed_cube(0.2, method, 0.5, 1.0);
        let (_, el, ff) = prepare(&s);
        let mut worst: f64 = 0.0;
        for i in 0..el.len() {
            worst = worst.max((ff.row_sum(i) - 1.0).abs());
        }
        assert!(worst < tol, "{method:?}: worst row sum error {worst}");
        for i in 0..el.len() {
            for j in 0..el.len() {
                let (a, b) = (ff.area[i] * ff.f(i, j), ff.area[j] * ff.f(j, i));
                assert!((a - b).abs() <= 0.01 * a.max(b) + 1e-12, "reciprocity {i} {j}: {a} {b}");
            }
        }
    }
}

#[test]
fn a_cube_with_a_block_inside_still_closes() {
    // occlusion must not lose light: rows of a closed room with a block in it still sum to 1
    let room = Object {
        name: "room".into(),
        material: 0,
        shape: Shape::Box {
            min: DVec3::ZERO,
            max: DVec3::ONE,
            inward: true,
        },
        transform: DAffine3::IDENTITY,
        element_size: None,
    };
    let block = Object {
        name: "block".into(),
        material: 0,
        shape: Shape::Box {
            min: DVec3::new(0.3, 0.0, 0.3),
            max: DVec3::new(0.6, 0.4, 0.7),
            inward: false,
        },
        transform: DAffine3::IDENTITY,
        element_size: None,
    };
    let s = scene(
        vec![material("wall", 0.5, 1.0)],
        vec![room, block],
        0.1,
        FormFactorMethod::Analytic,
    );
    let (_, el, ff) = prepare(&s);
    let mut errs: Vec<f64> = (0..el.len())
        .filter(|&i| ff.exposed[i] > 0.0)
        .map(|i| (ff.row_sum(i) - 1.0).abs())
        .collect();
    errs.sort_by(f64::total_cmp);
    let median = errs[errs.len() / 2];
    let p95 = errs[errs.len() * 95 / 100];
    assert!(median < 0.01 && p95 < 0.05, "median {median} p95 {p95}");
    // the floor under the block is buried
    assert!(ff.exposed.contains(&0.0));
}

/// F from polygon a to polygon b through the whole pipeline, each meshed at `size`.
fn pipeline_factor(a: Vec<DVec3>, b: Vec<DVec3>, size: f64, method: FormFactorMethod) -> f64 {
    let settings = FormFactorSettings {
        method,
        ..Default::default()
    };
    formfactor::between_polygons(&a, &b, Some(size), &settings).unwrap()
}

use radiosity::testing::{json_point as v, shape_polygon};

#[test]
fn every_reference_view_factor_within_one_percent() {
    let text = include_str!("../data/view-factors.json");
    let data: serde_json::Value = serde_json::from_str(text).unwrap();
    let cases = data["cases"].as_array().unwrap();
    assert!(cases.len() >= 19);
    for c in cases {
        let id = c["id"].as_str().unwrap();
        let expect = c["F"].as_f64().unwrap();
        let got = if let Some(p) = c["first"].get("point") {
            let poly = shape_polygon(&c["second"]);
            let n = radiosity::geometry::polygon::unit_normal(&poly).unwrap();
            point_to_polygon(v(&p["position"]), v(&p["normal"]).normalize(), &poly, n)
        } else {
            let a = shape_polygon(&c["first"]);
            let b = shape_polygon(&c["second"]);
            // one element per polygon (a huge element size): the method alone, no meshing help
            pipeline_factor(a, b, 1e6, FormFactorMethod::Analytic)
        };
        let err = (got - expect).abs() / expect;
        assert!(err < 0.01, "{id}: {got} vs {expect} ({:.3}%)", err * 100.0);
    }
}

#[test]
fn differential_method_converges_with_meshing() {
    // the seed's formula is poor for a single pair of near elements but converges as they shrink
    let a = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
    let b = vec![
        DVec3::new(0.0, 1.0, 1.0),
        DVec3::new(1.0, 1.0, 1.0),
        DVec3::new(1.0, 0.0, 1.0),
        DVec3::new(0.0, 0.0, 1.0),
    ];
    let coarse = pipeline_factor(a.clone(), b.clone(), 0.5, FormFactorMethod::Differential);
    let fine = pipeline_factor(a, b, 0.1, FormFactorMethod::Differential);
    let exact = 0.19982489569838738;
    assert!((fine - exact).abs() < (coarse - exact).abs());
    assert!((fine - exact).abs() / exact < 0.03, "{fine}");
}

fn cornell() -> Scene {
    let mut s = radiosity::scene::cornell_box();
    s.element_size = Some(60.0);
    for o in &mut s.objects {
        o.element_size = None;
    }
    s
}

#[test]
fn four_solvers_agree_on_the_cornell_box() {
    let s = cornell();
    let (_, el, ff) = prepare(&s);
    let reference = solve::solve(
        &el,
        &ff,
        &SolverSettings {
            method: SolverMethod::Direct,
            ..Default::default()
        },
        &Silent,
    )
    .unwrap();
    let rb = reference.display_radiosity(&el);
    for (method, relaxation) in [
        (SolverMethod::Jacobi, 1.0),
        (SolverMethod::GaussSeidel, 1.0),
        (SolverMethod::GaussSeidel, 1.2),
        (SolverMethod::Shooting, 1.0),
        (SolverMethod::Shooting, 1.2),
    ] {
        let settings = SolverSettings {
            method,
            relaxation,
            tolerance: 1e-7,
            ..Default::default()
        };
        let sol = solve::solve(&el, &ff, &settings, &Silent).unwrap();
        assert!(sol.converged, "{method:?}");
        let b = sol.display_radiosity(&el);
        // per surface, area-weighted, every band
        for si in 0..el.surface_start.len() - 1 {
            for band in 0..3 {
                let (mut x, mut y) = (0.0, 0.0);
                for i in el.surface_start[si] as usize..el.surface_start[si + 1] as usize {
                    x += el.area[i] * b[i * 3 + band];
                    y += el.area[i] * rb[i * 3 + band];
                }
                assert!(
                    (x - y).abs() <= 1e-3 * y.abs() + 1e-12,
                    "{method:?} surface {si} band {band}: {x} vs {y}"
                );
            }
        }
        // and per element
        let worst = b
            .iter()
            .zip(&rb)
            .map(|(a, r)| (a - r).abs() / r.abs().max(1e-9))
            .fold(0.0, f64::max);
        assert!(worst < 1e-3, "{method:?}: worst element difference {worst}");
    }
}

#[test]
fn energy_balance_of_the_open_cornell_box() {
    let s = cornell();
    let (_, el, ff) = prepare(&s);
    for method in SOLVERS {
        let sol = solve::solve(
            &el,
            &ff,
            &SolverSettings {
                method,
                tolerance: 1e-9,
                ..Default::default()
            },
            &Silent,
        )
        .unwrap();
        let b = &sol.radiosity;
        for band in 0..3 {
            let (mut emitted, mut absorbed, mut escaped) = (0.0, 0.0, 0.0);
            for i in 0..el.len() {
                let a = ff.area[i];
                let mut h = 0.0;
                for j in 0..el.len() {
                    h += ff.f(i, j) * b[j * 3 + band];
                }
                emitted += a * el.emission[i * 3 + band];
                absorbed += a * (1.0 - el.reflectance[i * 3 + band]) * h;
                escaped += a * b[i * 3 + band] * (1.0 - ff.row_sum(i));
            }
            let err = (emitted - absorbed - escaped).abs() / emitted;
            assert!(
                err < 1e-4,
                "{method:?} band {band}: emitted {emitted} absorbed {absorbed} escaped {escaped}"
            );
            assert!(escaped > 0.05 * emitted, "the open front lets light out");
        }
    }
}

#[test]
fn form_factors_do_not_depend_on_thread_count() {
    let s = cornell();
    let surfaces = radiosity::pipeline::surfaces(&s).unwrap();
    let el = radiosity::pipeline::elements(&s, &surfaces).unwrap();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let a = one.install(|| formfactor::compute(&el, &surfaces, &s.form_factors, 4096, &Silent).unwrap());
    let b = two.install(|| formfactor::compute(&el, &surfaces, &s.form_factors, 4096, &Silent).unwrap());
    assert_eq!(a.coupling, b.coupling);
    assert_eq!(a.exposed, b.exposed);
}

#[test]
fn meshing_respects_the_target_size_and_shares_vertices() {
    let s = radiosity::scene::cornell_box();
    let surfaces = radiosity::pipeline::surfaces(&s).unwrap();
    let el = radiosity::pipeline::elements(&s, &surfaces).unwrap();
    let size = s.element_size.unwrap();
    for i in 0..el.len() {
        assert!(el.size(i) <= size * 1.000001, "element {i} is {}", el.size(i));
    }
    // area is preserved per surface
    for (si, surf) in surfaces.surfaces.iter().enumerate() {
        let total: f64 = (el.surface_start[si]..el.surface_start[si + 1])
            .map(|i| el.area[i as usize])
            .sum();
        let exact = radiosity::geometry::polygon::polygon_area(&surf.polygon);
        assert!((total - exact).abs() < 1e-3 * exact, "surface {si}: {total} vs {exact}");
    }
    // vertices are shared: a grid of nu×nv cells has (nu+1)(nv+1) vertices, not 4·nu·nv
    assert!(el.vertices.len() < 2 * el.len());
}

#[test]
fn direct_solver_refuses_beyond_its_budget() {
    let s = closed_cube(0.1, FormFactorMethod::Analytic, 0.5, 1.0);
    let (_, el, ff) = prepare(&s);
    let settings = SolverSettings {
        method: SolverMethod::Direct,
        memory_budget_mib: 1,
        ..Default::default()
    };
    let err = solve::solve(&el, &ff, &settings, &Silent).unwrap_err().to_string();
    assert!(err.contains("budget") && err.contains("gauss-seidel"), "{err}");
}

/// Each method with the tolerance it is held to, and why:
/// - analytic: quadrature of an exact kernel, 1% as the goal sets it (measured ≤ 0.14%);
/// - exact: the double contour integral, limited by f32 storage of the matrix (1e-6);
/// - hemicube (128) and hemisphere (1024 rays): one receiver point per element, so on elements
///   of 1/8 of the polygon their error is the point-sampling error of the receiver plus aliasing
///   or ray noise; worst 3.1% (plates at 0.1 of their size), held to 5%;
/// - monte-carlo (64 pairs): the 1/r² kernel is unbounded at a shared edge, so the capped
///   estimate is 5% off there (perpendicular plates), held to 8%;
/// - differential: diverges for close elements; only the distant cases are held to 3%.
fn method_cases() -> Vec<(FormFactorMethod, f64, Option<f64>)> {
    vec![
        (FormFactorMethod::Analytic, 0.01, None),
        (FormFactorMethod::Exact, 1e-6, None),
        (FormFactorMethod::Hemicube, 0.05, Some(8.0)),
        (FormFactorMethod::Hemisphere, 0.05, Some(8.0)),
        (FormFactorMethod::MonteCarlo, 0.08, Some(8.0)),
    ]
}

#[test]
fn every_method_on_the_reference_polygon_cases() {
    let data: serde_json::Value = serde_json::from_str(include_str!("../data/view-factors.json")).unwrap();
    for (method, tol, split) in method_cases() {
        let mut worst: (f64, String) = (0.0, String::new());
        for c in data["cases"].as_array().unwrap() {
            if c["first"].get("polygon").is_none() || c["second"].get("polygon").is_none() {
                continue;
            }
            let (a, b) = (shape_polygon(&c["first"]), shape_polygon(&c["second"]));
            let size = split
                .map(|k| radiosity::geometry::polygon::bounding_diagonal(&a) / k)
                .unwrap_or(1e6);
            let got = pipeline_factor(a, b, size, method);
            let expect = c["F"].as_f64().unwrap();
            let err = (got - expect).abs() / expect;
            if err > worst.0 {
                worst = (err, c["id"].as_str().unwrap().to_string());
            }
        }
        println!("{method:?}: worst relative error {:.3e} ({})", worst.0, worst.1);
        assert!(worst.0 < tol, "{method:?}: {} off by {:.3}%", worst.1, worst.0 * 100.0);
    }
}

#[test]
fn every_method_closes_the_cube_and_passes_the_furnace() {
    // (method, row-sum tolerance, furnace tolerance, reciprocity tolerance)
    let cases = [
        (FormFactorMethod::Analytic, 0.01, 0.005, 1e-6),
        (FormFactorMethod::Exact, 1e-5, 1e-4, 1e-6),
        (FormFactorMethod::Hemicube, 0.01, 0.01, 0.35),
        (FormFactorMethod::Hemisphere, 1e-9, 1e-6, 0.6),
        (FormFactorMethod::MonteCarlo, 0.2, 0.2, 1e-6),
        (FormFactorMethod::Differential, 0.3, 0.4, 1e-6),
    ];
    for (method, rows_tol, furnace_tol, recip_tol) in cases {
        let s = closed_cube(0.25, method, 0.6, 2.0);
        let (_, el, ff) = prepare(&s);
        let rows = (0..el.len()).map(|i| (ff.row_sum(i) - 1.0).abs()).fold(0.0, f64::max);
        // reciprocity over pairs with a factor above 0.02 (20 of 1024 hemisphere rays; smaller
        // factors are dominated by sampling noise)
        let mut recip: f64 = 0.0;
        for i in 0..el.len() {
            for j in 0..el.len() {
                let (x, y) = (ff.area[i] * ff.f(i, j), ff.area[j] * ff.f(j, i));
                if ff.f(i, j) > 0.02 {
                    recip = recip.max((x - y).abs() / x.max(y));
                }
            }
        }
        let sol = solve::solve(
            &el,
            &ff,
            &SolverSettings {
                method: SolverMethod::GaussSeidel,
                tolerance: 1e-10,
                ..Default::default()
            },
            &Silent,
        )
        .unwrap();
        let furnace = sol.radiosity.iter().map(|b| (b - 5.0).abs() / 5.0).fold(0.0, f64::max);
        println!("{method:?}: rows {rows:.2e}, furnace {furnace:.2e}, reciprocity {recip:.2e}");
        assert!(rows < rows_tol, "{method:?}: row sums off by {rows}");
        assert!(furnace < furnace_tol, "{method:?}: furnace off by {furnace}");
        assert!(recip < recip_tol, "{method:?}: reciprocity off by {recip}");
    }
}

/// A warm start (the viewer's re-solve after a material edit) ends where a cold solve of the
/// edited scene ends, for every iterative solver, whether the edit adds light or takes it away
/// (shooting then shoots a negative residual); and a start at the solution stops at once.
#[test]
fn warm_starts_converge_to_the_edited_scene_for_every_iterative_solver() {
    let s = cornell();
    let (surfaces, el, ff) = prepare(&s);
    let direct = |el: &Elements| {
        let settings = SolverSettings {
            method: SolverMethod::Direct,
            ..Default::default()
        };
        solve::solve(el, &ff, &settings, &Silent).unwrap().radiosity
    };
    let before = direct(&el);
    let edit = |light: f64, red: f64| {
        let mut e = s.clone();
        for m in &mut e.materials {
            if m.name == "light" {
                m.emission.iter_mut().for_each(|x| *x *= light);
            }
            if m.name == "red" {
                m.reflectance[0] = red;
            }
        }
        radiosity::pipeline::elements(&e, &surfaces).unwrap()
    };
    for (light, red) in [(2.0, 0.63), (0.5, 0.63), (1.0, 0.1), (0.0, 0.63)] {
        let el2 = edit(light, red);
        let want = direct(&el2);
        let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1.0);
        for method in [SolverMethod::Jacobi, SolverMethod::GaussSeidel, SolverMethod::Shooting] {
            let settings = SolverSettings {
                method,
                tolerance: 1e-8,
                ..Default::default()
            };
            let warm = solve::solve_from(&el2, &ff, &settings, Some(&before), &Silent, &mut solve::NoObserver).unwrap();
            assert!(warm.converged, "{method:?} light ×{light} red {red}");
            let worst = warm
                .display_radiosity(&el2)
                .iter()
                .zip(&want)
                .map(|(a, b)| (a - b).abs() / scale)
                .fold(0.0, f64::max);
            assert!(worst < 1e-5, "{method:?} light ×{light} red {red}: worst {worst}");
        }
    }
    // from the solution itself: nothing to do
    for method in [SolverMethod::GaussSeidel, SolverMethod::Shooting] {
        let settings = SolverSettings {
            method,
            tolerance: 1e-6,
            ..Default::default()
        };
        let again = solve::solve_from(&el, &ff, &settings, Some(&before), &Silent, &mut solve::NoObserver).unwrap();
        assert!(again.iterations <= 1, "{method:?}: {} iterations", again.iterations);
    }
    // a start of the wrong size is refused
    let e = solve::solve_from(
        &el,
        &ff,
        &SolverSettings::default(),
        Some(&before[..3]),
        &Silent,
        &mut solve::NoObserver,
    )
    .unwrap_err();
    assert!(e.to_string().contains("initial solution"), "{e}");
}
