//! The shared state of one round of refinement ([`Refiner`]) and its small geometric tests;
//! the oracle (oracle.rs) and the visibility rays (visibility.rs) are its methods.

use super::oracle::DARK_FLOOR;
use super::tree::{band_max, Node, Tree, MAX_DEPTH};
use crate::geometry::bvh::Bvh;
use glam::DVec3;
use std::sync::atomic::AtomicU64;

/// Shared state of refinement.
pub(super) struct Refiner<'a> {
    pub(super) tree: &'a Tree,
    pub(super) bvh: &'a Bvh,
    /// Whether each geometry is two-sided (burial tests of the visibility rays).
    pub(super) two_sided: &'a [bool],
    /// Radiosity per node and band (the oracle's B).
    pub(super) b: &'a [f64],
    /// Largest reflectance of each root over bands.
    pub(super) rho_max: &'a [f64],
    pub(super) threshold: f64,
    pub(super) b_ref: f64,
    pub(super) rays: usize,
    pub(super) seed: u64,
    pub(super) rays_cast: AtomicU64,
    /// Shafts tested for occluders.
    pub(super) shafts: AtomicU64,
    /// Distance within which something on a shaft's boundary counts as outside it.
    pub(super) eps: f64,
}

impl Refiner<'_> {
    pub(super) fn bmax(&self, n: u32) -> f64 {
        band_max(self.b, self.tree.bands, n)
    }

    /// The radiosity an error at node `n` is measured against.
    pub(super) fn scale(&self, n: u32) -> f64 {
        (self.bmax(n) / self.b_ref).clamp(DARK_FLOOR, 1.0)
    }

    pub(super) fn can_split(&self, n: &Node) -> bool {
        n.size > self.tree.roots[n.root as usize].min_size * (1.0 + 1e-9) && n.depth < MAX_DEPTH
    }

    /// Whether any corner of `poly` lies in front of the plane through `x` with normal `n`.
    pub(super) fn any_in_front(poly: &[DVec3], x: DVec3, n: DVec3, eps: f64) -> bool {
        poly.iter().any(|&v| (v - x).dot(n) > eps)
    }

    pub(super) fn facing(&self, p: &Node, q: &Node) -> bool {
        let eps = 1e-9 * (p.size + q.size);
        Self::any_in_front(q.polygon(), p.centroid, p.normal, eps)
            && Self::any_in_front(p.polygon(), q.centroid, q.normal, eps)
    }
}
