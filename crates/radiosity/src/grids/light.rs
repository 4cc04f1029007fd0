//! The light at a grid point, split into direct and indirect.
//!
//! Direct: [`DirectLight::irradiance`], the one owner of direct irradiance, which the image's
//! direct mode takes too: every emitting polygon in closed form over the part the point sees,
//! and every photometric luminaire's I cos θ / d² with a shadow ray (from each point of an area
//! luminaire's opening rule).
//!
//! Indirect: gathered from the solved elements, Σ_j (B_j − E_j) · F(x → j) · V(x, j), with
//! B_j − E_j the light element j reflects (B as displayed: shooting's ambient included),
//! F(x → j) the closed-form point-to-polygon factor of the element (Lambert's contour
//! integral, [`point_to_polygon`]), and V(x, j) one shadow ray from x to the element's centroid
//! (so a shadow's edge across an element counts the whole element, or none of it). With every
//! reflectance 0 the indirect light is exactly 0.
//!
//! Every value is photometric: the Y of the bands (Rec. 709 weights, [`luminance_y`]); with the
//! scene's `unit` stated (or scene units taken as metres), lux.

use crate::formfactor::analytic::point_to_polygon;
use crate::mesh::Elements;
use crate::modeling::Surfaces;
use crate::photometry::luminaire::Luminaire;
use crate::photometry::luminance_y;
use crate::render::direct::{DirectLight, Scratch};
use glam::DVec3;

/// The light sources of a solved scene as a grid point sees them.
pub struct GridLight {
    direct: DirectLight,
    /// Elements that reflect light: polygon (3 or 4 corners), normal, centroid, geometry id, and
    /// Y of B − E.
    reflecting: Vec<Reflecting>,
}

struct Reflecting {
    corners: [DVec3; 4],
    count: usize,
    normal: DVec3,
    centroid: DVec3,
    geometry: u32,
    y: f64,
}

impl GridLight {
    /// The emitters of `surfaces` (`surface_emission` per surface), the photometric
    /// `luminaires`, and the reflected light of `elements` with `display` radiosity per element
    /// and band.
    pub fn new(
        surfaces: &Surfaces,
        surface_emission: &[Vec<f64>],
        luminaires: &[Luminaire],
        elements: &Elements,
        display: &[f64],
    ) -> GridLight {
        let bands = elements.bands;
        let reflecting = (0..elements.len())
            .filter_map(|i| {
                let reflected: Vec<f64> = (0..bands)
                    .map(|b| display[i * bands + b] - elements.emission[i * bands + b])
                    .collect();
                let y = luminance_y(&reflected);
                (y > 0.0).then(|| Reflecting {
                    corners: elements.quad(i),
                    count: if elements.is_triangle(i) { 3 } else { 4 },
                    normal: elements.normal[i],
                    centroid: elements.centroid[i],
                    geometry: elements.geometry[i],
                    y,
                })
            })
            .collect();
        GridLight {
            direct: DirectLight::new(surfaces, surface_emission).with_photometric(luminaires),
            reflecting,
        }
    }

    /// (direct, indirect) illuminance at x on a plane of unit normal n; `on` is the geometry id
    /// and surface x lies on (`u32::MAX` for a point in free space), which neither lights nor
    /// shadows it.
    pub fn at(&self, x: DVec3, n: DVec3, on: (u32, u32), scratch: &mut Scratch) -> (f64, f64) {
        let direct = luminance_y(&self.direct.irradiance(x, n, on.0, on.1, scratch));
        let bvh = self.direct.bvh();
        let mut indirect = 0.0;
        for r in &self.reflecting {
            if r.geometry == on.0 {
                continue;
            }
            let f = point_to_polygon(x, n, &r.corners[..r.count], r.normal);
            if f <= 0.0 {
                continue;
            }
            if !bvh.occluded(x, r.centroid - x, 1e-9, 1.0 - 1e-9, &[on.0, r.geometry]) {
                indirect += r.y * f;
            }
        }
        (direct, indirect)
    }
}
