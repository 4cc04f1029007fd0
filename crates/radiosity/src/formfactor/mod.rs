//! Form factors between all pairs of elements, computed once for all colour bands.
//!
//! The default method (`analytic`) follows Baum, Rushmeier & Winget 1989: the unoccluded factor
//! from the smaller element of a pair to the larger is the average of the exact point-to-polygon
//! factor ([`analytic::point_to_polygon`]) over the smaller element by Gauss–Legendre quadrature
//! (more points per direction the smaller the gap between the pair is against the element's size;
//! a graded rule for view-factor tables' pairs that share a vertex), times the visible fraction of
//! rays between stratified points of the two elements, weighted by the kernel
//! cos θi cos θj / r². Departures from the paper:
//! - the result is stored as the symmetric coupling G_ij = A_i F_ij, so reciprocity holds exactly;
//! - rays are cast only when some polygon can block the pair: each surface pair keeps a list of
//!   candidate occluders (triangles not separated from the pair by an axis-aligned slab or a
//!   polygon plane), filtered again per element pair; with no candidate the pair is unoccluded;
//! - parts of elements buried inside closed objects (the floor under a block, the ceiling behind
//!   the light) are found once by rays along the normal and left out: they neither receive nor
//!   send light, so the visible part of a cut element is not darkened by the hidden part (no
//!   light or shadow leaks at the feet of objects standing on a floor).
//!
//! The `differential` method is the textbook cos θi cos θj /(π r²) A_j between element centres,
//! with one visibility ray, for comparison.

pub mod analytic;
mod bodies;
mod clipped;
pub mod closed_form;
pub mod exact;
pub mod hemicube;
pub mod hemisphere;
mod occluders;
mod pairs;
mod rows;
pub mod visible;

use crate::error::{Error, Result};
use crate::geometry::burial::{burial_mask, pure_emitter, MASK};
use crate::geometry::sampling::grid_count;
use crate::geometry::Bvh;
use crate::mesh::Elements;
use crate::modeling::Surfaces;
use crate::progress::Progress;
use crate::scene::{FormFactorMethod, FormFactorSettings, Visibility};
use glam::DVec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Form factors of all element pairs.
#[derive(Debug, Clone)]
pub struct FormFactors {
    /// Number of elements.
    pub n: usize,
    /// G_ij = A_i F_ij, row-major n × n (symmetric for the pair methods).
    pub coupling: Vec<f32>,
    /// Whether G is symmetric (exact reciprocity): true for the pair methods, false for the
    /// receiver-row methods (hemicube, hemisphere).
    pub symmetric: bool,
    /// Exposed area of each element (area × exposed fraction): the A of A_i F_ij.
    pub area: Vec<f64>,
    /// Exposed fraction of each element (0: buried inside an object).
    pub exposed: Vec<f64>,
    /// Work done.
    pub stats: FormFactorStats,
}

/// What computing the form factors cost.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FormFactorStats {
    /// Element pairs (i < j) that could exchange light and were evaluated.
    pub pairs: u64,
    /// Visibility rays cast (pair rays and burial rays).
    pub rays: u64,
    /// Wall time in seconds.
    pub seconds: f64,
}

impl FormFactors {
    /// F_ij: the fraction of light leaving element i that reaches element j.
    #[inline]
    pub fn f(&self, i: usize, j: usize) -> f64 {
        if self.area[i] > 0.0 && !self.coupling.is_empty() {
            self.coupling[i * self.n + j] as f64 / self.area[i]
        } else {
            0.0
        }
    }

    /// Σ_j F_ij.
    pub fn row_sum(&self, i: usize) -> f64 {
        if self.area[i] <= 0.0 || self.coupling.is_empty() {
            return 0.0;
        }
        self.coupling[i * self.n..(i + 1) * self.n]
            .iter()
            .map(|&g| g as f64)
            .sum::<f64>()
            / self.area[i]
    }
}

/// Shared, read-only state of one form-factor computation.
struct Context<'a> {
    el: &'a Elements,
    bvh: &'a Bvh,
    tris: &'a [[DVec3; 3]],
    quads: Vec<[DVec3; 4]>,
    polys: Vec<Vec<DVec3>>,
    diam: Vec<f64>,
    /// Whether each element is on the back side of a two-sided polygon.
    back: Vec<bool>,
    /// Whether each geometry id is two-sided.
    two_sided: &'a [bool],
    /// For each surface, the surface on the other side of the same polygon (two-sided only).
    twin: Vec<Option<u32>>,
    /// Largest distance from an element's centroid to its corners.
    radius: Vec<f64>,
    lo: Vec<DVec3>,
    hi: Vec<DVec3>,
    tri_bounds: Vec<(DVec3, DVec3)>,
    exposed: Vec<f64>,
    masks: Vec<Option<Box<[bool; MASK * MASK]>>>,
    /// Candidate occluder triangles per geometry pair (a < b), when the scene is small enough.
    candidates: Option<Vec<Vec<u32>>>,
    /// The convex bodies among `tris` (exact visibility only; else none).
    bodies: bodies::Bodies,
    geometry_count: usize,
    eps: f64,
    rays: u32,
    samples: u32,
    quadrature: f64,
    obstruction: bool,
    visibility: Visibility,
    seed: u64,
}

/// Computes the form factors of all pairs of elements.
pub fn compute(
    el: &Elements,
    surfaces: &Surfaces,
    settings: &FormFactorSettings,
    memory_budget_mib: u64,
    progress: &dyn Progress,
) -> Result<FormFactors> {
    let started = Instant::now();
    let n = el.len();
    check_settings(settings, n, memory_budget_mib)?;

    // Step: visibility structure over all polygons
    let (tris, tri_tag) = surfaces.triangles();
    let bvh = Bvh::build(&tris, &tri_tag);
    let eps = 1e-7 * surfaces.diagonal.max(1e-300);
    let rays_cast = AtomicU64::new(0);
    let ctx = Context::new(el, surfaces, settings, &bvh, &tris, &tri_tag, eps, &rays_cast, progress);

    let pairs = AtomicU64::new(0);
    let mut coupling = vec![0f32; n * n];
    let kind = RowKind::new(&ctx, settings);
    let symmetric = kind.upper();
    dense_rows(&ctx, &kind, &mut coupling, progress, &pairs, &rays_cast)?;
    let area: Vec<f64> = (0..n).map(|i| el.area[i] * ctx.exposed[i]).collect();
    if let Some(k) = coupling.par_iter().position_first(|g| !g.is_finite()) {
        let (i, j) = (k / n.max(1), k % n.max(1));
        let place = format!("the coupling toward element {j} of");
        return Err(crate::finite::error("form factors", place, coupling[k] as f64, Some(i)));
    }
    Ok(FormFactors {
        n,
        coupling,
        symmetric,
        area,
        exposed: ctx.exposed,
        stats: FormFactorStats {
            pairs: pairs.into_inner(),
            rays: rays_cast.into_inner(),
            seconds: started.elapsed().as_secs_f64(),
        },
    })
}

/// The settings' own checks and the memory budget of an n × n matrix.
fn check_settings(settings: &FormFactorSettings, n: usize, memory_budget_mib: u64) -> Result<()> {
    check_method_settings(settings)?;
    let bytes = (n as u128) * (n as u128) * 4;
    if bytes > memory_budget_mib as u128 * 1024 * 1024 {
        return Err(Error::Invalid {
            message: format!(
                "{n} elements need a {:.0} MiB form-factor matrix, over the memory budget of {memory_budget_mib} MiB",
                bytes as f64 / 1048576.0
            ),
            hint: "use a larger meshing.element_size, or raise solver.memory_budget_mib".into(),
        });
    }
    Ok(())
}

/// The settings' own checks (the resolution of the hemicube, the counts).
fn check_method_settings(settings: &FormFactorSettings) -> Result<()> {
    let r = settings.hemicube_resolution;
    if settings.method == FormFactorMethod::Hemicube && !FormFactorSettings::valid_hemicube_resolution(r) {
        return Err(Error::Invalid {
            message: format!(
                "hemicube resolution {r} must be an even number from 2 to {}",
                FormFactorSettings::MAX_HEMICUBE_RESOLUTION
            ),
            hint: "e.g. 128 (the default) or 256".into(),
        });
    }
    for (name, value, max) in settings.counts() {
        if let Some(message) = crate::scene::count_problem(&format!("form_factors.{name}"), value as u64, max as u64) {
            return Err(Error::Invalid {
                message,
                hint: format!(
                    "give form_factors.{name} from 1 to {max}; the defaults are 16 visibility rays, 1024 \
                     hemisphere rays, 64 samples"
                ),
            });
        }
    }
    Ok(())
}

impl<'a> Context<'a> {
    /// The elements' geometry, burial masks (rays along the normals, counted in `rays_cast`) and
    /// candidate occluders, over the polygons' triangles `tris` and their BVH.
    fn new(
        el: &'a Elements,
        surfaces: &'a Surfaces,
        settings: &FormFactorSettings,
        bvh: &'a Bvh,
        tris: &'a [[DVec3; 3]],
        tri_tag: &[u32],
        eps: f64,
        rays_cast: &AtomicU64,
        progress: &dyn Progress,
    ) -> Context<'a> {
        let n = el.len();
        // Step: element geometry and burial masks
        let quads: Vec<[DVec3; 4]> = (0..n).map(|i| el.quad(i)).collect();
        let polys: Vec<Vec<DVec3>> = (0..n).map(|i| el.polygon(i)).collect();
        let diam: Vec<f64> = quads
            .iter()
            .map(|q| {
                let mut d: f64 = 0.0;
                for a in 0..4 {
                    for b in a + 1..4 {
                        d = d.max((q[a] - q[b]).length());
                    }
                }
                d
            })
            .collect();
        let obstruction = settings.obstruction;
        progress.start("burial test", n as u64);
        let burial: Vec<(f64, Option<Box<[bool; MASK * MASK]>>)> = (0..n)
            .into_par_iter()
            .map(|i| {
                // a pure emitter is never buried (see `geometry::burial`)
                let bands = i * el.bands..(i + 1) * el.bands;
                if !obstruction || pure_emitter(&el.emission[bands.clone()], &el.reflectance[bands]) {
                    return (1.0, None);
                }
                let (frac, mask, rays) =
                    burial_mask(bvh, &surfaces.two_sided, &quads[i], el.normal[i], el.geometry[i], eps);
                rays_cast.fetch_add(rays, Ordering::Relaxed);
                progress.advance(1);
                (frac, mask)
            })
            .collect();
        progress.finish();
        let (exposed, masks): (Vec<f64>, Vec<_>) = burial.into_iter().unzip();

        // Step: candidate occluders per pair of polygons (small scenes)
        let gcount = surfaces.geometry_count as usize;
        let candidates = if gcount <= 256 && obstruction {
            Some(occluders::geometry_pair_candidates(surfaces, tris, tri_tag, eps))
        } else {
            None
        };

        let radius: Vec<f64> = (0..n)
            .map(|i| {
                quads[i]
                    .iter()
                    .map(|c| (*c - el.centroid[i]).length())
                    .fold(0.0, f64::max)
            })
            .collect();
        let lo: Vec<DVec3> = quads.iter().map(|q| q[0].min(q[1]).min(q[2]).min(q[3])).collect();
        let hi: Vec<DVec3> = quads.iter().map(|q| q[0].max(q[1]).max(q[2]).max(q[3])).collect();
        Context {
            el,
            bvh,
            tris,
            quads,
            polys,
            diam,
            back: (0..n).map(|i| surfaces.surfaces[el.surface[i] as usize].back).collect(),
            two_sided: &surfaces.two_sided,
            twin: twins(surfaces),
            radius,
            lo,
            hi,
            tri_bounds: tris
                .iter()
                .map(|t| (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2])))
                .collect(),
            exposed,
            masks,
            candidates,
            bodies: if obstruction && settings.visibility == Visibility::Clip {
                bodies::Bodies::find(tris)
            } else {
                bodies::Bodies::default()
            },
            geometry_count: gcount,
            eps,
            rays: grid_count(settings.visibility_rays),
            samples: grid_count(settings.monte_carlo_samples),
            quadrature: settings.quadrature.max(1e-3),
            obstruction,
            visibility: settings.visibility,
            seed: settings.seed,
        }
    }
}

/// For each surface, the first other surface of the same geometry (the other side of a
/// two-sided polygon): one pass over the surfaces, not one per pair.
fn twins(surfaces: &Surfaces) -> Vec<Option<u32>> {
    let mut by_geometry: std::collections::HashMap<u32, Vec<u32>> = std::collections::HashMap::new();
    for (k, s) in surfaces.surfaces.iter().enumerate() {
        by_geometry.entry(s.geometry).or_default().push(k as u32);
    }
    (0..surfaces.surfaces.len())
        .map(|k| {
            by_geometry[&surfaces.surfaces[k].geometry]
                .iter()
                .copied()
                .find(|&m| m as usize != k)
        })
        .collect()
}

/// How the rows of a computation are made: the pair methods' upper parts (j > i, the lower
/// part being their mirror), or a receiver-row method's whole rows.
enum RowKind {
    Pairs(FormFactorMethod),
    Receiver(Box<rows::RowMethod>),
}

/// One thread's scratch space for [`RowKind::row`].
#[derive(Default)]
struct RowScratch {
    hemicube: hemicube::HemicubeScratch,
    visible: Vec<(u32, [DVec3; 4])>,
    out: Vec<(u32, f64)>,
}

impl RowKind {
    fn new(ctx: &Context, settings: &FormFactorSettings) -> RowKind {
        match settings.method {
            FormFactorMethod::Hemicube | FormFactorMethod::Hemisphere => {
                RowKind::Receiver(Box::new(rows::RowMethod::new(ctx, settings)))
            }
            m => RowKind::Pairs(m),
        }
    }

    /// Whether rows hold only their upper part (the matrix is symmetric).
    fn upper(&self) -> bool {
        matches!(self, RowKind::Pairs(_))
    }

    /// The work of row `i` of `n` in progress units (pairs for the pair methods).
    fn weight(&self, i: usize, n: usize) -> u64 {
        if self.upper() {
            (n - 1 - i) as u64
        } else {
            1
        }
    }

    /// Row i's non-zero couplings (j, G_ij), sorted by j: for the pair methods only j > i.
    /// A row depends on i alone (its random streams are keyed by the element indices), never on
    /// which other rows are computed; returns (pairs evaluated, rays cast).
    fn row(&self, ctx: &Context, i: usize, scratch: &mut RowScratch, entries: &mut Vec<(u32, f32)>) -> (u64, u64) {
        entries.clear();
        match self {
            RowKind::Pairs(method) => {
                let (mut pairs, mut rays) = (0u64, 0u64);
                for j in i + 1..ctx.el.len() {
                    let (g, evaluated, cast) = match method {
                        FormFactorMethod::Differential => ctx.differential_pair(i, j),
                        FormFactorMethod::MonteCarlo => ctx.monte_carlo_pair(i, j),
                        FormFactorMethod::Exact => ctx.pair(i, j, true),
                        _ => ctx.pair(i, j, false),
                    };
                    let g = g as f32;
                    if g != 0.0 {
                        entries.push((j as u32, g));
                    }
                    pairs += evaluated as u64;
                    rays += cast as u64;
                }
                (pairs, rays)
            }
            RowKind::Receiver(method) => {
                let RowScratch { hemicube, visible, out } = scratch;
                let rays = method.row(ctx, i, hemicube, visible, out);
                let a = ctx.el.area[i] * ctx.exposed[i];
                entries.extend(out.iter().map(|&(j, f)| (j, (a * f) as f32)).filter(|&(_, g)| g != 0.0));
                (out.len() as u64, rays)
            }
        }
    }
}

/// Every row into the dense matrix (pair methods: the upper triangle, then its mirror).
fn dense_rows(
    ctx: &Context,
    kind: &RowKind,
    coupling: &mut [f32],
    progress: &dyn Progress,
    pairs: &AtomicU64,
    rays_cast: &AtomicU64,
) -> Result<()> {
    let n = ctx.el.len();
    progress.start("form factors", (0..n).map(|i| kind.weight(i, n)).sum());
    coupling.par_chunks_mut(n.max(1)).enumerate().try_for_each_init(
        || (RowScratch::default(), Vec::new()),
        |(scratch, entries), (i, row)| {
            if progress.cancelled() {
                return Err(Error::Cancelled);
            }
            let (p, r) = kind.row(ctx, i, scratch, entries);
            for &(j, g) in entries.iter() {
                row[j as usize] = g;
            }
            pairs.fetch_add(p, Ordering::Relaxed);
            rays_cast.fetch_add(r, Ordering::Relaxed);
            progress.advance(kind.weight(i, n));
            Ok(())
        },
    )?;
    progress.finish();
    if kind.upper() {
        // Step: mirror into the lower triangle
        for i in 0..n {
            for j in i + 1..n {
                coupling[j * n + i] = coupling[i * n + j];
            }
        }
    }
    Ok(())
}

/// Rows `start..end` of the element coupling matrix, sparse (CSR, non-zeros only).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CouplingRows {
    /// The rows held, `start..end`.
    pub rows: std::ops::Range<usize>,
    /// Number of elements (columns).
    pub n: usize,
    /// Whether each row holds only its part right of the diagonal (j > i): the pair methods,
    /// whose matrix is symmetric, the rest being the mirror of other rows.
    pub upper: bool,
    /// Row r's entries are `indptr[r]..indptr[r + 1]` of `indices` and `data`.
    pub indptr: Vec<u64>,
    /// Column of each entry, increasing within a row.
    pub indices: Vec<u32>,
    /// G_ij = A_i F_ij of each entry.
    pub data: Vec<f32>,
    /// Exposed area of every element (all n).
    pub area: Vec<f64>,
    /// Work done.
    pub stats: FormFactorStats,
}

/// Rows `rows` of the coupling matrix, non-zeros only: memory in proportion to the non-zeros
/// and the element count, never n² (the non-zeros held are at most `memory_budget_mib`). Each row is the one [`compute`] makes (bit for bit),
/// whichever rows are computed together.
pub fn compute_rows(
    el: &Elements,
    surfaces: &Surfaces,
    settings: &FormFactorSettings,
    rows: std::ops::Range<usize>,
    memory_budget_mib: u64,
    progress: &dyn Progress,
) -> Result<CouplingRows> {
    let started = Instant::now();
    let n = el.len();
    check_method_settings(settings)?;
    if rows.start > rows.end || rows.end > n {
        return Err(Error::Invalid {
            message: format!("rows {}:{} are not within the {n} rows", rows.start, rows.end),
            hint: format!("give START:END with 0 <= START <= END <= {n}"),
        });
    }
    let (tris, tri_tag) = surfaces.triangles();
    let bvh = Bvh::build(&tris, &tri_tag);
    let eps = 1e-7 * surfaces.diagonal.max(1e-300);
    let rays_cast = AtomicU64::new(0);
    let ctx = Context::new(el, surfaces, settings, &bvh, &tris, &tri_tag, eps, &rays_cast, progress);
    let kind = RowKind::new(&ctx, settings);
    let pairs = AtomicU64::new(0);
    // Step: each row's entries, in parallel (one vector per row: the non-zeros only), a block
    // of rows at a time so that the non-zeros held are checked against the budget as they grow
    progress.start("form factors", rows.clone().map(|i| kind.weight(i, n)).sum());
    let budget = memory_budget_mib as u128 * 1024 * 1024;
    let mut per_row: Vec<Vec<(u32, f32)>> = Vec::with_capacity(rows.len());
    let mut held: u128 = 0;
    let block = 1024.max(4 * rayon::current_num_threads());
    for first in rows.clone().step_by(block) {
        let part: Vec<Vec<(u32, f32)>> = (first..(first + block).min(rows.end))
            .into_par_iter()
            .map_init(RowScratch::default, |scratch, i| {
                if progress.cancelled() {
                    return Err(Error::Cancelled);
                }
                let mut entries = Vec::new();
                let (p, r) = kind.row(&ctx, i, scratch, &mut entries);
                entries.shrink_to_fit();
                pairs.fetch_add(p, Ordering::Relaxed);
                rays_cast.fetch_add(r, Ordering::Relaxed);
                progress.advance(kind.weight(i, n));
                Ok(entries)
            })
            .collect::<Result<_>>()?;
        held += part.iter().map(|r| (r.len() * 8 + 24) as u128).sum::<u128>();
        per_row.extend(part);
        if held > budget {
            return Err(Error::Invalid {
                message: format!(
                    "the non-zero factors of rows {}:{} take {:.0} MiB, over the memory budget of {memory_budget_mib} MiB",
                    rows.start,
                    first + block,
                    held as f64 / 1048576.0
                ),
                hint: "compute fewer rows at a time (`--rows START:END` shards, merged afterwards)".into(),
            });
        }
    }
    progress.finish();
    // Step: CSR
    let nnz: usize = per_row.iter().map(Vec::len).sum();
    let mut out = CouplingRows {
        rows: rows.clone(),
        n,
        upper: kind.upper(),
        indptr: Vec::with_capacity(per_row.len() + 1),
        indices: Vec::with_capacity(nnz),
        data: Vec::with_capacity(nnz),
        area: (0..n).map(|i| el.area[i] * ctx.exposed[i]).collect(),
        stats: FormFactorStats::default(),
    };
    out.indptr.push(0);
    for (r, entries) in per_row.into_iter().enumerate() {
        for (j, g) in entries {
            if !g.is_finite() {
                let place = format!("the coupling toward element {j} of");
                return Err(crate::finite::error(
                    "form factors",
                    place,
                    g as f64,
                    Some(rows.start + r),
                ));
            }
            out.indices.push(j);
            out.data.push(g);
        }
        out.indptr.push(out.indices.len() as u64);
    }
    out.stats = FormFactorStats {
        pairs: pairs.into_inner(),
        rays: rays_cast.into_inner(),
        seconds: started.elapsed().as_secs_f64(),
    };
    Ok(out)
}

/// The form factor from polygon `first` to polygon `second` (each counter-clockwise about its
/// front, the fronts facing each other), each cut into elements of at most `element_size`
/// (`None`: one element per polygon), with obstruction by the two polygons only.
///
/// ```
/// use glam::DVec3;
/// use radiosity::formfactor::between_polygons;
/// use radiosity::scene::FormFactorSettings;
/// let a = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
/// let b = [DVec3::new(0.0, 1.0, 1.0), DVec3::new(1.0, 1.0, 1.0), DVec3::new(1.0, 0.0, 1.0), DVec3::new(0.0, 0.0, 1.0)];
/// let f = between_polygons(&a, &b, None, &FormFactorSettings::default()).unwrap();
/// assert!((f - 0.199825).abs() < 1e-5);
/// ```
pub fn between_polygons(
    first: &[DVec3],
    second: &[DVec3],
    element_size: Option<f64>,
    settings: &FormFactorSettings,
) -> Result<f64> {
    let all: Vec<DVec3> = first.iter().chain(second).copied().collect();
    let size = element_size.unwrap_or(1e3 * crate::geometry::polygon::bounding_diagonal(&all).max(1e-300));
    let (objects, materials) = crate::scene::polygon_objects(vec![
        ("first".into(), first.to_vec()),
        ("second".into(), second.to_vec()),
    ]);
    let surfaces = crate::modeling::build(&objects, &materials, Some(size))?;
    let el = crate::mesh::discretize(&surfaces, &materials, 1)?;
    let ff = compute(&el, &surfaces, settings, 4096, &crate::progress::Silent)?;
    let (mut coupled, mut area) = (0.0, 0.0);
    for i in (0..el.len()).filter(|&i| surfaces.objects[surfaces.surfaces[el.surface[i] as usize].object] == "first") {
        area += el.area[i];
        for j in (0..el.len()).filter(|&j| el.surface[j] != el.surface[i]) {
            coupled += ff.coupling[i * ff.n + j] as f64;
        }
    }
    Ok(if area > 0.0 { coupled / area } else { 0.0 })
}
