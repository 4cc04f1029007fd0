//! View3D's files (G. N. Walton, NIST; View3D 3.2 is the one EnergyPlus bundles): the `.vs3`
//! input (vertices, surfaces with their emissivities, obstruction-only surfaces, the control
//! line), read with located errors ([`read`]) and written back ([`write`]), and the two outputs
//! that stand in for View3D's: its text view-factor file and EnergyPlus'
//! `ZoneProperty:UserViewFactors:BySurfaceName` objects ([`output`]).
//!
//! Only the vertex-and-surface geometry (`F 3`) is read. A `.vs3` maps onto the view-factor
//! facets as `viewfactor::Facets::from_vs3` does: each radiating surface (`S`) a facet with its
//! name; surfaces combined (`cmb`) into an earlier one form one group, as View3D sums them in
//! its output; obstruction-only surfaces (`O`) block views and have no row or column.

pub mod output;
mod read;
mod write;

pub use read::{parse_vs3, read_vs3};
pub use write::vs3_text;

/// A View3D input file (`F 3`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Vs3 {
    /// The last title line (`T`), without its record letter; empty if none.
    pub title: String,
    pub control: Control,
    /// Vertex coordinates (`V`), numbered from 1 in the file.
    pub vertices: Vec<[f64; 3]>,
    /// Surfaces (`S` then `O`), numbered from 1 in the file: every radiating surface comes
    /// before the first obstruction.
    pub surfaces: Vec<Vs3Surface>,
}

/// What a surface does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceKind {
    /// `S`: has a row and a column of view factors.
    Radiating,
    /// `O`: blocks views between the others; no row or column.
    Obstruction,
}

/// One surface record: `S n v1 v2 v3 v4 base cmb emit name` (`v4 = 0`: a triangle);
/// `O n v1 v2 v3 v4`, optionally followed by the same four fields, which View3D ignores.
#[derive(Debug, Clone, PartialEq)]
pub struct Vs3Surface {
    pub kind: SurfaceKind,
    /// Vertex numbers (from 1), three or four, counter-clockwise seen from the front.
    pub vertices: Vec<u32>,
    /// Base surface (0: none). Subsurfaces are not read: always 0.
    pub base: u32,
    /// The earlier surface this one is combined with in the output (0: none).
    pub combine: u32,
    /// Emissivity in (0, 1] (an obstruction without the field: `None`).
    pub emissivity: Option<f64>,
    /// Name (no blanks); an obstruction without the field: empty.
    pub name: String,
}

/// The control line (`C name=value …`): the values given, others `None` (View3D's defaults in
/// brackets). The accuracy controls (eps, maxU, maxO, minO) belong to View3D's own
/// integration and are kept only to be written back; `encl` and `emit` are followed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Control {
    /// Convergence criterion (1e-4).
    pub eps: Option<f64>,
    /// Most recursions, unobstructed (12) and obstructed (8), and least obstructed (0).
    pub max_u: Option<i64>,
    pub max_o: Option<i64>,
    pub min_o: Option<i64>,
    /// One row (and column) to compute, from 1 (0: all).
    pub row: Option<i64>,
    pub col: Option<i64>,
    /// 1: the surfaces form an enclosure (factors made reciprocal and closed).
    pub encl: Option<i64>,
    /// 1: the output holds Hottel's total exchange factors (script-F) instead of F.
    pub emit: Option<i64>,
    /// Output: 0 text, 1 binary (written as text here).
    pub out: Option<i64>,
    /// Detail of View3D's log (0–3).
    pub list: Option<i64>,
    /// Reverse projections (0).
    pub prj_d: Option<i64>,
    /// Most temporary vertices of View3D's polygon clipping.
    pub max_v: Option<i64>,
}

impl Control {
    /// The integer controls by their names as View3D spells them, in the order written.
    pub(crate) fn integers(&self) -> [(&'static str, Option<i64>); 11] {
        [
            ("maxU", self.max_u),
            ("maxO", self.max_o),
            ("minO", self.min_o),
            ("row", self.row),
            ("col", self.col),
            ("encl", self.encl),
            ("emit", self.emit),
            ("out", self.out),
            ("list", self.list),
            ("prjD", self.prj_d),
            ("maxV", self.max_v),
        ]
    }

    /// The integer control named `name` (any case), for the reader.
    pub(crate) fn integer_mut(&mut self, name: &str) -> Option<&mut Option<i64>> {
        Some(match name.to_ascii_lowercase().as_str() {
            "maxu" => &mut self.max_u,
            "maxo" => &mut self.max_o,
            "mino" => &mut self.min_o,
            "row" => &mut self.row,
            "col" => &mut self.col,
            "encl" => &mut self.encl,
            "emit" => &mut self.emit,
            "out" => &mut self.out,
            "list" => &mut self.list,
            "prjd" => &mut self.prj_d,
            "maxv" => &mut self.max_v,
            _ => return None,
        })
    }

    /// Whether the surfaces form an enclosure (`encl = 1`).
    pub fn enclosure(&self) -> bool {
        self.encl.unwrap_or(0) != 0
    }

    /// Whether the output holds script-F (`emit = 1`).
    pub fn script_f(&self) -> bool {
        self.emit.unwrap_or(0) != 0
    }
}

impl Vs3 {
    /// Number of radiating surfaces (the rows of the matrix before combination).
    pub fn radiating(&self) -> usize {
        self.surfaces
            .iter()
            .filter(|s| s.kind == SurfaceKind::Radiating)
            .count()
    }

    /// The polygon of surface `s` (0-based).
    pub fn polygon(&self, s: usize) -> Vec<glam::DVec3> {
        self.surfaces[s]
            .vertices
            .iter()
            .map(|&v| glam::DVec3::from_array(self.vertices[v as usize - 1]))
            .collect()
    }

    /// The output surface (group) of each radiating surface, and the groups' names: a surface
    /// with `cmb = k` joins surface k's group, as View3D combines them.
    pub fn groups(&self) -> (Vec<u32>, Vec<String>) {
        let n = self.radiating();
        let (mut group, mut names) = (vec![0u32; n], Vec::new());
        for i in 0..n {
            let s = &self.surfaces[i];
            group[i] = if s.combine == 0 {
                names.push(s.name.clone());
                (names.len() - 1) as u32
            } else {
                group[s.combine as usize - 1]
            };
        }
        (group, names)
    }

    /// Whether any surface is combined with another.
    pub fn combines(&self) -> bool {
        self.surfaces.iter().any(|s| s.combine != 0)
    }

    /// Emissivity of each radiating surface.
    pub fn emissivities(&self) -> Vec<f64> {
        self.surfaces[..self.radiating()]
            .iter()
            .map(|s| s.emissivity.unwrap_or(1.0))
            .collect()
    }

    /// Emissivity of each output surface (group): the area-weighted mean of its surfaces'.
    pub fn group_emissivities(&self) -> Vec<f64> {
        let (group, names) = self.groups();
        let (mut ea, mut a) = (vec![0.0; names.len()], vec![0.0; names.len()]);
        for (i, e) in self.emissivities().into_iter().enumerate() {
            let area = crate::geometry::polygon::polygon_area(&self.polygon(i));
            let g = group[i] as usize;
            ea[g] += e * area;
            a[g] += area;
        }
        let own = |g: usize| {
            let first = group.iter().position(|&k| k as usize == g).unwrap_or(0);
            self.surfaces[first].emissivity.unwrap_or(1.0)
        };
        (0..names.len())
            .map(|g| if a[g] > 0.0 { ea[g] / a[g] } else { own(g) })
            .collect()
    }

    /// The warnings a run on this file gets: controls that are read but do not apply here.
    pub fn warnings(&self) -> Vec<String> {
        let c = &self.control;
        let mut out = Vec::new();
        let accuracy: Vec<&str> = [
            ("eps", c.eps.is_some()),
            ("maxU", c.max_u.is_some()),
            ("maxO", c.max_o.is_some()),
            ("minO", c.min_o.is_some()),
        ]
        .iter()
        .filter(|(_, given)| *given)
        .map(|(n, _)| *n)
        .collect();
        if !accuracy.is_empty() {
            out.push(format!(
                "the control line's {} set View3D's own integration and are not used: the accuracy is set by --quadrature (within 1e-4 by default)",
                accuracy.join(", ")
            ));
        }
        if c.row.unwrap_or(0) != 0 || c.col.unwrap_or(0) != 0 {
            out.push("the control line's row/col are not used: every row is computed (--rows computes a range)".into());
        }
        if c.out.unwrap_or(0) != 0 {
            out.push("the control line's out=1 (binary) is not used: outputs are text".into());
        }
        out
    }
}
