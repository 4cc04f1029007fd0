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
pub mod closed_form;
pub mod exact;
pub mod hemicube;
pub mod hemisphere;

use crate::error::{Error, Result};
use crate::geometry::sampling::{gauss_legendre_unit, grid_side, Rng};

use crate::geometry::burial::{burial_mask, buried, MASK};
use crate::geometry::polygon::bilinear;
use crate::geometry::Bvh;
use crate::mesh::Elements;
use crate::modeling::Surfaces;
use crate::progress::Progress;
use crate::scene::{FormFactorMethod, FormFactorSettings};
use analytic::LANES;
use glam::DVec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Gauss–Legendre points per direction on the receiver for renders (`quadrature` 1):
/// ceil(QUADRATURE_SCALE × diameter / gap), 2 to 16, where the gap is the distance between the
/// centres less the source's bounding radius, at least a tenth of the receiver's diameter (so a
/// touching pair takes 16); one point (the centre) only beyond a gap of SINGLE_POINT_DISTANCE
/// diameters, where its error, about 0.17 (diameter / gap)², is under 0.1%. (A single point at 4
/// diameters overestimates a directly opposed pair by about 1%.)
const QUADRATURE_SCALE: f64 = 2.5;
const SINGLE_POINT_DISTANCE: f64 = 12.0;
/// Most Gauss–Legendre points per direction in the rule of view-factor tables (`quadrature` > 1),
/// taken by close pairs that share no vertex (pairs that share one take the graded rule below).
/// With fewer, the worst factor of an icosphere interior exceeded 1e-4 (12: 1.5e-4, 10: 3e-4).
const TOUCHING_POINTS: usize = 16;
/// Points per direction of the graded rule that tables use for touching pairs (sharing a vertex,
/// the gap to the source clamped to a tenth of the receiver's size): Gauss–Legendre in u mapped
/// by the quintic smoothstep s = u³(10 − 15u + 6u²), which crowds the points towards all four
/// sides of the parameter square, i.e. every edge of the receiver, where the point-to-polygon
/// factor of a neighbour has its d ln d singularity (a shared edge or vertex). Measured against
/// the exact double contour on the 7,650 touching pairs of a 1,280-face icosphere interior:
/// 12 points (144 evaluations) give at most 6.5e-6 relative, plain Gauss–Legendre 16 × 16 (256)
/// 5.0e-5; graded 10 gives 2.7e-5 but 9.8e-4 on close parallel squares (which no longer take
/// this rule: they share no vertex), graded 8 gives 1.5e-4. On the hinged squares and triangles
/// of tests/viewfactor_enclosures.rs graded 12 is at most 1.7e-5 (plain 16: 5.1e-5).
const GRADED_POINTS: usize = 12;

/// The graded rule of [`GRADED_POINTS`] points on [0, 1] (nodes, weights with the map's Jacobian).
fn graded_unit() -> &'static [(f64, f64)] {
    use std::sync::OnceLock;
    static TABLE: OnceLock<Vec<(f64, f64)>> = OnceLock::new();
    TABLE.get_or_init(|| {
        gauss_legendre_unit(GRADED_POINTS)
            .iter()
            .map(|&(u, w)| {
                let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
                (s, w * 30.0 * u * u * (1.0 - u) * (1.0 - u))
            })
            .collect()
    })
}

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
    let r = settings.hemicube_resolution;
    if settings.method == FormFactorMethod::Hemicube && (!(2..=8192).contains(&r) || !r.is_multiple_of(2)) {
        return Err(Error::Invalid {
            message: format!("hemicube resolution {r} must be an even number from 2 to 8192"),
            hint: "e.g. 128 (the default) or 256".into(),
        });
    }
    if settings.visibility_rays == 0 || settings.hemisphere_rays == 0 || settings.monte_carlo_samples == 0 {
        return Err(Error::Invalid {
            message: "ray and sample counts must be at least 1".into(),
            hint: "leave them at their defaults (16 visibility rays, 1024 hemisphere rays, 64 samples)".into(),
        });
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

    // Step: visibility structure over all polygons
    let (tris, tri_tag) = surfaces.triangles();
    let bvh = Bvh::build(&tris, &tri_tag);
    let eps = 1e-7 * surfaces.diagonal.max(1e-300);
    let rays_cast = AtomicU64::new(0);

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
                burial_mask(&bvh, &surfaces.two_sided, &quads[i], el.normal[i], el.geometry[i], eps);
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
        Some(geometry_pair_candidates(surfaces, &tris, &tri_tag, eps))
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
    let ctx = Context {
        el,
        bvh: &bvh,
        tris: &tris,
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
        rays: grid_side(settings.visibility_rays).pow(2),
        samples: grid_side(settings.monte_carlo_samples).pow(2),
        quadrature: settings.quadrature.max(1e-3),
        obstruction,
        seed: settings.seed,
    };

    let pairs = AtomicU64::new(0);
    let mut coupling = vec![0f32; n * n];
    let symmetric = !matches!(
        settings.method,
        FormFactorMethod::Hemicube | FormFactorMethod::Hemisphere
    );
    if symmetric {
        // Step: upper triangle of the coupling matrix, one row per task
        progress.start("form factors", (n as u64) * (n as u64).saturating_sub(1) / 2);
        coupling.par_chunks_mut(n.max(1)).enumerate().try_for_each(|(i, row)| {
            if progress.cancelled() {
                return Err(Error::Cancelled);
            }
            let mut local_pairs = 0u64;
            let mut local_rays = 0u64;
            for j in i + 1..n {
                let (g, evaluated, rays) = match settings.method {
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
    } else {
        // Step: one row per receiver (hemicube or hemisphere at the element's centre)
        let rows = RowMethod::new(&ctx, settings);
        progress.start("form factors", n as u64);
        coupling.par_chunks_mut(n.max(1)).enumerate().try_for_each_init(
            || (hemicube::HemicubeScratch::new(), Vec::new(), Vec::new()),
            |(scratch, visible, out), (i, row)| {
                if progress.cancelled() {
                    return Err(Error::Cancelled);
                }
                let rays = rows.row(&ctx, i, scratch, visible, out);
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

/// For every pair of polygons, the triangles that may block a ray between them.
fn geometry_pair_candidates(surfaces: &Surfaces, tris: &[[DVec3; 3]], tri_tag: &[u32], eps: f64) -> Vec<Vec<u32>> {
    let g = surfaces.geometry_count as usize;
    let mut poly_of: Vec<Option<(&[DVec3], DVec3)>> = vec![None; g];
    for s in surfaces.surfaces.iter().filter(|s| !s.back) {
        poly_of[s.geometry as usize] = Some((&s.polygon, s.normal));
    }
    (0..g * g)
        .into_par_iter()
        .map(|k| {
            let (a, b) = (k / g, k % g);
            if a >= b {
                return Vec::new();
            }
            let (Some((pa, na)), Some((pb, nb))) = (poly_of[a], poly_of[b]) else {
                return Vec::new();
            };
            (0..tris.len() as u32)
                .filter(|&t| {
                    let tag = tri_tag[t as usize] as usize;
                    tag != a && tag != b && may_block(&tris[t as usize], pa, na, pb, nb, eps)
                })
                .collect()
        })
        .collect()
}

/// Conservative test: may triangle `t` meet the convex hull of polygons `a` and `b`?
fn may_block(t: &[DVec3; 3], a: &[DVec3], na: DVec3, b: &[DVec3], nb: DVec3, eps: f64) -> bool {
    // Step: axis-aligned slabs
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for p in a.iter().chain(b.iter()) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let tlo = t[0].min(t[1]).min(t[2]);
    let thi = t[0].max(t[1]).max(t[2]);
    if tlo.x >= hi.x - eps
        || tlo.y >= hi.y - eps
        || tlo.z >= hi.z - eps
        || thi.x <= lo.x + eps
        || thi.y <= lo.y + eps
        || thi.z <= lo.z + eps
    {
        return false;
    }
    // Step: the planes of the two polygons (when the other lies in front)
    let side = |pts: &[DVec3], o: DVec3, n: DVec3| -> (bool, bool) {
        let mut front = true;
        let mut back = true;
        for p in pts {
            let d = (*p - o).dot(n);
            front &= d >= -eps;
            back &= d <= eps;
        }
        (front, back)
    };
    if side(b, a[0], na).0 && side(t, a[0], na).1 {
        return false;
    }
    if side(a, b[0], nb).0 && side(t, b[0], nb).1 {
        return false;
    }
    // Step: the triangle's own plane
    let tn = (t[1] - t[0]).cross(t[2] - t[0]);
    let len = tn.length();
    if len > 0.0 {
        let tn = tn / len;
        let (f1, b1) = side(a, t[0], tn);
        let (f2, b2) = side(b, t[0], tn);
        if (f1 && f2) || (b1 && b2) {
            return false;
        }
    }
    true
}

/// The receiver-row methods: a hemicube or hemisphere at each element.
struct RowMethod {
    method: FormFactorMethod,
    hemicube: Option<hemicube::Hemicube>,
    /// Element-level BVH (for the hemisphere), tagged by geometry id.
    elements_bvh: Option<(Bvh, Vec<u32>)>,
    /// Every element as a hemicube polygon (id = element index).
    polygons: Vec<(u32, [DVec3; 4])>,
    rays: usize,
    rotate: bool,
    seed: u64,
}

impl RowMethod {
    fn new(ctx: &Context, settings: &FormFactorSettings) -> RowMethod {
        let el = ctx.el;
        let n = el.len();
        let method = settings.method;
        let elements_bvh = (method == FormFactorMethod::Hemisphere).then(|| {
            // the back side of a two-sided polygon is found through its front (see `row`)
            let (tris, tags, prim_element) = el.triangles(|i| !ctx.back[i], |i| el.geometry[i]);
            (Bvh::build(&tris, &tags), prim_element)
        });
        RowMethod {
            method,
            hemicube: (method == FormFactorMethod::Hemicube)
                .then(|| hemicube::Hemicube::new(settings.hemicube_resolution as usize)),
            elements_bvh,
            polygons: (0..n).map(|i| (i as u32, ctx.quads[i])).collect(),
            rays: settings.hemisphere_rays as usize,
            rotate: settings.hemicube_rotate,
            seed: settings.seed,
        }
    }

    /// The exposed point nearest the element's centre (parameter space), where the receiver sits.
    fn eye(ctx: &Context, i: usize) -> DVec3 {
        let mut best = (f64::INFINITY, (0.5, 0.5));
        if ctx.masks[i].is_some() {
            for a in 0..MASK {
                for b in 0..MASK {
                    let (s, t) = ((a as f64 + 0.5) / MASK as f64, (b as f64 + 0.5) / MASK as f64);
                    let d = (s - 0.5).powi(2) + (t - 0.5).powi(2);
                    if !buried(&ctx.masks[i], s, t) && d < best.0 {
                        best = (d, (s, t));
                    }
                }
            }
        }
        let (s, t) = best.1;
        let x = if ctx.masks[i].is_some() {
            bilinear(&ctx.quads[i], s, t).0
        } else {
            ctx.el.centroid[i]
        };
        x + ctx.el.normal[i] * ctx.eps
    }

    /// Row i of F into `out` as (j, F_ij); returns the rays cast.
    fn row(
        &self,
        ctx: &Context,
        i: usize,
        scratch: &mut hemicube::HemicubeScratch,
        visible: &mut Vec<(u32, [DVec3; 4])>,
        out: &mut Vec<(u32, f64)>,
    ) -> u64 {
        out.clear();
        if ctx.exposed[i] <= 0.0 {
            return 0;
        }
        let el = ctx.el;
        let eye = Self::eye(ctx, i);
        let n = el.normal[i];
        let mut rng = Rng::keyed(&[self.seed, 0x0052_4f57, i as u64]);
        match self.method {
            FormFactorMethod::Hemicube => {
                let hc = self.hemicube.as_ref().expect("hemicube built for the hemicube method");
                let up = ctx.quads[i][1] - ctx.quads[i][0];
                let angle = if self.rotate {
                    rng.next_f64() * std::f64::consts::TAU
                } else {
                    0.0
                };
                // the receiver's own polygon cannot be seen; leaving it out also keeps the
                // neighbours on a slightly bent surface from shading the eye
                // a two-sided polygon's two sides lie in one plane: keep only the side facing
                // the eye, or the z-buffer may keep the other (a depth tie) and lose the light
                let own = el.geometry[i];
                visible.clear();
                visible.extend(self.polygons.iter().filter(|(j, _)| {
                    let j = *j as usize;
                    el.geometry[j] != own
                        && !(ctx.two_sided[el.geometry[j] as usize] && (el.centroid[j] - eye).dot(el.normal[j]) >= 0.0)
                }));
                hc.render_rotated(scratch, eye, n, up, angle, visible, out);
                out.retain(|&(j, _)| ctx.exposed[j as usize] > 0.0);
                0
            }
            _ => {
                let (bvh, prim_element) = self
                    .elements_bvh
                    .as_ref()
                    .expect("element BVH built for the hemisphere method");
                let map = |p: u32| Some(prim_element[p as usize]);
                let back = |p: u32, x: DVec3| ctx.twin_element(prim_element[p as usize] as usize, x);
                hemisphere::hemisphere_row_two_sided(
                    bvh,
                    &map,
                    &back,
                    eye,
                    n,
                    self.rays,
                    &mut rng,
                    &[el.geometry[i]],
                    ctx.eps,
                    out,
                );
                out.retain(|&(j, _)| ctx.exposed[j as usize] > 0.0);
                self.rays as u64
            }
        }
    }
}

/// Möller–Trumbore segment test for the candidate lists (t in (t0, t1), any side).
#[inline]
fn segment_hits(tri: &[DVec3; 3], o: DVec3, d: DVec3, t0: f64, t1: f64) -> bool {
    let e1 = tri[1] - tri[0];
    let e2 = tri[2] - tri[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return false;
    }
    let inv = 1.0 / det;
    let s = o - tri[0];
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t = e2.dot(q) * inv;
    t > t0 && t < t1
}

impl Context<'_> {
    /// The element of the other side of element `e`'s two-sided polygon that contains `x`.
    fn twin_element(&self, e: usize, x: DVec3) -> Option<u32> {
        let el = self.el;
        let t = self.twin[el.surface[e] as usize]? as usize;
        let range = el.surface_start[t] as usize..el.surface_start[t + 1] as usize;
        let n = el.normal[range.start];
        range
            .clone()
            .find(|&k| {
                let p = &self.polys[k];
                (0..p.len()).all(|a| {
                    (p[(a + 1) % p.len()] - p[a]).cross(x - p[a]).dot(n) >= -1e-12 * self.diam[k] * self.diam[k]
                })
            })
            .map(|k| k as u32)
    }

    /// Whether some vertex of `poly` lies strictly in front of the plane through `o` with normal `n`.
    fn any_in_front(&self, poly: &[DVec3], o: DVec3, n: DVec3) -> bool {
        poly.iter().any(|p| (*p - o).dot(n) > self.eps)
    }

    /// Candidate occluders of the element pair (i, j): the triangles of the polygon pair's list
    /// whose bounding boxes overlap the pair's. `false` means "no lists: use the BVH".
    fn pair_candidates(&self, i: usize, j: usize, out: &mut Vec<u32>) -> bool {
        let Some(lists) = &self.candidates else {
            return false;
        };
        let (a, b) = (self.el.geometry[i] as usize, self.el.geometry[j] as usize);
        let list = &lists[a.min(b) * self.geometry_count + a.max(b)];
        out.clear();
        if list.is_empty() {
            return true;
        }
        let (lo, hi) = (self.lo[i].min(self.lo[j]), self.hi[i].max(self.hi[j]));
        let e = self.eps;
        for &t in list {
            let (tlo, thi) = self.tri_bounds[t as usize];
            if tlo.x < hi.x - e
                && tlo.y < hi.y - e
                && tlo.z < hi.z - e
                && thi.x > lo.x + e
                && thi.y > lo.y + e
                && thi.z > lo.z + e
            {
                out.push(t);
            }
        }
        true
    }

    /// Whether the pair (i, j) can exchange light at all (different polygons, both exposed,
    /// each partly in front of the other).
    fn facing(&self, i: usize, j: usize) -> bool {
        let el = self.el;
        if el.geometry[i] == el.geometry[j] || self.exposed[i] <= 0.0 || self.exposed[j] <= 0.0 {
            return false;
        }
        let (ci, ni, cj, nj) = (el.centroid[i], el.normal[i], el.centroid[j], el.normal[j]);
        self.any_in_front(&self.polys[j], ci, ni) && self.any_in_front(&self.polys[i], cj, nj)
    }

    /// Analytic (or exact) unoccluded coupling times the visible fraction.
    fn pair(&self, i: usize, j: usize, exact_factor: bool) -> (f64, bool, u32) {
        let el = self.el;
        // Step: cull pairs that cannot exchange light
        if !self.facing(i, j) {
            return (0.0, false, 0);
        }
        // Step: unoccluded coupling, integrated over the smaller element
        let (r, s) = if el.area[i] <= el.area[j] { (i, j) } else { (j, i) };
        let unoccluded = if exact_factor {
            exact::coupling(&self.polys[r], &self.polys[s]) * self.exposed[r]
        } else {
            self.analytic_coupling(r, s)
        };
        if unoccluded <= 0.0 {
            return (0.0, true, 0);
        }
        if !self.obstruction {
            return (unoccluded, true, 0);
        }
        let (vis, cast) = self.visible_fraction(i, j, r, s);
        (unoccluded * vis, true, cast)
    }

    /// A_r F_rs unoccluded, by Gauss–Legendre quadrature of the point-to-polygon factor over
    /// the exposed part of r, refined for close pairs.
    fn analytic_coupling(&self, r: usize, s: usize) -> f64 {
        let el = self.el;
        // the gap to the source's bounding sphere, not the centre distance: a small element
        // touching a large one is a close pair however far apart their centres are
        let centre = (el.centroid[r] - el.centroid[s]).length();
        let dist = (centre - self.radius[s]).max(0.1 * self.diam[r]).max(1e-300);
        let q = self.quadrature;
        let m = if q > 1.0 {
            // tables (quadrature > 1): Gauss–Legendre's error falls like (size / (2 gap))^(2m), so
            // take the fewest points that reach the tolerance; the centre alone only where its
            // error, about 0.2 (size / gap)², is below it; all 16 for touching pairs
            let tol = 1e-3 / (q * q * q);
            let rho = self.diam[r] / dist;
            if 0.2 * rho * rho < tol {
                1
            } else {
                let ratio = (0.5 * rho).min(0.999);
                ((tol.ln() / (2.0 * ratio.ln())).ceil() as usize).clamp(2, TOUCHING_POINTS)
            }
        } else if dist > SINGLE_POINT_DISTANCE * self.diam[r] {
            1
        } else {
            ((QUADRATURE_SCALE * self.diam[r] / dist).ceil() as usize).clamp(2, 16)
        };
        // pairs of tables that share a vertex (the gap clamped): the graded rule, GRADED_POINTS
        let touching = q > 1.0 && centre - self.radius[s] < 0.1 * self.diam[r] && {
            let tol2 = (1e-9 * self.diam[r]).powi(2);
            let (pr, ps) = (&self.polys[r], &self.polys[s]);
            pr.iter().any(|a| ps.iter().any(|b| (*a - *b).length_squared() <= tol2))
        };
        let nodes = if touching {
            graded_unit()
        } else {
            gauss_legendre_unit(m)
        };
        let (qr, nr, ns) = (&self.quads[r], el.normal[r], el.normal[s]);
        let (poly, mask) = (&self.polys[s][..], &self.masks[r]);
        let mut fsum = 0.0;
        let mut wsum = 0.0;
        // Step: Gauss–Legendre on the bilinear map (for a triangle: Duffy's collapsed square),
        // LANES points at a time through the batched kernel, summed in the same order
        let mut xs = [DVec3::ZERO; LANES];
        let mut ws = [0.0; LANES];
        let mut live = [false; LANES];
        let mut k = 0;
        let mut flush = |xs: &mut [DVec3; LANES], ws: &[f64; LANES], live: &[bool; LANES], k: usize| {
            if !live[..k].iter().any(|&b| b) {
                return;
            }
            if k <= 2 {
                for l in 0..k {
                    if live[l] {
                        fsum += ws[l] * analytic::point_to_polygon(xs[l], nr, poly, ns);
                    }
                }
                return;
            }
            for l in k..LANES {
                xs[l] = xs[0];
            }
            let f = analytic::point_to_polygon_4(xs, nr, poly, ns);
            for l in 0..k {
                if live[l] {
                    fsum += ws[l] * f[l];
                }
            }
        };
        for &(st, ws_) in nodes {
            for &(tt, wt) in nodes {
                let (x, jac) = bilinear(qr, st, tt);
                let w = ws_ * wt * jac;
                wsum += w;
                xs[k] = x;
                ws[k] = w;
                live[k] = !buried(mask, st, tt);
                k += 1;
                if k == LANES {
                    flush(&mut xs, &ws, &live, k);
                    k = 0;
                }
            }
        }
        if k > 0 {
            flush(&mut xs, &ws, &live, k);
        }
        if wsum <= 0.0 || fsum <= 0.0 {
            return 0.0;
        }
        el.area[r] * fsum / wsum
    }

    /// Whether the segment from `x` along `d` (t in (0, 1)) is blocked, by the candidate list
    /// when there is one, else by the BVH.
    #[inline]
    fn blocked(&self, x: DVec3, d: DVec3, list: Option<&[u32]>, ignore: &[u32; 2]) -> bool {
        match list {
            Some(c) => c
                .iter()
                .any(|&t| segment_hits(&self.tris[t as usize], x, d, 1e-9, 1.0 - 1e-9)),
            None => self.bvh.occluded(x, d, 1e-9, 1.0 - 1e-9, ignore),
        }
    }

    /// Kernel-weighted visible fraction between r and s over stratified, shuffled point pairs.
    fn visible_fraction(&self, i: usize, j: usize, r: usize, s: usize) -> (f64, u32) {
        let el = self.el;
        let mut cands = Vec::new();
        let has_list = self.pair_candidates(i, j, &mut cands);
        if has_list && cands.is_empty() {
            return (1.0, 0);
        }
        let list = if has_list && cands.len() <= 12 {
            Some(&cands[..])
        } else {
            None
        };
        let g = (self.rays as f64).sqrt() as usize;
        let mut rng = Rng::keyed(&[self.seed, i as u64, j as u64]);
        let mut perm: Vec<usize> = (0..g * g).collect();
        rng.shuffle(&mut perm);
        let (qr, qs, nr, ns) = (&self.quads[r], &self.quads[s], el.normal[r], el.normal[s]);
        let (mut wv, mut wt) = (0.0, 0.0);
        let mut cast = 0u32;
        let ignore = [el.geometry[r], el.geometry[s]];
        for (k, &pk) in perm.iter().enumerate() {
            let (sr, tr) = (
                ((k % g) as f64 + rng.next_f64()) / g as f64,
                ((k / g) as f64 + rng.next_f64()) / g as f64,
            );
            if buried(&self.masks[r], sr, tr) {
                continue;
            }
            let (ss, ts) = (
                ((pk % g) as f64 + rng.next_f64()) / g as f64,
                ((pk / g) as f64 + rng.next_f64()) / g as f64,
            );
            let (xr, jr) = bilinear(qr, sr, tr);
            let (xs, js) = bilinear(qs, ss, ts);
            let d = xs - xr;
            let r2 = d.length_squared();
            let w = jr * js * (nr.dot(d)).max(0.0) * (-ns.dot(d)).max(0.0) / (r2 * r2).max(1e-300);
            if w <= 0.0 {
                continue;
            }
            cast += 1;
            wt += w;
            if !self.blocked(xr, d, list, &ignore) {
                wv += w;
            }
        }
        (if wt > 0.0 { wv / wt } else { 1.0 }, cast)
    }

    /// Area-to-area Monte Carlo: G = (1/N) Σ cos θi cos θj V / (π r²) J_i J_j over stratified
    /// point pairs, capped so that no factor exceeds 1.
    fn monte_carlo_pair(&self, i: usize, j: usize) -> (f64, bool, u32) {
        let el = self.el;
        if !self.facing(i, j) {
            return (0.0, false, 0);
        }
        let mut cands = Vec::new();
        let has_list = self.obstruction && self.pair_candidates(i, j, &mut cands);
        let list = if has_list && cands.len() <= 12 {
            Some(&cands[..])
        } else {
            None
        };
        let no_occluder = !self.obstruction || (has_list && cands.is_empty());
        let g = (self.samples as f64).sqrt() as usize;
        let mut rng = Rng::keyed(&[self.seed, 0x4d43, i as u64, j as u64]);
        let mut perm: Vec<usize> = (0..g * g).collect();
        rng.shuffle(&mut perm);
        let (qi, qj, ni, nj) = (&self.quads[i], &self.quads[j], el.normal[i], el.normal[j]);
        let ignore = [el.geometry[i], el.geometry[j]];
        let mut sum = 0.0;
        let mut cast = 0u32;
        for (k, &pk) in perm.iter().enumerate() {
            let (si, ti) = (
                ((k % g) as f64 + rng.next_f64()) / g as f64,
                ((k / g) as f64 + rng.next_f64()) / g as f64,
            );
            let (sj, tj) = (
                ((pk % g) as f64 + rng.next_f64()) / g as f64,
                ((pk / g) as f64 + rng.next_f64()) / g as f64,
            );
            if buried(&self.masks[i], si, ti) || buried(&self.masks[j], sj, tj) {
                continue;
            }
            let (xi, ji) = bilinear(qi, si, ti);
            let (xj, jj) = bilinear(qj, sj, tj);
            let k = analytic::differential(xi, ni, xj, nj);
            if k <= 0.0 {
                continue;
            }
            if !no_occluder {
                cast += 1;
                if self.blocked(xi, xj - xi, list, &ignore) {
                    continue;
                }
            }
            sum += k * ji * jj;
        }
        let g2 = (g * g) as f64;
        let ai = el.area[i] * self.exposed[i];
        let aj = el.area[j] * self.exposed[j];
        ((sum / g2).min(ai.min(aj)), true, cast)
    }

    fn differential_pair(&self, i: usize, j: usize) -> (f64, bool, u32) {
        let el = self.el;
        if el.geometry[i] == el.geometry[j] || self.exposed[i] <= 0.0 || self.exposed[j] <= 0.0 {
            return (0.0, false, 0);
        }
        let (ci, cj) = (el.centroid[i], el.centroid[j]);
        let k = analytic::differential(ci, el.normal[i], cj, el.normal[j]);
        if k <= 0.0 {
            return (0.0, false, 0);
        }
        let ai = el.area[i] * self.exposed[i];
        let aj = el.area[j] * self.exposed[j];
        let blocked = self
            .bvh
            .occluded(ci, cj - ci, 1e-9, 1.0 - 1e-9, &[el.geometry[i], el.geometry[j]]);
        if blocked {
            return (0.0, true, 1);
        }
        // capped so that no single factor exceeds 1 (the formula diverges for close pairs)
        ((k * ai * aj).min(ai.min(aj)), true, 1)
    }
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
