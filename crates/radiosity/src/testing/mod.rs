//! Fixtures shared by the integration tests, the validation examples and the report examples:
//! the shapes of the reference view-factor cases, the partitioned room with its exact answers,
//! and small polygon builders. Not part of the engine's API (hidden from the documentation); it
//! lives in the library so that tests and examples use one copy.

pub mod room;
pub mod shapes;

use glam::DVec3;

/// A point of the reference JSON (`tests/data/view-factors.json`).
pub fn json_point(a: &serde_json::Value) -> DVec3 {
    DVec3::new(a[0].as_f64().unwrap(), a[1].as_f64().unwrap(), a[2].as_f64().unwrap())
}

/// A reference shape as a polygon (a disk as a regular 512-gon).
pub fn shape_polygon(s: &serde_json::Value) -> Vec<DVec3> {
    if let Some(p) = s.get("polygon") {
        return p.as_array().unwrap().iter().map(json_point).collect();
    }
    let d = &s["disk"];
    let (c, n, r) = (
        json_point(&d["center"]),
        json_point(&d["normal"]).normalize(),
        d["radius"].as_f64().unwrap(),
    );
    let (u, w) = crate::geometry::polygon::plane_basis(n);
    let k = 512;
    (0..k)
        .map(|i| {
            let a = 2.0 * std::f64::consts::PI * i as f64 / k as f64;
            c + (u * a.cos() + w * a.sin()) * r
        })
        .collect()
}
