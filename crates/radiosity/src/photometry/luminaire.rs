//! A photometric distribution placed in a scene, and its light on the elements: the first shot.
//!
//! The luminaire's frame (see [`super`]): its −z axis is the aim; its +x axis (the C0 plane) is
//! the scene's +x axis made perpendicular to the aim (the scene's +z axis when the aim is
//! within 8° of ±x), turned by `rotation` degrees about the aim (right-handed about the aim
//! direction); +y = z × x. A point opening: the light leaves the luminaire's position; an area
//! opening (a rectangle or a disk, [`super::opening`]) centred there in the frame's x–y plane:
//! each of its points sends I(direction) · dA / A, integrated by the opening's rule.
//!
//! The first shot ([`first_shot`]) is the one place where a luminaire lights the mesh: the
//! irradiance E = I(direction) · cos θ / d² at Gauss–Legendre points over each element (more
//! points for an element large against its distance), each point seen from the luminaire
//! through a shadow ray, averaged by area. The solvers add ρ·E to the element's emission, so
//! the light the element reflects at first enters the solve like emitted light
//! (`Elements::source` in `mesh`); the per-pixel direct light of the image takes the same
//! [`Luminaire::irradiance`].

use super::opening::Opening;
use super::Photometry;
use crate::geometry::Bvh;
use glam::{DQuat, DVec3};
use rayon::prelude::*;
use std::sync::Arc;

/// A luminaire placed in a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Luminaire {
    /// Its name in messages.
    pub name: String,
    pub photometry: Arc<Photometry>,
    /// Where its light leaves, in scene units.
    pub position: DVec3,
    /// Its frame in the scene: +x (C0), +y (C90), +z (against the aim), unit vectors.
    pub frame: [DVec3; 3],
    /// The factor on every intensity (maintenance factor, or lamp flux over the file's).
    pub flux_scale: f64,
    /// Metres per scene unit: distances in 1/d² are in metres, so irradiance is in lux.
    pub metres_per_unit: f64,
    /// Its luminous opening, in scene units, centred on `position` in the frame's x–y plane.
    pub opening: Opening,
}

impl Luminaire {
    /// A luminaire at `position` aimed along `aim`, turned by `rotation` degrees about it;
    /// `None` when `aim` is zero or not finite.
    pub fn new(
        name: String,
        photometry: Arc<Photometry>,
        position: DVec3,
        aim: DVec3,
        rotation: f64,
        flux_scale: f64,
        metres_per_unit: f64,
    ) -> Option<Luminaire> {
        let a = aim.try_normalize()?;
        let reference = if a.x.abs() > 0.99 { DVec3::Z } else { DVec3::X };
        let x0 = reference.reject_from_normalized(a).normalize();
        let x = DQuat::from_axis_angle(a, rotation.to_radians()) * x0;
        let z = -a;
        let y = z.cross(x);
        Some(Luminaire {
            name,
            photometry,
            position,
            frame: [x, y, z],
            flux_scale,
            metres_per_unit,
            opening: Opening::Point,
        })
    }

    /// The same luminaire with the luminous opening `opening` (scene units).
    pub fn with_opening(mut self, opening: Opening) -> Luminaire {
        self.opening = opening;
        self
    }

    /// The intensity in candela towards the scene direction `d` (scaled by `flux_scale`).
    pub fn intensity_towards(&self, d: DVec3) -> f64 {
        let [x, y, z] = self.frame;
        self.flux_scale
            * self
                .photometry
                .intensity_towards(DVec3::new(d.dot(x), d.dot(y), d.dot(z)))
    }

    /// The luminaire's flux in lumens: the table's integral times `flux_scale`.
    pub fn flux(&self) -> f64 {
        self.flux_scale * self.photometry.flux()
    }

    /// The irradiance in lux at the point p (unit normal n, on geometry `own`): I cos θ / d²
    /// from each point of the opening (one for a point opening) by its weight, zero behind p's
    /// surface or where `bvh` blocks the segment to that point.
    pub fn irradiance(&self, p: DVec3, n: DVec3, own: u32, bvh: Option<&Bvh>) -> f64 {
        if self.opening == Opening::Point {
            return self.irradiance_from(self.position, p, n, own, bvh);
        }
        let [x, y, _] = self.frame;
        let mut sum = 0.0;
        let distance = self.position.distance(p);
        self.opening.scene_points(self.position, x, y, distance, |q, w| {
            sum += w * self.irradiance_from(q, p, n, own, bvh);
        });
        sum
    }

    /// The irradiance at p of a point source at q with this luminaire's intensities.
    fn irradiance_from(&self, q: DVec3, p: DVec3, n: DVec3, own: u32, bvh: Option<&Bvh>) -> f64 {
        let v = q - p;
        let d2 = v.length_squared();
        if d2 <= 0.0 {
            return 0.0;
        }
        let cos = n.dot(v) / d2.sqrt();
        if cos <= 0.0 {
            return 0.0;
        }
        let intensity = self.intensity_towards(-v);
        if intensity <= 0.0 {
            return 0.0;
        }
        if let Some(b) = bvh {
            if b.occluded(p, v, 1e-9, 1.0 - 1e-9, &[own]) {
                return 0.0;
            }
        }
        intensity * cos / (d2 * self.metres_per_unit * self.metres_per_unit)
    }
}

/// One element as the first shot sees it: its four corners (a triangle repeats its third),
/// unit normal, centroid and geometry id (its own polygon does not shadow it).
#[derive(Debug, Clone, Copy)]
pub struct Patch {
    pub corners: [DVec3; 4],
    pub normal: DVec3,
    pub centroid: DVec3,
    pub geometry: u32,
}

/// The most Gauss–Legendre points along each side of a patch.
const MAX_PATCH_ORDER: usize = 12;

/// The fewest Gauss–Legendre points along each side of an element in the dense first shot
/// ([`first_shot`]): 3 × 3 on an element small against its distance.
pub const ELEMENT_ORDER: usize = 3;

/// The irradiance in lux from every luminaire on each patch, averaged over the patch (the light
/// is white: the same in every band); empty when there is no luminaire.
pub fn first_shot(luminaires: &[Luminaire], patches: &[Patch], bvh: &Bvh) -> Vec<f64> {
    if luminaires.is_empty() {
        return Vec::new();
    }
    patches
        .par_iter()
        .map(|patch| patch_irradiance(luminaires, patch, Some(bvh), ELEMENT_ORDER))
        .collect()
}

/// The irradiance in lux from every luminaire averaged over one patch, with at least
/// `fewest` × `fewest` points ([`mean_irradiance`]): the one rule by which a luminaire's light
/// lands on a part of a surface, for the dense elements ([`first_shot`]) and for the nodes of
/// hierarchical radiosity alike. Shadowed by `bvh`; unshadowed without one.
pub fn patch_irradiance(luminaires: &[Luminaire], patch: &Patch, bvh: Option<&Bvh>, fewest: usize) -> f64 {
    luminaires.iter().map(|l| mean_irradiance(l, patch, bvh, fewest)).sum()
}

/// One luminaire's irradiance averaged over a patch: m × m Gauss–Legendre points of its
/// bilinear map, m = ⌈4 D / r⌉ + `fewest` − 1 from `fewest` to 12 (D the patch's diameter, r its
/// distance to the luminaire).
fn mean_irradiance(lum: &Luminaire, patch: &Patch, bvh: Option<&Bvh>, fewest: usize) -> f64 {
    let c = patch.corners;
    let diameter = (0..4)
        .flat_map(|a| (a + 1..4).map(move |b| (a, b)))
        .map(|(a, b)| c[a].distance(c[b]))
        .fold(0.0, f64::max);
    let r = lum.position.distance(patch.centroid).max(1e-300);
    let fewest = fewest.clamp(1, MAX_PATCH_ORDER);
    let m = ((4.0 * diameter / r).ceil() as usize + fewest - 1).clamp(fewest, MAX_PATCH_ORDER);
    let rule = crate::geometry::sampling::gauss_legendre_unit(m);
    let (mut sum, mut area) = (0.0, 0.0);
    for &(s, ws) in rule {
        for &(t, wt) in rule {
            let p = c[0] * ((1.0 - s) * (1.0 - t)) + c[1] * (s * (1.0 - t)) + c[2] * (s * t) + c[3] * ((1.0 - s) * t);
            let ds = (c[1] - c[0]) * (1.0 - t) + (c[2] - c[3]) * t;
            let dt = (c[3] - c[0]) * (1.0 - s) + (c[2] - c[1]) * s;
            let w = ws * wt * ds.cross(dt).length();
            sum += w * lum.irradiance(p, patch.normal, patch.geometry, bvh);
            area += w;
        }
    }
    if area > 0.0 {
        sum / area
    } else {
        0.0
    }
}
