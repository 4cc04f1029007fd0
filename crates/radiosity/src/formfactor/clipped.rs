//! Exact visibility for the pair methods (`visibility = "clip"`): A_r F_rs as the integral over
//! the receiver r of the factor from each of its points to the part of the source s that the
//! point sees ([`PlanarSource::clipped_factor`]). No rays, so no sampling error.
//!
//! Sources: the visible part of a polygon from a point, Nishita & Nakamae 1985; integrating it
//! over the receiver, as View3D does for obstructed pairs (Walton 2002, NISTIR 6925); the
//! degree-5 seven-point triangle rule of Dunavant 1985 ("High degree efficient symmetrical
//! Gaussian quadrature rules for the triangle").
//!
//! Per element pair that something may block:
//! 1. the occluders: the pair's candidate list (small scenes), else the triangles of the BVH that
//!    may meet the convex hull of the pair (the tree walked inside the shaft between the two
//!    boxes, Haines & Wallace 1991, then each triangle tested); the triangles of one convex body (a box, however
//!    finely cut: [`super::bodies`]) count as one occluder, and beyond [`MAX_OCCLUDERS`] the
//!    pair uses rays;
//! 2. the receiver split along the lines where occluders meet its plane inside it (a partition
//!    standing on the floor, the foot of a box): across such a line the source is seen through
//!    different gaps, a jump that no quadrature resolves, while within each piece the integrand
//!    is continuous; and along the line where the source itself crosses it (the floor under a
//!    partition's side, which only one half of the floor faces), where the point-to-polygon
//!    factor has a kink that Gauss–Legendre over the whole receiver resolves only to about 1e-3;
//! 3. each piece fanned into triangles, integrated by the seven-point rule with global adaptive
//!    subdivision: the triangle of largest error is split into its four midpoint children until
//!    the errors sum to at most 1e-3 / q³ of the unoccluded coupling (q the `quadrature`
//!    accuracy; of [`ABSOLUTE_FLOOR`] times the receiver's area where the pair's factor is
//!    smaller), or [`MAX_POINTS`] points have been evaluated. A first triangle's error is the
//!    difference between its seven-point estimate and the one-point rule at its centre (one of
//!    the seven: no extra evaluation, and pessimistic: O(h²) where the rule's error is O(h⁶));
//!    four children share the difference between their sum and their parent's estimate, the
//!    error of the coarser level, which bounds theirs, in proportion to their own centre-rule
//!    differences (so the share stays where the integrand bends). On the furnished 442-facet
//!    room this took the mean points per pair from 1,380 to 450, and the pairs that stop at
//!    [`MAX_POINTS`] from 18% to 2.5%;
//! 4. at each point the occluders that the pyramid over the source does not leave outside (a
//!    body by its bounding box), and the factor of what they leave of the source: a body that
//!    the point is outside of by its convex shadow, any other by its triangles among the pair's
//!    occluders.
//!
//! Invariants: deterministic (no randomness, the same for any thread count); between zero and
//! the smaller area; zero when every point's view is blocked; where nothing blocks the pair, the
//! exact method's contour integral is kept as it is.
//!
//! Departures: receivers partly buried inside a closed object (a floor under a block) use rays
//! (their buried mask lives on the element's parameter square); a receiver is split into at most
//! [`MAX_PIECES`] pieces.

use super::bodies::{Body, NO_BODY};
use super::occluders::may_block;
use super::visible::{clip3, ClipScratch, PlanarSource};
use super::Context;
use crate::geometry::shaft::Shaft;
use glam::DVec3;
use std::collections::BinaryHeap;

/// The most occluders a pair is clipped by when they come from the BVH (no candidate lists):
/// beyond, the pair's visibility is sampled by rays (a furnished room's floor under a table:
/// each point clips by every triangle, so the cost of a pair grows with them).
pub const MAX_OCCLUDERS: usize = 64;
/// The most pieces a receiver is split into along the lines where occluders touch it.
pub const MAX_PIECES: usize = 64;
/// The most points one pair's integration evaluates (it stops refining there).
pub const MAX_POINTS: usize = 4096;
/// The factor below which a pair's integration tolerance is absolute (see `clipped_coupling`).
pub const ABSOLUTE_FLOOR: f64 = 0.01;

/// Dunavant's degree-5 rule: barycentric coordinates and weights (summing to 1).
const RULE: [([f64; 3], f64); 7] = {
    const A1: f64 = 0.059_715_871_789_770;
    const B1: f64 = 0.470_142_064_105_115;
    const W1: f64 = 0.132_394_152_788_506;
    const A2: f64 = 0.797_426_985_353_087;
    const B2: f64 = 0.101_286_507_323_456;
    const W2: f64 = 0.125_939_180_544_827;
    const C: f64 = 1.0 / 3.0;
    [
        ([C, C, C], 0.225),
        ([A1, B1, B1], W1),
        ([B1, A1, B1], W1),
        ([B1, B1, A1], W1),
        ([A2, B2, B2], W2),
        ([B2, A2, B2], W2),
        ([B2, B2, A2], W2),
    ]
};

/// The factor from points of the receiver to the visible part of the source.
struct Integrand<'a> {
    src: PlanarSource,
    normal: DVec3,
    /// The pair's occluders: triangles of no convex body, and convex bodies with their
    /// triangles among the pair's occluders.
    loose: &'a [[DVec3; 3]],
    bodies: &'a [(u32, Vec<[DVec3; 3]>)],
    /// The scene's convex bodies.
    all_bodies: &'a [Body],
    local: Vec<[DVec3; 3]>,
    local_bodies: Vec<u32>,
    sides: Vec<(DVec3, f64)>,
    scratch: ClipScratch,
    /// Points evaluated so far.
    points: usize,
}

impl Integrand<'_> {
    /// The visible factor at x.
    fn at(&mut self, x: DVec3) -> f64 {
        let (src, n) = (&self.src, self.normal);
        let Some((sx, whole)) = src.seen_from(x, n) else {
            return 0.0;
        };
        let (lo, hi) = (src.lo.min(x), src.hi.max(x));
        let tol = 1e-12 * (hi - lo).length();
        src.side_planes(x, &mut self.sides);
        self.local.clear();
        self.local_bodies.clear();
        let sides = &self.sides;
        let keep = self
            .loose
            .iter()
            .filter(|t| src.triangle_may_shadow(t, x, n, sides, tol));
        self.local.extend(keep);
        // a body that x is outside casts one convex shadow, else its triangles do
        for (b, tris) in self.bodies {
            let body = &self.all_bodies[*b as usize];
            if !src.box_may_shadow(body.lo, body.hi, lo, hi, x, n, sides, tol) {
                continue;
            }
            if body.outside(x) {
                self.local_bodies.push(*b);
            } else {
                let keep = tris.iter().filter(|t| src.triangle_may_shadow(t, x, n, sides, tol));
                self.local.extend(keep);
            }
        }
        if self.local.is_empty() && self.local_bodies.is_empty() {
            return whole;
        }
        let all = self.all_bodies;
        let bodies = self.local_bodies.iter().map(|&b| all[b as usize].shape());
        src.clipped_factor_with(x, n, sx, whole, tol, &self.local, bodies, &mut self.scratch)
    }

    /// Triangle t of (signed) area `area` as a region of the adaptive integration: its
    /// integral by the seven-point rule, and as its error the difference from the one-point
    /// rule at its centre (the rule's first point: no extra evaluation).
    fn region(&mut self, t: [DVec3; 3], area: f64) -> Region {
        self.points += RULE.len();
        let (mut sum, mut centre) = (0.0, 0.0);
        for (k, (b, w)) in RULE.into_iter().enumerate() {
            let v = self.at(t[0] * b[0] + t[1] * b[1] + t[2] * b[2]);
            if k == 0 {
                centre = v;
            }
            sum += w * v;
        }
        let fine = sum * area;
        Region {
            err: (fine - centre * area).abs(),
            fine,
            t,
            area,
        }
    }

    /// The integral over the triangles (each with its signed area) by global adaptive
    /// subdivision: the region of largest error is split at its edges' midpoints into four
    /// until the errors sum to at most `tol`, or [`MAX_POINTS`] points have been evaluated.
    /// A split's four children share as their error the difference between their sum and
    /// their parent's integral (the error of the coarser level, which bounds theirs), in
    /// proportion to their own centre-rule differences.
    fn integrate(&mut self, tris: &[([DVec3; 3], f64)], tol: f64) -> f64 {
        let mut heap = BinaryHeap::new();
        let mut err = 0.0;
        for &(t, area) in tris {
            let r = self.region(t, area);
            err += r.err;
            heap.push(r);
        }
        while err > tol && self.points < MAX_POINTS {
            let Some(worst) = heap.pop() else { break };
            err -= worst.err;
            let t = worst.t;
            let (m01, m12, m20) = ((t[0] + t[1]) * 0.5, (t[1] + t[2]) * 0.5, (t[2] + t[0]) * 0.5);
            let kids = [[t[0], m01, m20], [m01, t[1], m12], [m20, m12, t[2]], [m01, m12, m20]]
                .map(|kid| self.region(kid, 0.25 * worst.area));
            let family = (worst.fine - kids.iter().map(|r| r.fine).sum::<f64>()).abs();
            let shares: f64 = kids.iter().map(|r| r.err).sum();
            for mut r in kids {
                r.err = if shares > 0.0 {
                    family * (r.err / shares)
                } else {
                    0.25 * family
                };
                err += r.err;
                heap.push(r);
            }
        }
        heap.iter().map(|r| r.fine).sum()
    }
}

/// A triangle of the adaptive integration, ordered by its error.
struct Region {
    err: f64,
    /// Its integral by the seven-point rule.
    fine: f64,
    t: [DVec3; 3],
    /// Its signed area.
    area: f64,
}

impl PartialEq for Region {
    fn eq(&self, other: &Self) -> bool {
        self.err.total_cmp(&other.err).is_eq()
    }
}

impl Eq for Region {}

impl PartialOrd for Region {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Region {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.err.total_cmp(&other.err)
    }
}

impl Context<'_> {
    /// A_r F_rs of the pair (i, j) with exact visibility (r the receiver, s the source), given
    /// its unoccluded coupling (`exact_unoccluded`: by the contour integral, so exact where
    /// nothing blocks); `None` where the pair's visibility is left to rays (a partly buried
    /// receiver, too many occluders, a degenerate source).
    pub(super) fn clipped_coupling(
        &self,
        i: usize,
        j: usize,
        r: usize,
        s: usize,
        unoccluded: f64,
        exact_unoccluded: bool,
    ) -> Option<f64> {
        if self.masks[r].is_some() {
            return None;
        }
        let el = self.el;
        // Step: the occluders: triangles, and the convex bodies among them (each counted once)
        let mut occluders: Vec<[DVec3; 3]> = Vec::new();
        let mut loose: Vec<[DVec3; 3]> = Vec::new();
        let mut bodies: Vec<(u32, Vec<[DVec3; 3]>)> = Vec::new();
        let of_body = &self.bodies.of_triangle;
        let mut add = |t: u32| {
            occluders.push(self.tris[t as usize]);
            match of_body.get(t as usize).copied().unwrap_or(NO_BODY) {
                NO_BODY => loose.push(self.tris[t as usize]),
                b => match bodies.iter().position(|&(c, _)| c == b) {
                    Some(k) => bodies[k].1.push(self.tris[t as usize]),
                    None => bodies.push((b, vec![self.tris[t as usize]])),
                },
            }
            loose.len() + bodies.len() > MAX_OCCLUDERS
        };
        let mut cands = Vec::new();
        if self.pair_candidates(i, j, &mut cands) {
            for &t in &cands {
                add(t);
            }
        } else {
            let (pr, ps) = (&self.polys[r][..], &self.polys[s][..]);
            let (nr, ns) = (el.normal[r], el.normal[s]);
            // the shaft between the two boxes prunes the tree's nodes (Haines & Wallace), the
            // finer test each triangle
            let shaft = Shaft::between((self.lo[r], self.hi[r]), (self.lo[s], self.hi[s]), self.eps);
            let few = self.bvh.region_prims_until(
                &[el.geometry[r], el.geometry[s]],
                |bl, bh| shaft.may_meet_box(bl, bh),
                |t| shaft.may_meet_triangle(t) && may_block(t, pr, nr, ps, ns, self.eps),
                &mut add,
            );
            if !few {
                return None;
            }
        }
        let occluders = &occluders[..];
        if exact_unoccluded && occluders.is_empty() {
            return Some(unoccluded);
        }
        // Step: the receiver split where occluders, or the source itself, cross it; where only
        // the source is cut, the roles swap (A_r F_rs = A_s F_sr)
        let mut pieces = self.split(r, s, occluders);
        let (r, s) = if pieces.len() == 1 && self.masks[s].is_none() {
            let other = self.split(s, r, occluders);
            if other.len() > 1 {
                pieces = other;
                (s, r)
            } else {
                (r, s)
            }
        } else {
            (r, s)
        };
        // pairs that nothing blocks and nothing cuts keep their quadrature, unless they touch
        // (a graded singularity along the receiver's edge)
        let close = (el.centroid[r] - el.centroid[s]).length() - self.radius[s] < 0.1 * self.diam[r];
        if occluders.is_empty() && pieces.len() == 1 && !close {
            return Some(unoccluded);
        }
        let ps = &self.polys[s];
        let nr = el.normal[r];
        let src = PlanarSource::new(ps.clone(), el.normal[s])?;
        let mut tris = Vec::new();
        for p in &pieces {
            for k in 1..p.len().saturating_sub(1) {
                let t = [p[0], p[k], p[k + 1]];
                let area = 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).dot(nr);
                tris.push((t, area));
            }
        }
        let total: f64 = tris.iter().map(|(_, a)| a).sum();
        if total.abs() <= 0.0 {
            return Some(0.0);
        }
        // Step: each triangle integrated adaptively, to 1e-3 / q³ of the unoccluded coupling, or
        // of a hundredth of the receiver's area where the pair's factor is smaller (an error of
        // 3.7e-7 in the factor at q = 3: small pairs need no relative accuracy to sum to 1e-4)
        let q3 = self.quadrature * self.quadrature * self.quadrature;
        let tol = 1e-3 / q3 * unoccluded.max(ABSOLUTE_FLOOR * el.area[r]);
        let mut f = Integrand {
            src,
            normal: nr,
            loose: &loose,
            bodies: &bodies,
            all_bodies: &self.bodies.bodies,
            local: Vec::new(),
            local_bodies: Vec::new(),
            sides: Vec::new(),
            scratch: ClipScratch::default(),
            points: 0,
        };
        let sum = f.integrate(&tris, tol);
        let g = (sum * total.signum()) * self.exposed[r];
        Some(g.clamp(0.0, el.area[r].min(el.area[s])))
    }

    /// Polygon r split along the lines where the occluders meet its plane and where the plane
    /// of polygon s crosses it.
    fn split(&self, r: usize, s: usize, occluders: &[[DVec3; 3]]) -> Vec<Vec<DVec3>> {
        let (pr, nr) = (&self.polys[r], self.el.normal[r]);
        let (o, eps) = (pr[0], self.eps);
        let cuts = occluders
            .iter()
            .filter_map(|t| triangle_cut(t, o, nr, eps))
            .chain(plane_cut(o, nr, self.polys[s][0], self.el.normal[s]));
        split_receiver(pr, nr, cuts, eps)
    }
}

/// A cut of a receiver: the line through `p` along the unit vector `e`, over the parameters
/// [t0, t1] (a segment, or the whole line).
struct Cut {
    p: DVec3,
    e: DVec3,
    t0: f64,
    t1: f64,
}

/// Where triangle t meets the plane through o with normal n (`tol`: the distance below which a
/// point counts as on the plane): the segment, if the triangle reaches above the plane there.
fn triangle_cut(t: &[DVec3; 3], o: DVec3, n: DVec3, tol: f64) -> Option<Cut> {
    let h = t.map(|y| (y - o).dot(n));
    // wholly on or behind the plane (no light passes there), or wholly above it
    if h.iter().all(|&v| v <= tol) || h.iter().all(|&v| v > tol) {
        return None;
    }
    let mut pts = [DVec3::ZERO; 6];
    let mut m = 0;
    for k in 0..3 {
        let (a, b) = (k, (k + 1) % 3);
        if h[a].abs() <= tol {
            pts[m] = t[a];
            m += 1;
        }
        if (h[a] > tol && h[b] < -tol) || (h[a] < -tol && h[b] > tol) {
            pts[m] = t[a] + (t[b] - t[a]) * (h[a] / (h[a] - h[b]));
            m += 1;
        }
    }
    let mut best = (0.0, DVec3::ZERO, DVec3::ZERO);
    for a in 0..m {
        for b in a + 1..m {
            let d = (pts[a] - pts[b]).length_squared();
            if d > best.0 {
                best = (d, pts[a], pts[b]);
            }
        }
    }
    let (len2, p, q) = best;
    (len2 > tol * tol).then(|| Cut {
        p,
        e: (q - p) / len2.sqrt(),
        t0: 0.0,
        t1: len2.sqrt(),
    })
}

/// The line where the plane (o2, n2) meets the plane (o1, n1), if they are not parallel.
fn plane_cut(o1: DVec3, n1: DVec3, o2: DVec3, n2: DVec3) -> Option<Cut> {
    let e = n2.cross(n1);
    let len2 = e.length_squared();
    if len2 <= 1e-18 {
        return None;
    }
    let (d1, d2, c) = (n1.dot(o1), n2.dot(o2), n1.dot(n2));
    let den = n1.length_squared() * n2.length_squared() - c * c;
    let p = (n1 * (d1 * n2.length_squared() - d2 * c) + n2 * (d2 * n1.length_squared() - d1 * c)) / den;
    Some(Cut {
        p,
        e: e / len2.sqrt(),
        t0: f64::NEG_INFINITY,
        t1: f64::INFINITY,
    })
}

/// The receiver polygon (normal n) split along the cuts that cross it; `tol` is the distance
/// below which a point counts as on a line.
fn split_receiver(poly: &[DVec3], n: DVec3, cuts: impl Iterator<Item = Cut>, tol: f64) -> Vec<Vec<DVec3>> {
    let mut pieces = vec![poly.to_vec()];
    let mut scratch = Vec::new();
    for cut in cuts {
        if pieces.len() >= MAX_PIECES {
            break;
        }
        let side_n = cut.e.cross(n).normalize_or_zero();
        if side_n == DVec3::ZERO {
            continue;
        }
        let side = |y: DVec3| (y - cut.p).dot(side_n);
        // split each piece that the cut (not only its line) crosses
        let mut next = Vec::with_capacity(pieces.len() + 1);
        for piece in pieces {
            if next.len() + 1 >= MAX_PIECES || !chord_meets(&piece, &cut, &side, tol) {
                next.push(piece);
                continue;
            }
            let mut a = piece.clone();
            clip3(&mut a, &mut scratch, side);
            let mut b = piece;
            clip3(&mut b, &mut scratch, |y| -side(y));
            next.extend([a, b].into_iter().filter(|q| q.len() >= 3));
        }
        pieces = next;
    }
    pieces
}

/// Whether the cut's line cuts the piece strictly and its chord there overlaps the cut.
fn chord_meets(piece: &[DVec3], cut: &Cut, side: &impl Fn(DVec3) -> f64, tol: f64) -> bool {
    let m = piece.len();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut pos, mut neg) = (false, false);
    for k in 0..m {
        let (a, b) = (piece[k], piece[(k + 1) % m]);
        let (sa, sb) = (side(a), side(b));
        pos |= sa > tol;
        neg |= sa < -tol;
        if (sa > 0.0) != (sb > 0.0) && sa != sb {
            let y = a + (b - a) * (sa / (sa - sb));
            let t = (y - cut.p).dot(cut.e);
            lo = lo.min(t);
            hi = hi.max(t);
        }
    }
    pos && neg && hi > cut.t0 + tol && lo < cut.t1 - tol
}
