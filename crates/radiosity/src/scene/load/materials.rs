//! Validation of the `materials` table: the scene's band count (the longest per-band list; a
//! single number broadcasts), reflectances in [0, 1), and emission or radiance (E = π·L), or
//! luminance or luminous flux (`emitters.rs`).
//!
//! [`check_material`] holds the rules of one value, for the scene loader and for front ends that
//! edit materials (the viewer).

use super::{join, show_path, Cx, Seg};
use crate::error::{Error, SceneError};
use crate::scene::format::{Bands, MaterialFile};
use crate::scene::Material;
use std::collections::BTreeMap;

/// The largest emission (or radiance) a material may give, in W/m² per band. Far above any
/// physical source (the Sun's surface emits about 6.3e7 W/m²), and far enough below `f64::MAX`
/// that emitted power, a sum over areas, cannot overflow to infinity.
pub const MAX_EMISSION: f64 = 1e30;

/// A property of a material that holds a value per band.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MaterialProperty {
    /// The diffuse reflectance ρ, in [0, 1).
    Reflectance,
    /// The radiant exitance E, from 0 to 1e30 (`MAX_EMISSION`).
    Emission,
    /// The emitted radiance L (E = π·L), from 0 to 1e30 (`MAX_EMISSION`).
    Radiance,
    /// The colour of a luminance or luminous flux, from 0 to 1e30.
    Color,
}

impl MaterialProperty {
    /// The key in scene files.
    pub fn key(self) -> &'static str {
        match self {
            MaterialProperty::Reflectance => "reflectance",
            MaterialProperty::Emission => "emission",
            MaterialProperty::Radiance => "radiance",
            MaterialProperty::Color => "color",
        }
    }

    fn allows(self, v: f64) -> bool {
        match self {
            MaterialProperty::Reflectance => (0.0..1.0).contains(&v),
            MaterialProperty::Emission | MaterialProperty::Radiance | MaterialProperty::Color => {
                (0.0..=MAX_EMISSION).contains(&v)
            }
        }
    }
}

/// A material value that breaks the rules.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialError {
    /// The band of the bad value in a list; `None` for a single number or the whole list.
    pub band: Option<usize>,
    pub message: String,
    pub hint: String,
}

impl From<MaterialError> for Error {
    fn from(e: MaterialError) -> Error {
        Error::Invalid {
            message: e.message,
            hint: e.hint,
        }
    }
}

/// The error of an empty per-band list.
fn empty_list(key: &str, name: &str) -> MaterialError {
    MaterialError {
        band: None,
        message: format!("`{key}` of material `{name}` is an empty list"),
        hint: "give one number per colour band, e.g. [0.7, 0.7, 0.7], or a single number for the same \
               value in every band"
            .into(),
    }
}

/// Checks `property` of material `name` in a scene of `bands` bands and gives its value per
/// band: a list of `bands` numbers or a single number for every band, each a reflectance in
/// [0, 1) or an emission or radiance of 0 or more.
pub fn check_material(
    name: &str,
    property: MaterialProperty,
    value: &Bands,
    bands: usize,
) -> Result<Vec<f64>, MaterialError> {
    let key = property.key();
    let values = match value {
        Bands::Uniform(v) => vec![*v; bands],
        Bands::PerBand(v) if v.is_empty() => return Err(empty_list(key, name)),
        Bands::PerBand(v) if v.len() != bands => {
            return Err(MaterialError {
                band: None,
                message: format!(
                    "`{key}` of material `{name}` has {} value{}, but the scene has {bands} bands",
                    v.len(),
                    if v.len() == 1 { "" } else { "s" }
                ),
                hint: "give one number per band, or a single number for the same value in every band".into(),
            })
        }
        Bands::PerBand(v) => v.clone(),
    };
    let bad = match value {
        Bands::Uniform(v) => (!property.allows(*v)).then_some((*v, None)),
        Bands::PerBand(vs) => vs
            .iter()
            .enumerate()
            .find(|(_, v)| !property.allows(**v))
            .map(|(i, v)| (*v, Some(i))),
    };
    let Some((v, band)) = bad else {
        return Ok(values);
    };
    let at = band.map(|i| format!(" (band {i})")).unwrap_or_default();
    let (message, hint) = match property {
        MaterialProperty::Reflectance => (
            format!("reflectance {v} of material `{name}`{at} is outside [0, 1)"),
            "a reflectance is the fraction of light a surface reflects: use a value from 0 to below 1 \
             (e.g. 0.8); 1 or more would create energy"
                .to_string(),
        ),
        // NaN and infinities are refused by the number parser before this
        MaterialProperty::Emission | MaterialProperty::Radiance | MaterialProperty::Color if v > MAX_EMISSION => (
            format!("{key} {v} of material `{name}`{at} is too large"),
            format!(
                "`{key}` must be at most {MAX_EMISSION:e}: a larger value overflows the emitted power; \
                 rescale the scene's units"
            ),
        ),
        MaterialProperty::Emission | MaterialProperty::Radiance | MaterialProperty::Color => (
            format!("{key} {v} of material `{name}`{at} is negative"),
            format!(
                "`{key}` must be a finite number, 0 or more and at most {MAX_EMISSION:e}, in every band; leave \
                 it out for a surface that does not emit"
            ),
        ),
    };
    Err(MaterialError { band, message, hint })
}

impl Cx<'_> {
    pub(super) fn materials(&self, m: &BTreeMap<String, MaterialFile>) -> Result<(usize, Vec<Material>), SceneError> {
        fn lists(mat: &MaterialFile) -> [(&'static str, Option<&Bands>); 4] {
            [
                ("reflectance", Some(&mat.reflectance)),
                ("emission", mat.emission.as_ref()),
                ("radiance", mat.radiance.as_ref()),
                ("color", mat.color.as_ref()),
            ]
        }
        // The scene's band count: the longest list (a single number broadcasts).
        let mut bands = 1;
        let mut longest: Option<Vec<Seg>> = None;
        for (name, mat) in m {
            for (key, b) in lists(mat) {
                if let Some(Bands::PerBand(v)) = b {
                    let p = path!["materials", name, key];
                    if v.is_empty() {
                        let e = empty_list(key, name);
                        return Err(self.at(&p, e.message, e.hint));
                    }
                    if v.len() > bands {
                        bands = v.len();
                        longest = Some(p.to_vec());
                    }
                }
            }
        }
        for (name, mat) in m {
            for (key, b) in lists(mat) {
                if let Some(Bands::PerBand(v)) = b {
                    if v.len() != bands {
                        let other = longest.as_deref().map(show_path).unwrap_or_default();
                        return Err(self.at(
                            &path!["materials", name, key],
                            format!(
                                "`{key}` of material `{name}` has {} value{}, but the scene has \
                                 {bands} bands (`{other}` has {bands})",
                                v.len(),
                                if v.len() == 1 { "" } else { "s" }
                            ),
                            "every per-band list in the scene must have the same length; a \
                             single number stands for the same value in every band",
                        ));
                    }
                }
            }
        }

        let mut out = Vec::with_capacity(m.len());
        for (name, mat) in m {
            let base = path!["materials", name];
            let check = |property: MaterialProperty, value: &Bands| {
                check_material(name, property, value, bands).map_err(|e| {
                    let p = join(&base, path![property.key()]);
                    let p = match e.band {
                        Some(i) => join(&p, path![i]),
                        None => p,
                    };
                    self.at(&p, e.message, e.hint)
                })
            };
            let reflectance = check(MaterialProperty::Reflectance, &mat.reflectance)?;
            let given: Vec<&str> = [
                ("emission", mat.emission.is_some()),
                ("radiance", mat.radiance.is_some()),
                ("luminance", mat.luminance.is_some()),
                ("luminous_flux", mat.luminous_flux.is_some()),
            ]
            .iter()
            .filter(|g| g.1)
            .map(|g| g.0)
            .collect();
            if given.len() > 1 {
                return Err(self.at_key(
                    &join(&base, path![given[1]]),
                    format!("material `{name}` gives both `{}` and `{}`", given[0], given[1]),
                    "give only one of them: `emission` is the radiant exitance E, `radiance` the \
                     radiance L (E = π·L), `luminance` cd/m², `luminous_flux` lm",
                ));
            }
            let emission = match (&mat.emission, &mat.radiance) {
                (Some(e), _) => check(MaterialProperty::Emission, e)?,
                (None, Some(r)) => check(MaterialProperty::Radiance, r)?
                    .into_iter()
                    .map(|l| std::f64::consts::PI * l)
                    .collect(),
                (None, None) => self.photometric_emission(name, mat, bands, &check)?,
            };
            out.push(Material {
                name: name.clone(),
                reflectance,
                emission,
                two_sided: mat.two_sided,
            });
        }
        Ok((bands, out))
    }
}
