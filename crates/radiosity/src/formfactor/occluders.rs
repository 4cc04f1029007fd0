//! Candidate occluders for small scenes: for each pair of polygons, the triangles that may
//! block a ray between them (not separated from the pair by an axis-aligned slab or a polygon
//! plane); per element pair, those whose bounding boxes overlap the pair's; and the segment test
//! against them.

use super::Context;
use crate::modeling::Surfaces;
use glam::DVec3;
use rayon::prelude::*;

/// For every pair of polygons, the triangles that may block a ray between them.
pub(super) fn geometry_pair_candidates(
    surfaces: &Surfaces,
    tris: &[[DVec3; 3]],
    tri_tag: &[u32],
    eps: f64,
) -> Vec<Vec<u32>> {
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
pub(super) fn may_block(t: &[DVec3; 3], a: &[DVec3], na: DVec3, b: &[DVec3], nb: DVec3, eps: f64) -> bool {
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

/// Möller–Trumbore segment test for the candidate lists (t in (t0, t1), any side).
#[inline]
pub(super) fn segment_hits(tri: &[DVec3; 3], o: DVec3, d: DVec3, t0: f64, t1: f64) -> bool {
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
    /// Candidate occluders of the element pair (i, j): the triangles of the polygon pair's list
    /// whose bounding boxes overlap the pair's. `false` means "no lists: use the BVH".
    pub(super) fn pair_candidates(&self, i: usize, j: usize, out: &mut Vec<u32>) -> bool {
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
}
