//! View factors between named surfaces, for engineers: facets (mesh faces or scene polygons),
//! aggregation into groups, reciprocity and closure enforcement, and a summary.
//!
//! The facet matrix is kept as the coupling G_ab = A_a F_ab in f32, sparse ([`ViewFactors`]:
//! memory in proportion to the non-zeros, never n²); F is formed row by row when written. Rows
//! can be computed apart, as shards, and merged ([`shard`]): the merge is bit for bit the
//! single run.
//!
//! [`ViewFactorOptions`] holds the options every front end offers, their defaults (facets are
//! usually far larger than render elements: more rays per pair, and a finer receiver quadrature,
//! than for images) and their checks.

mod shard;
mod sparse;
pub mod wire;

pub use shard::{balanced_rows, check, compute_shard, merge, mesh_hash, Merged, Shard, ShardMeta, SHARD_FORMAT};
pub use sparse::{Csr, Summary, ViewFactors};

use crate::error::{Error, Result};
use crate::formfactor::FormFactorStats;
use crate::geometry::polygon::{is_planar, polygon_area, unit_normal};
use crate::io::mesh::MeshData;
use crate::mesh::Elements;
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
    /// Whether each facet is the back side of the facet before it: one two-sided polygon, whose
    /// sides are two rows and columns but one obstacle (empty: none is).
    pub back: Vec<bool>,
    /// How many of the facets, the last ones, only block views (View3D's obstruction
    /// surfaces): they have no row or column in the matrix.
    pub obstructions: usize,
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

    /// Facets from a View3D file: each radiating surface by its name, grouped as the file
    /// combines them (`cmb`); the obstruction surfaces last, blocking views only.
    pub fn from_vs3(vs3: &crate::io::view3d::Vs3) -> Facets {
        let (group, groups) = vs3.groups();
        let radiating = group.len();
        let mut out = Facets {
            groups,
            group,
            obstructions: vs3.surfaces.len() - radiating,
            ..Default::default()
        };
        let (mut nonplanar, mut degenerate) = (Vec::new(), Vec::new());
        for (f, s) in vs3.surfaces.iter().enumerate() {
            out.names.push(if s.name.is_empty() {
                format!("obstruction {}", f + 1)
            } else {
                s.name.clone()
            });
            if f >= radiating {
                out.group.push(0);
            }
            out.pieces
                .push(split_face(&vs3.polygon(f), f, &mut nonplanar, &mut degenerate));
        }
        out.note(nonplanar, degenerate);
        out
    }

    /// Facets from the surfaces of a scene (each object's faces), grouped by object.
    pub fn from_surfaces(surfaces: &Surfaces) -> Facets {
        let mut out = Facets {
            groups: surfaces.objects.clone(),
            warnings: surfaces.warnings.clone(),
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
            out.back.push(s.back);
        }
        if !out.back.iter().any(|&b| b) {
            out.back.clear();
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

    /// Number of facets (obstructions included).
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Number of rows (and columns) of the matrix: the facets that are not only obstructions.
    pub fn rows(&self) -> usize {
        self.len() - self.obstructions.min(self.len())
    }

    /// Whether there are no facets.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Whether facet `f` is the back side of facet f − 1 ([`Facets::back`]).
    pub fn is_back(&self, f: usize) -> bool {
        self.back.get(f).copied().unwrap_or(false)
    }

    /// Checks that each back facet follows a front one of one piece and mirrors it.
    pub fn check_sides(&self) -> Result<()> {
        if self.back.is_empty() {
            return Ok(());
        }
        let bad = |f: usize, why: &str| {
            Err(Error::Invalid {
                message: format!("facet {} ('{}') is marked as a back side, but {why}", f, self.names[f]),
                hint: "a back facet follows its front facet and has its vertices in reverse order".into(),
            })
        };
        if self.back.len() != self.len() {
            return Err(Error::Invalid {
                message: format!("{} back-side flags for {} facets", self.back.len(), self.len()),
                hint: "give one flag per facet, or none".into(),
            });
        }
        for f in (0..self.len()).filter(|&f| self.back[f]) {
            if f == 0 || self.back[f - 1] {
                return bad(f, "the facet before it is not a front side");
            }
            let (front, back) = (&self.pieces[f - 1], &self.pieces[f]);
            let mirrored = front.len() == 1
                && back.len() == 1
                && front[0].len() == back[0].len()
                && front[0].iter().rev().all(|v| back[0].contains(v));
            if !mirrored {
                return bad(f, "its polygon is not the front facet's, reversed");
            }
        }
        Ok(())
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

/// The facets as elements: their surfaces, the elements (made facet by facet, so each facet's
/// elements are consecutive) and each element's facet. Facets are cut into elements of at most
/// `element_size` if given (one element per facet piece otherwise).
fn elements(facets: &Facets, element_size: Option<f64>) -> Result<(Surfaces, Elements, Vec<usize>)> {
    // Step: a scene of polygons, one object per facet piece; a front facet whose back side
    // is the next facet is one two-sided polygon (its sides share one obstacle, so neither
    // blocks the other's pairs), the others one-sided
    facets.check_sides()?;
    let mut objects = Vec::new();
    let mut piece_facet = Vec::new();
    let mut two_sided = Vec::new();
    for (f, pieces) in facets.pieces.iter().enumerate() {
        if facets.is_back(f) {
            continue;
        }
        for p in pieces {
            objects.push((facets.names[f].clone(), p.clone()));
            piece_facet.push(f);
            two_sided.push(facets.is_back(f + 1));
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
    let (mut objects, mut materials) = crate::scene::polygon_objects(objects);
    if two_sided.iter().any(|&t| t) {
        let mut both = materials[0].clone();
        both.two_sided = true;
        materials.push(both);
        for (o, &t) in objects.iter_mut().zip(&two_sided) {
            o.material = usize::from(t);
        }
    }
    let surfaces = crate::modeling::build(
        &objects,
        &materials,
        Some(element_size.unwrap_or(10.0 * diag.max(1e-300))),
    )?;
    let el = crate::mesh::discretize(&surfaces, &materials, 1)?;
    let element_facet: Vec<usize> = (0..el.len())
        .map(|i| {
            let s = &surfaces.surfaces[el.surface[i] as usize];
            piece_facet[s.object] + usize::from(s.back)
        })
        .collect();
    debug_assert!(element_facet.windows(2).all(|w| w[0] <= w[1]));
    Ok((surfaces, el, element_facet))
}

/// Computes the facet view-factor matrix; facets are cut into elements of at most
/// `element_size` first if given (one element per facet otherwise). It is the one shard of
/// every row ([`compute_shard`]), merged: memory in proportion to the non-zeros (at most
/// `memory_budget_mib` of them), never n².
pub fn compute(
    facets: &Facets,
    settings: &FormFactorSettings,
    element_size: Option<f64>,
    memory_budget_mib: u64,
    progress: &dyn Progress,
) -> Result<(ViewFactors, FormFactorStats)> {
    let shard = compute_shard(
        facets,
        settings,
        element_size,
        0..facets.rows(),
        memory_budget_mib,
        progress,
    )?;
    let merged = merge(vec![("the matrix".into(), shard)])?;
    Ok((merged.vf, merged.stats))
}

/// The stage after the facet matrix, the same for a single run and a merge of shards: groups
/// (`grouping`: each facet's group and the group names), then `corrections`.
pub fn finish(
    mut vf: ViewFactors,
    grouping: Option<(&[u32], &[String])>,
    corrections: &[Correction],
    summarize: bool,
) -> Finished {
    if let Some((group, groups)) = grouping {
        vf = vf.grouped(group, groups);
    }
    let before = (summarize || !corrections.is_empty()).then(|| vf.summary());
    let change = correct(&mut vf, corrections);
    let after = (summarize && change.is_some()).then(|| vf.summary());
    Finished {
        vf,
        before,
        change,
        after,
    }
}

/// What [`finish`] made: the matrix, its summary before and after the corrections, and the
/// corrections' largest change of a factor (`None` without corrections).
#[derive(Debug, Clone)]
pub struct Finished {
    pub vf: ViewFactors,
    pub before: Option<Summary>,
    pub change: Option<f64>,
    pub after: Option<Summary>,
}

/// Applies `corrections` (both: [`ViewFactors::enforce_both`]); the largest change of a
/// factor, or `None` without corrections.
pub fn correct(vf: &mut ViewFactors, corrections: &[Correction]) -> Option<f64> {
    let reciprocity = corrections.contains(&Correction::Reciprocity);
    let closure = corrections.contains(&Correction::Closure);
    match (reciprocity, closure) {
        (true, true) => Some(vf.enforce_both()),
        (true, false) => Some(vf.enforce_reciprocity()),
        (false, true) => Some(vf.enforce_closure()),
        (false, false) => None,
    }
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

impl Correction {
    /// The corrections a View3D file asks for: an enclosure (`encl = 1`) is made reciprocal and
    /// closed, as View3D normalizes it.
    pub fn of_vs3(vs3: &crate::io::view3d::Vs3) -> Vec<Correction> {
        if vs3.control.enclosure() {
            vec![Correction::Reciprocity, Correction::Closure]
        } else {
            Vec::new()
        }
    }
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
        correct(vf, &self.corrections)
    }

    /// Rows `rows` of the facet matrix ([`compute_shard`]) with these options over `base`.
    pub fn compute_shard(
        &self,
        facets: &Facets,
        base: FormFactorSettings,
        rows: std::ops::Range<usize>,
        progress: &dyn Progress,
    ) -> Result<Shard> {
        compute_shard(
            facets,
            &self.settings(base),
            self.element_size,
            rows,
            Self::MEMORY_BUDGET_MIB,
            progress,
        )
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
