//! Closure: in a closed scene every direction above a surface meets another surface, so the
//! factors of each receiver sum to one. The links' factors are estimates (the oracle lets each
//! err by up to its tolerance), and at high albedo a receiver whose factors sum to 1 + δ has its
//! radiosity raised by about δ·ρ/(1 − ρ): +9% for δ = 1% at ρ = 0.9, +50% at ρ = 0.99. So the
//! solve scales the factors of every leaf that sees a closed scene until they sum to one.
//!
//! Whether the scene is closed is found by rays: [`CLOSURE_RAYS`] cosine-distributed rays from
//! stratified points of every wholly exposed leaf, each of which should meet the front of a
//! surface (or either side of a two-sided one) at any distance from zero on (so that a face
//! resting on another, as a table's underside on the floor, meets it). The scene counts as
//! closed when at most [`LEAK`] of all these rays escape or meet the back of a one-sided surface
//! (the gap between a ceiling and a lamp just below it, a model's cracks and flipped faces);
//! then the factors of every exposed leaf none of whose rays leaked are scaled, and a leaf that
//! leaked keeps its own. A leaf near a small leak whose rays all missed it is scaled up by the
//! leak's share of its view, at most a few per cent there. An open scene (more rays leak) scales nothing: its sums are
//! below one by amounts that rays would only estimate, and a per-leaf test would be fooled (4
//! rays from a leaf of the Cornell box's back wall all meet a wall two times in three, though a
//! tenth of its view is the open front). A hole that no ray finds costs at most its own factor.
//!
//! The scaling is that of Sinkhorn & Knopp (1967) made symmetric, as view-factor tools enforce
//! closure and reciprocity together: the factor from leaf j to leaf i becomes r_i F_ij c_j, with
//! receiver scales r and source scales c. A few symmetric steps (r = c = s, s_i ← s_i / √T_i,
//! T_i being the scaled sum at leaf i) keep the scaled couplings nearly reciprocal, so that the
//! light a leaf sends is nearly all received; a last step sets r_i = s_i / T_i, so every closed
//! leaf's factors sum to one exactly. A closed furnace then gives E / (1 − ρ) at every leaf.
//! A leaf whose sum is below [`MIN_SCALED_SUM`] is not scaled up, so no scale exceeds 2.
//!
//! In any scene, open or closed, the factors of a leaf are capped to sum to at most
//! [`MAX_SUM`], since the surfaces it sees cover its hemisphere at most once. It is a guard: at
//! ρ·sum > 1 the light grows at every bounce, and the uncapped solve of the FlightHelmet ran to
//! infinity. Its leaves once summed to 30 and more without clusters (a leaf 95% buried in the
//! shell divided couplings measured between two buried points by its 5% of exposed area: fixed
//! in part in visibility.rs: 14 at most on the helmet's two largest parts). With clusters, the
//! light a cluster receives is shared by its roots' openness in it (cluster_openness.rs), which
//! brought FlightHelmet part 4's largest sum from 2.40 to 1.92 (docs/performance.md).

use super::push_pull::MAX_BANDS;
use super::sweep::Sweep;
use super::tree::{Node, Tree, NONE};
use crate::geometry::bvh::Bvh;
use crate::geometry::polygon::plane_basis;
use crate::geometry::sampling::{sample_cosine_hemisphere, Rng};
use crate::progress::Progress;
use rayon::prelude::*;

/// Rays per leaf of the closure test (stratified 2 × 2 over the leaf).
pub(super) const CLOSURE_RAYS: usize = 4;

/// Largest share of the closure rays that may leak in a scene that counts as closed (a model's
/// cracks and flipped faces leak a little: the gallery's torus 1% of its own rays).
pub(super) const LEAK: f64 = 0.01;

/// The least factor sum that closure scales up to one. A closed leaf's sum is off by the
/// oracle's errors, a few per cent; a sum below this is not such an error but a leaf whose view
/// the links do not cover (one buried in another model's volume, or seeing the world through a
/// crack no ray found), and scaling it by 1 / sum could make it arbitrarily bright: it keeps
/// its own factors.
pub(super) const MIN_SCALED_SUM: f64 = 0.5;

/// The largest factor sum a leaf keeps outside a closed scene. The oracle's errors make sums of
/// a few per cent over one near contacts (the Cornell box's blocks on its floor, as the dense
/// matrix has them too); far above that the light of the leaf grows at every bounce, and the
/// sum is capped here (ρ · 1.1 < 1 for every ρ below 0.9; a closed scene's sums are one).
pub(super) const MAX_SUM: f64 = 1.1;

/// The leaves whose factors summed above [`MAX_SUM`], in any scene, and the largest such sum;
/// and how well the links cover what the tested leaves see.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Overfull {
    pub(super) leaves: u64,
    pub(super) largest: f64,
    /// Over the leaves whose closure was tested, weighted by area: the mean of their factor
    /// sums (each capped at [`MAX_SUM`], as the solve caps it) and the share of their closure
    /// rays that met a surface's front, an estimate of the sum without the links' errors (0, 0
    /// when no leaf was tested).
    pub(super) mean_sum: f64,
    pub(super) mean_hits: f64,
}

/// Symmetric scaling steps before the last (receiver-only) one.
pub(super) const SYMMETRIC_STEPS: usize = 4;

/// What is known of a leaf's closure: not tested, or 1 + the number of its rays that leaked.
pub(super) const UNTESTED: u8 = 0;
pub(super) const TIGHT: u8 = 1;

/// What the closure test found over the current leaves.
#[derive(Debug, Clone, Copy)]
pub(super) struct Verdict {
    pub(super) closed: bool,
    pub(super) leaked: u64,
    pub(super) tested: u64,
    /// Rays cast by this test (the leaves tested before were not tested again).
    pub(super) cast: u64,
}

/// Tests the wholly exposed leaves not yet tested (`closure`, per node, grown to the tree's
/// size); returns whether the scene counts as closed (see the module doc) and the rays.
pub(super) fn test_leaves(
    tree: &Tree,
    bvh: &Bvh,
    two_sided: &[bool],
    seed: u64,
    eps: f64,
    closure: &mut Vec<u8>,
) -> Verdict {
    closure.resize(tree.nodes.len(), UNTESTED);
    let todo: Vec<u32> = (0..tree.nodes.len() as u32)
        .into_par_iter()
        .filter(|&i| {
            let i = i as usize;
            tree.nodes[i].first_child == NONE && closure[i] == UNTESTED && tree.exposed_points[i] >= 1.0
        })
        .collect();
    let found: Vec<u8> = todo
        .par_iter()
        .map(|&i| {
            let n = &tree.nodes[i as usize];
            let own = tree.roots[n.root as usize].geometry;
            TIGHT + leaked_rays(bvh, two_sided, n, own, seed, i, eps)
        })
        .collect();
    for (&i, &c) in todo.iter().zip(&found) {
        closure[i as usize] = c;
    }
    // the verdict is over the current leaves
    let (leaked, tested) = (0..tree.nodes.len())
        .into_par_iter()
        .filter(|&i| tree.nodes[i].first_child == NONE && closure[i] != UNTESTED)
        .map(|i| ((closure[i] - TIGHT) as u64, CLOSURE_RAYS as u64))
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    Verdict {
        closed: tested > 0 && leaked as f64 <= LEAK * tested as f64,
        leaked,
        tested,
        cast: (todo.len() * CLOSURE_RAYS) as u64,
    }
}

/// How many of the leaf's closure rays leak: escape, or first meet the back of a one-sided
/// surface.
fn leaked_rays(bvh: &Bvh, two_sided: &[bool], n: &Node, own: u32, seed: u64, index: u32, eps: f64) -> u8 {
    let (u, v) = plane_basis(n.normal);
    let mut rng = Rng::keyed(&[seed, 0x434c_4f53, index as u64]);
    let side = 2;
    let mut leaked = 0;
    for k in 0..CLOSURE_RAYS {
        let (s, t) = (
            ((k % side) as f64 + rng.next_f64()) / side as f64,
            ((k / side) as f64 + rng.next_f64()) / side as f64,
        );
        let (x, _) = n.point(s, t);
        let l = sample_cosine_hemisphere(rng.next_f64(), rng.next_f64());
        let d = u * l.x + v * l.y + n.normal * l.z;
        let closed = bvh
            .closest_hit(x, d, -eps, f64::INFINITY, &[own])
            .is_some_and(|h| h.front || two_sided.get(bvh.tag(h.prim) as usize).copied().unwrap_or(false));
        leaked += u8::from(!closed);
    }
    leaked
}

/// The receiver and source scales of every leaf (new numbering; 1 for inner nodes and buried
/// leaves): symmetric Sinkhorn steps, then a receiver-only step that makes the factors of each
/// leaf of a closed scene (`closed`) sum to one, and those of every other leaf sum to at
/// most [`MAX_SUM`] (see closure.rs). Says how many leaves' factors summed above that, and the
/// tested leaves' mean factor sum against their closure rays' share of hits.
pub(super) fn closure_scales(
    sweep: &Sweep<'_>,
    closure: &[u8],
    closed: bool,
    gathered: &mut [f64],
    gathered_slopes: &mut [[f64; 2]],
    progress: &dyn Progress,
) -> (Vec<f64>, Vec<f64>, Overfull) {
    let (tree, order) = (sweep.tree, sweep.order);
    let (n, bands) = (tree.nodes.len(), tree.bands);
    // per leaf: scaled to one (closed), capped at one (exposed) or left alone
    let kind: Vec<u8> = (0..n)
        .map(|k| {
            let old = order.old_of[k] as usize;
            if order.first_child[k] != NONE || tree.exposed[old] <= 0.0 {
                return 0;
            }
            let tight = closed && closure.get(old).is_none_or(|&v| v <= TIGHT);
            if tight {
                2
            } else {
                1
            }
        })
        .collect();
    let mut s = vec![1.0; n];
    let mut recv = vec![1.0; n];
    let mut overfull = Overfull::default();
    if !kind.iter().any(|&c| c > 0) {
        return (recv, s, overfull);
    }
    // the scales, as source values (replicated over the bands), pulled up by each step
    let mut src = vec![1.0; n * bands];
    let mut out = vec![0.0; n * bands];
    let mut out_src = vec![0.0; n * bands];
    // Step: the sums as they are, to report the leaves over MAX_SUM and the links' coverage
    let sums = |_k: u32, _old: usize, acc: &[f64; MAX_BANDS]| ([acc[0]; MAX_BANDS], [1.0; MAX_BANDS]);
    sweep.run(&src, &src, gathered, gathered_slopes, &mut out, &mut out_src, &sums);
    let (mut sum_area, mut hit_area, mut area) = (0.0, 0.0, 0.0);
    for k in (0..n).filter(|&k| kind[k] > 0) {
        let sum = out[k * bands];
        if sum > MAX_SUM {
            overfull.leaves += 1;
            overfull.largest = overfull.largest.max(sum);
        }
        let old = order.old_of[k] as usize;
        if let Some(&c) = closure.get(old).filter(|&&c| c != UNTESTED) {
            let a = tree.nodes[old].area;
            sum_area += a * sum.min(MAX_SUM);
            hit_area += a * (1.0 - (c - TIGHT) as f64 / CLOSURE_RAYS as f64);
            area += a;
        }
    }
    if area > 0.0 {
        overfull.mean_sum = sum_area / area;
        overfull.mean_hits = hit_area / area;
    }
    for step in 0..=SYMMETRIC_STEPS {
        let last = step == SYMMETRIC_STEPS;
        let s_now = &s;
        let leaf = |k: u32, _old: usize, acc: &[f64; MAX_BANDS]| {
            let k = k as usize;
            // the scaled sum of this leaf's factors, and its new scale (kept in `up`)
            let total = s_now[k] * acc[0];
            // the sum it is scaled to, if any: one in a closed scene, at most MAX_SUM elsewhere
            let target = match kind[k] {
                2 if acc[0] >= MIN_SCALED_SUM || total > 1.0 => 1.0,
                1 | 2 if total > MAX_SUM => MAX_SUM,
                _ => 0.0,
            };
            let scale = if target == 0.0 || !total.is_finite() {
                s_now[k]
            } else if last {
                s_now[k] * target / total
            } else {
                s_now[k] * (target / total).sqrt()
            };
            let v = if last { s_now[k] } else { scale };
            ([scale; MAX_BANDS], [v; MAX_BANDS])
        };
        sweep.run(&src, &src, gathered, gathered_slopes, &mut out, &mut out_src, &leaf);
        let leaves = (0..n).filter(|&k| order.first_child[k] == NONE);
        if last {
            for k in leaves {
                recv[k] = out[k * bands];
            }
        } else {
            for k in leaves {
                s[k] = out[k * bands];
            }
            std::mem::swap(&mut src, &mut out_src);
        }
    }
    if area > 0.0 {
        progress.message(&format!(
            "closure: the factors of the exposed leaves sum to {:.4} on average (by area), where their closure rays meet a surface {:.4} of the time",
            overfull.mean_sum, overfull.mean_hits
        ));
    }
    if overfull.leaves > 0 {
        progress.message(&format!(
            "closure: the factors of {} leaves summed above {MAX_SUM} (largest {:.3}), capped at {MAX_SUM}",
            overfull.leaves, overfull.largest
        ));
    }
    (recv, s, overfull)
}
