//! Calculation grids: the illuminance at the points of a work plane or over named surfaces,
//! split into direct and indirect light, and the statistics a lighting designer checks
//! (EN 12464-1: Em, Emin, Emax, U0 = Emin/Em, Emin/Emax).
//!
//! [`evaluate`] takes a solved scene's parts ([`GridInput`]) and the scene's grids
//! (`scene::Grid`, from `[[grids]]`): `layout` places the points (EN 12464-1's spacing by
//! default), `light` finds the direct light at each (the image's own direct light,
//! `render::direct`) and the indirect light gathered from the solved elements, `stats` sums them
//! up. Each point gets two values: on the grid's plane (horizontal on a work plane; on the
//! surface for a surface grid) and on a vertical plane facing the grid's `facing`. Values are
//! the photometric Y of the bands: lux when the scene states its unit (or is in metres).
//!
//! Results do not depend on the thread count (no randomness; each point is computed alone).

mod layout;
mod light;
mod stats;

pub use layout::{en12464_spacing, layout, Layout, Panel, MAX_POINTS};
pub use light::GridLight;
pub use stats::Statistics;

use crate::error::{Error, Result};
use crate::mesh::Elements;
use crate::modeling::Surfaces;
use crate::photometry::luminaire::Luminaire;
use crate::progress::Progress;
use crate::render::direct::Scratch;
use crate::scene::{Grid, GridKind};
use glam::DVec3;
use rayon::prelude::*;

/// A solved scene as the grids read it.
pub struct GridInput<'a> {
    pub surfaces: &'a Surfaces,
    pub elements: &'a Elements,
    /// Display radiosity per element and band ([`crate::solve::Solution::display_radiosity`]).
    pub display: &'a [f64],
    /// Emission per surface and band (the emitting polygons' direct light).
    pub surface_emission: &'a [Vec<f64>],
    /// The photometric luminaires.
    pub luminaires: &'a [Luminaire],
    /// Metres per scene unit (EN 12464-1's default spacing is in metres).
    pub metres_per_unit: f64,
}

/// Illuminance split into its direct and indirect parts, one value per point (lx).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Split {
    pub direct: Vec<f64>,
    pub indirect: Vec<f64>,
}

impl Split {
    /// Direct plus indirect, per point.
    pub fn total(&self) -> Vec<f64> {
        self.direct.iter().zip(&self.indirect).map(|(d, i)| d + i).collect()
    }
}

/// One grid's points and values.
#[derive(Debug, Clone, PartialEq)]
pub struct GridValues {
    pub name: String,
    /// `"work plane"` or `"surface"`.
    pub kind: &'static str,
    pub layout: Layout,
    /// On the grid's plane: horizontal on a work plane, on the surface for a surface grid.
    pub horizontal: Split,
    /// On a vertical plane facing the grid's `facing`.
    pub vertical: Split,
    /// The unit direction the vertical values face.
    pub facing: DVec3,
}

impl GridValues {
    /// Statistics of the total horizontal and vertical illuminance.
    pub fn statistics(&self) -> (Statistics, Statistics) {
        (
            Statistics::of(&self.horizontal.total()),
            Statistics::of(&self.vertical.total()),
        )
    }
}

/// Every grid of `grids` over the solved scene; a grid that does not fit the scene (a work
/// plane outside it, too many points) is refused at its place in the scene file before any is
/// computed.
pub fn evaluate(input: &GridInput, grids: &[Grid], progress: &dyn Progress) -> Result<Vec<GridValues>> {
    let lights: Vec<DVec3> = input.luminaires.iter().map(|l| l.position).collect();
    let layouts = grids
        .iter()
        .map(|g| layout(g, input.surfaces, &lights, input.metres_per_unit))
        .collect::<Result<Vec<_>>>()?;
    let light = GridLight::new(
        input.surfaces,
        input.surface_emission,
        input.luminaires,
        input.elements,
        input.display,
    );
    let total: usize = layouts.iter().map(|l| l.points.len()).sum();
    progress.start("grids", total as u64);
    let mut out = Vec::with_capacity(grids.len());
    for (grid, layout) in grids.iter().zip(layouts) {
        let values: Vec<[f64; 4]> = layout
            .points
            .par_iter()
            .enumerate()
            .map_init(Scratch::default, |scratch, (k, &x)| {
                if progress.cancelled() {
                    return Err(Error::Cancelled);
                }
                let (hd, hi) = light.at(x, layout.normals[k], layout.on[k], scratch);
                let (vd, vi) = light.at(x, grid.facing, layout.on[k], scratch);
                progress.advance(1);
                Ok([hd, hi, vd, vi])
            })
            .collect::<Result<_>>()?;
        let column = |c: usize| values.iter().map(|v| v[c]).collect::<Vec<f64>>();
        let g = GridValues {
            name: grid.name.clone(),
            kind: match grid.kind {
                GridKind::WorkPlane { .. } => "work plane",
                GridKind::Surface { .. } => "surface",
            },
            horizontal: Split {
                direct: column(0),
                indirect: column(1),
            },
            vertical: Split {
                direct: column(2),
                indirect: column(3),
            },
            facing: grid.facing,
            layout,
        };
        check_finite(&g)?;
        out.push(g);
    }
    progress.finish();
    Ok(out)
}

/// The first value of a grid that is not finite, as an error naming the grid and point.
fn check_finite(g: &GridValues) -> Result<()> {
    let columns = [
        ("horizontal direct", &g.horizontal.direct),
        ("horizontal indirect", &g.horizontal.indirect),
        ("vertical direct", &g.vertical.direct),
        ("vertical indirect", &g.vertical.indirect),
    ];
    for (what, values) in columns {
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            let place = format!("the {what} illuminance of grid `{}` at point {k}", g.name);
            return Err(crate::finite::error("grids", place, values[k], None));
        }
    }
    Ok(())
}
