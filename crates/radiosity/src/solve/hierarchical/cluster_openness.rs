//! How open each root is inside each cluster above it: the share of its cosine-distributed
//! rays that leave the cluster's bounds before they meet a surface.
//!
//! A link with a cluster at its receiving end carries light between the two ends as wholes,
//! with one visible fraction V for the pair (cluster.rs). Its roots share that light in
//! proportion to their openness o_i in the cluster, not equally:
//!
//!   H_i = V · I_S(ω) · max(0, −n_i·ω) / d² · o_i / ō(ω),
//!   ō(ω) = Σ_j A_j o_j max(0, −n_j·ω) / Σ_j A_j max(0, −n_j·ω)   (over the cluster's roots),
//!
//! so the cluster's total Σ A_i H_i is unchanged (V times the unoccluded total, V from the
//! pair's rays), and a root in a fold of a layered model, whose view is mostly its cluster's
//! other parts, takes a share in proportion to what it sees out of the cluster. ō is summed
//! exactly over the roots when the link's entry is made, as the projected area is.
//!
//! Departure from Smits, Arvo & Greenberg (1994) and Sillion (1995), whose clusters share what
//! they receive by projected area alone: there a root hidden by its neighbours gathered the
//! cluster's mean visibility from every direction, so the factors of the FlightHelmet's
//! layered straps summed to 2.4, where no leaf's may pass one (the closure cap of 1.1 then cut
//! their light). The openness stands in for the root's visibility toward the link's other end:
//! it is its mean over the hemisphere, not its value toward ω.
//!
//! Invariants: o ∈ [0, 1]; a root none of whose ray origins is exposed (wholly buried) has
//! o = 1, as it receives nothing through its exposed area anyway; the rays are keyed by the
//! seed and the root, so the result does not depend on the thread count.

use super::cluster::Clusters;
use super::tree::{Tree, NONE};
use crate::geometry::burial::{burial_directions, buried_at};
use crate::geometry::bvh::Bvh;
use crate::geometry::polygon::plane_basis;
use crate::geometry::sampling::{sample_cosine_hemisphere, Rng};
use glam::DVec3;
use rayon::prelude::*;

/// Rays per side of a root's stratified openness rays (OPEN_SIDE² rays per root).
const OPEN_SIDE: usize = 4;

/// Where ō(ω) is below this, the roots facing ω see almost nothing out of the cluster (a
/// cluster holding the walls around them): they share its light by projected area alone.
pub(super) const MIN_MEAN_OPENNESS: f64 = 0.02;

impl Clusters {
    /// The openness of root `r` in the cluster `k` levels above it (0: the cluster right above).
    #[inline]
    pub(super) fn openness(&self, r: u32, level: usize) -> f64 {
        if self.open_at.is_empty() {
            return 1.0;
        }
        let at = self.open_at[r as usize] as usize + level;
        if at < self.open_at[r as usize + 1] as usize {
            self.open[at] as f64
        } else {
            1.0
        }
    }

    /// Whether the openness was measured (clusters built and `Tree::cluster_openness` run).
    #[inline]
    pub(super) fn has_openness(&self) -> bool {
        !self.open_at.is_empty()
    }

    /// How many levels cluster `k` lies above root `r`, which it must hold.
    #[inline]
    pub(super) fn level_of(&self, r: u32, k: usize) -> usize {
        let chain = (self.open_at[r as usize + 1] - self.open_at[r as usize]) as usize;
        chain - 1 - self.depth[k] as usize
    }
}

impl Tree {
    /// Measures the openness of every root in each cluster above it (see the module doc), after
    /// the clusters are built and the roots' burial known; returns the rays cast.
    pub(super) fn cluster_openness(&mut self, bvh: &Bvh, two_sided: &[bool], eps: f64, seed: u64) -> u64 {
        let nroots = self.roots.len();
        let cl = &self.clusters;
        if cl.list.is_empty() {
            return 0;
        }
        let mut depth = vec![0u16; cl.list.len()];
        for k in 1..cl.list.len() {
            depth[k] = depth[(cl.list[k].parent - cl.first_node) as usize] + 1;
        }
        let found: Vec<(Vec<f32>, u64)> = (0..nroots as u32)
            .into_par_iter()
            .map(|r| self.root_openness(bvh, two_sided, eps, seed, r))
            .collect();
        let mut open_at = Vec::with_capacity(nroots + 1);
        let mut open = Vec::new();
        let mut rays = 0;
        open_at.push(0u32);
        for (o, cast) in found {
            open.extend_from_slice(&o);
            open_at.push(open.len() as u32);
            rays += cast;
        }
        let cl = &mut self.clusters;
        cl.depth = depth;
        cl.open_at = open_at;
        cl.open = open;
        rays
    }

    /// Root `r`'s openness in each cluster above it, nearest first, and the rays cast.
    fn root_openness(&self, bvh: &Bvh, two_sided: &[bool], eps: f64, seed: u64, r: u32) -> (Vec<f32>, u64) {
        let cl = &self.clusters;
        let mut chain = Vec::new();
        let mut c = cl.root_parent[r as usize];
        while c != NONE {
            let k = (c - cl.first_node) as usize;
            chain.push(k);
            c = cl.list[k].parent;
        }
        if chain.is_empty() {
            return (Vec::new(), 0);
        }
        let node = &self.nodes[r as usize];
        let own = self.roots[node.root as usize].geometry;
        let partly_buried = self.exposed_points[r as usize] < 1.0;
        let (u, v) = plane_basis(node.normal);
        let mut rng = Rng::keyed(&[seed, 0x4f50_454e, r as u64]);
        let mut open = vec![0u32; chain.len()];
        let (mut counted, mut cast) = (0u32, 0u64);
        for k in 0..OPEN_SIDE * OPEN_SIDE {
            let (s, t) = (
                ((k % OPEN_SIDE) as f64 + rng.next_f64()) / OPEN_SIDE as f64,
                ((k / OPEN_SIDE) as f64 + rng.next_f64()) / OPEN_SIDE as f64,
            );
            let l = sample_cosine_hemisphere(rng.next_f64(), rng.next_f64());
            let (x, _) = node.point(s, t);
            if partly_buried {
                let (buried, n) = buried_at(bvh, two_sided, x, &burial_directions(node.normal), own, eps);
                cast += n;
                if buried {
                    continue;
                }
            }
            let d = u * l.x + v * l.y + node.normal * l.z;
            let hit = bvh.closest_hit(x, d, -eps, f64::INFINITY, &[own]).map(|h| x + h.t * d);
            cast += 1;
            counted += 1;
            for (o, &k) in open.iter_mut().zip(&chain) {
                let c = &cl.list[k];
                let margin = 1e-6 * (c.hi - c.lo).length();
                if hit.is_none_or(|p| !inside(p, c.lo + DVec3::splat(margin), c.hi - DVec3::splat(margin))) {
                    *o += 1;
                }
            }
        }
        let o = open
            .iter()
            .map(|&o| if counted == 0 { 1.0 } else { o as f32 / counted as f32 })
            .collect();
        (o, cast)
    }
}

#[inline]
fn inside(p: DVec3, lo: DVec3, hi: DVec3) -> bool {
    p.x > lo.x && p.y > lo.y && p.z > lo.z && p.x < hi.x && p.y < hi.y && p.z < hi.z
}
