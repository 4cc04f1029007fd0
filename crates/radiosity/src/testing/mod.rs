//! Fixtures shared by the integration tests, the validation examples and the report examples:
//! the shapes of the reference view-factor cases, the partitioned room with its exact answers,
//! and small polygon builders. Not part of the engine's API (hidden from the documentation); it
//! lives in the library so that tests and examples use one copy.

pub mod fuzz;
pub mod mutate;
pub mod photometry;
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

/// The furnace: a closed unit box whose walls all emit `emission` and reflect `reflectance`,
/// meshed at `element_size`, seen from inside (a 12 × 12 image in the direct mode). Every point
/// of it has radiosity E / (1 − ρ), whatever the solver.
pub fn furnace(reflectance: f64, emission: f64, element_size: f64) -> crate::scene::Scene {
    let text = format!(
        r#"
[camera]
eye = [0.5, 0.5, 0.1]
look_at = [0.5, 0.5, 1]
fov = 70
resolution = [12, 12]
[materials.wall]
reflectance = {reflectance}
emission = {emission}
[[objects]]
type = "box"
min = [0, 0, 0]
max = [1, 1, 1]
inward = true
material = "wall"
[meshing]
element_size = {element_size}
[render]
mode = "direct"
"#
    );
    crate::scene::parse_str(&text, "furnace.toml", None).expect("the furnace scene parses")
}
