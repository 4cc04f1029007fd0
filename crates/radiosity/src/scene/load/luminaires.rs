//! The scene's unit of length and its `[[luminaires]]`: each photometric file read (relative to
//! the scene's folder, a regular file within the model size cap, as mesh files are) and parsed,
//! its faults named by the file's own line; each luminaire placed.

use super::{join, Cx, Seg};
use crate::error::SceneError;
use crate::photometry::luminaire::Luminaire;
use crate::photometry::{ies, ldt, Format, Photometry};
use crate::scene::format::{LuminaireFile, SceneFile};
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
        Luminaire::new(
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
        })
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
