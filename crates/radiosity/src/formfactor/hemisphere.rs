//! Hemisphere ray casting: one row F_ij of a receiving point by Monte Carlo over the
//! Nusselt analog.
//!
//! # Sources
//!
//! * Nusselt, "Graphische Bestimmung des Winkelverhältnisses bei der Wärmestrahlung", *VDI
//!   Zeitschrift* 72, 1928: the factor from a differential area to a surface is the fraction of
//!   the unit disc covered by the surface's projection onto the hemisphere and then onto the
//!   tangent plane. Sampling that disc uniformly is sampling directions with density cos θ / π
//!   (Malley's method; Malley, "A shading method for computer generated images", M.Sc. thesis,
//!   University of Utah, 1988), so each ray carries the same weight 1/N and F_ij is the
//!   fraction of rays whose first hit is polygon j.
//! * Stratification: a jittered grid on the unit square (Cook, "Stochastic sampling in computer
//!   graphics", *ACM Transactions on Graphics* 5(1), 1986), mapped to the disc by the polar map
//!   (r = √u₁, φ = 2π u₂).
//!
//! # Departures
//!
//! * The grid is the largest square g × g with g² ≤ N; the N − g² remaining rays are uniform
//!   (so every N is unbiased and each ray still weighs exactly 1/N).
//! * A ray that first meets the back of a polygon stops there and counts for nothing
//!   (one-sided surfaces); a ray that escapes counts for nothing.
//! * The per-id counts are kept as integers in a sorted list (binary search per hit), so the
//!   result does not depend on the order of the hits and `out` holds only the ids hit.

use crate::geometry::polygon::plane_basis;
use crate::geometry::sampling::{sample_cosine_hemisphere, Rng};
use crate::geometry::Bvh;
use glam::DVec3;

/// Form factors from the differential area at `eye` with normal `normal` to the polygons of
/// `bvh`, by `rays` cosine-weighted rays (stratified; see the module notes) drawn from `rng`.
///
/// Each ray starts at `eye`, ignores the triangles tagged in `ignore_tags` and hits nothing
/// closer than `t_min` (along the unit direction). A ray whose first hit is the front of
/// triangle `prim` with `prim_to_id(prim) == Some(id)` adds 1/rays to `id`. `out` is cleared and
/// receives `(id, F)` sorted by id, one entry per id hit.
#[allow(clippy::too_many_arguments)]
pub fn hemisphere_row(
    bvh: &Bvh,
    prim_to_id: &dyn Fn(u32) -> Option<u32>,
    eye: DVec3,
    normal: DVec3,
    rays: usize,
    rng: &mut Rng,
    ignore_tags: &[u32],
    t_min: f64,
    out: &mut Vec<(u32, f64)>,
) {
    hemisphere_row_two_sided(
        bvh,
        prim_to_id,
        &|_, _| None,
        eye,
        normal,
        rays,
        rng,
        ignore_tags,
        t_min,
        out,
    )
}

/// [`hemisphere_row`] where a ray that first meets the back of triangle `prim` at `point` counts
/// for `back_to_id(prim, point)`: the other side of a two-sided polygon, which lies in the same
/// plane (a ray would otherwise stop at whichever of the two coincident sides it met first).
#[allow(clippy::too_many_arguments)]
pub fn hemisphere_row_two_sided(
    bvh: &Bvh,
    prim_to_id: &dyn Fn(u32) -> Option<u32>,
    back_to_id: &dyn Fn(u32, DVec3) -> Option<u32>,
    eye: DVec3,
    normal: DVec3,
    rays: usize,
    rng: &mut Rng,
    ignore_tags: &[u32],
    t_min: f64,
    out: &mut Vec<(u32, f64)>,
) {
    out.clear();
    if rays == 0 {
        return;
    }
    let n = normal.normalize();
    let (u, v) = plane_basis(n);
    let mut g = (rays as f64).sqrt() as usize;
    while g * g > rays {
        g -= 1;
    }
    while (g + 1) * (g + 1) <= rays {
        g += 1;
    }
    let inv_g = 1.0 / g as f64;
    for k in 0..rays {
        // Step 1: the sample on the unit square: a jittered grid cell, or uniform beyond it.
        let (s1, s2) = if k < g * g {
            (
                ((k % g) as f64 + rng.next_f64()) * inv_g,
                ((k / g) as f64 + rng.next_f64()) * inv_g,
            )
        } else {
            (rng.next_f64(), rng.next_f64())
        };
        let l = sample_cosine_hemisphere(s1, s2);
        let dir = u * l.x + v * l.y + n * l.z;
        // Step 2: the first hit; count it when it is the front of a polygon with an id.
        let Some(hit) = bvh.closest_hit(eye, dir, t_min, f64::INFINITY, ignore_tags) else {
            continue;
        };
        let id = if hit.front {
            prim_to_id(hit.prim)
        } else {
            back_to_id(hit.prim, eye + dir * hit.t)
        };
        let Some(id) = id else {
            continue;
        };
        match out.binary_search_by_key(&id, |e| e.0) {
            Ok(i) => out[i].1 += 1.0,
            Err(i) => out.insert(i, (id, 1.0)),
        }
    }
    // Step 3: counts to fractions.
    let inv = 1.0 / rays as f64;
    for e in out.iter_mut() {
        e.1 *= inv;
    }
}
