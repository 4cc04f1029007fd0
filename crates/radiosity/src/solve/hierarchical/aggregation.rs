//! The aggregate oracle: the light of all of a node's links together must fall evenly on it.

use super::links::{both_ends, Links};
use super::oracle::{linear_residual_spread, spread_mean, DARK_FLOOR};
use super::tree::{band_max, Tree, MAX_DEPTH};
use rayon::prelude::*;

/// Share of the allowance that the links a flagged node keeps may spend (see [`aggregate_pushes`]).
/// A larger share pushes fewer links down (each push makes four) and leaves more of the node's
/// light uneven. 0.4 is the largest share below the first that fails the Cornell test (0.5
/// reaches its limit); against 0.25 it makes 22% fewer links at 1M elements, and for as many
/// links a smaller error against the fine dense reference (docs/validation.md).
pub(super) const KEEP_SHARE: f64 = 0.4;

/// Nodes whose links together bring light that varies over them by more than the threshold
/// (the spread over 5 points of Σ_links ρ B_source F(point → source) × visibility), beyond what
/// the solve represents, and which of their links to hand down to their children.
///
/// The solve pushes the light of a wholly visible link whose source is far from the receiver
/// (see [`Tree::linear_light`]) down as a linear function of the receiver's (s, t), fitted to
/// the five points; so for those links only what is left of their sum once linear counts
/// ([`linear_residual_spread`]), and for the others the whole spread of their sum. Light that
/// falls off steadily over a wall from a far lamp then keeps its link instead of becoming four.
///
/// Only the links that make the light uneven need the finer level: the links of a flagged node
/// are taken by their own spread (likewise residual or whole), smallest first, and those whose
/// spreads sum to at most [`KEEP_SHARE`] of the allowance stay (the spread of a sum is at most
/// the sum of the spreads, so what stays cannot flag the node again); the rest are pushed to the
/// children.
///
/// Only the nodes marked in `changed` are examined: within a pass the radiosity is fixed, so a
/// node whose links have not changed since it was last examined (and not flagged) would give the
/// same answer again. The light at a node's points is `sums`, kept by the caller as links come
/// and go.
///
/// Returns the nodes to split and, sorted by link, `(link, node)`: link `link` is to be replaced
/// by links from the children of `node` (one of its ends).
pub(super) fn aggregate_pushes(
    tree: &Tree,
    b: &[f64],
    links: &Links,
    changed: &[bool],
    rho_max: &[f64],
    threshold: f64,
    tolerance: f64,
) -> (Vec<u32>, Vec<(u32, u32)>) {
    let n = tree.nodes.len();
    let bands = tree.bands;
    // the links of the nodes to examine (in link order), grouped by either end (compressed rows)
    let touches = |k: usize| {
        let (p, q, _) = links.ends[k];
        (changed[p as usize] || changed[q as usize]) && links.is_live(k)
    };
    let (count, by_node) = if (0..links.len()).into_par_iter().all(touches) {
        // all of them (the first look of a pass): no list of indices
        both_ends(n, links.len(), |k| links.ends[k], |i| i, |k, _, _, _| k as u32)
    } else {
        let touched: Vec<u32> = (0..links.len() as u32)
            .into_par_iter()
            .filter(|&k| touches(k as usize))
            .collect();
        both_ends(
            n,
            touched.len(),
            |j| links.ends[touched[j] as usize],
            |i| i,
            |j, _, _, _| touched[j],
        )
    };
    let bmax = |i: u32| band_max(b, bands, i);
    let b_ref = threshold / tolerance;
    let flagged: Vec<(u32, Vec<u32>)> = (0..n as u32)
        .into_par_iter()
        .filter_map(|i| {
            let node = &tree.nodes[i as usize];
            if tree.clusters.is_cluster(i)
                || !changed[i as usize]
                || node.depth >= MAX_DEPTH
                || node.size <= tree.roots[node.root as usize].min_size * (1.0 + 1e-9)
            {
                return None;
            }
            let own_links = &by_node[count[i as usize] as usize..count[i as usize + 1] as usize];
            if own_links.len() < 2 {
                return None;
            }
            // the light of link k at the points of this node: its weight and factors
            let light = |k: u32| {
                let (p, q, _) = links.ends[k as usize];
                let (y, end) = if p == i { (q, 0) } else { (p, 1) };
                let w = bmax(y) * links.vis[k as usize] as f64;
                let lin = links.vis[k as usize] >= 1.0 && tree.linear_light(i, y);
                (w, links.factors[k as usize].end(end), lin)
            };
            let mut sums = [[0.0f64; 5]; 2];
            for &k in own_links {
                let (w, f, lin) = light(k);
                for (s, x) in sums[lin as usize].iter_mut().zip(f) {
                    *s += w * x;
                }
            }
            // how unevenly light falls beyond what the solve's push represents: the spread of
            // the even links' sum, and what the linear links' sum leaves once linear
            let spread_of = |f: &[f64; 5], lin: bool| {
                if lin {
                    linear_residual_spread(f)
                } else {
                    spread_mean(f).0
                }
            };
            let uneven = spread_of(&sums[0], false) + spread_of(&sums[1], true);
            let scale = (bmax(i) / b_ref).clamp(DARK_FLOOR, 1.0);
            let rho = rho_max[node.root as usize];
            let allowance = threshold * scale;
            if rho * uneven <= allowance {
                return None;
            }
            // keep the evenest links while their spreads sum to a share of the allowance
            let mut own: Vec<(f64, u32)> = own_links
                .iter()
                .filter_map(|&k| {
                    let (w, f, lin) = light(k);
                    (w > 0.0).then(|| (w * spread_of(&f, lin), k))
                })
                .collect();
            own.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let mut kept = 0.0;
            let mut cut = own.len();
            for (j, &(sp, _)) in own.iter().enumerate() {
                if rho * (kept + sp) > KEEP_SHARE * allowance {
                    cut = j;
                    break;
                }
                kept += sp;
            }
            let pushed: Vec<u32> = own[cut..].iter().map(|&(_, k)| k).collect();
            (!pushed.is_empty()).then_some((i, pushed))
        })
        .collect();
    // a link flagged at both ends goes down at the first (by node index); the other end looks
    // again in the next round
    let split: Vec<u32> = flagged.iter().map(|&(i, _)| i).collect();
    let mut pushes: Vec<(u32, u32)> = flagged
        .iter()
        .flat_map(|(i, ks)| ks.iter().map(move |&k| (k, *i)))
        .collect();
    pushes.par_sort_unstable();
    pushes.dedup_by_key(|&mut (k, _)| k);
    (split, pushes)
}
