//! Prints the known-answer figures of docs/validation.md as Markdown tables.
//! Usage: cargo run --release -p radiosity --example validation_report
use glam::{DAffine3, DVec3};
use radiosity::formfactor::{self, analytic::point_to_polygon, between_polygons};
use radiosity::progress::Silent;
use radiosity::scene::*;
use std::time::Instant;

use radiosity::testing::{json_point as v, shape_polygon};

fn main() {
    let data: serde_json::Value =
        serde_json::from_str(include_str!("../tests/data/view-factors.json")).expect("reference data");
    println!("### Closed-form view factors (one element per polygon; differential: elements of 1/8 the size)\n");
    println!("| case | exact | analytic | error | time | differential | error |");
    println!("|---|---|---|---|---|---|---|");
    for c in data["cases"].as_array().unwrap() {
        let id = c["id"].as_str().unwrap();
        let exact = c["F"].as_f64().unwrap();
        let (analytic, seconds, diff) = if let Some(p) = c["first"].get("point") {
            let poly = shape_polygon(&c["second"]);
            let n = radiosity::geometry::polygon::unit_normal(&poly).unwrap();
            let t = Instant::now();
            let f = point_to_polygon(v(&p["position"]), v(&p["normal"]).normalize(), &poly, n);
            (f, t.elapsed().as_secs_f64(), None)
        } else {
            let (a, b) = (shape_polygon(&c["first"]), shape_polygon(&c["second"]));
            let t = Instant::now();
            let f = between_polygons(&a, &b, None, &FormFactorSettings::default()).unwrap();
            let secs = t.elapsed().as_secs_f64();
            let size = radiosity::geometry::polygon::bounding_diagonal(&a) / 8.0;
            let d = if a.len() > 8 {
                None
            } else {
                let s = FormFactorSettings {
                    method: FormFactorMethod::Differential,
                    ..Default::default()
                };
                Some(between_polygons(&a, &b, Some(size), &s).unwrap())
            };
            (f, secs, d)
        };
        let rel = |x: f64| format!("{:.4}%", 100.0 * (x - exact).abs() / exact);
        println!(
            "| {id} | {exact:.6} | {analytic:.6} | {} | {:.2} ms | {} | {} |",
            rel(analytic),
            seconds * 1e3,
            diff.map_or("–".into(), |d| format!("{d:.6}")),
            diff.map_or("–".into(), rel)
        );
    }

    println!("\n### Closed cube (unit cube, inward faces, elements of 0.2): row sums and furnace\n");
    let cube = |method| Scene {
        camera: Camera {
            eye: DVec3::splat(0.5),
            look_at: DVec3::ONE,
            up: DVec3::Y,
            fov_y_deg: 40.0,
            width: 8,
            height: 8,
        },
        bands: 3,
        materials: vec![Material {
            name: "w".into(),
            reflectance: vec![0.6; 3],
            emission: vec![2.0; 3],
            two_sided: false,
        }],
        objects: vec![Object {
            name: "room".into(),
            material: 0,
            shape: Shape::Box {
                min: DVec3::ZERO,
                max: DVec3::ONE,
                inward: true,
            },
            transform: DAffine3::IDENTITY,
            element_size: None,
        }],
        element_size: Some(0.2),
        form_factors: FormFactorSettings {
            method,
            ..Default::default()
        },
        solver: SolverSettings::default(),
        hierarchical: Default::default(),
        adaptive: Default::default(),
        render: RenderSettings::default(),
        thermal: Default::default(),
        photometric: Default::default(),
    };
    println!(
        "| form factors | elements | worst row-sum error | solver | worst furnace error (B vs E/(1−ρ)) | iterations |"
    );
    println!("|---|---|---|---|---|---|");
    for method in [FormFactorMethod::Analytic, FormFactorMethod::Differential] {
        let s = cube(method);
        let surfaces = radiosity::pipeline::surfaces(&s).unwrap();
        let el = radiosity::pipeline::elements(&s, &surfaces).unwrap();
        let ff = formfactor::compute(&el, &surfaces, &s.form_factors, 4096, &Silent).unwrap();
        let rows = (0..el.len()).map(|i| (ff.row_sum(i) - 1.0).abs()).fold(0.0, f64::max);
        for solver in [
            SolverMethod::Direct,
            SolverMethod::Jacobi,
            SolverMethod::GaussSeidel,
            SolverMethod::Shooting,
        ] {
            let settings = SolverSettings {
                method: solver,
                tolerance: 1e-9,
                ..Default::default()
            };
            let sol = radiosity::solve::solve(&el, &ff, &settings, &Silent).unwrap();
            let b = sol.display_radiosity(&el);
            let worst = b.iter().map(|x| (x - 5.0).abs() / 5.0).fold(0.0, f64::max);
            println!(
                "| {method:?} | {} | {:.3}% | {solver:?} | {:.3}% | {} |",
                el.len(),
                rows * 100.0,
                worst * 100.0,
                sol.iterations
            );
        }
    }
}
