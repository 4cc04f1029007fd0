//! The scene's unit of length and its `[[luminaires]]`: each photometric file read (relative to
//! the scene's folder, a regular file within the model size cap, as mesh files are) and parsed,
//! its faults named by the file's own line; each luminaire placed, with the luminous opening
//! its scene states or its file's.

use super::{join, Cx, Seg};
use crate::error::SceneError;
use crate::photometry::luminaire::Luminaire;
use crate::photometry::opening::{Opening, MAX_OPENING_METRES};
use crate::photometry::{ies, ldt, Format, Photometry};
use crate::scene::format::{LuminaireFile, OpeningFile, OpeningShape, SceneFile};
use crate::scene::Photometric;
use glam::DVec3;
use std::sync::Arc;

impl Cx<'_> {
    pub(super) fn photometric(&self, f: &SceneFile) -> Result<Photometric, SceneError> {
        let mut p = Photometric {
            unit: f.unit,
            luminaires: Vec::with_capacity(f.luminaires.len()),
            grids: Vec::new(),
        };
        let metres = p.metres_per_unit();
        for (i, l) in f.luminaires.iter().enumerate() {
            p.luminaires.push(self.luminaire(i, l, metres)?);
        }
        Ok(p)
    }

    fn luminaire(&self, i: usize, l: &LuminaireFile, metres: f64) -> Result<Luminaire, SceneError> {
        let base = path!["luminaires", i];
        let name = l.name.clone().unwrap_or_else(|| format!("luminaire{i}"));
        if !(l.flux_scale > 0.0 && l.flux_scale <= 1e30) {
            return Err(self.at(
                &join(&base, path!["flux_scale"]),
                format!("luminaire `{name}` has a flux scale of {}", l.flux_scale),
                "`flux_scale` multiplies the file's intensities: a positive number (a maintenance factor such as 0.8)",
            ));
        }
        let photometry = self.photometry_file(&base, &name, &l.file)?;
        let opening = match &l.opening {
            Some(o) => self.opening(&join(&base, path!["opening"]), &name, o, metres)?,
            None => self.file_opening(&join(&base, path!["file"]), &name, photometry.opening, metres)?,
        };
        let lum = Luminaire::new(
            name.clone(),
            Arc::new(photometry),
            DVec3::from_array(l.position),
            DVec3::from_array(l.aim),
            l.rotation,
            l.flux_scale,
            metres,
        )
        .ok_or_else(|| {
            self.at(
                &join(&base, path!["aim"]),
                format!("luminaire `{name}` is aimed at a zero vector"),
                "`aim` is the direction of the luminaire's nadir (γ = 0), any length but 0: [0, -1, 0] aims it straight down",
            )
        })?;
        Ok(lum.with_opening(opening))
    }

    /// The opening a scene states, checked: the sizes its shape needs, each above 0 and at most
    /// [`MAX_OPENING_METRES`], and no other.
    fn opening(&self, at: &[Seg], name: &str, o: &OpeningFile, metres: f64) -> Result<Opening, SceneError> {
        let keys: [(&str, Option<f64>); 3] = [("length", o.length), ("width", o.width), ("diameter", o.diameter)];
        let needs: &[&str] = match o.shape {
            OpeningShape::Point => &[],
            OpeningShape::Rectangle => &["length", "width"],
            OpeningShape::Disk => &["diameter"],
        };
        let shape = match o.shape {
            OpeningShape::Point => "a point",
            OpeningShape::Rectangle => "a rectangle",
            OpeningShape::Disk => "a disk",
        };
        let hint = "a rectangular opening gives `length` (along C0–C180) and `width` (along C90–C270), a disk `diameter`, a point neither; sizes in scene units";
        let size = |key: &str| -> Result<f64, SceneError> {
            let value = keys.iter().find(|k| k.0 == key).and_then(|k| k.1);
            let Some(v) = value else {
                return Err(self.at(
                    at,
                    format!("the opening of luminaire `{name}` is {shape} without a `{key}`"),
                    hint,
                ));
            };
            if !(v > 0.0 && v * metres <= MAX_OPENING_METRES) {
                return Err(self.at(
                    &join(at, path![key]),
                    format!("the opening of luminaire `{name}` has a {key} of {v}"),
                    format!(
                        "an opening's sizes are above 0 and at most {MAX_OPENING_METRES} m (in scene units; `\"point\"` for a point source)"
                    ),
                ));
            }
            Ok(v)
        };
        for (key, value) in keys {
            if value.is_some() && !needs.contains(&key) {
                return Err(self.at(
                    &join(at, path![key]),
                    format!("the opening of luminaire `{name}` is {shape}: it has no `{key}`"),
                    hint,
                ));
            }
        }
        Ok(match o.shape {
            OpeningShape::Point => Opening::Point,
            OpeningShape::Rectangle => Opening::Rectangle {
                length: size("length")?,
                width: size("width")?,
            },
            OpeningShape::Disk => Opening::Disk {
                diameter: size("diameter")?,
            },
        })
    }

    /// The opening a photometric file states (metres), in scene units; one larger than
    /// [`MAX_OPENING_METRES`] is refused at the file.
    fn file_opening(&self, at: &[Seg], name: &str, o: Opening, metres: f64) -> Result<Opening, SceneError> {
        if o.size().is_nan() || o.size() > MAX_OPENING_METRES {
            return Err(self.at(
                at,
                format!(
                    "the photometric file of luminaire `{name}` states a {} opening {} m across",
                    o.shape(),
                    o.size()
                ),
                format!(
                    "an opening is at most {MAX_OPENING_METRES} m: check the file's units, or give the luminaire's \
                     `opening` in the scene (`{{ shape = \"point\" }}` for a point source)"
                ),
            ));
        }
        Ok(o.scaled(1.0 / metres))
    }

    fn photometry_file(&self, base: &[Seg], name: &str, file: &str) -> Result<Photometry, SceneError> {
        let fp = join(base, path!["file"]);
        let resolved = self.resolve(file);
        let shown = resolved.display().to_string();
        let Some(format) = Format::from_path(&resolved) else {
            return Err(self.at(
                &fp,
                format!("photometric file `{shown}` of luminaire `{name}` is neither .ies nor .ldt"),
                "give an IES LM-63 file (.ies) or a EULUMDAT file (.ldt)",
            ));
        };
        let bytes = self.read_named(
            &fp,
            &resolved,
            &format!("photometric file `{shown}` of luminaire `{name}`"),
        )?;
        // photometric files are often Latin-1 in their text lines; the numbers are ASCII
        let text = String::from_utf8_lossy(&bytes);
        let parsed = match format {
            Format::Ies => ies::parse(&text),
            Format::Eulumdat => ldt::parse(&text),
        };
        parsed.map_err(|e| {
            self.at(
                &fp,
                format!("photometric file `{shown}` (luminaire `{name}`): {e}"),
                e.hint.clone(),
            )
        })
    }
}
