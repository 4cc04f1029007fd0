//! Shared by the tests and the validation examples (examples include it with `#[path]`): the
//! reference view-factor cases and the partitioned room.
#![allow(dead_code)]

use glam::{DAffine3, DVec3};
use radiosity::scene::*;

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// A point of the reference JSON.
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
    let (u, w) = radiosity::geometry::polygon::plane_basis(n);
    let k = 512;
    (0..k)
        .map(|i| {
            let a = 2.0 * std::f64::consts::PI * i as f64 / k as f64;
            c + (u * a.cos() + w * a.sin()) * r
        })
        .collect()
}

/// The partitioned room meshed at `element_size`, with `settings`.
pub fn partitioned_room(element_size: f64, settings: FormFactorSettings) -> Scene {
    let material = |name: &str, two_sided| Material {
        name: name.into(),
        reflectance: vec![0.5],
        emission: vec![0.0],
        two_sided,
    };
    let object = |name: &str, material, shape| Object {
        name: String::from(name),
        material,
        shape,
        transform: DAffine3::IDENTITY,
        element_size: None,
    };
    Scene {
        camera: Camera {
            eye: v(0.5, 0.5, -3.0),
            look_at: v(0.5, 0.5, 0.5),
            up: DVec3::Y,
            fov_y_deg: 40.0,
            width: 1,
            height: 1,
        },
        bands: 1,
        materials: vec![material("wall", false), material("partition", true)],
        objects: vec![
            object(
                "room",
                0,
                Shape::Box {
                    min: DVec3::ZERO,
                    max: DVec3::ONE,
                    inward: true,
                },
            ),
            object(
                "partition",
                1,
                Shape::Polygon {
                    vertices: vec![v(0.5, 0.0, 0.0), v(0.5, 1.0, 0.0), v(0.5, 1.0, 1.0), v(0.5, 0.0, 1.0)],
                },
            ),
        ],
        element_size: Some(element_size),
        form_factors: settings,
        solver: Default::default(),
        hierarchical: Default::default(),
        adaptive: Default::default(),
        render: Default::default(),
    }
}
