//! Validation of the thermal model (`radiosity thermal`): the spectral bands and each
//! material's `emissivity` (one value, or one per band), each
//! object's one boundary condition (`temperature` in K, `temperature_c` in °C, `heat_flux`,
//! `adiabatic`), and the `[thermal]` table's ambient.

use super::{Cx, Seg};
use crate::error::SceneError;
use crate::scene::format::{Bands, ObjectFile, SceneFile};
use crate::scene::{band_edges_problem, emissivity_problem, Boundary, Object, ThermalSettings, CELSIUS_OFFSET};

const ONE_BOUNDARY: &str = "an object has one boundary condition: a fixed temperature (`temperature` in K or \
                            `temperature_c` in °C), a net `heat_flux` in W/m², or `adiabatic = true`";

impl Cx<'_> {
    /// The thermal model. `objects` are the validated objects after model files were split into
    /// their parts (`<name>/<part>`), which take the boundary of their object.
    pub(super) fn thermal(&self, f: &SceneFile, objects: &[Object]) -> Result<ThermalSettings, SceneError> {
        // Step: the bands, then the emissivities in the materials' order (the names sorted)
        let bands = f.thermal.bands.clone().unwrap_or_default();
        if let Some((message, hint)) = band_edges_problem(&bands) {
            return Err(self.at(&path!["thermal", "bands"], message, hint));
        }
        let mut emissivity = Vec::with_capacity(f.materials.len());
        for (name, m) in &f.materials {
            let at = path!["materials", name, "emissivity"];
            let what = format!("material `{name}`");
            let values = match &m.emissivity {
                None => {
                    emissivity.push(None);
                    continue;
                }
                Some(Bands::Uniform(e)) => vec![*e],
                Some(Bands::PerBand(v)) if bands.is_empty() => {
                    return Err(self.at(
                        &at,
                        format!("{what} gives {} emissivities but the scene has no spectral bands", v.len()),
                        "give one number for a grey surface, or set `thermal.bands` (edges in µm, e.g. `bands = [4.0]`) and one emissivity per band",
                    ))
                }
                Some(Bands::PerBand(v)) if v.len() != bands.len() + 1 => {
                    return Err(self.at(
                        &at,
                        format!(
                            "{what} gives {} emissivities for the {} bands of `thermal.bands`",
                            v.len(),
                            bands.len() + 1
                        ),
                        "give one emissivity per band: one more than the band edges (or one number for a grey surface)",
                    ))
                }
                Some(Bands::PerBand(v)) => v.clone(),
            };
            for (k, e) in values.iter().enumerate() {
                if let Some((message, hint)) = emissivity_problem(*e, &what) {
                    let at = if values.len() > 1 {
                        [&at[..], &path![k]].concat()
                    } else {
                        at.to_vec()
                    };
                    return Err(self.at(&at, message, hint));
                }
            }
            emissivity.push(Some(values));
        }
        // Step: each file object's boundary, then each validated object's by name
        let mut given: Vec<(String, bool, Option<Boundary>)> = Vec::with_capacity(f.objects.len());
        for (i, o) in f.objects.iter().enumerate() {
            let name = o.name.clone().unwrap_or_else(|| format!("{}{i}", o.kind.as_str()));
            let b = self.boundary(&path!["objects", i], o, &name)?;
            given.push((name, o.kind == crate::scene::format::ObjectType::Mesh, b));
        }
        let boundary = objects
            .iter()
            .map(|obj| {
                let exact = given.iter().find(|(n, _, _)| *n == obj.name);
                let part = || {
                    given
                        .iter()
                        .filter(|(n, mesh, _)| *mesh && obj.name.starts_with(&format!("{n}/")))
                        .max_by_key(|(n, _, _)| n.len())
                };
                exact.or_else(part).and_then(|(_, _, b)| *b)
            })
            .collect();
        // Step: the ambient
        let t = &f.thermal;
        let ambient = match (t.ambient_temperature, t.ambient_temperature_c) {
            (Some(_), Some(_)) => {
                return Err(self.at_key(
                    &path!["thermal", "ambient_temperature_c"],
                    "`thermal` gives both `ambient_temperature` and `ambient_temperature_c`",
                    "give the ambient temperature once: in kelvin (`ambient_temperature`) or in degrees Celsius (`ambient_temperature_c`)",
                ))
            }
            (Some(k), None) => Some(self.kelvin(&path!["thermal", "ambient_temperature"], k, 0.0, "the ambient")?),
            (None, Some(c)) => Some(self.kelvin(
                &path!["thermal", "ambient_temperature_c"],
                c + CELSIUS_OFFSET,
                c,
                "the ambient",
            )?),
            (None, None) => None,
        };
        Ok(ThermalSettings {
            ambient,
            emissivity,
            bands,
            boundary,
        })
    }

    /// One object's boundary condition, if it gives one; csg operands give none.
    fn boundary(&self, base: &[Seg], o: &ObjectFile, name: &str) -> Result<Option<Boundary>, SceneError> {
        for (k, operand) in o.objects.iter().flatten().enumerate() {
            if let Some(key) = operand.present_boundary_keys().first() {
                let at = [base, &path!["objects", k, *key]].concat();
                return Err(self.at_key(
                    &at,
                    format!("an operand of csg `{name}` gives `{key}`"),
                    "the operands of a csg make one object: give its boundary condition to the csg",
                ));
            }
            self.boundary(&[base, &path!["objects", k]].concat(), operand, name)?;
        }
        let keys = o.present_boundary_keys();
        if keys.len() > 1 {
            return Err(self.at_key(
                &[base, &path![keys[1]]].concat(),
                format!(
                    "object `{name}` gives two boundary conditions, `{}` and `{}`",
                    keys[0], keys[1]
                ),
                ONE_BOUNDARY,
            ));
        }
        let Some(&key) = keys.first() else {
            return Ok(None);
        };
        let at = [base, &path![key]].concat();
        let what = format!("object `{name}`");
        let b = match key {
            "temperature" => Boundary::Temperature(self.kelvin(&at, o.temperature.unwrap_or(0.0), 0.0, &what)?),
            "temperature_c" => {
                let c = o.temperature_c.unwrap_or(0.0);
                Boundary::Temperature(self.kelvin(&at, c + CELSIUS_OFFSET, c, &what)?)
            }
            "heat_flux" => Boundary::HeatFlux(o.heat_flux.unwrap_or(0.0)),
            _ => Boundary::Adiabatic,
        };
        if let Some((message, hint)) = b.problem(&what) {
            return Err(self.at(&at, message, hint));
        }
        Ok(Some(b))
    }

    /// A temperature `kelvin` (given as `celsius` when that key was used) at `at`, at least 0 K.
    fn kelvin(&self, at: &[Seg], kelvin: f64, celsius: f64, what: &str) -> Result<f64, SceneError> {
        if kelvin >= 0.0 {
            return Ok(kelvin);
        }
        let celsius_key = matches!(at.last(), Some(Seg::Key(k)) if k.ends_with("_c"));
        let (message, hint) = if celsius_key {
            (
                format!("temperature {celsius} °C of {what} is below absolute zero (−273.15 °C)"),
                "`_c` keys are in degrees Celsius, at least −273.15",
            )
        } else {
            (
                format!("temperature {kelvin} K of {what} is below absolute zero"),
                "`temperature` is in kelvin, at least 0 (20 °C is 293.15 K); use `temperature_c` for degrees Celsius",
            )
        };
        Err(self.at(at, message, hint))
    }
}
