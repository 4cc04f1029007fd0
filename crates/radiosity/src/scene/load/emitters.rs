//! Emitters given photometrically: a material's `luminance` (cd/m²) or `luminous_flux` (lm),
//! with an optional `color`, turned into the exitance per band that the solvers take.
//!
//! The colour c (white if omitted) is scaled to a photometric value of 1: c / Y(c), with
//! Y = 0.2126 R + 0.7152 G + 0.0722 B for RGB ([`crate::photometry::luminance_y`]). Then
//! - `luminance = L`: E_b = π · L · c_b / Y(c) (a Lambertian surface of luminance L has
//!   exitance πL), in lm/m² per band;
//! - `luminous_flux = Φ`: E_b = Φ / A · c_b / Y(c), A the material's emitting area in m² (the
//!   area of every polygon, box and mesh with that material, each side of a two-sided one,
//!   through the scene's `unit`), so that Σ E·A over the scene is Φ. Parts buried inside
//!   closed objects are counted in A though their light is lost.

use super::{join, Cx, Seg};
use crate::error::SceneError;
use crate::geometry::polygon::polygon_area;
use crate::photometry::luminance_y;
use crate::scene::format::{Bands, MaterialFile, SceneFile};
use crate::scene::load::materials::MaterialProperty;
use crate::scene::{Material, Object, Shape};
use glam::DVec3;
use std::f64::consts::PI;

/// A material's per-band check ([`super::check_material`] located at its key).
pub(super) type CheckBands<'a> = dyn Fn(MaterialProperty, &Bands) -> Result<Vec<f64>, SceneError> + 'a;

impl Cx<'_> {
    /// The exitance per band of a material that gives `luminance`, `luminous_flux` (in lm, to
    /// be divided by the area in [`Cx::spread_luminous_flux`]) or neither (zero).
    pub(super) fn photometric_emission(
        &self,
        name: &str,
        mat: &MaterialFile,
        bands: usize,
        check: &CheckBands<'_>,
    ) -> Result<Vec<f64>, SceneError> {
        let base = path!["materials", name];
        let (key, value) = match (mat.luminance, mat.luminous_flux) {
            (Some(l), _) => ("luminance", l),
            (None, Some(f)) => ("luminous_flux", f),
            (None, None) => {
                if mat.color.is_some() {
                    return Err(self.at_key(
                        &join(&base, path!["color"]),
                        format!("material `{name}` gives a `color` but neither `luminance` nor `luminous_flux`"),
                        "`color` is the colour of a luminance or a luminous flux; give `emission` or `radiance` \
                         per band for other emitters",
                    ));
                }
                return Ok(vec![0.0; bands]);
            }
        };
        if !(0.0..=super::materials::MAX_EMISSION).contains(&value) {
            return Err(self.at(
                &join(&base, path![key]),
                format!("`{key}` of material `{name}` is {value}"),
                format!("`{key}` is a number from 0 to {:e}", super::materials::MAX_EMISSION),
            ));
        }
        let color = match &mat.color {
            Some(c) => check(MaterialProperty::Color, c)?,
            None => vec![1.0; bands],
        };
        let y = luminance_y(&color);
        if y <= 0.0 {
            return Err(self.at(
                &join(&base, path!["color"]),
                format!("the `color` of material `{name}` has no photometric value (Y = 0)"),
                "a colour of light needs some green, red or blue: Y = 0.2126 R + 0.7152 G + 0.0722 B",
            ));
        }
        let scale = if key == "luminance" { PI * value } else { value };
        Ok(color.iter().map(|c| scale * c / y).collect())
    }

    /// Divides the emission of every material with `luminous_flux` by its emitting area in m².
    pub(super) fn spread_luminous_flux(
        &self,
        f: &SceneFile,
        materials: &mut [Material],
        objects: &[Object],
    ) -> Result<(), SceneError> {
        let metres = f.unit.map_or(1.0, |u| u.metres());
        for (index, (name, mat)) in f.materials.iter().enumerate() {
            if mat.luminous_flux.is_none() {
                continue;
            }
            let at: Vec<Seg> = path!["materials", name, "luminous_flux"].to_vec();
            let mut area = 0.0;
            for o in objects.iter().filter(|o| o.material == index) {
                let Some(a) = object_area(o) else {
                    return Err(self.at(
                        &at,
                        format!(
                            "material `{name}` spreads a luminous flux over its surfaces, but object `{}` is a generated \
                             shape, whose area is known only once it is tessellated",
                            o.name
                        ),
                        "give luminous_flux to materials of polygons, boxes and meshes, or give this material a \
                         `luminance` (cd/m²) instead",
                    ));
                };
                area += a;
            }
            if materials[index].two_sided {
                area *= 2.0;
            }
            let m2 = area * metres * metres;
            if m2 <= 0.0 {
                return Err(self.at(
                    &at,
                    format!("no object uses material `{name}`: its luminous flux has no surface to leave from"),
                    "give the material to an object, or remove `luminous_flux`",
                ));
            }
            materials[index].emission.iter_mut().for_each(|e| *e /= m2);
        }
        Ok(())
    }
}

/// The area of a polygon, box or mesh object in scene units² after its transform; `None` for
/// the shapes the loader does not tessellate.
fn object_area(o: &Object) -> Option<f64> {
    let t = o.transform;
    Some(match &o.shape {
        Shape::Polygon { vertices } => {
            let v: Vec<DVec3> = vertices.iter().map(|p| t.transform_point3(*p)).collect();
            polygon_area(&v)
        }
        Shape::Box { min, max, .. } => {
            let d = *max - *min;
            let e = [DVec3::X * d.x, DVec3::Y * d.y, DVec3::Z * d.z].map(|v| t.transform_vector3(v));
            2.0 * (e[0].cross(e[1]).length() + e[1].cross(e[2]).length() + e[2].cross(e[0]).length())
        }
        Shape::Mesh {
            positions, triangles, ..
        } => triangles
            .iter()
            .map(|tri| {
                let [a, b, c] = tri.map(|k| t.transform_point3(positions[k as usize]));
                0.5 * (b - a).cross(c - a).length()
            })
            .sum(),
        _ => return None,
    })
}
