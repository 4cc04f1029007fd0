//! View factors between named surfaces, for engineers: facets (mesh faces or scene polygons),
//! aggregation into groups, reciprocity and closure enforcement, and a summary.
//!
//! The facet matrix is kept as the coupling G_ab = A_a F_ab in f32 (as [`FormFactors`]); F is
//! formed row by row when written, so a large matrix is held once.
//!
//! [`ViewFactorOptions`] holds the options every front end offers, their defaults (facets are
//! usually far larger than render elements: more rays per pair, and a finer receiver quadrature,
//! than for images) and their checks.

use crate::error::{Error, Result};
use crate::formfactor::{self, FormFactorStats, FormFactors};
use crate::geometry::polygon::{is_planar, polygon_area, unit_normal};
use crate::io::mesh::MeshData;
use crate::modeling::Surfaces;
use crate::progress::Progress;
use crate::scene::{FormFactorMethod, FormFactorSettings, Visibility};
use glam::DVec3;
use std::fmt::Display;

/// Facets: the rows and columns of a view-factor matrix.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Facets {
    /// Each facet's polygons (a non-planar face is split into triangles that stay one facet).
    pub pieces: Vec<Vec<Vec<DVec3>>>,
    /// Facet names.
    pub names: Vec<String>,
    /// Group of each facet (index into `groups`).
    pub group: Vec<u32>,
    /// Group names.
    pub groups: Vec<String>,
    /// Notes about faces whose factors are uncertain (non-planar, zero area).
    pub warnings: Vec<String>,
}

impl Facets {
    /// Facets from mesh faces; faces are named `<group>/<index>`.
    pub fn from_mesh(mesh: &MeshData) -> Facets {
        let mut out = Facets {
            groups: mesh.groups.clone(),
            ..Default::default()
        };
        let (mut nonplanar, mut degenerate) = (Vec::new(), Vec::new());
        for f in 0..mesh.faces.len() {
            let poly = mesh.polygon(f);
            let g = mesh.face_group[f];
            out.names.push(format!("{}/{}", mesh.groups[g as usize], f));
            out.group.push(g);
            out.pieces.push(split_face(&poly, f, &mut nonplanar, &mut degenerate));
        }
        out.note(nonplanar, degenerate);
        out
    }

    /// Facets from the surfaces of a scene (each object's faces), grouped by object.
    pub fn from_surfaces(surfaces: &Surfaces) -> Facets {
        let mut out = Facets {
            groups: surfaces.objects.clone(),
            ..Default::default()
        };
        let mut count = vec![0usize; surfaces.objects.len()];
        for s in surfaces.surfaces.iter() {
            let k = count[s.object];
            count[s.object] += 1;
            let name = &surfaces.objects[s.object];
            out.names.push(if s.back {
                format!("{name}/{k}-back")
            } else {
                format!("{name}/{k}")
            });
            out.group.push(s.object as u32);
            out.pieces.push(vec![s.polygon.clone()]);
        }
        // single-face objects keep the plain object name
        for (i, s) in surfaces.surfaces.iter().enumerate() {
            if count[s.object] == 1 {
                out.names[i] = surfaces.objects[s.object].clone();
            }
        }
        out
    }

    fn note(&mut self, nonplanar: Vec<usize>, degenerate: Vec<usize>) {
        let list = |v: &[usize]| {
            let shown: Vec<String> = v.iter().take(8).map(|f| (f + 1).to_string()).collect();
            format!(
                "{}{}",
                shown.join(", "),
                if v.len() > 8 {
                    format!(" and {} more", v.len() - 8)
                } else {
                    String::new()
                }
            )
        };
        if !nonplanar.is_empty() {
            self.warnings.push(format!(
                "{} non-planar face(s) split into triangles (faces {}); their factors are those of the triangulated face",
                nonplanar.len(),
                list(&nonplanar)
            ));
        }
        if !degenerate.is_empty() {
            self.warnings.push(format!(
                "{} face(s) of zero area get zero rows and columns (faces {})",
                degenerate.len(),
                list(&degenerate)
            ));
        }
    }

    /// Number of facets.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether there are no facets.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }
}

fn split_face(poly: &[DVec3], f: usize, nonplanar: &mut Vec<usize>, degenerate: &mut Vec<usize>) -> Vec<Vec<DVec3>> {
    if unit_normal(poly).is_none() || polygon_area(poly) <= 0.0 {
        degenerate.push(f);
        return Vec::new();
    }
    if is_planar(poly) {
        return vec![poly.to_vec()];
    }
    nonplanar.push(f);
    // a fan from the first vertex: every triangle is planar
    let tris: Vec<Vec<DVec3>> = (1..poly.len() - 1)
        .map(|k| vec![poly[0], poly[k], poly[k + 1]])
        .filter(|t| unit_normal(t).is_some())
        .collect();
    tris
}

/// A view-factor matrix between facets (or groups).
#[derive(Debug, Clone)]
pub struct ViewFactors {
    pub names: Vec<String>,
    /// Area of each row.
    pub area: Vec<f64>,
    /// G_ab = A_a F_ab, row-major.
    pub coupling: Vec<f32>,
}

impl ViewFactors {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether the matrix is empty.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// F_ab.
    pub fn f(&self, a: usize, b: usize) -> f64 {
        if self.area[a] > 0.0 {
            self.coupling[a * self.len() + b] as f64 / self.area[a]
        } else {
            0.0
        }
    }

    /// Row a of F into `out`.
    pub fn row(&self, a: usize, out: &mut Vec<f64>) {
        out.clear();
        out.extend((0..self.len()).map(|b| self.f(a, b)));
    }

    /// Row sums, and the largest reciprocity error |A_a F_ab − A_b F_ba| / max(A_a F_ab, A_b F_ba)
    /// over pairs whose factor exceeds 1e-6.
    pub fn summary(&self) -> Summary {
        let n = self.len();
        let rows: Vec<f64> = (0..n)
            .filter(|&a| self.area[a] > 0.0)
            .map(|a| (0..n).map(|b| self.f(a, b)).sum())
            .collect();
        let mut recip: f64 = 0.0;
        for a in 0..n {
            for b in a + 1..n {
                let (x, y) = (self.coupling[a * n + b] as f64, self.coupling[b * n + a] as f64);
                let m = x.max(y);
                if m > 0.0 && (self.f(a, b) > 1e-6 || self.f(b, a) > 1e-6) {
                    recip = recip.max((x - y).abs() / m);
                }
            }
        }
        Summary {
            rows: n,
            row_sum_min: rows.iter().copied().fold(f64::INFINITY, f64::min),
            row_sum_max: rows.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            row_sum_mean: rows.iter().sum::<f64>() / rows.len().max(1) as f64,
            reciprocity_error: recip,
        }
    }

    /// Aggregates rows and columns into groups: G_AB = Σ_{a∈A, b∈B} G_ab.
    pub fn grouped(&self, group: &[u32], groups: &[String]) -> ViewFactors {
        let (n, m) = (self.len(), groups.len());
        let mut coupling = vec![0f64; m * m];
        let mut area = vec![0f64; m];
        for a in 0..n {
            let ga = group[a] as usize;
            area[ga] += self.area[a];
            for b in 0..n {
                coupling[ga * m + group[b] as usize] += self.coupling[a * n + b] as f64;
            }
        }
        ViewFactors {
            names: groups.to_vec(),
            area,
            coupling: coupling.into_iter().map(|g| g as f32).collect(),
        }
    }

    /// Makes A_a F_ab = A_b F_ba by averaging; returns the largest change of a factor.
    pub fn enforce_reciprocity(&mut self) -> f64 {
        let n = self.len();
        let mut change: f64 = 0.0;
        for a in 0..n {
            for b in a + 1..n {
                let (x, y) = (self.coupling[a * n + b], self.coupling[b * n + a]);
                let mean = 0.5 * (x + y);
                if self.area[a] > 0.0 {
                    change = change.max(((mean - x) as f64 / self.area[a]).abs());
                }
                if self.area[b] > 0.0 {
                    change = change.max(((mean - y) as f64 / self.area[b]).abs());
                }
                self.coupling[a * n + b] = mean;
                self.coupling[b * n + a] = mean;
            }
        }
        change
    }

    /// Scales every row with a positive sum to sum to 1 (for closed enclosures); returns the
    /// largest change of a factor.
    pub fn enforce_closure(&mut self) -> f64 {
        let n = self.len();
        let mut change: f64 = 0.0;
        for a in 0..n {
            let row = &mut self.coupling[a * n..(a + 1) * n];
            let sum: f64 = row.iter().map(|&g| g as f64).sum();
            if sum <= 0.0 || self.area[a] <= 0.0 {
                continue;
            }
            let k = self.area[a] / sum;
            for g in row.iter_mut() {
                let new = (*g as f64 * k) as f32;
                change = change.max(((new - *g) as f64 / self.area[a]).abs());
                *g = new;
            }
        }
        change
    }

    /// Both: alternate closure and reciprocity (iterative proportional fitting) until the rows
    /// sum to 1 within 1e-6 and the matrix is reciprocal; returns the largest total change.
    pub fn enforce_both(&mut self) -> f64 {
        let before = self.coupling.clone();
        for _ in 0..200 {
            self.enforce_closure();
            self.enforce_reciprocity();
            let s = self.summary();
            if (s.row_sum_max - 1.0).abs() < 1e-6 && (s.row_sum_min - 1.0).abs() < 1e-6 {
                break;
            }
        }
        let n = self.len();
        (0..n * n)
            .map(|k| ((self.coupling[k] - before[k]) as f64 / self.area[k / n].max(1e-300)).abs())
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max)
    }
}

/// Row sums and reciprocity of a matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub rows: usize,
    pub row_sum_min: f64,
    pub row_sum_max: f64,
    pub row_sum_mean: f64,
    pub reciprocity_error: f64,
}

/// Computes the facet view-factor matrix; facets are cut into elements of at most
/// `element_size` first if given (one element per facet otherwise).
pub fn compute(
    facets: &Facets,
    settings: &FormFactorSettings,
    element_size: Option<f64>,
    memory_budget_mib: u64,
    progress: &dyn Progress,
) -> Result<(ViewFactors, FormFactorStats)> {
    // Step: a scene of one-sided polygons, one object per facet piece
    let mut objects = Vec::new();
    let mut piece_facet = Vec::new();
    for (f, pieces) in facets.pieces.iter().enumerate() {
        for p in pieces {
            objects.push((facets.names[f].clone(), p.clone()));
            piece_facet.push(f);
        }
    }
    if objects.is_empty() {
        return Err(Error::Invalid {
            message: "there is no face of non-zero area".into(),
            hint: "check the input mesh".into(),
        });
    }
    let all: Vec<DVec3> = facets.pieces.iter().flatten().flatten().copied().collect();
    let diag = crate::geometry::polygon::bounding_diagonal(&all);
    let (objects, materials) = crate::scene::polygon_objects(objects);
    let surfaces = crate::modeling::build(
        &objects,
        &materials,
        Some(element_size.unwrap_or(10.0 * diag.max(1e-300))),
    )?;
    let el = crate::mesh::discretize(&surfaces, &materials, 1)?;
    let ff: FormFactors = formfactor::compute(&el, &surfaces, settings, memory_budget_mib, progress)?;
    let stats = ff.stats;

    // Step: elements → facets (reusing the element matrix when they are one to one)
    let n = facets.len();
    let element_facet: Vec<usize> = (0..el.len())
        .map(|i| piece_facet[surfaces.surfaces[el.surface[i] as usize].object])
        .collect();
    let mut area = vec![0f64; n];
    for i in 0..el.len() {
        area[element_facet[i]] += ff.area[i];
    }
    let one_to_one = el.len() == n && element_facet.iter().enumerate().all(|(i, &f)| i == f);
    let coupling = if one_to_one {
        ff.coupling
    } else {
        let mut c = vec![0f64; n * n];
        let m = el.len();
        for i in 0..m {
            let fi = element_facet[i];
            for j in 0..m {
                c[fi * n + element_facet[j]] += ff.coupling[i * m + j] as f64;
            }
        }
        c.into_iter().map(|g| g as f32).collect()
    };
    Ok((
        ViewFactors {
            names: facets.names.clone(),
            area,
            coupling,
        },
        stats,
    ))
}

/// A correction of a view-factor matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Correction {
    /// A_a F_ab = A_b F_ba, by averaging.
    Reciprocity,
    /// Rows sum to 1 (closed enclosures).
    Closure,
}

named!(Correction {
    Reciprocity => "reciprocity",
    Closure => "closure",
});

/// How a front end writes its options in messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spelling {
    /// Command-line flags: `--quadrature 5`, `--no-obstruction`.
    Flags,
    /// Keyword arguments: `quadrature = 5`, `obstruction=False`.
    Keywords,
}

impl Spelling {
    /// The option `key` (snake case) as the front end names it.
    fn name(self, key: &str) -> String {
        match self {
            Spelling::Flags => format!("--{}", key.replace('_', "-")),
            Spelling::Keywords => key.to_string(),
        }
    }

    /// The option `key` given `value`.
    fn given(self, key: &str, value: impl Display) -> String {
        match self {
            Spelling::Flags => format!("{} {value}", self.name(key)),
            Spelling::Keywords => format!("{key} = {value}"),
        }
    }
}

/// The options of a view-factor computation, as every front end offers them.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewFactorOptions {
    pub method: FormFactorMethod,
    /// Off: every pair of facets sees each other whole.
    pub obstruction: bool,
    /// Facets are cut into elements of at most this size first; `None`: one element per facet.
    pub element_size: Option<f64>,
    /// Receiver quadrature accuracy of the analytic method ([`FormFactorSettings::quadrature`]).
    pub quadrature: f64,
    /// Rays per facet pair (analytic, exact, monte-carlo) or per facet (hemisphere); `None`:
    /// [`ViewFactorOptions::PAIR_RAYS`] and [`ViewFactorOptions::HEMISPHERE_RAYS`].
    pub rays: Option<u32>,
    /// Hemicube resolution; `None`: the base settings' own.
    pub resolution: Option<u32>,
    /// How the analytic and exact methods account for what blocks a pair; `None`: exact
    /// clipping ([`Visibility::Clip`]), or sampled rays when `rays` is given.
    pub visibility: Option<Visibility>,
    /// Corrections applied to the matrix, in any order.
    pub corrections: Vec<Correction>,
}

impl ViewFactorOptions {
    /// Rays per facet pair when `rays` is not given.
    pub const PAIR_RAYS: u32 = 256;
    /// Hemisphere rays per facet when `rays` is not given.
    pub const HEMISPHERE_RAYS: u32 = 4096;
    /// Memory the facet matrix may take, in MiB.
    pub const MEMORY_BUDGET_MIB: u64 = 16 * 1024;
    /// The defaults: analytic factors with obstruction, one element per facet, quadrature 3
    /// (within about 1e-4 of the exact factor), no corrections.
    pub const DEFAULT: ViewFactorOptions = ViewFactorOptions {
        method: FormFactorMethod::Analytic,
        obstruction: true,
        element_size: None,
        quadrature: 3.0,
        rays: None,
        resolution: None,
        visibility: None,
        corrections: Vec::new(),
    };

    /// Checks every option; errors name the option as `spelling` writes it.
    pub fn check(&self, spelling: Spelling) -> Result<()> {
        let invalid = |message: String, hint: String| Err(Error::Invalid { message, hint });
        if let Some(s) = self.element_size {
            if !(s > 0.0 && s.is_finite()) {
                return invalid(
                    format!("{} is not a positive length", spelling.given("element_size", s)),
                    "leave it out for one element per face".into(),
                );
            }
        }
        if !(self.quadrature >= 0.1 && self.quadrature <= 100.0) {
            return invalid(
                format!(
                    "{} is outside [0.1, 100]",
                    spelling.given("quadrature", self.quadrature)
                ),
                format!("leave it out for {}", Self::DEFAULT.quadrature),
            );
        }
        if self.rays == Some(0) || self.resolution.is_some_and(|r| r < 2) {
            return invalid(
                format!(
                    "{} and {} must be positive (resolution at least 2)",
                    spelling.name("rays"),
                    spelling.name("resolution")
                ),
                "leave them out for the defaults".into(),
            );
        }
        let max_rays = match self.method {
            FormFactorMethod::Hemisphere => FormFactorSettings::MAX_HEMISPHERE_RAYS,
            _ => FormFactorSettings::MAX_VISIBILITY_RAYS,
        };
        if let Some(r) = self.rays.filter(|&r| r > max_rays) {
            return invalid(
                format!(
                    "{} is more than {max_rays}, the most the {} method takes",
                    spelling.given("rays", r),
                    self.method.as_str()
                ),
                format!(
                    "the work grows with the rays; leave it out for {} (hemisphere: {})",
                    Self::PAIR_RAYS,
                    Self::HEMISPHERE_RAYS
                ),
            );
        }
        if self
            .resolution
            .is_some_and(|r| !FormFactorSettings::valid_hemicube_resolution(r))
        {
            return invalid(
                format!(
                    "{} must be an even number from 2 to {}",
                    spelling.name("resolution"),
                    FormFactorSettings::MAX_HEMICUBE_RESOLUTION
                ),
                format!("e.g. {}", spelling.given("resolution", 256)),
            );
        }
        if let Some(v) = self.visibility {
            if !matches!(self.method, FormFactorMethod::Analytic | FormFactorMethod::Exact) {
                return invalid(
                    format!(
                        "{} does not apply to {}: only the analytic and exact methods have a choice of visibility",
                        spelling.given("visibility", v.as_str()),
                        self.method.as_str()
                    ),
                    format!(
                        "leave {} out, or use the analytic or exact method",
                        spelling.name("visibility")
                    ),
                );
            }
            if v == Visibility::Clip && self.rays.is_some() {
                return invalid(
                    format!(
                        "{} casts no rays, so {} has no effect",
                        spelling.given("visibility", "clip"),
                        spelling.name("rays")
                    ),
                    format!(
                        "leave {} out, or give {} for sampled visibility",
                        spelling.name("rays"),
                        spelling.given("visibility", "rays")
                    ),
                );
            }
        }
        if !self.obstruction && matches!(self.method, FormFactorMethod::Hemicube | FormFactorMethod::Hemisphere) {
            let (off, methods) = match spelling {
                Spelling::Flags => ("--no-obstruction", "--method analytic or exact"),
                Spelling::Keywords => ("obstruction=False", "method=\"analytic\" or \"exact\""),
            };
            return invalid(
                format!(
                    "{off} does not apply to {}: its z-buffer or rays always see the nearest face",
                    self.method.as_str()
                ),
                format!("use {methods} for unobstructed view factors"),
            );
        }
        Ok(())
    }

    /// The visibility the analytic and exact methods use: as given, else exact clipping, or rays
    /// when a ray count is given.
    pub fn effective_visibility(&self) -> Visibility {
        self.visibility.unwrap_or(if self.rays.is_some() {
            Visibility::Rays
        } else {
            Visibility::Clip
        })
    }

    /// `base` (a scene's settings, or the defaults) with these options.
    pub fn settings(&self, mut base: FormFactorSettings) -> FormFactorSettings {
        base.method = self.method;
        base.quadrature = self.quadrature;
        base.obstruction = self.obstruction;
        base.visibility = self.effective_visibility();
        let r = self.rays.unwrap_or(Self::PAIR_RAYS);
        base.visibility_rays = r;
        base.monte_carlo_samples = r;
        base.hemisphere_rays = self.rays.unwrap_or(Self::HEMISPHERE_RAYS);
        if let Some(r) = self.resolution {
            base.hemicube_resolution = r;
        }
        base
    }

    /// The facet matrix ([`compute`]) with these options over `base` settings.
    pub fn compute(
        &self,
        facets: &Facets,
        base: FormFactorSettings,
        progress: &dyn Progress,
    ) -> Result<(ViewFactors, FormFactorStats)> {
        compute(
            facets,
            &self.settings(base),
            self.element_size,
            Self::MEMORY_BUDGET_MIB,
            progress,
        )
    }

    /// Applies the corrections (both: [`ViewFactors::enforce_both`]); the largest change of a
    /// factor, or `None` without corrections.
    pub fn correct(&self, vf: &mut ViewFactors) -> Option<f64> {
        let reciprocity = self.corrections.contains(&Correction::Reciprocity);
        let closure = self.corrections.contains(&Correction::Closure);
        match (reciprocity, closure) {
            (true, true) => Some(vf.enforce_both()),
            (true, false) => Some(vf.enforce_reciprocity()),
            (false, true) => Some(vf.enforce_closure()),
            (false, false) => None,
        }
    }
}

impl Default for ViewFactorOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_are_checked_and_named_as_each_front_end_spells_them() {
        assert!(ViewFactorOptions::default().check(Spelling::Flags).is_ok());
        let bad = |o: ViewFactorOptions, spelling| o.check(spelling).unwrap_err().to_string();
        let q = ViewFactorOptions {
            quadrature: 500.0,
            ..Default::default()
        };
        assert!(bad(q.clone(), Spelling::Flags).starts_with("--quadrature 500 is outside"));
        assert!(bad(q, Spelling::Keywords).starts_with("quadrature = 500 is outside"));
        let hemicube = ViewFactorOptions {
            method: FormFactorMethod::Hemicube,
            obstruction: false,
            ..Default::default()
        };
        assert!(bad(hemicube.clone(), Spelling::Flags).contains("--no-obstruction does not apply to hemicube"));
        assert!(bad(hemicube, Spelling::Keywords).contains("obstruction=False does not apply to hemicube"));
        let rays = ViewFactorOptions {
            rays: Some(0),
            ..Default::default()
        };
        assert!(bad(rays, Spelling::Keywords).contains("rays and resolution must be positive"));
        let odd = ViewFactorOptions {
            resolution: Some(7),
            ..Default::default()
        };
        assert!(bad(odd, Spelling::Flags).contains("--resolution must be an even number"));
    }

    #[test]
    fn options_fill_the_settings() {
        let s = ViewFactorOptions::default().settings(FormFactorSettings::default());
        assert_eq!(
            (s.visibility_rays, s.monte_carlo_samples, s.hemisphere_rays),
            (256, 256, 4096)
        );
        assert_eq!(s.quadrature, 3.0);
        let s = ViewFactorOptions {
            rays: Some(9),
            resolution: Some(64),
            ..Default::default()
        }
        .settings(FormFactorSettings::default());
        assert_eq!(
            (s.visibility_rays, s.hemisphere_rays, s.hemicube_resolution),
            (9, 9, 64)
        );
    }
}
