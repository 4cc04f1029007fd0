//! Visibility between nodes: stratified, kernel-weighted rays between two nodes, the occluders
//! in a pair's shaft (Haines & Wallace 1991) handed down to its parts, and the potentially
//! visible set of root groups.

use super::links::Candidate;
use super::refiner::Refiner;
use super::tree::{Node, Points, Tree, NONE};
use crate::geometry::burial::{burial_directions, buried_at};
use crate::geometry::bvh::Bvh;
use crate::geometry::sampling::Rng;
use crate::geometry::shaft::Shaft;
use crate::progress::Progress;
use glam::DVec3;
use rayon::prelude::*;
use std::sync::atomic::Ordering;

/// Triangles that rays of a pair test instead of the whole BVH (`None`: the BVH).
pub(super) type Among<'a> = Option<&'a [u32]>;

/// Most occluders in a pair's shaft for its rays to test them alone instead of the BVH.
pub(super) const FEW_OCCLUDERS: usize = 12;

/// The occluders in a pair's shaft when there are at most [`FEW_OCCLUDERS`] (`len` of them;
/// [`Few::NONE`] when the pair hands none down). A pair's parts inherit it: every segment
/// between two parts lies between the two wholes, so every triangle it can hit is on this list,
/// and filtering the list by the part's own shaft replaces a walk of the BVH (same links, rays
/// and image on the office; test `a_parts_occluders_are_the_filtered_list_of_the_whole`).
#[derive(Debug, Clone, Copy)]
pub(super) struct Few {
    pub(super) len: u8,
    pub(super) tri: [u32; FEW_OCCLUDERS],
}

impl Few {
    pub(super) const NONE: Few = Few {
        len: u8::MAX,
        tri: [0; FEW_OCCLUDERS],
    };

    pub(super) fn of(list: &[u32]) -> Few {
        let mut f = Few {
            len: list.len() as u8,
            tri: [0; FEW_OCCLUDERS],
        };
        f.tri[..list.len()].copy_from_slice(list);
        f
    }

    pub(super) fn list(&self) -> Option<&[u32]> {
        (self.len != u8::MAX).then(|| &self.tri[..self.len as usize])
    }
}

/// What a pair's shaft holds.
pub(super) enum InShaft {
    None,
    Few,
    Many,
}

impl Refiner<'_> {
    /// Visible fraction of the pair by `g`×`g` stratified, shuffled point pairs, kernel weighted;
    /// rays are tested against the triangles `among` when given (every triangle that may meet
    /// the pair's shaft), else against the whole BVH.
    pub(super) fn visibility(&self, pi: u32, qi: u32, g: usize, among: Among<'_>) -> f64 {
        self.sample_visibility(pi, qi, g, false, among)
    }

    /// Whether any of the rays of [`Self::visibility`] (same points, same order) is unblocked,
    /// stopping at the first that is: `visibility(pi, qi, g) > 0`, with fewer rays.
    pub(super) fn any_visible(&self, pi: u32, qi: u32, g: usize, among: Among<'_>) -> bool {
        self.sample_visibility(pi, qi, g, true, among) > 0.0
    }

    /// Whether the segment from `x` by `d` (t in (1e-9, 1 − 1e-9)) is blocked.
    #[inline]
    pub(super) fn blocked(&self, x: DVec3, d: DVec3, ignore: &[u32; 2], among: Among<'_>) -> bool {
        match among {
            Some(list) => self.bvh.occluded_among(list, x, d, 1e-9, 1.0 - 1e-9),
            None => self.bvh.occluded(x, d, 1e-9, 1.0 - 1e-9, ignore),
        }
    }

    /// [`Self::visibility`]; with `first_only`, any positive value once a weighted ray is unblocked.
    ///
    /// A partly buried end (exposed fraction e < 1, see [`Tree`](super::tree::Tree)) exchanges
    /// light only from its exposed part, and the solve divides the coupling by the exposed area
    /// A·e; so the coupling times the visible fraction has to estimate the coupling of the
    /// exposed parts. A ray from a buried point is mostly blocked by the object it is buried in,
    /// but not always: when both ends lie in one closed volume (a strap's triangles inside a
    /// helmet's shell) it meets nothing, and counted as seen, it made the factors of FlightHelmet
    /// leaves sum to 30 and more. So an unblocked ray whose end on a partly buried node is
    /// buried (`geometry::burial::buried_at`, two or three rays) counts as blocked.
    pub(super) fn sample_visibility(&self, pi: u32, qi: u32, g: usize, first_only: bool, among: Among<'_>) -> f64 {
        let (p, q) = (&self.tree.nodes[pi as usize], &self.tree.nodes[qi as usize]);
        let ignore = [
            self.tree.roots[p.root as usize].geometry,
            self.tree.roots[q.root as usize].geometry,
        ];
        let (ep, eq) = (self.exposure(pi), self.exposure(qi));
        let mut rng = Rng::keyed(&[self.seed, 0x4852, pi as u64, qi as u64, g as u64]);
        // the permutation lives on the stack for up to 8 × 8 rays (zeroing a larger array cost
        // 2% of the first pass: most looks are of 2 × 2 or 4 × 4 rays)
        let mut small = [0u32; 64];
        let mut large = Vec::new();
        let perm: &mut [u32] = if g * g <= small.len() {
            &mut small[..g * g]
        } else {
            large.resize(g * g, 0);
            &mut large
        };
        for (k, v) in perm.iter_mut().enumerate() {
            *v = k as u32;
        }
        rng.shuffle(perm);
        let perm = &*perm;
        let (sp, sq) = (Points::of(p), Points::of(q));
        let (mut wv, mut wt) = (0.0, 0.0);
        let mut cast = 0;
        let cell = 1.0 / g as f64;
        for (k, &pk) in perm.iter().enumerate() {
            let pk = pk as usize;
            // the four jitters within the strata from one draw, 16 bits each (a 65,536th of a
            // stratum is finer than any shadow the rays resolve)
            let bits = rng.next_u64();
            let jitter = |i: u32| (((bits >> (16 * i)) & 0xFFFF) as f64 + 0.5) * (1.0 / 65_536.0);
            let (xp, jp) = sp.at(((k % g) as f64 + jitter(0)) * cell, ((k / g) as f64 + jitter(1)) * cell);
            let (xq, jq) = sq.at(
                ((pk % g) as f64 + jitter(2)) * cell,
                ((pk / g) as f64 + jitter(3)) * cell,
            );
            let d = xq - xp;
            let r2 = d.length_squared();
            let w = jp * jq * p.normal.dot(d).max(0.0) * (-q.normal.dot(d)).max(0.0) / (r2 * r2).max(1e-300);
            if w <= 0.0 {
                continue;
            }
            wt += w;
            cast += 1;
            if !self.blocked(xp, d, &ignore, among)
                && self.exposed_end(xp, p.normal, ignore[0], ep, &mut cast)
                && self.exposed_end(xq, q.normal, ignore[1], eq, &mut cast)
            {
                wv += w;
                if first_only {
                    break;
                }
            }
        }
        self.rays_cast.fetch_add(cast, Ordering::Relaxed);
        if wt > 0.0 {
            wv / wt
        } else {
            // no point pair faces: the pair is grazing; count it as seen if the centres are,
            // over the exposed parts of its ends (taken as independent)
            let d = q.centroid - p.centroid;
            self.rays_cast.fetch_add(1, Ordering::Relaxed);
            if self.blocked(p.centroid, d, &ignore, among) {
                0.0
            } else {
                ep * eq
            }
        }
    }

    /// Whether the point x of a node of exposed fraction `e` (normal `n`, its own geometry
    /// `own`) is exposed: always for a wholly exposed node, else by [`Self::buried_point`].
    #[inline]
    pub(super) fn exposed_end(&self, x: DVec3, n: DVec3, own: u32, e: f64, cast: &mut u64) -> bool {
        e >= 1.0 || !self.buried_point(x, n, own, cast)
    }

    /// Whether the point x of a partly buried node (normal `n`, its own geometry `own`) is
    /// buried; adds the rays to `cast`.
    fn buried_point(&self, x: DVec3, n: DVec3, own: u32, cast: &mut u64) -> bool {
        let (buried, rays) = buried_at(self.bvh, self.two_sided, x, &burial_directions(n), own, self.eps);
        *cast += rays;
        buried
    }

    /// The exposed fraction of node `i` that its links exchange light from and that the solve
    /// divides their couplings by: the node's own burial estimate (kept when it is split).
    #[inline]
    pub(super) fn exposure(&self, i: u32) -> f64 {
        self.tree.exposed_points[i as usize]
    }

    /// The visible fraction of the pair by `first`² rays; before the pair is given up as wholly
    /// hidden, a second look with `again`² rays (a partly hidden pair that the first look missed
    /// would otherwise lose its light).
    pub(super) fn seen(&self, pi: u32, qi: u32, first: usize, again: usize, among: Among<'_>) -> f64 {
        let v = self.visibility(pi, qi, first, among);
        if v > 0.0 {
            v
        } else {
            self.visibility(pi, qi, again, among)
        }
    }

    /// `seen(pi, qi, first, again) > 0`, each look stopping at its first unblocked ray.
    pub(super) fn seen_at_all(&self, pi: u32, qi: u32, first: usize, again: usize, among: Among<'_>) -> bool {
        self.any_visible(pi, qi, first, among) || self.any_visible(pi, qi, again, among)
    }

    /// The occluders in the pair's shaft (see [`Shaft`]): none (the pair and all pairs of its
    /// parts see themselves wholly), a few (listed in `out`, for rays to test alone), or more
    /// than [`FEW_OCCLUDERS`]. With `parent` (the occluders of a pair whose shaft holds this
    /// one's), that list is filtered instead of walking the BVH. Counted in `shafts`.
    pub(super) fn occluders(&self, pi: u32, qi: u32, parent: Option<&[u32]>, out: &mut Vec<u32>) -> InShaft {
        let (p, q) = (&self.tree.nodes[pi as usize], &self.tree.nodes[qi as usize]);
        let ignore = [
            self.tree.roots[p.root as usize].geometry,
            self.tree.roots[q.root as usize].geometry,
        ];
        let bounds = |n: &Node| {
            let poly = n.polygon();
            poly.iter()
                .fold((poly[0], poly[0]), |(lo, hi), &v| (lo.min(v), hi.max(v)))
        };
        let shaft = Shaft::between(bounds(p), bounds(q), self.eps);
        self.shafts.fetch_add(1, Ordering::Relaxed);
        if let Some(parent) = parent {
            self.bvh
                .region_triangles_among(parent, |v| shaft.may_meet_triangle(v), out);
            return if out.is_empty() { InShaft::None } else { InShaft::Few };
        }
        let few = self.bvh.region_triangles(
            &ignore,
            |lo, hi| shaft.may_meet_box(lo, hi),
            |v| shaft.may_meet_triangle(v),
            FEW_OCCLUDERS,
            out,
        );
        match (few, out.is_empty()) {
            (true, true) => InShaft::None,
            (true, false) => InShaft::Few,
            (false, _) => InShaft::Many,
        }
    }
}

/// Which groups of nearby roots may see each other: a potentially visible set found by rays, so
/// that the candidate root pairs of a building of closed rooms grow with the rooms and their
/// neighbours rather than with the square of the number of roots.
///
/// Roots are ordered along a Morton curve of their centroids and cut into groups of
/// [`GROUP`]; from every root [`PVS_RAYS`] cosine-distributed rays (stratified over the root
/// and over directions) find the first root they hit, and a hit marks the two groups as
/// possibly visible to each other (both ways). Root pairs in unmarked groups are never examined.
/// A pair of groups is missed only when none of the 2 × `GROUP` × `PVS_RAYS` rays between them
/// finds the other, which takes a form factor between the groups of order 1 / (`GROUP` ×
/// `PVS_RAYS`) or less; its light is then lost. Scenes where every root sees thousands of others
/// (a large open hall) gain nothing and lose nothing but the rays.
///
/// Smaller groups with more rays keep that bound and cut the candidate pairs that are wholly
/// hidden (in the office, pairs in neighbouring rooms whose groups straddle a wall; each costs
/// a full look and a second look before it is dropped). On 49 rooms, groups of 8 roots with 256
/// rays cast 44.9 M rays of refinement where groups of 32 with 64 cast 58.5 M (the image within
/// 0.011%); groups of 4 with 512 lose 0.04% of the light (more group pairs, each a chance to
/// miss).
pub(super) struct GroupVisibility {
    pub(super) group: Vec<u32>,
    pub(super) groups: usize,
    /// groups × groups bits.
    pub(super) bits: Vec<u64>,
    pub(super) rays: u64,
}

/// Roots per group of the potentially visible set.
pub(super) const GROUP: usize = 8;

/// Rays from each root for the potentially visible set.
pub(super) const PVS_RAYS: usize = 256;

impl GroupVisibility {
    pub(super) fn discover(roots: &[Node], group_size: usize, seed: u64, progress: &dyn Progress) -> GroupVisibility {
        let n = roots.len();
        // Step: groups along a Morton curve of the centroids
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for r in roots {
            lo = lo.min(r.centroid);
            hi = hi.max(r.centroid);
        }
        let extent = (hi - lo).max_element().max(1e-300);
        let spread = |x: u64| {
            // 21 bits → every third bit of 63
            let mut x = x & 0x1f_ffff;
            x = (x | x << 32) & 0x1f_0000_0000_ffff;
            x = (x | x << 16) & 0x1f_0000_ff00_00ff;
            x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
            x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
            (x | x << 2) & 0x1249_2492_4924_9249
        };
        let mut order: Vec<(u64, u32)> = roots
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let c = (r.centroid - lo) / extent * 2_097_151.0;
                let key = spread(c.x as u64) | spread(c.y as u64) << 1 | spread(c.z as u64) << 2;
                (key, i as u32)
            })
            .collect();
        order.sort_unstable();
        let mut group = vec![0u32; n];
        for (k, &(_, i)) in order.iter().enumerate() {
            group[i as usize] = (k / group_size) as u32;
        }
        let groups = n.div_ceil(group_size).max(1);
        let words = (groups * groups).div_ceil(64);
        let mut bits = vec![0u64; words];
        let set = |bits: &mut [u64], a: u32, b: u32| {
            let k = a as usize * groups + b as usize;
            bits[k / 64] |= 1 << (k % 64);
        };
        for g in 0..groups as u32 {
            set(&mut bits, g, g);
        }
        if groups == 1 {
            return GroupVisibility {
                group,
                groups,
                bits,
                rays: 0,
            };
        }
        // Step: rays from every root against the roots themselves (each tagged by its index)
        let mut tris = Vec::with_capacity(2 * n);
        let mut tags = Vec::with_capacity(2 * n);
        for (i, r) in roots.iter().enumerate() {
            let q = &r.quad;
            tris.push([q[0], q[1], q[2]]);
            tags.push(i as u32);
            if !r.triangle {
                tris.push([q[0], q[2], q[3]]);
                tags.push(i as u32);
            }
        }
        let bvh = Bvh::build(&tris, &tags);
        let side = crate::geometry::sampling::grid_side(PVS_RAYS as u32) as usize;
        let hits: Vec<Vec<u32>> = (0..n)
            .into_par_iter()
            .map(|i| {
                let r = &roots[i];
                let (u, v) = crate::geometry::polygon::plane_basis(r.normal);
                let mut rng = Rng::keyed(&[seed, 0x5056_5321, i as u64]);
                let mut seen = Vec::new();
                for k in 0..side * side {
                    let (x, _) = r.point(
                        ((k % side) as f64 + rng.next_f64()) / side as f64,
                        ((k / side) as f64 + rng.next_f64()) / side as f64,
                    );
                    let l = crate::geometry::sampling::sample_cosine_hemisphere(rng.next_f64(), rng.next_f64());
                    let d = u * l.x + v * l.y + r.normal * l.z;
                    let eps = 1e-9 * r.size.max(1e-300);
                    if let Some(h) = bvh.closest_hit(x, d, eps, f64::INFINITY, &[i as u32]) {
                        seen.push(bvh.tag(h.prim));
                    }
                }
                progress.advance(1);
                seen
            })
            .collect();
        let rays = (n * side * side) as u64;
        for (i, seen) in hits.iter().enumerate() {
            for &j in seen {
                let (a, b) = (group[i], group[j as usize]);
                set(&mut bits, a, b);
                set(&mut bits, b, a);
            }
        }
        GroupVisibility {
            group,
            groups,
            bits,
            rays,
        }
    }

    pub(super) fn may_see(&self, p: u32, q: u32) -> bool {
        let k = self.group[p as usize] as usize * self.groups + self.group[q as usize] as usize;
        self.bits[k / 64] & (1 << (k % 64)) != 0
    }
}

/// The candidate root pairs: roots of different geometry, in groups that may see each other
/// (`pvs`), each in front of the other.
pub(super) fn root_pairs(tree: &Tree, pvs: &GroupVisibility) -> Vec<Candidate> {
    let nroots = tree.roots.len();
    (0..nroots as u32)
        .into_par_iter()
        .flat_map_iter(|p| {
            let nodes = &tree.nodes;
            let roots = &tree.roots;
            (p + 1..nroots as u32).filter_map(move |q| {
                let (a, b) = (&nodes[p as usize], &nodes[q as usize]);
                if roots[a.root as usize].geometry == roots[b.root as usize].geometry || !pvs.may_see(p, q) {
                    return None;
                }
                let eps = 1e-9 * (a.size + b.size);
                (Refiner::any_in_front(b.polygon(), a.centroid, a.normal, eps)
                    && Refiner::any_in_front(a.polygon(), b.centroid, b.normal, eps))
                .then_some((p, q, false, NONE))
            })
        })
        .collect()
}
