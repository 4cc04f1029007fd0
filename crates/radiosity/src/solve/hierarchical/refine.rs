//! One pass of refinement: the frontier of candidate pairs decided round by round (level
//! synchronous: every pair of a round decided in parallel, then the chosen nodes split in sorted
//! order, so node numbering, random streams and results do not depend on the thread count),
//! then the aggregate oracle, until nothing changes.

use super::aggregation::aggregate_pushes;
use super::first_shot::uneven_leaves;
use super::links::{children_pairs, self_pairs, split_pair, Candidate, EndFactors, Links};
use super::memory::Budget;
use super::oracle::Decision;
use super::refiner::Refiner;
use super::tree::{split_nodes, Tree, NONE};
use super::visibility::Few;
use crate::error::{Error, Result};
use crate::geometry::bvh::Bvh;
use crate::progress::Progress;
use rayon::prelude::*;
use std::sync::atomic::AtomicU64;

/// Candidate pairs decided together (see [`decide_round`]).
const DECIDE_BLOCK: usize = 1 << 18;

/// What refinement reads and does not change.
pub(super) struct Context<'a> {
    pub(super) bvh: &'a Bvh,
    /// Whether each geometry is two-sided (burial tests).
    pub(super) two_sided: &'a [bool],
    /// Largest reflectance of each root over bands.
    pub(super) rho_max: &'a [f64],
    pub(super) threshold: f64,
    pub(super) b_ref: f64,
    /// The settings' tolerance (`threshold` / `b_ref`).
    pub(super) tolerance: f64,
    /// Rays per side of a link's visibility square.
    pub(super) rays: usize,
    pub(super) seed: u64,
    /// Distance within which something on a shaft's boundary counts as outside it.
    pub(super) eps: f64,
    /// What the tree, links and pairs may hold (checked before each round).
    pub(super) budget: Budget,
}

/// What refinement changes: the tree, the oracle's radiosity per node and band, the links, the
/// pairs still to decide, the leaves' closure, and the counts of pairs examined, shafts tested and rays cast.
pub(super) struct State {
    pub(super) tree: Tree,
    pub(super) b: Vec<f64>,
    pub(super) links: Links,
    pub(super) frontier: Vec<Candidate>,
    /// What is known of each node's closure (see closure.rs).
    pub(super) closure: Vec<u8>,
    pub(super) pairs: u64,
    pub(super) shafts: u64,
    pub(super) rays: u64,
}

impl Context<'_> {
    fn refiner<'b>(&'b self, tree: &'b Tree, b: &'b [f64]) -> Refiner<'b> {
        Refiner {
            tree,
            bvh: self.bvh,
            two_sided: self.two_sided,
            b,
            rho_max: self.rho_max,
            threshold: self.threshold,
            b_ref: self.b_ref,
            rays: self.rays,
            seed: self.seed,
            rays_cast: AtomicU64::new(0),
            shafts: AtomicU64::new(0),
            eps: self.eps,
        }
    }

    fn split(&self, st: &mut State, nodes: Vec<u32>) {
        split_nodes(
            &mut st.tree,
            &mut st.b,
            nodes,
            self.bvh,
            self.two_sided,
            self.eps,
            &mut st.rays,
        );
    }
}

/// Refines the links with the current radiosity (pass `pass`, counted from 0); returns the rounds.
pub(super) fn refine_pass(cx: &Context<'_>, st: &mut State, pass: u32, progress: &dyn Progress) -> Result<u32> {
    // nodes whose links changed since the aggregate oracle last looked at them
    let mut changed = vec![false; st.tree.nodes.len()];
    let mut rounds = 0;
    // the occluder lists the frontier's pairs inherit (see `Few`)
    let mut inherited: Vec<Few> = Vec::new();
    rounds += split_unevenly_lit(cx, st, pass)?;
    changed.resize(st.tree.nodes.len(), false);
    if pass > 0 {
        rounds += 1;
        reexamine_links(cx, st, &mut changed, progress);
    }
    loop {
        while !st.frontier.is_empty() {
            if progress.cancelled() {
                return Err(Error::Cancelled);
            }
            rounds += 1;
            let when = format!("refinement pass {}, round {rounds}", pass + 1);
            cx.budget
                .check(st.tree.nodes.len(), st.links.len(), st.frontier.len(), &when)?;
            inherited = decide_round(cx, st, &inherited, &mut changed, progress);
        }
        if !aggregate_round(cx, st, &mut changed) {
            break;
        }
    }
    st.links.retain_live();
    Ok(rounds)
}

/// Splits the leaves on which the luminaires' first shot falls unevenly (first_shot.rs), round
/// by round until none is left, and integrates those that cannot be split adaptively; returns
/// the rounds.
fn split_unevenly_lit(cx: &Context<'_>, st: &mut State, pass: u32) -> Result<u32> {
    let mut rounds = 0;
    loop {
        let (split, fine) = {
            let r = cx.refiner(&st.tree, &st.b);
            uneven_leaves(&st.tree, &st.b, cx.rho_max, cx.threshold, cx.b_ref, |n| r.can_split(n))
        };
        st.tree.light_finely(&fine, cx.bvh);
        if split.is_empty() {
            return Ok(rounds);
        }
        rounds += 1;
        let when = format!("refinement pass {}, first-shot round {rounds}", pass + 1);
        cx.budget
            .check(st.tree.nodes.len() + 4 * split.len(), st.links.len(), 0, &when)?;
        cx.split(st, split);
    }
}

/// A later pass re-examines every link with the solved radiosity (the same factors and
/// visibility, weighed by the new radiosity): kept, or split at one end (its children's pairs
/// become the frontier).
fn reexamine_links(cx: &Context<'_>, st: &mut State, changed: &mut Vec<bool>, progress: &dyn Progress) {
    let split_at: Vec<u32> = {
        let r = cx.refiner(&st.tree, &st.b);
        let links = &st.links;
        (0..links.len())
            .into_par_iter()
            .map(|k| r.redecide(links, k).unwrap_or(NONE))
            .collect()
    };
    st.pairs += st.links.len() as u64;
    progress.advance(st.links.len() as u64);
    let to_split = split_at.iter().copied().filter(|&n| n != NONE).collect();
    cx.split(st, to_split);
    st.frontier = children_pairs(&st.tree, &st.links.ends, &st.links.clear, &split_at);
    changed.resize(st.tree.nodes.len(), false);
    for (&(p, q, _), &n) in st.links.ends.iter().zip(&split_at) {
        if n == NONE {
            changed[p as usize] = true;
            changed[q as usize] = true;
        }
    }
    st.links.retain(|k| split_at[k] == NONE);
}

/// Decides every pair of the frontier (with the occluder lists `inherited` from the round
/// before), appends the new links, splits the chosen nodes and makes the next frontier; returns
/// the occluder lists that frontier inherits.
fn decide_round(
    cx: &Context<'_>,
    st: &mut State,
    inherited: &[Few],
    changed: &mut Vec<bool>,
    progress: &dyn Progress,
) -> Vec<Few> {
    let refiner = cx.refiner(&st.tree, &st.b);
    let links = &mut st.links;
    // decided a block at a time, so that the factors of pairs that are not linked are held for
    // one block only; the new links are appended in the frontier's order
    let mut decisions: Vec<Decision> = Vec::with_capacity(st.frontier.len());
    // per decision, the occluders its parts inherit (an index into `handed`)
    let mut hand_down: Vec<u32> = Vec::with_capacity(st.frontier.len());
    let mut handed: Vec<Few> = Vec::new();
    for block in st.frontier.chunks(DECIDE_BLOCK) {
        let out: Vec<(Decision, EndFactors, Few)> = block
            .par_iter()
            .map(|&(p, q, clear, from)| {
                let parent = (from != NONE).then(|| inherited[from as usize].list()).flatten();
                refiner.decide(p, q, clear, parent)
            })
            .collect();
        // the new links and the handed-down lists, in the frontier's order, on all threads
        let first = links.len();
        let linked = || {
            block
                .par_iter()
                .zip(&out)
                .filter_map(|(&(p, q, _, _), &(d, f, _))| match d {
                    Decision::Link(g, v, clear) => Some((p, q, g, v, clear, f)),
                    _ => None,
                })
        };
        links.ends.par_extend(linked().map(|(p, q, g, ..)| (p, q, g)));
        links.vis.par_extend(linked().map(|(_, _, _, v, ..)| v));
        links.clear.par_extend(linked().map(|(.., clear, _)| clear));
        links.factors.par_extend(linked().map(|(.., f)| f));
        let mut next = handed.len() as u32;
        hand_down.extend(out.iter().map(|(_, _, few)| {
            if few.list().is_some() {
                next += 1;
                next - 1
            } else {
                NONE
            }
        }));
        handed.par_extend(
            out.par_iter()
                .filter_map(|(_, _, few)| few.list().is_some().then_some(*few)),
        );
        for &(p, q, _) in &links.ends[first..] {
            changed[p as usize] = true;
            changed[q as usize] = true;
        }
        decisions.par_extend(out.into_par_iter().map(|(d, _, _)| d));
    }
    st.pairs += st.frontier.len() as u64;
    st.rays += refiner.rays_cast.into_inner();
    st.shafts += refiner.shafts.into_inner();
    progress.advance(st.frontier.len() as u64);
    // Step: split the chosen nodes in a fixed order (deterministic numbering)
    let to_split = decisions
        .par_iter()
        .filter_map(|d| match d {
            Decision::Split(n, _) => Some(*n),
            _ => None,
        })
        .collect();
    cx.split(st, to_split);
    let tree = &st.tree;
    st.frontier = st
        .frontier
        .par_iter()
        .zip(&decisions)
        .zip(&hand_down)
        .flat_map_iter(|((&(p, q, _, _), d), &few)| {
            let (n, clear, selfish) = match *d {
                Decision::Split(n, clear) => (n, clear, NONE),
                Decision::SplitSelf(n) => (NONE, false, n),
                _ => (NONE, false, NONE),
            };
            let own = (selfish != NONE)
                .then(|| self_pairs(tree, selfish))
                .into_iter()
                .flatten();
            split_pair(tree, p, q, n, clear, few).chain(own)
        })
        .collect();
    changed.resize(st.tree.nodes.len(), false);
    handed
}

/// The aggregate oracle: the light of all a node's links together must fall evenly on it (many
/// small links that each pass the oracle can together vary strongly, as at a concave corner);
/// nodes where it does not are split and the links it hands down become the frontier. Returns
/// whether any node was split.
fn aggregate_round(cx: &Context<'_>, st: &mut State, changed: &mut Vec<bool>) -> bool {
    let (split, pushes) = aggregate_pushes(
        &st.tree,
        &st.b,
        &st.links,
        changed,
        cx.rho_max,
        cx.threshold,
        cx.tolerance,
    );
    changed.fill(false);
    if split.is_empty() {
        return false;
    }
    cx.split(st, split);
    // the pushed links are replaced by pairs of the children at the end they go down at
    // (`pushes` is in link order, as the pairs of a scan of all links would be), and marked
    // dead: removed once the pass is refined, not by moving all links each round
    let tree = &st.tree;
    let links = &st.links;
    st.frontier = pushes
        .par_iter()
        .flat_map_iter(|&(k, n)| {
            let (p, q, _) = links.ends[k as usize];
            split_pair(tree, p, q, n, links.clear[k as usize], NONE)
        })
        .collect();
    changed.resize(st.tree.nodes.len(), false);
    for &(k, _) in &pushes {
        let (p, q, _) = st.links.ends[k as usize];
        changed[p as usize] = true;
        changed[q as usize] = true;
        st.links.bury(k as usize);
    }
    true
}
