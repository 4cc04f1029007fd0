//! Refinement of the pairs with a cluster at one end or both (see cluster.rs for how light
//! crosses their links).
//!
//! The oracle bounds the light a link could carry: from a source S of exposed area A_S and
//! mean radiosity B_S, no point farther than d from S's bounding sphere receives more than
//! B_S A_S / (π d²), since every element's kernel B_j A_j cos cos / (π r²) is at most
//! B_j A_j / (π d²). The error of a link is that bound times the receiver's largest reflectance,
//! measured against the receiver's radiosity as for patches (floored at a tenth of the scene's
//! mean); a pair whose error is above the threshold, or whose bounding spheres meet, is split at
//! the end with the larger sphere. A pair of a cluster with itself becomes the pairs of its two
//! children (each with itself, and the two together).
//!
//! Visibility is the kernel-weighted fraction of unblocked rays between points drawn on the
//! two ends (on a cluster: a root drawn in proportion to its exposed area, then a point on it).
//! A pair whose rays are all blocked, also on a second look, is dropped only if its light were
//! it wholly visible is at most [`HIDDEN_SHARE`] × N times the threshold, N being the rays of
//! the second look: a pair of visible fraction v escapes N rays with probability (1 − v)^N,
//! so the light lost on average, v (1 − v)^N times its bound, is at most 1 / (e N) of the bound,
//! under a 64th of the threshold (oracle.rs, shared with patch pairs). A pair that may carry more is split instead, so two rooms that share a
//! wall are examined part by part and two rooms far apart are dropped whole. The test comes
//! before the split too: a pair the oracle splits whose light is within that bound is looked
//! at first, and dropped with all the pairs of its parts when hidden (its rays stop at the
//! first unblocked one, so a visible pair costs a ray or a few).
//!
//! Rays per pair (r per side for patch pairs, `visibility_rays` = r²): a link the oracle
//! would split if it were partly hidden gets (2r)², stopped as soon as one ray is blocked and
//! one is not (the pair is then split, as all its rays would have decided); the others need the
//! fraction only for the light they carry, and get r², and (2r)² on the second look (as
//! between patches, oracle.rs: their light is at most a quarter of the threshold, so what a
//! hidden verdict loses on average is under 1/(4e·N) of the threshold after N rays). On the
//! FlightHelmet in a room (94,747 roots) these took the first pass from 476 M rays and 52 M
//! pairs examined to 244 M and 29 M (docs/performance.md).

use super::cluster::{cone_faces_away, Cluster};
use super::links::EndFactors;
use super::oracle::{Decision, HIDDEN_SHARE, PARTIAL_BOOST, RELOOK};
use super::refiner::Refiner;
use super::tree::{Node, Points};
use super::visibility::Few;
use crate::geometry::sampling::Rng;
use glam::DVec3;
use std::sync::atomic::Ordering;

/// Rays per side of a cluster pair's first look, as a multiple of a patch pair's.
const CLUSTER_RAYS: usize = 2;

/// When a pair's visibility rays may stop before all are cast. The rays after the stop only add
/// to both of the fraction's sums, so the fraction so far settles the question asked: `Seen`,
/// whether the pair is seen at all (the fraction is then above 0, as all the rays' would be);
/// `Partial`, whether it is partly hidden (strictly between 0 and 1, likewise).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Stop {
    Never,
    Seen,
    Partial,
}

impl Refiner<'_> {
    /// Whether node `n` is a cluster.
    #[inline]
    pub(super) fn is_cluster(&self, n: u32) -> bool {
        self.tree.clusters.is_cluster(n)
    }

    /// The bounding sphere of node `n`: centre and radius.
    pub(super) fn sphere(&self, n: u32) -> (DVec3, f64) {
        if self.is_cluster(n) {
            let c = self.tree.clusters.of(n);
            return (0.5 * (c.lo + c.hi), 0.5 * (c.hi - c.lo).length());
        }
        let node = &self.tree.nodes[n as usize];
        let r = node
            .polygon()
            .iter()
            .map(|v| (*v - node.centroid).length())
            .fold(0.0, f64::max);
        (node.centroid, r)
    }

    /// The largest reflectance of node `n` (over its roots and bands).
    fn rho_of(&self, n: u32) -> f64 {
        if self.is_cluster(n) {
            self.tree.clusters.of(n).rho_max
        } else {
            self.rho_max[self.tree.nodes[n as usize].root as usize]
        }
    }

    /// The exposed area of node `n`.
    fn exposed_area_of(&self, n: u32) -> f64 {
        self.tree.nodes[n as usize].area * self.tree.exposed[n as usize]
    }

    /// Whether node `n` can be split (a cluster always can).
    fn splittable(&self, n: u32) -> bool {
        self.is_cluster(n) || self.can_split(&self.tree.nodes[n as usize])
    }

    /// The errors of a link between p and q at each end (relative to the receiver's radiosity),
    /// and the distance between their bounding spheres; `None` when the spheres meet.
    pub(super) fn cluster_errors(&self, pi: u32, qi: u32) -> Option<(f64, f64)> {
        let ((cp, rp), (cq, rq)) = (self.sphere(pi), self.sphere(qi));
        let d = (cp - cq).length() - rp - rq;
        if d <= 0.0 {
            return None;
        }
        let reach = std::f64::consts::PI * d * d;
        let at_p = self.rho_of(pi) * self.bmax(qi) * self.exposed_area_of(qi) / reach;
        let at_q = self.rho_of(qi) * self.bmax(pi) * self.exposed_area_of(pi) / reach;
        Some((at_p / self.scale(pi), at_q / self.scale(qi)))
    }

    /// The end of (p, q) to split: the one with the larger bounding sphere, if it can be split.
    fn larger_end(&self, pi: u32, qi: u32) -> Option<u32> {
        let (rp, rq) = (self.sphere(pi).1, self.sphere(qi).1);
        let (a, b) = if rp >= rq { (pi, qi) } else { (qi, pi) };
        if self.splittable(a) {
            Some(a)
        } else if self.splittable(b) {
            Some(b)
        } else {
            None
        }
    }

    /// Whether a patch faces away from every point of a cluster's bounds (then no light passes).
    fn faces_away(&self, patch: u32, cluster: &Cluster) -> bool {
        let n = &self.tree.nodes[patch as usize];
        let eps = 1e-9 * (n.size + (cluster.hi - cluster.lo).length());
        (0..8).all(|k| {
            let v = DVec3::new(
                if k & 1 == 0 { cluster.lo.x } else { cluster.hi.x },
                if k & 2 == 0 { cluster.lo.y } else { cluster.hi.y },
                if k & 4 == 0 { cluster.lo.z } else { cluster.hi.z },
            );
            (v - n.centroid).dot(n.normal) <= eps
        })
    }

    /// What to do with a pair that has a cluster at one end or both.
    pub(super) fn decide_cluster(&self, pi: u32, qi: u32, clear: bool) -> (Decision, EndFactors, Few) {
        let none = |d| (d, EndFactors::default(), Few::NONE);
        if pi == qi {
            return none(Decision::SplitSelf(pi));
        }
        // Step: an end that faces away from the other exchanges nothing with it (a patch by its
        // plane, a cluster by the cone of its normals)
        for (a, b) in [(pi, qi), (qi, pi)] {
            if !self.is_cluster(a) && self.is_cluster(b) && self.faces_away(a, self.tree.clusters.of(b)) {
                return none(Decision::Drop);
            }
            if self.is_cluster(a) {
                let ((ca, ra), (cb, rb)) = (self.sphere(a), self.sphere(b));
                if cone_faces_away(self.tree.clusters.of(a).cone, ca, ra, cb, rb) {
                    return none(Decision::Drop);
                }
            }
        }
        // Step: the oracle, unoccluded
        let error = match self.cluster_errors(pi, qi) {
            Some((ep, eq)) => ep.max(eq),
            None => f64::INFINITY,
        };
        let split = self.larger_end(pi, qi);
        let g = CLUSTER_RAYS * self.rays;
        let again = (2 * g).max(RELOOK);
        // what a wholly hidden pair may carry, were it visible, to be dropped (see the module doc)
        let bounded = error <= HIDDEN_SHARE * (again * again) as f64 * self.threshold;
        if error > self.threshold {
            if let Some(n) = split {
                // a pair to split whose light is bounded is first looked at: wholly hidden, it
                // is dropped with all the pairs of its parts (rays stop at the first unblocked one)
                if !clear
                    && bounded
                    && self.cluster_visibility(pi, qi, g, Stop::Seen) <= 0.0
                    && self.cluster_visibility(pi, qi, again, Stop::Seen) <= 0.0
                {
                    return none(Decision::Drop);
                }
                return none(Decision::Split(n, clear));
            }
        }
        // Step: its visible fraction, with a second look before it is given up. A pair that is
        // split if partly visible needs only to be told partly visible: its rays stop at the
        // first blocked and the first unblocked one (the same decision as all its rays give).
        // The others need the fraction only for the light they carry: half the rays per side
        // keep its noise under an eighth of the threshold, as between patches (oracle.rs), and
        // their second look needs no more rays than the first look of the others
        let settle = error * PARTIAL_BOOST > self.threshold && split.is_some();
        let (first, again) = if settle { (g, again) } else { (g.div_ceil(2), g) };
        let vis = if clear {
            1.0
        } else {
            let stop = if settle { Stop::Partial } else { Stop::Never };
            let v = self.cluster_visibility(pi, qi, first, stop);
            if v > 0.0 {
                v
            } else {
                self.cluster_visibility(pi, qi, again, stop)
            }
        };
        if vis <= 0.0 {
            return match split {
                Some(n) if !bounded => none(Decision::Split(n, false)),
                _ => none(Decision::Drop),
            };
        }
        if vis < 1.0 && error * PARTIAL_BOOST > self.threshold {
            if let Some(n) = split {
                return none(Decision::Split(n, false));
            }
        }
        none(Decision::Link(vis as f32, vis as f32, clear))
    }

    /// Whether cluster link (p, q), of visible fraction `vis`, is to be split now that the
    /// radiosity has been solved: the end to split, or `None` to keep it.
    pub(super) fn redecide_cluster(&self, pi: u32, qi: u32, vis: f64) -> Option<u32> {
        let error = match self.cluster_errors(pi, qi) {
            Some((ep, eq)) => ep.max(eq),
            None => f64::INFINITY,
        };
        let boost = if vis < 1.0 { PARTIAL_BOOST } else { 1.0 };
        (error * boost > self.threshold)
            .then(|| self.larger_end(pi, qi))
            .flatten()
    }

    /// A point of node `n` drawn by (u, s, t) ∈ [0, 1)³, with the normal there, the area scale
    /// of the draw, the geometry id to ignore and the patch node it lies on: on a cluster, a
    /// root drawn in proportion to its exposed area (scale 1), then (s, t) on it.
    fn draw_point(&self, n: u32, points: &Option<Points<'_>>, u: f64, s: f64, t: f64) -> (DVec3, DVec3, f64, u32, u32) {
        let tree = self.tree;
        match points {
            Some(p) => {
                let node = &tree.nodes[n as usize];
                let (x, j) = p.at(s, t);
                (x, node.normal, j, tree.roots[node.root as usize].geometry, n)
            }
            None => {
                let r = tree.clusters.draw_root(tree.clusters.of(n), u);
                let node: &Node = &tree.nodes[r as usize];
                (
                    node.point(s, t).0,
                    node.normal,
                    1.0,
                    tree.roots[node.root as usize].geometry,
                    r,
                )
            }
        }
    }

    /// The kernel-weighted visible fraction of a pair with a cluster end, by `g`² stratified
    /// point pairs (rays against the whole BVH); an unblocked ray with a buried end on a partly
    /// buried patch counts as blocked, as between patches (see `sample_visibility`).
    ///
    /// `stop` may end the rays early, where the fraction so far already settles what the caller
    /// decides (see [`Stop`]).
    fn cluster_visibility(&self, pi: u32, qi: u32, g: usize, stop: Stop) -> f64 {
        let tree = self.tree;
        let points = |n: u32| (!self.is_cluster(n)).then(|| Points::of(&tree.nodes[n as usize]));
        let (pp, pq) = (points(pi), points(qi));
        let mut rng = Rng::keyed(&[self.seed, 0x434c_5553, pi as u64, qi as u64, g as u64]);
        let cell = 1.0 / g as f64;
        let (mut wv, mut wt) = (0.0, 0.0);
        let mut cast = 0;
        for k in 0..g * g {
            let (a, b) = ((k % g) as f64, (k / g) as f64);
            let (xp, np, jp, gp, sp) =
                self.draw_point(pi, &pp, (a + rng.next_f64()) * cell, rng.next_f64(), rng.next_f64());
            let (xq, nq, jq, gq, sq) =
                self.draw_point(qi, &pq, (b + rng.next_f64()) * cell, rng.next_f64(), rng.next_f64());
            let d = xq - xp;
            let r2 = d.length_squared();
            let w = jp * jq * np.dot(d).max(0.0) * (-nq.dot(d)).max(0.0) / (r2 * r2).max(1e-300);
            if w <= 0.0 {
                continue;
            }
            cast += 1;
            wt += w;
            if !self.bvh.occluded(xp, d, 1e-9, 1.0 - 1e-9, &[gp, gq])
                && self.exposed_end(xp, np, gp, self.exposure(sp), &mut cast)
                && self.exposed_end(xq, nq, gq, self.exposure(sq), &mut cast)
            {
                wv += w;
            }
            let done = match stop {
                Stop::Never => false,
                Stop::Seen => wv > 0.0,
                Stop::Partial => wv > 0.0 && wv < wt,
            };
            if done {
                break;
            }
        }
        self.rays_cast.fetch_add(cast, Ordering::Relaxed);
        if wt > 0.0 {
            wv / wt
        } else {
            0.0
        }
    }
}
