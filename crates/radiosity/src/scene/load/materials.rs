//! Validation of the `materials` table: the scene's band count (the longest per-band list; a
//! single number broadcasts), reflectances in [0, 1), and emission or radiance (E = π·L).

use super::{join, show_path, Cx, Seg};
use crate::error::SceneError;
use crate::scene::format::{Bands, MaterialFile};
use crate::scene::Material;
use std::collections::BTreeMap;

/// The largest emission (or π × radiance) a material may give, in W/m² per band. Far above any
/// physical source (the Sun's surface emits about 6.3e7 W/m²), and far enough below `f64::MAX`
/// that emitted power, a sum over areas, cannot overflow to infinity.
pub const MAX_EMISSION: f64 = 1e30;

impl Cx<'_> {
    pub(super) fn materials(&self, m: &BTreeMap<String, MaterialFile>) -> Result<(usize, Vec<Material>), SceneError> {
        fn lists(mat: &MaterialFile) -> [(&'static str, Option<&Bands>); 3] {
            [
                ("reflectance", Some(&mat.reflectance)),
                ("emission", mat.emission.as_ref()),
                ("radiance", mat.radiance.as_ref()),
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
                        return Err(self.at(
                            &p,
                            format!("`{key}` of material `{name}` is an empty list"),
                            "give one number per colour band, e.g. [0.7, 0.7, 0.7], or a single \
                             number for the same value in every band",
                        ));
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
            let reflectance = self.bands(&base, "reflectance", &mat.reflectance, bands, |v| {
                (0.0..1.0).contains(&v)
            });
            let reflectance = reflectance.map_err(|(p, v, band)| {
                self.at(
                    &p,
                    format!("reflectance {v} of material `{name}`{band} is outside [0, 1)"),
                    "a reflectance is the fraction of light a surface reflects: use a value from \
                     0 up to but not including 1 (e.g. 0.8); 1 or more would create energy",
                )
            })?;
            if mat.emission.is_some() && mat.radiance.is_some() {
                return Err(self.at_key(
                    &join(&base, path!["radiance"]),
                    format!("material `{name}` gives both `emission` and `radiance`"),
                    "give only one of them: `emission` is the radiant exitance E, `radiance` the \
                     radiance L, and E = π·L",
                ));
            }
            let non_negative = |key: &str, b: &Bands| {
                self.bands(&base, key, b, bands, |v| (0.0..=MAX_EMISSION).contains(&v))
                    .map_err(|(p, v, band)| {
                        // NaN and infinities are refused by the number parser before this.
                        if v > MAX_EMISSION {
                            self.at(
                                &p,
                                format!("{key} {v} of material `{name}`{band} is too large"),
                                format!(
                                    "`{key}` must be at most {MAX_EMISSION:e}: a larger value \
                                     overflows the emitted power; rescale the scene's units"
                                ),
                            )
                        } else {
                            self.at(
                                &p,
                                format!("{key} {v} of material `{name}`{band} is negative"),
                                format!(
                                    "`{key}` must be 0 or more in every band; leave it out for \
                                     a surface that does not emit"
                                ),
                            )
                        }
                    })
            };
            let emission = match (&mat.emission, &mat.radiance) {
                (Some(e), _) => non_negative("emission", e)?,
                (None, Some(r)) => non_negative("radiance", r)?
                    .into_iter()
                    .map(|l| std::f64::consts::PI * l)
                    .collect(),
                (None, None) => vec![0.0; bands],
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

    /// Expands `b` to `bands` values, checking each with `ok`; on failure, the path of the bad
    /// value, the value, and " (band i)" for a list.
    #[allow(clippy::type_complexity)]
    fn bands(
        &self,
        base: &[Seg],
        key: &str,
        b: &Bands,
        bands: usize,
        ok: impl Fn(f64) -> bool,
    ) -> Result<Vec<f64>, (Vec<Seg>, f64, String)> {
        let p = join(base, path![key]);
        match b {
            Bands::Uniform(v) => {
                if ok(*v) {
                    Ok(vec![*v; bands])
                } else {
                    Err((p, *v, String::new()))
                }
            }
            Bands::PerBand(vs) => {
                for (i, v) in vs.iter().enumerate() {
                    if !ok(*v) {
                        return Err((join(&p, path![i]), *v, format!(" (band {i})")));
                    }
                }
                Ok(vs.clone())
            }
        }
    }
}
