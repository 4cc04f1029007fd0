//! The solve: Jacobi gathering over the links with push-pull (push_pull.rs) along the rows of
//! rows.rs, warm-started from the last solution; at the end, the irradiance from reflected light
//! alone (for the image's per-point direct light).

use super::closure::{closure_scales, Overfull};
use super::cluster_solve::ClusterLight;
use super::links::EndFactors;
use super::push_pull::{PushPull, MAX_BANDS};
use super::rows::{patch_rows, slope_rows, Rows, SlopeRows, SolveOrder};
use super::tree::Tree;
use crate::progress::Progress;
use crate::solve::IterationRecord;
use rayon::prelude::*;
use std::time::Instant;

/// Called after every Jacobi sweep with (iteration, elapsed seconds, residual, tree, radiosity).
pub(super) type OnSweep<'a> = dyn FnMut(u64, f64, f64, &Tree, &[f64]) + 'a;

/// The linear operator of one sweep: the rows, their slopes and the solver's numbering.
pub(super) struct Sweep<'a> {
    pub(super) tree: &'a Tree,
    pub(super) order: &'a SolveOrder,
    pub(super) rows: &'a Rows,
    pub(super) slopes: &'a SlopeRows,
    pub(super) clusters: &'a ClusterLight,
}

impl Sweep<'_> {
    /// The clusters' values and source values (`out`, `out_src`: the clusters' part of the
    /// solver's numbering) as the exposed-area means of their children's, bottom up, from the
    /// patches' (`patch_out`, `patch_src`).
    fn pull_clusters(&self, patch_out: &[f64], patch_src: &[f64], out: &mut [f64], out_src: &mut [f64]) {
        let (tree, bands) = (self.tree, self.tree.bands);
        let cl = &tree.clusters;
        for k in (0..cl.list.len()).rev() {
            let (mut w, mut v, mut s) = (0.0, [0.0; MAX_BANDS], [0.0; MAX_BANDS]);
            for &c in &cl.list[k].children {
                let wc = tree.nodes[c as usize].area * tree.exposed[c as usize];
                let (vals, srcs) = if cl.is_cluster(c) {
                    let j = (c - cl.first_node) as usize * bands;
                    (&out[j..j + bands], &out_src[j..j + bands])
                } else {
                    let j = self.order.new_of[c as usize] as usize * bands;
                    (&patch_out[j..j + bands], &patch_src[j..j + bands])
                };
                for b in 0..bands {
                    v[b] += wc * vals[b];
                    s[b] += wc * srcs[b];
                }
                w += wc;
            }
            for b in 0..bands {
                out[k * bands + b] = if w > 0.0 { v[b] / w } else { 0.0 };
                out_src[k * bands + b] = if w > 0.0 { s[b] / w } else { 0.0 };
            }
        }
    }

    /// Gathers from `src` and pushes the irradiance down every root, each leaf's new value and
    /// source value given by `leaf` (new index, tree index, irradiance); the values are pulled
    /// up as exposed-area means into `out` and `out_src`. Returns the largest change against
    /// `before` and the largest value, over exposed leaves, and the first leaf (new index) whose
    /// value is not finite, if any.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn run<L>(
        &self,
        src: &[f64],
        before: &[f64],
        gathered: &mut [f64],
        gathered_slopes: &mut [[f64; 2]],
        out: &mut [f64],
        out_src: &mut [f64],
        leaf: &L,
    ) -> (f64, f64, Option<u32>)
    where
        L: Fn(u32, usize, &[f64; MAX_BANDS]) -> ([f64; MAX_BANDS], [f64; MAX_BANDS]) + Sync,
    {
        let bands = self.tree.bands;
        // Step: gather irradiance along links, and what clusters bring to each root
        self.rows.gather(src, bands, gathered);
        self.slopes.gather(src, bands, gathered_slopes);
        let down = self.clusters.gather(self.tree, self.order, src, gathered);
        // Step: push-pull per root, each into its own block of the new values
        let patches = *self.order.starts.last().unwrap_or(&0) as usize * bands;
        let (out, out_clusters) = out.split_at_mut(patches);
        let (out_src, out_src_clusters) = out_src.split_at_mut(patches);
        let mut blocks = Vec::with_capacity(self.order.starts.len() - 1);
        let (mut rest, mut rest_src) = (&mut out[..], &mut out_src[..]);
        for w in self.order.starts.windows(2) {
            let len = (w[1] - w[0]) as usize * bands;
            let (block, tail) = rest.split_at_mut(len);
            let (block_src, tail_src) = rest_src.split_at_mut(len);
            blocks.push((w[0], block, block_src));
            rest = tail;
            rest_src = tail_src;
        }
        let (gathered, gathered_slopes) = (&*gathered, &*gathered_slopes);
        let result = blocks
            .into_par_iter()
            .map(|(start, out, out_src)| {
                let mut walk = PushPull {
                    tree: self.tree,
                    order: self.order,
                    gathered,
                    slopes: gathered_slopes,
                    slope_row: &self.slopes.row_of,
                    b: before,
                    start,
                    out,
                    out_src,
                    leaf,
                    change: 0.0,
                    bmax: 0.0,
                    bad: None,
                };
                let mut from_clusters = [0.0; MAX_BANDS];
                from_clusters[..bands].copy_from_slice(&down[start as usize * bands..(start as usize + 1) * bands]);
                walk.node(start, &from_clusters, None);
                (walk.change, walk.bmax, walk.bad)
            })
            .reduce(
                || (0.0, 0.0, None),
                |x, y| (x.0.max(y.0), x.1.max(y.1), x.2.into_iter().chain(y.2).min()),
            );
        // Step: the clusters' values, the exposed-area means of their children's, bottom up
        let (head, head_src) = (&*out, &*out_src);
        self.pull_clusters(head, head_src, out_clusters, out_src_clusters);
        result
    }
}

/// What [`gather_solve`] did: the iterations so far, whether it converged or was cancelled, and
/// the leaves whose factors summed above [`MAX_SUM`].
pub(super) struct Gathered {
    pub(super) iterations: u64,
    pub(super) converged: bool,
    pub(super) cancelled: bool,
    pub(super) overfull: Overfull,
}

/// Jacobi gathering over the links with push-pull, warm-started from `b`; in a closed scene
/// (`closed`; `closure`: what is known of each leaf's closure) the factors of every exposed leaf that
/// did not leak are scaled to sum to one (see closure.rs). Returns what it did ([`Gathered`]),
/// or the first node whose radiosity is not a finite number and that value.
#[allow(clippy::too_many_arguments)]
pub(super) fn gather_solve(
    tree: &Tree,
    links: &[(u32, u32, f32)],
    vis: &[f32],
    factors: &[EndFactors],
    closure: &[u8],
    closed: bool,
    b: &mut [f64],
    settings: &crate::scene::SolverSettings,
    progress: &dyn Progress,
    started: Instant,
    mut iterations: u64,
    history: &mut Vec<IterationRecord>,
    on_sweep: &mut OnSweep<'_>,
    indirect: Option<&mut Vec<f64>>,
) -> Result<Gathered, (u32, f64)> {
    let bands = tree.bands;
    let n = tree.nodes.len();
    // Step: the nodes renumbered root by root, each root's subtree in one block: push-pull
    // then writes disjoint blocks in parallel, and the gather reads the radiosity of nearby
    // nodes from nearby memory (a room's roots are numbered together)
    let order = SolveOrder::new(tree);
    // Step: both directions of every link, grouped by receiver (CSR), in the new numbering
    let rows = patch_rows(tree, links, &order);
    let slopes = slope_rows(tree, links, vis, factors, &order);
    let cluster_light = ClusterLight::new(tree, links, vis, &order);
    let sweep = Sweep {
        tree,
        order: &order,
        rows: &rows,
        slopes: &slopes,
        clusters: &cluster_light,
    };
    let mut gathered = vec![0.0; n * bands];
    let mut gathered_slopes = vec![[0.0; 2]; slopes.rows.len() * bands];
    // Step: the closure scales of the leaves (receiver and source)
    let (recv, send, overfull) = closure_scales(&sweep, closure, closed, &mut gathered, &mut gathered_slopes, progress);
    let cap = settings.max_iterations.unwrap_or(10_000);
    let tol = settings.tolerance;
    progress.start("solve (hierarchical)", 0);
    let mut cur = vec![0.0; n * bands];
    order.to_new(b, &mut cur, bands);
    // the source values: the radiosity scaled at the leaves (inner nodes take theirs from the
    // first sweep's pull)
    let mut cur_src = cur.clone();
    for (k, v) in cur_src.chunks_mut(bands).enumerate() {
        v.iter_mut().for_each(|x| *x *= send[k]);
    }
    let mut next = vec![0.0; n * bands];
    let mut next_src = vec![0.0; n * bands];
    let leaf = |k: u32, old: usize, acc: &[f64; MAX_BANDS]| {
        let root = &tree.roots[tree.nodes[old].root as usize];
        let (r, s) = (recv[k as usize], send[k as usize]);
        let (mut up, mut src) = ([0.0; MAX_BANDS], [0.0; MAX_BANDS]);
        // the luminaires' first shot is the leaf's own (not scaled by closure: no factor carries it)
        let lit = tree.lit.at(old);
        for c in 0..bands {
            up[c] = root.emission[c] + root.reflectance[c] * (r * acc[c] + lit);
            src[c] = s * up[c];
        }
        (up, src)
    };
    let mut sweeps = 0u64;
    let converged = loop {
        if progress.cancelled() {
            progress.finish();
            return Ok(Gathered {
                iterations,
                converged: false,
                cancelled: true,
                overfull,
            });
        }
        let (change, bmax, bad) = sweep.run(
            &cur_src,
            &cur,
            &mut gathered,
            &mut gathered_slopes,
            &mut next,
            &mut next_src,
            &leaf,
        );
        if let Some(k) = bad {
            progress.finish();
            let at = k as usize * bands..(k as usize + 1) * bands;
            let value = next[at.clone()]
                .iter()
                .chain(&next_src[at])
                .copied()
                .find(|v| !v.is_finite());
            return Err((order.old_of[k as usize], value.unwrap_or(f64::NAN)));
        }
        std::mem::swap(&mut cur, &mut next);
        std::mem::swap(&mut cur_src, &mut next_src);
        order.to_old(&cur, b, bands);
        iterations += 1;
        sweeps += 1;
        let residual = change / bmax.max(1e-300);
        let elapsed = started.elapsed().as_secs_f64();
        history.push(IterationRecord {
            iteration: iterations,
            elapsed,
            residual,
            unshot: residual,
        });
        on_sweep(iterations, elapsed, residual, tree, b);
        progress.advance(1);
        if residual < tol {
            break true;
        }
        if sweeps >= cap {
            break false;
        }
    };
    progress.finish();
    // Step: the irradiance from reflected light, F (B − E)
    if let Some(out) = indirect {
        let scratch = Scratch {
            gathered: &mut gathered,
            gathered_slopes: &mut gathered_slopes,
            next: &mut next,
            next_src: &mut next_src,
        };
        *out = reflected_irradiance(&sweep, &recv, &send, &cur_src, &cur, scratch);
    }
    Ok(Gathered {
        iterations,
        converged,
        cancelled: false,
        overfull,
    })
}

/// Buffers a sweep overwrites: the gathered values and slopes, and two value buffers.
struct Scratch<'a> {
    gathered: &'a mut [f64],
    gathered_slopes: &'a mut [[f64; 2]],
    next: &'a mut [f64],
    next_src: &'a mut [f64],
}

/// The irradiance from reflected light, F (B − E), per node and band (tree numbering) of the
/// converged sources `src` (solver numbering; `before` the values, for the sweeps' change):
/// two more sweeps, one that pulls the emission's source values up the tree and one that
/// gathers the difference (the gather and the push are linear in the sources).
fn reflected_irradiance(
    sweep: &Sweep<'_>,
    recv: &[f64],
    send: &[f64],
    src: &[f64],
    before: &[f64],
    scratch: Scratch<'_>,
) -> Vec<f64> {
    let Scratch {
        gathered,
        gathered_slopes,
        next,
        next_src,
    } = scratch;
    let (tree, bands) = (sweep.tree, sweep.tree.bands);
    let emitted = |k: u32, old: usize, _acc: &[f64; MAX_BANDS]| {
        let root = &tree.roots[tree.nodes[old].root as usize];
        let (mut up, mut e) = ([0.0; MAX_BANDS], [0.0; MAX_BANDS]);
        for c in 0..bands {
            up[c] = root.emission[c];
            e[c] = send[k as usize] * up[c];
        }
        (up, e)
    };
    sweep.run(src, before, gathered, gathered_slopes, next, next_src, &emitted);
    let reflected: Vec<f64> = src.iter().zip(next_src.iter()).map(|(b, e)| b - e).collect();
    let irradiance = |k: u32, _old: usize, acc: &[f64; MAX_BANDS]| {
        let mut h = [0.0; MAX_BANDS];
        for c in 0..bands {
            h[c] = recv[k as usize] * acc[c];
        }
        (h, [0.0; MAX_BANDS])
    };
    sweep.run(
        &reflected,
        before,
        gathered,
        gathered_slopes,
        next,
        next_src,
        &irradiance,
    );
    let mut out = vec![0.0; tree.nodes.len() * bands];
    sweep.order.to_old(next, &mut out, bands);
    out
}
