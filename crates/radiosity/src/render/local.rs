//! The local pass of the direct mode: the vertex values of the indirect irradiance, with the
//! light of each vertex's nearby elements taken at the vertex, and the rest of its light
//! reduced by the share of its view those elements cover.
//!
//! An element's indirect irradiance H_e = Σ_j R_j F̄_ej (R_j = B_j − E_j, F̄_ej the factor
//! averaged over e) is right on average, but the display needs point values, and the mean of
//! the elements around a vertex is not the value at it where nearby surfaces fill much of its
//! view: in a corner a wall covers half the view of the floor beside it, and hides the far
//! surfaces that the floor's elements see on average. So at every vertex v, with N the
//! elements within [`REACH`] diameters of v's own,
//!
//!   H(v) = Σ_{j ∈ N} R_j F(v → j) + (H̄ − Σ_{j ∈ N} R_j F̄_j) · (1 − S(v)) / (1 − S̄),
//!
//! where the bars are the means over the elements around v (weighted by exposed area) of the
//! element values and averaged factors, F(v → j) is the point factor in closed form (taken a
//! ten-thousandth of the way from v into each of its elements: on a wall's line the adjacent
//! wall is seen edge-on, a factor of zero that is not the limit), F̄ a 3 × 3 Gauss rule over
//! the element, and S = Σ_{j ∈ N} F the share of the view that N covers. The far light is
//! taken as even over the part of the view that N leaves open.
//!
//! Departures from the classic local pass (a gather with visibility at every shading point):
//! it corrects vertex values only, so between vertices the values are still interpolated; it
//! takes the elements of N as unoccluded from the vertex, and the far light as even over the
//! open part of the view. Guards: near elements that cover more than the whole view are scaled
//! back to it, the far light is scaled up at most [`MAX_OPEN`] times, no vertex value
//! changes by more than [`MAX_CHANGE`] either way, and a vertex with more than [`MAX_NEAR`]
//! nearby elements keeps the mean.

use crate::formfactor::analytic::point_to_polygon;
use crate::geometry::polygon::bilinear;
use crate::geometry::Bvh;
use crate::mesh::{vertex_values, Elements};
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

/// The vertex values (per vertex and band) of the indirect irradiance `h` (per element and
/// band), corrected at each vertex for its nearby elements as the module doc says; `reflected`
/// is R = B − E per element and band, `weight` each element's exposed fraction, `bvh` the
/// elements' triangles with `prim_element` the element of each.
pub fn local_vertex_values(
    el: &Elements,
    h: &[f64],
    reflected: &[f64],
    weight: &[f64],
    bvh: &Bvh,
    prim_element: &[u32],
) -> Vec<f64> {
    let bands = el.bands;
    let mut out = vertex_values(el, h, weight);
    let (at, around) = elements_around(el);
    let polygons: Vec<Vec<DVec3>> = (0..el.len()).map(|j| el.polygon(j)).collect();
    let hanging: std::collections::HashSet<u32> = el.hanging.iter().map(|h| h[0]).collect();
    // the factor from e, averaged over e, to element j
    let mean_factor = |e: usize, j: usize| {
        let (q, n) = (el.quad(e), el.normal[e]);
        let (mut f, mut w) = (0.0, 0.0);
        for &(s, ws) in &GAUSS {
            for &(t, wt) in &GAUSS {
                let (x, jac) = bilinear(&q, s, t);
                let k = ws * wt * jac;
                f += k * point_to_polygon(x, n, &polygons[j], el.normal[j]);
                w += k;
            }
        }
        if w > 0.0 {
            f / w
        } else {
            0.0
        }
    };
    out.par_chunks_mut(bands)
        .enumerate()
        .for_each_init(Vec::new, |prims, (v, value)| {
            if hanging.contains(&(v as u32)) {
                return;
            }
            let es = &around[at[v] as usize..at[v + 1] as usize];
            let ws: Vec<f64> = es.iter().map(|&e| el.area[e as usize] * weight[e as usize]).collect();
            let wsum: f64 = ws.iter().sum();
            if es.is_empty() || wsum <= 0.0 {
                return;
            }
            let x = el.vertices[v];
            let reach = REACH
                * es.iter()
                    .map(|&e| {
                        let q = el.quad(e as usize);
                        (q[0] - q[2]).length().max((q[1] - q[3]).length())
                    })
                    .fold(0.0, f64::max);
            let (lo, hi) = (x - DVec3::splat(reach), x + DVec3::splat(reach));
            let surface = el.surface[es[0] as usize];
            bvh.region_prims(&[surface], |a, b| a.cmple(hi).all() && b.cmpge(lo).all(), prims);
            let mut near: Vec<u32> = prims.iter().map(|&p| prim_element[p as usize]).collect();
            near.sort_unstable();
            near.dedup();
            if near.len() > MAX_NEAR {
                // a large element beside a detailed model: its vertex keeps the mean
                return;
            }
            // Step: the near elements' light and share of the view, at v and on average
            let (mut s_point, mut s_mean) = (0.0, 0.0);
            let mut light_point = [0.0; 8];
            let mut light_mean = [0.0; 8];
            for &j in &near {
                let j = j as usize;
                let (mut point, mut mean) = (0.0, 0.0);
                for (&e, &w) in es.iter().zip(&ws) {
                    let e = e as usize;
                    let inside = x + (el.centroid[e] - x) * 1e-4;
                    point += w * point_to_polygon(inside, el.normal[e], &polygons[j], el.normal[j]);
                    mean += w * mean_factor(e, j);
                }
                let (point, mean) = (point / wsum, mean / wsum);
                s_point += point;
                s_mean += mean;
                for b in 0..bands.min(8) {
                    light_point[b] += reflected[j * bands + b] * point;
                    light_mean[b] += reflected[j * bands + b] * mean;
                }
            }
            if near.is_empty() {
                return;
            }
            // Step: the far light, even over the part of the view the near elements leave open
            // (near elements that overlap as seen from v, layers or two models in one place, would
            // cover more than the whole view: their light and share are scaled back to it)
            for (share, light) in [(&mut s_point, &mut light_point), (&mut s_mean, &mut light_mean)] {
                if *share > 1.0 {
                    light.iter_mut().for_each(|l| *l /= *share);
                    *share = 1.0;
                }
            }
            let open = ((1.0 - s_point) / (1.0 - s_mean).max(1e-3)).min(MAX_OPEN);
            for b in 0..bands.min(8) {
                let far = (value[b] - light_mean[b]).max(0.0);
                let v = value[b];
                value[b] = (light_point[b] + far * open).clamp(v / MAX_CHANGE, v * MAX_CHANGE);
            }
        });
    // hanging vertices take the value the larger element interpolates there
    for &[hv, a, b] in &el.hanging {
        for k in 0..bands {
            out[hv as usize * bands + k] = 0.5 * (out[a as usize * bands + k] + out[b as usize * bands + k]);
        }
    }
    out
}
