//! The photometric luminaires' first shot over the quadtree: every node's irradiance from the
//! scene's luminaires, which its leaves add, times ρ, to their emission (B = E + ρ (H_lum + F B),
//! as the dense solvers take `Elements::source`), and the refinement it drives.
//!
//! **Where the light lands** is decided by one rule,
//! [`patch_irradiance`](crate::photometry::luminaire::patch_irradiance) (the dense elements'
//! first shot too): I cos θ / d² at Gauss–Legendre points with a shadow ray each, from every
//! point of an area luminaire's opening. A node is integrated as its four quadrants (the
//! children it would have), each with at least 2 × 2 points and more where the quadrant is large
//! against its distance to the luminaire, so a node is at least a composite 4 × 4 rule (the
//! dense element's is 3 × 3). Its value H is the area mean of the quadrants'. Every node gets it
//! when it is made (the roots at the start, the children of a split in `tree::grow_node_data`),
//! so every node that can become a leaf has its own first shot, integrated over itself. Inner
//! nodes' values serve the oracle only: the solve takes the leaves' H, and pull gives inner
//! nodes the area mean of their leaves' radiosity, so push-pull carries the first shot like
//! emission.
//!
//! **Refinement.** Each node also keeps how unevenly the light falls on it: near a luminaire
//! (closer than `tree::FAR_RATIO` allows), or on a triangle, the largest difference between a
//! quadrant's mean and H; far from every luminaire, what is left once the quadrants' light is
//! linear in the node's (s, t), and the shadow (how far the quadrants depart from their
//! unshadowed light scaled to the same mean), as the solve lets a far emitter's light fall
//! linearly over a receiver ([`unevenness`]). A leaf is split while ρ × that exceeds the BF
//! oracle's threshold, relative to the node's radiosity as the oracle measures errors
//! ([`uneven_leaves`], before each pass's link refinement): shadow edges and the light near a
//! luminaire refine the receiver as an emitter's would, down to the element size. A leaf at the
//! element size that is still uneven (a shadow's edge across it) is integrated adaptively
//! ([`adaptive_light`]: quadrants cut three levels further where their light differs), since the
//! 2 × 2 rule places a straight edge only to a quarter of the quadrant: on the lit-room test the
//! floor's first shot under the table's shadow errs by −0.9% without it and by −0.001% with it
//! (the dense 0.5 m elements: +1.3%; `photometry_hierarchical.rs`).
//!
//! **Cost.** Every node costs each luminaire that faces it at least 16 points with a shadow ray
//! (and, far from it, as many without), so the first shot grows as nodes × luminaires: on the
//! office example (12 downlights, 6,748 nodes) it took 3.0 s of the 8.1 s the whole
//! `radiosity illuminance` took, on the shared 2-core machine under load. Reusing the parent's quadrant means, or one point per
//! quadrant far from a luminaire, would cut it; neither is done yet.
//!
//! The oracle's radiosity takes the first shot too: the reference radiosity (mean E + ρH of the
//! roots over 1 − mean ρ), the first pass's estimate (E + ρH + ρ B_ref), and new nodes start from
//! their parent's radiosity plus ρ times the difference of their first shots, so the spread of a
//! lit source's radiosity over its children is known before any solve.

use super::oracle::DARK_FLOOR;
use super::tree::{band_max, Node, Tree, FAR_RATIO, NONE};
use crate::geometry::bvh::Bvh;
use crate::photometry::luminaire::{patch_irradiance, Luminaire, Patch};
use rayon::prelude::*;

/// The fewest Gauss–Legendre points along each side of a node's quadrant.
const QUADRANT_ORDER: usize = 2;

/// Levels of quadrants below a leaf's own that [`adaptive_light`] may cut.
const ADAPTIVE_DEPTH: u32 = 3;

/// The spread, relative to a leaf's brightest quadrant, under which adaptive quadrature stops
/// cutting a part.
const EVEN: f64 = 0.01;

/// The luminaires and their first shot per node (both empty when the scene has none).
#[derive(Debug, Clone, Default)]
pub(super) struct Lit {
    pub(super) luminaires: Vec<Luminaire>,
    /// The mean irradiance over each node (lux, the same in every band; 0 for a cluster).
    pub(super) value: Vec<f64>,
    /// How unevenly the first shot falls over each node ([`unevenness`], or the largest
    /// difference between a quadrant's mean and the node's).
    pub(super) spread: Vec<f32>,
}

impl Lit {
    pub(super) fn new(luminaires: &[Luminaire]) -> Lit {
        Lit {
            luminaires: luminaires.to_vec(),
            ..Lit::default()
        }
    }

    /// Whether the scene has luminaires.
    pub(super) fn is_lit(&self) -> bool {
        !self.luminaires.is_empty()
    }

    /// The first shot of node `i` (0 without luminaires).
    #[inline]
    pub(super) fn at(&self, i: usize) -> f64 {
        self.value.get(i).copied().unwrap_or(0.0)
    }
}

/// The first shot of one node (the area mean of its quadrants') and how unevenly it falls
/// ([`unevenness`]).
fn node_light(luminaires: &[Luminaire], node: &Node, own: u32, bvh: &Bvh) -> (f64, f32) {
    let lit = quadrant_light(luminaires, node, own, Some(bvh));
    let (mean, spread) = mean_spread(&lit);
    let far = !node.triangle
        && luminaires.iter().all(|l| {
            let d = l.position.distance(node.centroid) - 0.5 * node.size - 0.5 * l.opening.size();
            d > 0.0 && node.size < FAR_RATIO * d
        });
    if !far || spread <= 0.0 {
        return (mean, spread as f32);
    }
    let open = quadrant_light(luminaires, node, own, None).map(|p| p.1);
    let lit = lit.map(|p| p.1);
    (mean, unevenness(&lit, &open, mean) as f32)
}

/// How unevenly light from luminaires far from a quad node falls on it, from its quadrants'
/// first shots `lit` (in the order of `Node::children`) and their unshadowed ones `open`: what is
/// left of `lit` once linear in the node's (s, t) (the solve's leaf keeps the mean, and the
/// display interpolates between leaves, as the solve pushes a far emitter's light down as
/// linear), and the shadow: how far `lit` departs from `open` scaled to the same mean. Light that
/// falls off steadily from a far luminaire then keeps a large leaf; a shadow's edge, even one
/// along the node's axes (which looks linear over four quadrants), does not.
fn unevenness(lit: &[f64; 4], open: &[f64; 4], mean: f64) -> f64 {
    // the four quadrant centres at (±¼, ±¼): the residual of the least-squares plane is ±twist
    let twist = 0.25 * (lit[0] - lit[1] + lit[2] - lit[3]).abs();
    let open_mean = open.iter().sum::<f64>() / 4.0;
    let scale = if open_mean > 0.0 { mean / open_mean } else { 0.0 };
    let shadow = lit
        .iter()
        .zip(open)
        .map(|(l, o)| (l - scale * o).abs())
        .fold(0.0, f64::max);
    twist.max(shadow)
}

/// The quadrants of `node` (as nodes) and the mean first shot over each, shadowed by `bvh`
/// (unshadowed without).
fn quadrant_light(luminaires: &[Luminaire], node: &Node, own: u32, bvh: Option<&Bvh>) -> [(Node, f64); 4] {
    node.children().map(|(quad, triangle)| {
        let q = Node::new(quad, triangle, node.root, node.depth, node.normal);
        let patch = Patch {
            corners: quad,
            normal: node.normal,
            centroid: q.centroid,
            geometry: own,
        };
        let e = patch_irradiance(luminaires, &patch, bvh, QUADRANT_ORDER);
        (q, e)
    })
}

/// The area mean of the parts' values and the largest difference from it.
fn mean_spread(parts: &[(Node, f64); 4]) -> (f64, f64) {
    let area: f64 = parts.iter().map(|p| p.0.area).sum();
    if area <= 0.0 {
        return (0.0, 0.0);
    }
    let mean = parts.iter().map(|p| p.0.area * p.1).sum::<f64>() / area;
    let spread = parts.iter().map(|p| (p.1 - mean).abs()).fold(0.0, f64::max);
    (mean, spread)
}

/// The first shot of a leaf that cannot be split but on which the light falls unevenly (a
/// shadow's edge across it): adaptive quadrature, each quadrant whose own quadrants differ by
/// more than [`EVEN`] of the leaf's brightest quadrant cut again, [`ADAPTIVE_DEPTH`] levels at
/// most. A straight edge is then located to 1/2^(depth + 2) of the leaf's side instead of the
/// 2 × 2 rule's 1/4.
fn adaptive_light(luminaires: &[Luminaire], node: &Node, own: u32, bvh: &Bvh) -> f64 {
    let parts = quadrant_light(luminaires, node, own, Some(bvh));
    let brightest = parts.iter().map(|p| p.1).fold(0.0, f64::max);
    refine_parts(luminaires, parts, own, bvh, EVEN * brightest, ADAPTIVE_DEPTH)
}

/// The area mean over `parts`, each part whose quadrants differ by more than `tol` from its
/// mean taken as the mean of its quadrants, `depth` levels down.
fn refine_parts(luminaires: &[Luminaire], parts: [(Node, f64); 4], own: u32, bvh: &Bvh, tol: f64, depth: u32) -> f64 {
    let (mut sum, mut area) = (0.0, 0.0);
    for (part, value) in parts {
        let mut v = value;
        if depth > 0 {
            let inner = quadrant_light(luminaires, &part, own, Some(bvh));
            let (mean, spread) = mean_spread(&inner);
            v = if spread > tol {
                refine_parts(luminaires, inner, own, bvh, tol, depth - 1)
            } else {
                mean
            };
        }
        sum += part.area * v;
        area += part.area;
    }
    if area > 0.0 {
        sum / area
    } else {
        0.0
    }
}

impl Tree {
    /// The first shot of the nodes made since the last call (clusters get none), when the scene
    /// has luminaires.
    pub(super) fn light_new_nodes(&mut self, bvh: &Bvh) {
        if !self.lit.is_lit() {
            return;
        }
        let from = self.lit.value.len();
        let new: Vec<(f64, f32)> = (from..self.nodes.len())
            .into_par_iter()
            .map(|i| {
                if self.clusters.is_cluster(i as u32) {
                    return (0.0, 0.0);
                }
                let n = &self.nodes[i];
                node_light(&self.lit.luminaires, n, self.roots[n.root as usize].geometry, bvh)
            })
            .collect();
        self.lit.value.extend(new.iter().map(|v| v.0));
        self.lit.spread.extend(new.iter().map(|v| v.1));
    }
}

impl Tree {
    /// The first shot of the leaves `leaves` (which cannot be split) by adaptive quadrature
    /// ([`adaptive_light`]); their spread is then 0 (they are not looked at again).
    pub(super) fn light_finely(&mut self, leaves: &[u32], bvh: &Bvh) {
        let values: Vec<f64> = leaves
            .par_iter()
            .map(|&i| {
                let n = &self.nodes[i as usize];
                adaptive_light(&self.lit.luminaires, n, self.roots[n.root as usize].geometry, bvh)
            })
            .collect();
        for (&i, v) in leaves.iter().zip(values) {
            self.lit.value[i as usize] = v;
            self.lit.spread[i as usize] = 0.0;
        }
    }
}

/// The leaves whose first shot falls unevenly over them: ρ × spread over the node's radiosity
/// (as the BF oracle scales it, at least [`DARK_FLOOR`] of `b_ref`, at most `b_ref`) above the
/// threshold; those that may still be split, and those that may not (for
/// [`Tree::light_finely`]), each in increasing order.
pub(super) fn uneven_leaves(
    tree: &Tree,
    b: &[f64],
    rho_max: &[f64],
    threshold: f64,
    b_ref: f64,
    can_split: impl Fn(&Node) -> bool + Sync,
) -> (Vec<u32>, Vec<u32>) {
    if !tree.lit.is_lit() {
        return (Vec::new(), Vec::new());
    }
    let uneven: Vec<(u32, bool)> = (0..tree.nodes.len() as u32)
        .into_par_iter()
        .filter_map(|i| {
            let n = &tree.nodes[i as usize];
            if n.first_child != NONE || tree.clusters.is_cluster(i) {
                return None;
            }
            let scale = (band_max(b, tree.bands, i) / b_ref).clamp(DARK_FLOOR, 1.0);
            let error = rho_max[n.root as usize] * tree.lit.spread[i as usize] as f64 / scale;
            (error > threshold).then(|| (i, can_split(n)))
        })
        .collect();
    let split = uneven.iter().filter(|u| u.1).map(|u| u.0).collect();
    let fine = uneven.iter().filter(|u| !u.1).map(|u| u.0).collect();
    (split, fine)
}

#[cfg(test)]
mod tests {
    use super::unevenness;

    /// Light linear in (s, t) is even (the leaf's mean and the display's interpolation hold it);
    /// a shadow's edge along the node's axis is not, though its four quadrants are linear; a node
    /// wholly in shadow is even.
    #[test]
    fn linear_light_is_even_and_a_shadow_along_an_axis_is_not() {
        // f = 10 + 4 s + 2 t at the quadrants' centres (±¼, ±¼), in `Node::children`'s order
        let linear = [8.5, 9.5, 10.5, 9.5];
        assert_eq!(unevenness(&linear, &linear, 9.5), 0.0);
        let open = [10.0; 4];
        assert_eq!(unevenness(&[10.0, 10.0, 0.0, 0.0], &open, 5.0), 5.0);
        assert_eq!(unevenness(&[0.0; 4], &open, 0.0), 0.0);
        // a corner quadrant lit alone: the twist
        assert_eq!(unevenness(&[4.0, 0.0, 0.0, 0.0], &[4.0, 0.0, 0.0, 0.0], 1.0), 1.0);
    }
}
