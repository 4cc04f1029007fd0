//! The local pass of the direct mode: the indirect irradiance at each shading point, the light
//! of the nearby elements taken in closed form at the point itself and the rest of the light
//! interpolated from the vertices, reduced there by the share of the view the nearby elements
//! cover.
//!
//! An element's indirect irradiance H_e = Σ_j R_j F̄_ej (R_j = B_j − E_j, F̄_ej the factor
//! averaged over e) is right on average, but the display needs point values, and the mean of
//! the elements around a vertex is not the value at it where nearby surfaces fill much of its
//! view: in a corner a wall covers half the view of the floor beside it, and hides the far
//! surfaces that the floor's elements see on average. So at every vertex v, with N(v) the
//! elements within [`REACH`] diameters of v's own that may face them, the far light is
//!
//!   H_far(v) = (H̄ − Σ_{j ∈ N(v)} R_j F̄_j) · (1 − S(v)) / (1 − S̄),
//!
//! where the bars are the means over the elements around v (weighted by exposed area) of the
//! element values and averaged factors, F̄ a 3 × 3 Gauss rule over the element, S(v) =
//! Σ_{j ∈ N(v)} F(v → j) the share of the view that N(v) covers, and F(v → j) the point factor
//! in closed form (taken a ten-thousandth of the way from v into each of its elements: on a
//! wall's line the adjacent wall is seen edge-on, a factor of zero that is not the limit). At a
//! point x of an element with corner weights w_k (bilinear or barycentric),
//!
//!   H(x) = Σ_k w_k [ H_far(v_k) + Σ_{j ∈ N(v_k)} R_j F(x → j) ],
//!
//! so the near light follows the point (the darkening into a corner, the floor at a block's
//! foot) instead of a line between two vertex values, and at a vertex H is the vertex value
//! H_far + Σ R_j F(v → j). The weights sum to one and along an edge only its two vertices
//! count, so H is continuous across elements.
//!
//! Departures from the classic local pass (a gather with visibility at every shading point):
//! the elements of N are taken as unoccluded from the point, and the far light as even over
//! the open part of the view and interpolated between the vertices. Guards: the far light is
//! scaled up at most [`MAX_OPEN`] times, no vertex value changes by more than [`MAX_CHANGE`]
//! either way, and a vertex with more than [`MAX_NEAR`] nearby elements, or whose near
//! elements overlap as seen from it (they cover more than the whole view), keeps the mean and
//! takes no near light. A vertex inside a closed object ([`crate::geometry::burial`]: under a
//! block's foot) sees nothing, so its far light is the mean of its exposed neighbours'.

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
const MIN_OPEN: f64 = 1e-3;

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
    near: Vec<u32>,
    buried: bool,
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
    /// `start[v]..start[v + 1]` index `near`: the near elements of vertex v.
    start: Vec<u32>,
    near: Vec<u32>,
    /// The ends of the edge each hanging vertex lies on (`u32::MAX` for the others); empty
    /// when the mesh has none.
    ends: Vec<[u32; 2]>,
    /// R = B − E per element and band.
    reflected: Vec<f64>,
    /// For each element, `u32::MAX`, or where its cells' values start in `cell_values`
    /// (CELLS² × bands: R of the element with the direct light of each cell's centre in
    /// place of the element's mean direct light).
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
                if near.is_empty() || near.len() > MAX_NEAR {
                    // nothing near, or a large element beside a detailed model: the mean
                    return VertexPass {
                        far,
                        near: Vec::new(),
                        buried,
                    };
                }
                // Step: the near elements' light and share of the view, at v and on average;
                // those of a factor below MIN_FACTOR both ways stay in the far light
                let (mut s_point, mut s_mean) = (0.0, 0.0);
                let mut light_point = [0.0; 8];
                let mut light_mean = [0.0; 8];
                near.retain(|&j| {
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
                    let (point, mean) = (point / wsum, mean / wsum);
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
                    };
                }
                let open = ((1.0 - s_point) / (1.0 - s_mean).max(1e-3)).min(MAX_OPEN);
                for b in 0..bands.min(8) {
                    let rest = (value[b] - light_mean[b]).max(0.0);
                    let total = (light_point[b] + rest * open).clamp(value[b] / MAX_CHANGE, value[b] * MAX_CHANGE);
                    far[b] = (total - light_point[b]).max(0.0) / (1.0 - s_point).max(MIN_OPEN);
                }
                VertexPass { far, near, buried }
            })
            .collect();
        // Step: the near elements whose direct light varies across them, cell by cell
        let mut is_near = vec![false; el.len()];
        for p in &per_vertex {
            for &j in &p.near {
                is_near[j as usize] = true;
            }
        }
        let near_elements: Vec<usize> = (0..el.len()).filter(|&j| is_near[j]).collect();
        let cells: Vec<Option<Vec<f64>>> = near_elements
            .par_iter()
            .map_init(Scratch::default, |scratch, &j| {
                cell_light(el, j, &reflected[j * bands..(j + 1) * bands], light, eps, scratch)
            })
            .collect();
        let mut cell_at = vec![u32::MAX; el.len()];
        let mut cell_values = Vec::new();
        for (&j, c) in near_elements.iter().zip(cells) {
            if let Some(c) = c {
                cell_at[j] = cell_values.len() as u32;
                cell_values.extend(c);
            }
        }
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
        LocalPass {
            bands,
            far,
            start,
            near,
            ends,
            reflected: reflected.to_vec(),
            cell_at,
            cell_values,
        }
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
            factors.extend(list.iter().map(|&j| (j, wv, phi)));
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

/// The values of element j's cells (CELLS² × bands, cell (a, b) at (a·CELLS + b)·bands): its
/// reflected light `r` with the reflected direct light at each cell's centre in place of the
/// element's mean, the mean kept (area-weighted, every value at least 0); `None` where the
/// cells' reflected direct light differs by less than [`VARIES`] of r (or j reflects nothing).
fn cell_light(
    el: &Elements,
    j: usize,
    r: &[f64],
    light: &DirectLight,
    eps: f64,
    scratch: &mut Scratch,
) -> Option<Vec<f64>> {
    let bands = el.bands;
    let rmax = r.iter().fold(0.0f64, |a, &b| a.max(b));
    if rmax <= 0.0 {
        return None;
    }
    let q = el.quad(j);
    let n = el.normal[j];
    let k = CELLS as f64;
    let mut direct = vec![0.0; CELLS * CELLS * bands];
    let mut area = [0.0; CELLS * CELLS];
    for a in 0..CELLS {
        for b in 0..CELLS {
            let (x, jac) = bilinear(&q, (a as f64 + 0.5) / k, (b as f64 + 0.5) / k);
            area[a * CELLS + b] = jac;
            let h = light.irradiance(x + n * eps, n, el.geometry[j], el.surface[j], scratch);
            for c in 0..bands {
                direct[(a * CELLS + b) * bands + c] = el.reflectance[j * bands + c] * h[c.min(2)];
            }
        }
    }
    let total: f64 = area.iter().sum();
    if total <= 0.0 {
        return None;
    }
    let mut out = vec![0.0; CELLS * CELLS * bands];
    let mut varies = false;
    for c in 0..bands {
        let mean = (0..CELLS * CELLS).map(|i| area[i] * direct[i * bands + c]).sum::<f64>() / total;
        for i in 0..CELLS * CELLS {
            let d = direct[i * bands + c] - mean;
            varies |= d.abs() > VARIES * rmax;
            out[i * bands + c] = (r[c] + d).max(0.0);
        }
    }
    varies.then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::{self, surface_emission, Solved};
    use crate::progress::Silent;
    use crate::render::{corner_weights, Lookup};
    use crate::scene;

    /// A floor meeting a wall, lit through a shelf that shadows the floor.
    const SCENE: &str = r#"
[camera]
eye = [0.5, 2, -1]
look_at = [0.5, 0, 0.5]
fov = 50
resolution = [8, 8]
[materials]
white = { reflectance = 0.7 }
light = { reflectance = 0, emission = 5 }
[[objects]]
type = "polygon"
material = "white"
vertices = [[0, 0, 0], [0, 0, 1], [1, 0, 1], [1, 0, 0]]
[[objects]]
type = "polygon"
material = "white"
vertices = [[0, 0, 0], [0, 1, 0], [0, 1, 1], [0, 0, 1]]
[[objects]]
type = "polygon"
material = "white"
vertices = [[0.4, 0.4, 0.4], [0.4, 0.4, 0.6], [0.6, 0.4, 0.6], [0.6, 0.4, 0.4]]
[[objects]]
type = "polygon"
material = "light"
vertices = [[0.3, 1, 0.3], [0.7, 1, 0.3], [0.7, 1, 0.7], [0.3, 1, 0.7]]
[meshing]
element_size = 0.1
[render]
mode = "direct"
"#;

    fn solved() -> (scene::Scene, Solved) {
        let s = scene::parse_str(SCENE, "local.toml", None).unwrap();
        let solved = pipeline::solve_scene(&s, &Silent).unwrap();
        (s, solved)
    }

    /// The pass of a solved scene, with its lookup and the direct light.
    fn pass(s: &scene::Scene, solved: &Solved) -> (LocalPass, DirectLight) {
        let el = &solved.elements;
        let display = solved.solution.display_radiosity(el);
        let h = solved.solution.indirect_irradiance(el, &solved.form_factors).unwrap();
        let reflected: Vec<f64> = display.iter().zip(&el.emission).map(|(b, e)| b - e).collect();
        let lookup = Lookup::new(el, &solved.surfaces, &display, &solved.form_factors.exposed);
        let light = DirectLight::new(&solved.surfaces, &surface_emission(s, &solved.surfaces));
        let pass = LocalPass::new(
            el,
            &h,
            &reflected,
            &solved.form_factors.exposed,
            (&lookup.bvh, &lookup.prim_element, &lookup.two_sided_surface),
            &light,
            solved.surfaces.diagonal,
        );
        (pass, light)
    }

    /// Along an edge two elements share, the value is the same from both (only the edge's two
    /// vertices count, each with its near elements): no seams, near light taken per point.
    #[test]
    fn the_pass_is_continuous_across_the_edges_of_elements() {
        let (s, solved) = solved();
        let el = &solved.elements;
        let (pass, _) = pass(&s, &solved);
        assert!(!pass.near.is_empty(), "the wall and the floor are near each other");
        let mut edges: std::collections::HashMap<(u32, u32), Vec<usize>> = Default::default();
        for e in 0..el.len() {
            let c = el.corners[e];
            let n = if el.is_triangle(e) { 3 } else { 4 };
            for k in 0..n {
                let (a, b) = (c[k], c[(k + 1) % n]);
                edges.entry((a.min(b), a.max(b))).or_default().push(e);
            }
        }
        let mut scratch = LocalScratch::default();
        let (mut checked, mut with_near) = (0, 0);
        for (&(a, b), es) in edges.iter().filter(|(_, es)| es.len() == 2) {
            let m = 0.5 * (el.vertices[a as usize] + el.vertices[b as usize]);
            let mut value = |e: usize| {
                let n = el.normal[e];
                let x = m + n * 1e-9;
                pass.irradiance(el, &pass.far, (e, x, n), &corner_weights(el, e, m), &mut scratch)
            };
            let (u, v) = (value(es[0]), value(es[1]));
            for c in 0..3 {
                assert!(
                    (u[c] - v[c]).abs() <= 1e-9 * u[c].abs().max(1e-12),
                    "edge {a}-{b}: {u:?} against {v:?}"
                );
            }
            checked += 1;
            let near = |v: u32| pass.start[v as usize + 1] > pass.start[v as usize];
            with_near += usize::from(near(a) || near(b));
        }
        assert!(
            checked > 100 && with_near > 20,
            "{checked} edges, {with_near} with near elements"
        );
    }

    /// A near element with a shadow's edge on it is taken cell by cell, and its cells keep the
    /// element's mean reflected light (area-weighted), their differences being those of the
    /// reflected direct light.
    #[test]
    fn the_cells_of_a_shadowed_element_keep_its_mean() {
        let (s, solved) = solved();
        let el = &solved.elements;
        let (pass, _) = pass(&s, &solved);
        let cut: Vec<usize> = (0..el.len()).filter(|&j| pass.cell_at[j] != u32::MAX).collect();
        assert!(
            !cut.is_empty(),
            "the shelf's shadow falls on floor elements near the wall"
        );
        let k = CELLS as f64;
        for &j in &cut {
            let q = el.quad(j);
            let values = &pass.cell_values[pass.cell_at[j] as usize..][..CELLS * CELLS];
            let (mut sum, mut area) = (0.0, 0.0);
            for a in 0..CELLS {
                for b in 0..CELLS {
                    let (_, jac) = bilinear(&q, (a as f64 + 0.5) / k, (b as f64 + 0.5) / k);
                    sum += jac * values[a * CELLS + b];
                    area += jac;
                }
            }
            let r = pass.reflected[j];
            if values.iter().all(|&v| v > 0.0) {
                assert!(
                    (sum / area - r).abs() <= 1e-9 * r,
                    "element {j}: mean {} against {r}",
                    sum / area
                );
            }
            let (lo, hi) = values
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
            assert!(hi - lo > VARIES * r, "element {j} is cut although its light is even");
        }
    }
}
