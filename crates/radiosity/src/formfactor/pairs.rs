//! One element pair's coupling by the pair methods: `analytic` (Gauss–Legendre over the smaller
//! element of the exact point-to-polygon factor, times the visible fraction of stratified rays),
//! `exact` (the double contour integral), `monte_carlo` and `differential`.

use super::occluders::segment_hits;
use super::{analytic, exact, Context};
use crate::geometry::burial::buried;
use crate::geometry::polygon::bilinear;
use crate::geometry::sampling::{gauss_legendre_unit, Rng};
use crate::scene::Visibility;
use analytic::LANES;
use glam::DVec3;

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
/// of tests/integration/viewfactor_enclosures.rs graded 12 is at most 1.7e-5 (plain 16: 5.1e-5).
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

impl Context<'_> {
    /// Whether some vertex of `poly` lies strictly in front of the plane through `o` with normal `n`.
    fn any_in_front(&self, poly: &[DVec3], o: DVec3, n: DVec3) -> bool {
        poly.iter().any(|p| (*p - o).dot(n) > self.eps)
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
    pub(super) fn pair(&self, i: usize, j: usize, exact_factor: bool) -> (f64, bool, u32) {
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
        if self.visibility == Visibility::Clip {
            if let Some(g) = self.clipped_coupling(i, j, r, s, unoccluded, exact_factor) {
                return (g, true, 0);
            }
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
    pub(super) fn monte_carlo_pair(&self, i: usize, j: usize) -> (f64, bool, u32) {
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

    pub(super) fn differential_pair(&self, i: usize, j: usize) -> (f64, bool, u32) {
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
