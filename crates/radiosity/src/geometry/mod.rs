//! Geometry: polygons, rays and the bounding-volume hierarchy used for every visibility query.

pub mod burial;
pub mod bvh;
pub mod polygon;
pub mod sampling;
pub mod shaft;

pub use bvh::{Bvh, Hit};
