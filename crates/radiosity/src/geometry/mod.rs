//! Geometry: polygons, rays and the bounding-volume hierarchy used for every visibility query.

pub mod burial;
pub mod bvh;
pub mod polygon;
pub mod sampling;
pub mod shaft;

pub use bvh::{Bvh, Hit};

/// The largest world coordinate a surface may have. The form-factor kernels take fourth powers
/// of distances and areas are products of two: below 1e60 every such value stays finite, far
/// above any scene measured in any unit.
pub const MAX_COORDINATE: f64 = 1e60;

/// The largest coordinate of `points` in magnitude (NaN counts as infinite).
pub fn largest_coordinate(points: &[glam::DVec3]) -> f64 {
    points
        .iter()
        .flat_map(|p| p.to_array())
        .map(|c| if c.is_nan() { f64::INFINITY } else { c.abs() })
        .fold(0.0, f64::max)
}
