//! Time per pair of the exact polygon-to-polygon form factor (double contour integral) on six
//! configurations, from parallel quads to faces sharing an edge. Prints one line per pair.
//! Usage: cargo run --release -p radiosity --example exact_formfactor_timing
use glam::DVec3;
use radiosity::formfactor::exact::polygon_to_polygon;
use radiosity::testing::shapes::{c14_pair, generic_rotation, parallelogram, rect_z, regular_tetrahedron, transform};

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

fn main() {
    use std::hint::black_box;
    use std::time::Instant;
    let tet = regular_tetrahedron();
    let tilted_a = parallelogram([v(0.0, 0.0, 0.0), v(1.0, 0.2, 0.1), v(0.3, 0.9, -0.1)]);
    let tilted_b = parallelogram([v(0.4, 0.1, 1.2), v(0.3, 0.8, 0.4), v(0.9, -0.2, 0.3)]);
    let (sa, sb) = c14_pair(1.0, 1.0, 1.0);
    let (ra, rb) = (
        transform(&sa, 1.0, generic_rotation(), DVec3::ZERO),
        transform(&sb, 1.0, generic_rotation(), DVec3::ZERO),
    );
    let pairs: Vec<(&str, Vec<DVec3>, Vec<DVec3>)> = vec![
        (
            "opposed unit quads at distance 1",
            rect_z(0.0, 1.0, 0.0, 1.0, 0.0, true),
            rect_z(0.0, 1.0, 0.0, 1.0, 1.0, false),
        ),
        (
            "opposed unit quads at distance 20 (far field)",
            rect_z(0.0, 1.0, 0.0, 1.0, 0.0, true),
            rect_z(0.0, 1.0, 0.0, 1.0, 20.0, false),
        ),
        ("perpendicular quads sharing an edge", sa, sb),
        ("the same, rotated (not axis-aligned)", ra, rb),
        ("tilted quads, no parallel edges", tilted_a, tilted_b),
        ("tetrahedron faces (shared edge, 60°)", tet[0].clone(), tet[1].clone()),
    ];
    for (name, a, b) in &pairs {
        let mut n = 0u64;
        let start = Instant::now();
        while start.elapsed().as_secs_f64() < 0.5 {
            for _ in 0..100 {
                black_box(polygon_to_polygon(black_box(a), black_box(b)));
            }
            n += 100;
        }
        println!(
            "{name:40} {:8.2} µs per pair",
            start.elapsed().as_secs_f64() * 1e6 / n as f64
        );
    }
}
