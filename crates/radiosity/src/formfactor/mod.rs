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
use crate::geometry::burial::{burial_mask, MASK};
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
    let symmetric = !matches!(
        settings.method,
        FormFactorMethod::Hemicube | FormFactorMethod::Hemisphere
    );
    if symmetric {
        pair_rows(&ctx, settings.method, &mut coupling, progress, &pairs, &rays_cast)?;
    } else {
        receiver_rows(&ctx, settings, &mut coupling, progress, &pairs, &rays_cast)?;
    }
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
                if !obstruction {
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
            twin: (0..surfaces.surfaces.len())
                .map(|k| {
                    let g = surfaces.surfaces[k].geometry;
                    (0..surfaces.surfaces.len())
                        .find(|&m| m != k && surfaces.surfaces[m].geometry == g)
                        .map(|m| m as u32)
                })
                .collect(),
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

/// The symmetric pair methods: the upper triangle of the coupling matrix, one row per task,
/// mirrored into the lower.
fn pair_rows(
    ctx: &Context,
    method: FormFactorMethod,
    coupling: &mut [f32],
    progress: &dyn Progress,
    pairs: &AtomicU64,
    rays_cast: &AtomicU64,
) -> Result<()> {
    let n = ctx.el.len();
    // Step: upper triangle of the coupling matrix, one row per task
    progress.start("form factors", (n as u64) * (n as u64).saturating_sub(1) / 2);
    coupling.par_chunks_mut(n.max(1)).enumerate().try_for_each(|(i, row)| {
        if progress.cancelled() {
            return Err(Error::Cancelled);
        }
        let mut local_pairs = 0u64;
        let mut local_rays = 0u64;
        for j in i + 1..n {
            let (g, evaluated, rays) = match method {
                FormFactorMethod::Differential => ctx.differential_pair(i, j),
                FormFactorMethod::MonteCarlo => ctx.monte_carlo_pair(i, j),
                FormFactorMethod::Exact => ctx.pair(i, j, true),
                _ => ctx.pair(i, j, false),
            };
            row[j] = g as f32;
            local_pairs += evaluated as u64;
            local_rays += rays as u64;
        }
        pairs.fetch_add(local_pairs, Ordering::Relaxed);
        rays_cast.fetch_add(local_rays, Ordering::Relaxed);
        progress.advance((n - 1 - i) as u64);
        Ok(())
    })?;
    progress.finish();

    // Step: mirror into the lower triangle
    for i in 0..n {
        for j in i + 1..n {
            coupling[j * n + i] = coupling[i * n + j];
        }
    }
    Ok(())
}

/// The receiver-row methods: one row per receiver (hemicube or hemisphere at the element's
/// centre).
fn receiver_rows(
    ctx: &Context,
    settings: &FormFactorSettings,
    coupling: &mut [f32],
    progress: &dyn Progress,
    pairs: &AtomicU64,
    rays_cast: &AtomicU64,
) -> Result<()> {
    let el = ctx.el;
    let n = el.len();
    // Step: one row per receiver (hemicube or hemisphere at the element's centre)
    let rows = rows::RowMethod::new(ctx, settings);
    progress.start("form factors", n as u64);
    coupling.par_chunks_mut(n.max(1)).enumerate().try_for_each_init(
        || (hemicube::HemicubeScratch::new(), Vec::new(), Vec::new()),
        |(scratch, visible, out), (i, row)| {
            if progress.cancelled() {
                return Err(Error::Cancelled);
            }
            let rays = rows.row(ctx, i, scratch, visible, out);
            let a = el.area[i] * ctx.exposed[i];
            for &(j, f) in out.iter() {
                row[j as usize] = (a * f) as f32;
            }
            pairs.fetch_add(out.len() as u64, Ordering::Relaxed);
            rays_cast.fetch_add(rays, Ordering::Relaxed);
            progress.advance(1);
            Ok(())
        },
    )?;
    progress.finish();
    Ok(())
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
