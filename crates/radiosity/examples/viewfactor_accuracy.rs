//! Checks a view-factor matrix against the exact double-contour value on a random sample of
//! facet pairs, and times it. Usage:
//!   cargo run --release -p radiosity --example viewfactor_accuracy -- MESH.obj [SAMPLES] [QUADRATURE]
use radiosity::formfactor::exact::polygon_to_polygon;
use radiosity::geometry::sampling::Rng;
use radiosity::progress::Silent;
use radiosity::scene::FormFactorSettings;
use radiosity::viewfactor::{compute, Facets};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = std::path::Path::new(args.get(1).map(String::as_str).unwrap_or("ico.obj"));
    let samples: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2000);
    let mesh = radiosity::io::mesh::read_mesh(path).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    let facets = Facets::from_mesh(&mesh);
    let mut settings = FormFactorSettings {
        obstruction: false,
        quadrature: 3.0,
        ..Default::default()
    };
    if let Some(q) = args.get(3).and_then(|s| s.parse().ok()) {
        settings.quadrature = q;
    }
    let t = Instant::now();
    let (vf, _) = compute(&facets, &settings, None, 16 * 1024, &Silent).unwrap();
    let seconds = t.elapsed().as_secs_f64();
    let n = vf.len();
    let mut rng = Rng::keyed(&[42]);
    let mut errs = Vec::new();
    for _ in 0..samples {
        let (a, b) = (rng.below(n), rng.below(n));
        if a == b {
            continue;
        }
        let exact = polygon_to_polygon(&facets.pieces[a][0], &facets.pieces[b][0]);
        if exact > 0.0 {
            errs.push((vf.f(a, b) - exact).abs() / exact);
        }
    }
    errs.sort_by(f64::total_cmp);
    println!(
        "{} facets: matrix in {seconds:.3} s; {} sampled pairs vs exact: median rel. error {:.2e}, 99th pct {:.2e}, max {:.2e}",
        n,
        errs.len(),
        errs[errs.len() / 2],
        errs[errs.len() * 99 / 100],
        errs[errs.len() - 1]
    );
}
