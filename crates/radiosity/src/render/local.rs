//! The local pass of the direct mode: the indirect irradiance at each shading point, the light
//! of the nearby elements taken in closed form at the point itself and the rest, the far
//! light, interpolated from the vertices as a radiance times the share of the point's view that
//! the nearby elements leave open.
//!
//! An element's indirect irradiance H_e = Σ_j R_j F̄_ej (R_j = B_j − E_j, F̄_ej the factor
//! averaged over e) is right on average, but the display needs point values, and the mean of
//! the elements around a vertex is not the value at it where nearby surfaces fill much of its
//! view: in a corner a wall covers half the view of the floor beside it, and hides the far
//! surfaces that the floor's elements see on average. So every vertex v has its near elements
//! N(v): those within [`REACH`] diameters of v's own that may face them, each with the share
//! σ_j of it that v sees (four rays) and a factor of at least [`MIN_FACTOR`]. At a point x of
//! an element with corner weights w_k (bilinear or barycentric),
//!
//!   H(x) = Σ_k w_k [ L_far(v_k) (1 − S_k(x)) + Σ_{j ∈ N(v_k)} σ_j R_j F(x → j) ],
//!   S_k(x) = Σ_{j ∈ N(v_k)} σ_j F(x → j),
//!
//! F in closed form, so the near light follows the point (the darkening into a corner, the
//! floor at a block's foot) instead of a line between two vertex values. The weights sum to
//! one and along an edge only its two vertices count, so H is continuous across elements. The
//! far radiance L_far(v) is the classic local pass's gather at the vertex ([`gather_far`](gather::gather_far)):
//! Σ R_j F(v → j) V(v, j) over every other element, visibility by rays, divided by
//! 1 − S(v). Where vertices × elements pass [`GATHER_PAIRS`] it is estimated instead from the
//! element means around v (bars: weighted by exposed area; F̄ a 3 × 3 Gauss rule over the
//! element):
//!
//!   L_far(v) (1 − S(v)) = (H̄ − Σ_{j ∈ N(v)} R_j F̄_j) · (1 − S(v)) / (1 − S̄),
//!
//! that is, the far light taken as even over the open part of the view, which cannot tell a
//! bright wall that a block hides from a dark opening it leaves open. Point factors at a vertex
//! are taken a ten-thousandth of the way from v into its elements (on a wall's line the
//! adjacent wall is seen edge-on, a factor of zero that is not the limit). A near element whose
//! reflected light varies by more than [`VARIES`] of R over its [`CELLS`]² cells shares its
//! factor among its cells by their differential factors, each share carrying the cell's value:
//! R with the cell's own reflected light in place of the mean, that is ρ times the direct light
//! at the cell's centre plus the indirect light the pass itself gives there (a second pass over
//! the near elements, the first having cut them by their direct light only). So a shadow's edge
//! on a near element, and the darkening of a floor into the foot of a wall, are seen from the
//! points beside them.
//!
//! Departures from the classic local pass (a gather with visibility at every shading point):
//! the gather is at the vertices, and at the points only the near elements are taken, with the
//! visibility their vertices see. Guards: the estimate scales the far light up at most
//! [`MAX_OPEN`] times and changes no vertex value by more than [`MAX_CHANGE`] either way; a
//! vertex with more than [`MAX_NEAR`] nearby elements, or whose near elements overlap as seen
//! from it (they cover more than the whole view), takes no near light. A vertex inside a closed
//! object ([`crate::geometry::burial`]: under a block's foot) sees nothing, so its far light is
//! the mean of its exposed neighbours'.

mod gather;

pub use gather::GATHER_PAIRS;
use gather::{cell_direct, cut_cells, gather_far, visible_share};

use crate::formfactor::analytic::point_to_polygon;
use crate::geometry::burial::{burial_directions, buried_at};
use crate::geometry::polygon::bilinear;
use crate::geometry::Bvh;
use crate::mesh::{vertex_values, Elements};
use crate::render::direct::{DirectLight, Scratch};
use glam::DVec3;
use rayon::prelude::*;

/// How far around a vertex its elements' neighbours are taken, in diameters of its largest
/// element.
pub const REACH: f64 = 1.5;

/// The most nearby elements a vertex is corrected for; a vertex with more (a large element
/// beside a detailed model) keeps the mean of its elements.
pub const MAX_NEAR: usize = 96;

/// The most the far light at a vertex is scaled up by (a vertex more open than its elements
/// on average, on a ridge).
const MAX_OPEN: f64 = 2.0;

/// The most a vertex value is changed by, as a ratio either way: a guard against the model's
/// assumptions where they fail (surfaces that meet at a sliver, near elements that hide each
/// other); in a corner of the Cornell box the change is about a tenth.
const MAX_CHANGE: f64 = 1.5;

/// A near element is cut into CELLS × CELLS cells (in its bilinear parameters) where the direct
/// light across it varies, so that a shadow's edge on it is seen from the points beside it.
pub const CELLS: usize = 3;

/// How much the reflected direct light of a near element's cells may differ, as a share of its
/// reflected light R, before the element is taken cell by cell.
const VARIES: f64 = 0.05;

/// The least factor, at a vertex or on average over its elements, of a near element whose
/// light is taken at the shading points; smaller ones stay in the far light.
pub const MIN_FACTOR: f64 = 2e-3;

/// The least open share of a vertex's view its far light is divided by (a vertex almost
/// closed in by near elements).
const MIN_OPEN: f64 = 0.25;

/// Gauss–Legendre nodes and weights on [0, 1], three points.
const GAUSS: [(f64, f64); 3] = [
    (0.112_701_665_379_258_3, 5.0 / 18.0),
    (0.5, 8.0 / 18.0),
    (0.887_298_334_620_741_7, 5.0 / 18.0),
];

/// The elements around each vertex, as offsets `at` into `list` (CSR).
fn elements_around(el: &Elements) -> (Vec<u32>, Vec<u32>) {
    let nv = el.vertices.len();
    let corners = |e: usize| if el.is_triangle(e) { 3 } else { 4 };
    let mut at = vec![0u32; nv + 1];
    for e in 0..el.len() {
        for &c in &el.corners[e][..corners(e)] {
            at[c as usize + 1] += 1;
        }
    }
    for v in 0..nv {
        at[v + 1] += at[v];
    }
    let mut list = vec![0u32; at[nv] as usize];
    let mut fill = at.clone();
    for e in 0..el.len() {
        for &c in &el.corners[e][..corners(e)] {
            list[fill[c as usize] as usize] = e as u32;
            fill[c as usize] += 1;
        }
    }
    (at, list)
}

/// The number of distinct corners of element `j` (its polygon is that prefix of its quad).
fn corners_of(el: &Elements, j: usize) -> usize {
    if el.is_triangle(j) {
        3
    } else {
        4
    }
}

/// Whether element j may send light to some point of the elements `es` around a vertex: one of
/// their corners lies in front of j's plane and one of j's corners in front of some of theirs
/// (coplanar elements and those facing away never exchange light).
fn may_face(el: &Elements, es: &[u32], j: usize) -> bool {
    let qj = el.quad(j);
    let (nj, pj) = (el.normal[j], qj[0]);
    let tol = 1e-9 * (qj[0] - qj[2]).length().max(1e-300);
    es.iter().any(|&e| {
        let (qe, ne) = (el.quad(e as usize), el.normal[e as usize]);
        qe.iter().any(|&c| (c - pj).dot(nj) > tol) && qj.iter().any(|&c| (c - qe[0]).dot(ne) > tol)
    })
}

/// What one vertex keeps: its far light per band, its near elements, and whether its own value
/// is to be replaced by its neighbours' far light (it lies inside a closed object).
struct VertexPass {
    far: [f64; 8],
    /// Each near element with the share of it the vertex sees.
    near: Vec<(u32, f64)>,
    buried: bool,
    /// Where the vertex's light is taken (a ten-thousandth of the way into its elements, off
    /// the surface) and its first element; `None` for a vertex whose elements are all buried,
    /// a hanging vertex, or one on no element.
    probe: Option<(DVec3, usize)>,
}

/// The indirect irradiance of the direct mode, taken at each shading point as the far light
/// interpolated from the vertices plus the near elements' light in closed form at the point
/// itself ([`LocalPass::irradiance`]); the module doc gives the split at the vertices.
///
/// Invariants: at a vertex the value is the local pass's vertex value (the near light at the
/// vertex is the one the split subtracted); along an edge only its two vertices count, so the
/// value is continuous across elements (each vertex's near elements are taken with that
/// vertex's interpolation weight: a partition of unity). Vertices inside a closed object (under
/// a block's foot, as [`crate::geometry::burial`] finds them) are never seen, but the elements
/// that straddle the object's edge interpolate towards them: they take the mean far light of
/// their exposed neighbours, so the light seen beside the foot is not pulled towards a value
/// that the local pass scaled up for a vertex that sees nothing.
#[derive(Debug, Clone)]
pub struct LocalPass {
    bands: usize,
    /// The far light per vertex and band, per unit of open view: the vertex's far light is
    /// this times the share of its view that its near elements leave open.
    pub far: Vec<f64>,
    /// `start[v]..start[v + 1]` index `near`: the near elements of vertex v, each with the
    /// share of it that v sees.
    start: Vec<u32>,
    near: Vec<(u32, f64)>,
    /// The ends of the edge each hanging vertex lies on (`u32::MAX` for the others); empty
    /// when the mesh has none.
    ends: Vec<[u32; 2]>,
    /// R = B − E per element and band.
    reflected: Vec<f64>,
    /// For each element, `u32::MAX`, or where its cells' values start in `cell_values`
    /// (CELLS² × bands: R of the element with the reflected light of each cell's centre in
    /// place of the element's mean, [`gather::cut_cells`]).
    cell_at: Vec<u32>,
    cell_values: Vec<f64>,
}

impl LocalPass {
    /// The split of the indirect irradiance `h` (per element and band) at every vertex, as the
    /// module doc says; `reflected` is R = B − E per element and band, `weight` each element's
    /// exposed fraction, `bvh` the elements' triangles (tagged by surface) with `prim_element`
    /// the element of each, and `two_sided` per surface (for the burial test).
    pub fn new(
        el: &Elements,
        h: &[f64],
        reflected: &[f64],
        weight: &[f64],
        (bvh, prim_element, two_sided): (&Bvh, &[u32], &[bool]),
        light: &DirectLight,
        diag: f64,
    ) -> LocalPass {
        let bands = el.bands;
        let mean = vertex_values(el, h, weight);
        let (at, around) = elements_around(el);
        let hanging: std::collections::HashSet<u32> = el.hanging.iter().map(|h| h[0]).collect();
        let eps = 1e-7 * diag.max(1e-300);
        // the factor from e, averaged over e, to element j
        let mean_factor = |e: usize, j: usize, pj: &[DVec3]| {
            let (q, n) = (el.quad(e), el.normal[e]);
            let (mut f, mut w) = (0.0, 0.0);
            for &(s, ws) in &GAUSS {
                for &(t, wt) in &GAUSS {
                    let (x, jac) = bilinear(&q, s, t);
                    let k = ws * wt * jac;
                    f += k * point_to_polygon(x, n, pj, el.normal[j]);
                    w += k;
                }
            }
            if w > 0.0 {
                f / w
            } else {
                0.0
            }
        };
        let per_vertex: Vec<VertexPass> = (0..el.vertices.len())
            .into_par_iter()
            .map_init(Vec::new, |prims, v| {
                let value = &mean[v * bands..(v + 1) * bands];
                let mut far = [0.0; 8];
                far[..bands.min(8)].copy_from_slice(&value[..bands.min(8)]);
                let keep = |far: [f64; 8]| VertexPass {
                    far,
                    near: Vec::new(),
                    buried: false,
                    probe: None,
                };
                if hanging.contains(&(v as u32)) {
                    return keep(far);
                }
                let es = &around[at[v] as usize..at[v + 1] as usize];
                let ws: Vec<f64> = es.iter().map(|&e| el.area[e as usize] * weight[e as usize]).collect();
                let wsum: f64 = ws.iter().sum();
                if es.is_empty() || wsum <= 0.0 {
                    return keep(far);
                }
                let x = el.vertices[v];
                // Step: is v inside a closed object (seen from its first element)?
                let e0 = es[0] as usize;
                let probe = x + (el.centroid[e0] - x) * 1e-4 + el.normal[e0] * eps;
                let (buried, _) = buried_at(
                    bvh,
                    two_sided,
                    probe,
                    &burial_directions(el.normal[e0]),
                    el.surface[e0],
                    eps,
                );
                let reach = REACH
                    * es.iter()
                        .map(|&e| {
                            let q = el.quad(e as usize);
                            (q[0] - q[2]).length().max((q[1] - q[3]).length())
                        })
                        .fold(0.0, f64::max);
                let (lo, hi) = (x - DVec3::splat(reach), x + DVec3::splat(reach));
                let surface = el.surface[e0];
                bvh.region_prims(&[surface], |a, b| a.cmple(hi).all() && b.cmpge(lo).all(), prims);
                let mut near: Vec<u32> = prims.iter().map(|&p| prim_element[p as usize]).collect();
                near.sort_unstable();
                near.dedup();
                near.retain(|&j| may_face(el, es, j as usize));
                // the share of each near element seen from v (four rays): a near element behind
                // another, or partly under a block, lights v by that share only
                let centre = es.iter().map(|&e| el.centroid[e as usize]).sum::<DVec3>() / es.len() as f64;
                let from = x + (centre - x) * 1e-4 + el.normal[e0] * eps;
                let mut near: Vec<(u32, f64)> = near
                    .into_iter()
                    .map(|j| {
                        (
                            j,
                            visible_share(bvh, (from, el.normal[e0]), el, j as usize, surface, eps),
                        )
                    })
                    .filter(|&(_, seen)| seen > 0.0)
                    .collect();
                if near.is_empty() || near.len() > MAX_NEAR {
                    // nothing near, or a large element beside a detailed model: the mean
                    return VertexPass {
                        far,
                        near: Vec::new(),
                        buried,
                        probe: Some((from, e0)),
                    };
                }
                // Step: the near elements' light and share of the view, at v and on average;
                // those of a factor below MIN_FACTOR both ways stay in the far light
                let (mut s_point, mut s_mean) = (0.0, 0.0);
                let mut light_point = [0.0; 8];
                let mut light_mean = [0.0; 8];
                near.retain(|&(j, seen)| {
                    let j = j as usize;
                    let qj = el.quad(j);
                    let pj = &qj[..corners_of(el, j)];
                    let (mut point, mut mean) = (0.0, 0.0);
                    for (&e, &w) in es.iter().zip(&ws) {
                        let e = e as usize;
                        let inside = x + (el.centroid[e] - x) * 1e-4;
                        point += w * point_to_polygon(inside, el.normal[e], pj, el.normal[j]);
                        mean += w * mean_factor(e, j, pj);
                    }
                    let (point, mean) = (seen * point / wsum, seen * mean / wsum);
                    if point.max(mean) < MIN_FACTOR {
                        return false;
                    }
                    s_point += point;
                    s_mean += mean;
                    for b in 0..bands.min(8) {
                        light_point[b] += reflected[j * bands + b] * point;
                        light_mean[b] += reflected[j * bands + b] * mean;
                    }
                    true
                });
                // Step: the far light, even over the part of the view the near elements leave
                // open. Near elements that overlap as seen from v (layers, two models in one
                // place) would cover more than the whole view: the vertex keeps the mean, and
                // no near light is taken at its shading points.
                if s_point > 1.0 || s_mean > 1.0 {
                    return VertexPass {
                        far,
                        near: Vec::new(),
                        buried,
                        probe: Some((from, e0)),
                    };
                }
                let open = ((1.0 - s_point) / (1.0 - s_mean).max(1e-3)).min(MAX_OPEN);
                for b in 0..bands.min(8) {
                    let rest = (value[b] - light_mean[b]).max(0.0);
                    let total = (light_point[b] + rest * open).clamp(value[b] / MAX_CHANGE, value[b] * MAX_CHANGE);
                    far[b] = (total - light_point[b]).max(0.0) / (1.0 - s_point).max(MIN_OPEN);
                }
                VertexPass {
                    far,
                    near,
                    buried,
                    probe: Some((from, e0)),
                }
            })
            .collect();
        // Step: where the scene is small enough, the far light of each vertex gathered from every
        // element it sees, instead of the estimate above
        let mut per_vertex = per_vertex;
        gather_far(el, reflected, &mut per_vertex, bvh, eps);
        // Step: the near elements whose direct light varies across them, cell by cell
        let mut is_near = vec![false; el.len()];
        for p in &per_vertex {
            for &(j, _) in &p.near {
                is_near[j as usize] = true;
            }
        }
        let near_elements: Vec<usize> = (0..el.len()).filter(|&j| is_near[j]).collect();
        let direct: Vec<_> = near_elements
            .par_iter()
            .map_init(Scratch::default, |scratch, &j| cell_direct(el, j, light, eps, scratch))
            .collect();
        let (cell_at, cell_values) = cut_cells(el, &near_elements, &direct, reflected, None, eps);
        // Step: buried vertices take the mean far light of the exposed vertices of their elements
        let mut far = vec![0.0; el.vertices.len() * bands];
        for (v, p) in per_vertex.iter().enumerate() {
            far[v * bands..(v + 1) * bands].copy_from_slice(&p.far[..bands]);
        }
        for (v, p) in per_vertex.iter().enumerate().filter(|(_, p)| p.buried) {
            let mut sum = [0.0; 8];
            let mut count = 0usize;
            for &e in &around[at[v] as usize..at[v + 1] as usize] {
                let e = e as usize;
                let n = if el.is_triangle(e) { 3 } else { 4 };
                for &u in &el.corners[e][..n] {
                    let u = u as usize;
                    if !per_vertex[u].buried && !hanging.contains(&(u as u32)) {
                        count += 1;
                        for b in 0..bands.min(8) {
                            sum[b] += per_vertex[u].far[b];
                        }
                    }
                }
            }
            if count > 0 {
                for b in 0..bands.min(8) {
                    far[v * bands + b] = sum[b] / count as f64;
                }
            } else {
                far[v * bands..(v + 1) * bands].copy_from_slice(&p.far[..bands]);
            }
        }
        // Step: the near lists (CSR); a hanging vertex has none of its own: shading takes it as
        // half of each end of its edge, as the larger element interpolates it (the display is
        // continuous across the junction)
        let mut start = Vec::with_capacity(per_vertex.len() + 1);
        start.push(0u32);
        let mut near = Vec::new();
        for p in per_vertex {
            near.extend(p.near);
            start.push(near.len() as u32);
        }
        let mut ends = Vec::new();
        if !el.hanging.is_empty() {
            ends = vec![[u32::MAX; 2]; el.vertices.len()];
            for &[hv, a, b] in &el.hanging {
                ends[hv as usize] = [a, b];
            }
        }
        let mut pass = LocalPass {
            bands,
            far,
            start,
            near,
            ends,
            reflected: reflected.to_vec(),
            cell_at,
            cell_values,
        };
        // Step: the near elements' cells again, each with its reflected indirect light as the
        // pass now gives it at the cell (the floor darkening into the foot of a wall lights
        // the wall's bottom less than the floor element's mean does)
        (pass.cell_at, pass.cell_values) = cut_cells(el, &near_elements, &direct, reflected, Some(&pass), eps);
        pass
    }

    /// The light of near element j at x (normal n), per band, and its factor from x, in closed
    /// form over the element. Where j is taken cell by cell, its factor is shared among the
    /// cells in proportion to each cell's differential factor from x (its area times the
    /// cosines over π r², r kept at least half the cell's size), and each share carries the
    /// cell's own value: the shadow's edge on j is seen, at the cost of one closed form.
    fn near_light(&self, el: &Elements, j: usize, x: DVec3, n: DVec3, light: &mut [f64; 3]) -> f64 {
        let bands = self.bands;
        let qj = el.quad(j);
        let f = point_to_polygon(x, n, &qj[..corners_of(el, j)], el.normal[j]).max(0.0);
        let at = self.cell_at[j];
        if at == u32::MAX || f == 0.0 {
            for (b, l) in light.iter_mut().enumerate().take(bands.min(3)) {
                *l = self.reflected[j * bands + b] * f;
            }
            return f;
        }
        let k = CELLS as f64;
        let nj = el.normal[j];
        let r2_min = 0.25 * el.area[j] / (k * k);
        let mut kernel = [0.0; CELLS * CELLS];
        let mut sum = 0.0;
        for a in 0..CELLS {
            for b in 0..CELLS {
                let (y, jac) = bilinear(&qj, (a as f64 + 0.5) / k, (b as f64 + 0.5) / k);
                let d = y - x;
                let r2 = d.length_squared();
                let (ci, cj) = (d.dot(n), -d.dot(nj));
                let w = if ci > 0.0 && cj > 0.0 {
                    jac * ci * cj / (r2 * r2.max(r2_min))
                } else {
                    0.0
                };
                kernel[a * CELLS + b] = w;
                sum += w;
            }
        }
        *light = [0.0; 3];
        if sum <= 0.0 {
            for (b, l) in light.iter_mut().enumerate().take(bands.min(3)) {
                *l = self.reflected[j * bands + b] * f;
            }
            return f;
        }
        for (i, w) in kernel.iter().enumerate() {
            let values = &self.cell_values[at as usize + i * bands..];
            for (c, l) in light.iter_mut().enumerate().take(bands.min(3)) {
                *l += values[c] * f * w / sum;
            }
        }
        f
    }

    /// The indirect irradiance (per band, three: one band repeated) at the point `x` of element
    /// `e` (normal `n`), whose corners have the interpolation weights `w`, as the module doc
    /// gives it; `far` is the pass's far light ([`LocalPass::far`], smoothed across facets where
    /// the display is).
    pub fn irradiance(
        &self,
        el: &Elements,
        far: &[f64],
        (e, x, n): (usize, DVec3, DVec3),
        w: &[f64; 4],
        scratch: &mut LocalScratch,
    ) -> [f64; 3] {
        let bands = self.bands;
        let LocalScratch { corners, factors } = scratch;
        // Step: the corners with their weights, hanging vertices as half of each end
        corners.clear();
        for k in 0..4 {
            if w[k] > 0.0 {
                corners.push((el.corners[e][k], w[k]));
            }
        }
        let mut i = 0;
        while i < corners.len() {
            let (v, wv) = corners[i];
            match self.ends.get(v as usize) {
                Some(&[a, b]) if a != u32::MAX => {
                    corners[i] = (a, 0.5 * wv);
                    corners.push((b, 0.5 * wv));
                }
                _ => i += 1,
            }
        }
        // Step: the far light of the corners; then each near element once, with the summed
        // weight W of the corners it is near to and Φ, their weights times their far light:
        // Σ_k w_k far_k (1 − S_k(x)) = Σ_k w_k far_k − Σ_j F_j Φ_j, and the near light Σ_j W_j L_j
        let mut out = [0.0; 3];
        factors.clear();
        for &(v, wv) in corners.iter() {
            let v = v as usize;
            let mut phi = [0.0; 3];
            for (b, p) in phi.iter_mut().enumerate().take(bands.min(3)) {
                *p = wv * far[v * bands + b];
                out[b] += *p;
            }
            let list = &self.near[self.start[v] as usize..self.start[v + 1] as usize];
            factors.extend(list.iter().map(|&(j, seen)| (j, wv * seen, phi.map(|p| p * seen))));
        }
        if factors.len() > 1 {
            factors.sort_unstable_by_key(|&(j, _, _)| j);
            let mut kept = 0;
            for i in 0..factors.len() {
                if kept > 0 && factors[kept - 1].0 == factors[i].0 {
                    let (_, w, phi) = factors[i];
                    let merged = &mut factors[kept - 1];
                    merged.1 += w;
                    for b in 0..3 {
                        merged.2[b] += phi[b];
                    }
                } else {
                    factors[kept] = factors[i];
                    kept += 1;
                }
            }
            factors.truncate(kept);
        }
        for &(j, w, phi) in factors.iter() {
            let mut light = [0.0; 3];
            let f = self.near_light(el, j as usize, x, n, &mut light);
            for b in 0..bands.min(3) {
                out[b] += w * light[b] - f * phi[b];
            }
        }
        for o in out.iter_mut() {
            *o = o.max(0.0);
        }
        if bands == 1 {
            out[1] = out[0];
            out[2] = out[0];
        }
        out
    }
}

/// Reusable buffers of [`LocalPass::irradiance`] (one per thread).
#[derive(Debug, Default)]
pub struct LocalScratch {
    corners: Vec<(u32, f64)>,
    factors: Vec<(u32, f64, [f64; 3])>,
}

#[cfg(test)]
mod tests;
