//! The solve: Jacobi gathering over the links with push-pull (irradiance gathered at a node
//! pushed down to its leaves, as a linear function where the link's light is; radiosity pulled
//! up as the exposed-area mean).

use super::closure::{Overfull, MAX_SUM, MIN_SCALED_SUM, SYMMETRIC_STEPS, TIGHT};
use super::cluster_solve::ClusterLight;
use super::links::{both_ends, EndFactors};
use super::oracle::linear_fit;
use super::tree::{Tree, NONE};
use crate::progress::Progress;
use crate::solve::IterationRecord;
use rayon::prelude::*;
use std::time::Instant;

/// Called after every Jacobi sweep with (iteration, elapsed seconds, residual, tree, radiosity).
pub(super) type OnSweep<'a> = dyn FnMut(u64, f64, f64, &Tree, &[f64]) + 'a;

/// Most colour bands (values are kept on the stack during push-pull).
pub(super) const MAX_BANDS: usize = 16;

/// The gather's rows: both directions of every link grouped by receiver (CSR) in the solver's
/// numbering, each entry a source and its factor per unit of the receiver's exposed area.
pub(super) struct Rows {
    pub(super) count: Vec<u32>,
    pub(super) from: Vec<u32>,
    pub(super) fac: Vec<f32>,
}

impl Rows {
    /// Irradiance gathered along the rows from the source values `src` (`bands` per node).
    fn gather(&self, src: &[f64], bands: usize, out: &mut [f64]) {
        let (count, from, fac) = (&self.count, &self.from, &self.fac);
        match bands {
            1 => gather::<1>(count, from, fac, src, out),
            3 => gather::<3>(count, from, fac, src, out),
            _ => out.par_chunks_mut(bands).enumerate().for_each(|(i, g)| {
                g.iter_mut().for_each(|x| *x = 0.0);
                for k in count[i] as usize..count[i + 1] as usize {
                    let s = from[k] as usize;
                    let f = fac[k] as f64;
                    for c in 0..bands {
                        g[c] += f * src[s * bands + c];
                    }
                }
            }),
        }
    }
}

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
    fn run<L>(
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
/// (`closure`: what is known of each leaf's closure) the factors of every exposed leaf that
/// did not leak are scaled to sum to one (see closure.rs). Returns what it did ([`Gathered`]),
/// or the first node whose radiosity is not a finite number and that value.
#[allow(clippy::too_many_arguments)]
pub(super) fn gather_solve(
    tree: &Tree,
    links: &[(u32, u32, f32)],
    vis: &[f32],
    factors: &[EndFactors],
    closure: Option<&[u8]>,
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
    let (recv, send, overfull) = closure_scales(&sweep, closure, &mut gathered, &mut gathered_slopes, progress);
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
        for c in 0..bands {
            up[c] = root.emission[c] + root.reflectance[c] * (r * acc[c]);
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

/// Both directions of every link between patches, grouped by receiver (CSR) in the solver's
/// numbering, with factors per unit of the receiver's exposed area (each node's own burial
/// estimate, by which its links' rays decide which ends to test for burial: visibility.rs); a
/// wholly buried end receives nothing. Links with a cluster end carry their light apart
/// (cluster_solve.rs).
fn patch_rows(tree: &Tree, links: &[(u32, u32, f32)], order: &SolveOrder) -> Rows {
    let n = tree.nodes.len();
    let exposed_area = |i: u32| tree.nodes[i as usize].area * tree.exposed_points[i as usize];
    let cl = &tree.clusters;
    let patch_links: Vec<u32> = if cl.list.is_empty() {
        Vec::new()
    } else {
        (0..links.len() as u32)
            .into_par_iter()
            .filter(|&k| {
                let (p, q, _) = links[k as usize];
                !cl.is_cluster(p) && !cl.is_cluster(q)
            })
            .collect()
    };
    let (count, entries) = both_ends(
        n,
        if cl.list.is_empty() {
            links.len()
        } else {
            patch_links.len()
        },
        |k| {
            if cl.list.is_empty() {
                links[k]
            } else {
                links[patch_links[k] as usize]
            }
        },
        |i| order.new_of[i as usize],
        |_, receiver, source, g| {
            let a = exposed_area(receiver);
            (
                order.new_of[source as usize],
                if a > 0.0 { (g as f64 / a) as f32 } else { 0.0 },
            )
        },
    );
    let (from, fac): (Vec<u32>, Vec<f32>) = entries.into_iter().unzip();
    Rows { count, from, fac }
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

/// The receiver and source scales of every leaf (new numbering; 1 for inner nodes and buried
/// leaves): symmetric Sinkhorn steps, then a receiver-only step that makes the factors of each
/// leaf of a closed scene (`closure` given) sum to one, and those of every other leaf sum to at
/// most [`MAX_SUM`] (see closure.rs). Says how many leaves' factors summed above that.
fn closure_scales(
    sweep: &Sweep<'_>,
    closure: Option<&[u8]>,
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
            let tight = closure.is_some_and(|c| c.get(old).is_none_or(|&v| v <= TIGHT));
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
    // Step: the sums as they are, to report the leaves over MAX_SUM
    let sums = |_k: u32, _old: usize, acc: &[f64; MAX_BANDS]| ([acc[0]; MAX_BANDS], [1.0; MAX_BANDS]);
    sweep.run(&src, &src, gathered, gathered_slopes, &mut out, &mut out_src, &sums);
    for k in (0..n).filter(|&k| kind[k] > 0) {
        let sum = out[k * bands];
        if sum > MAX_SUM {
            overfull.leaves += 1;
            overfull.largest = overfull.largest.max(sum);
        }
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
    if overfull.leaves > 0 {
        progress.message(&format!(
            "closure: the factors of {} leaves summed above {MAX_SUM} (largest {:.3}), capped at {MAX_SUM}",
            overfull.leaves, overfull.largest
        ));
    }
    (recv, s, overfull)
}

/// The slopes over (s, t) of the light that links bring to inner quad nodes (from the link's
/// factors at the receiver's five points), for the linear push of push-pull, in rows by receiver
/// in the solver's numbering; leaves and triangles take their light as even. Only the links
/// with such an end are grouped. None without `factors`.
fn slope_rows(
    tree: &Tree,
    links: &[(u32, u32, f32)],
    vis: &[f32],
    factors: &[EndFactors],
    order: &SolveOrder,
) -> SlopeRows {
    let n = tree.nodes.len();
    let exposed_area = |i: u32| tree.nodes[i as usize].area * tree.exposed_points[i as usize];
    let slope_end = |k: usize, receiver: u32, source: u32| {
        !factors.is_empty()
            && vis[k] >= 1.0
            && !tree.clusters.is_cluster(receiver)
            && !tree.clusters.is_cluster(source)
            && tree.nodes[receiver as usize].first_child != NONE
            && tree.exposed[receiver as usize] >= 1.0
            && exposed_area(receiver) > 0.0
            && tree.linear_light(receiver, source)
    };
    let sloped: Vec<u32> = (0..links.len() as u32)
        .into_par_iter()
        .filter(|&k| {
            let (p, q, _) = links[k as usize];
            slope_end(k as usize, p, q) || slope_end(k as usize, q, p)
        })
        .collect();
    let (slope_count, slope_entries) = both_ends(
        n,
        sloped.len(),
        |j| links[sloped[j] as usize],
        |i| order.new_of[i as usize],
        |j, receiver, source, g| {
            let k = sloped[j] as usize;
            if !slope_end(k, receiver, source) {
                return (NONE, [0.0f32; 2]);
            }
            let end = if links[k].0 == receiver { 0 } else { 1 };
            let (rs, rt) = relative_slopes(&factors[k].end(end));
            let f = g as f64 / exposed_area(receiver);
            (order.new_of[source as usize], [(f * rs) as f32, (f * rt) as f32])
        },
    );
    drop(sloped);
    SlopeRows::compact(&slope_count, &slope_entries)
}

/// The gather of [`gather_solve`] for `B` bands known at compile time (the common one and
/// three): the band loop unrolled and one bounds check per entry. The same sums in the same
/// order as the general loop, so the same bits.
pub(super) fn gather<const B: usize>(count: &[u32], src: &[u32], fac: &[f32], b: &[f64], out: &mut [f64]) {
    let (b, _) = b.as_chunks::<B>();
    let (out, _) = out.as_chunks_mut::<B>();
    out.par_iter_mut().enumerate().for_each(|(i, g)| {
        let mut acc = [0.0; B];
        for k in count[i] as usize..count[i + 1] as usize {
            let f = fac[k] as f64;
            let v = &b[src[k] as usize];
            for c in 0..B {
                acc[c] += f * v[c];
            }
        }
        *g = acc;
    });
}

/// The entries of the solve's rows that bring light with a slope (to inner quad nodes), in
/// rows of their own: most rows (leaves) have none, and the gather of slopes reads only these.
pub(super) struct SlopeRows {
    /// The receiver (new index) of each row.
    pub(super) rows: Vec<u32>,
    /// The row of each new index ([`NONE`]: none).
    pub(super) row_of: Vec<u32>,
    /// `count[r]..count[r + 1]` are the entries of row r.
    pub(super) count: Vec<u32>,
    pub(super) src: Vec<u32>,
    /// Slopes along s and t of the factor (per unit of exposed area).
    pub(super) slope: Vec<[f32; 2]>,
}

impl SlopeRows {
    /// From rows of (source, slope) entries (source [`NONE`] or slope zero: none).
    pub(super) fn compact(count: &[u32], entries: &[(u32, [f32; 2])]) -> SlopeRows {
        let n = count.len() - 1;
        let some = |k: usize| entries[k].0 != NONE && entries[k].1 != [0.0; 2];
        let rows: Vec<u32> = (0..n as u32)
            .into_par_iter()
            .filter(|&i| (count[i as usize] as usize..count[i as usize + 1] as usize).any(some))
            .collect();
        let mut row_of = vec![NONE; n];
        for (r, &i) in rows.iter().enumerate() {
            row_of[i as usize] = r as u32;
        }
        let per_row: Vec<Vec<(u32, [f32; 2])>> = rows
            .par_iter()
            .map(|&i| {
                (count[i as usize] as usize..count[i as usize + 1] as usize)
                    .filter(|&k| some(k))
                    .map(|k| entries[k])
                    .collect()
            })
            .collect();
        let mut c = Vec::with_capacity(rows.len() + 1);
        c.push(0u32);
        let total = per_row.iter().map(Vec::len).sum();
        let mut src = Vec::with_capacity(total);
        let mut slope = Vec::with_capacity(total);
        for r in per_row {
            for (a, b) in r {
                src.push(a);
                slope.push(b);
            }
            c.push(src.len() as u32);
        }
        SlopeRows {
            rows,
            row_of,
            count: c,
            src,
            slope,
        }
    }

    /// The slopes of the irradiance gathered from radiosity `b` (`bands` per node), per row.
    pub(super) fn gather(&self, b: &[f64], bands: usize, out: &mut [[f64; 2]]) {
        match bands {
            1 => return self.gather_for::<1>(b, out),
            3 => return self.gather_for::<3>(b, out),
            _ => {}
        }
        out.par_chunks_mut(bands).enumerate().for_each(|(r, g)| {
            g.iter_mut().for_each(|x| *x = [0.0; 2]);
            for k in self.count[r] as usize..self.count[r + 1] as usize {
                let [fs, ft] = self.slope[k];
                let v = &b[self.src[k] as usize * bands..(self.src[k] as usize + 1) * bands];
                for c in 0..bands {
                    g[c][0] += fs as f64 * v[c];
                    g[c][1] += ft as f64 * v[c];
                }
            }
        });
    }

    /// [`SlopeRows::gather`] for `B` bands known at compile time (the same sums in the same order).
    pub(super) fn gather_for<const B: usize>(&self, b: &[f64], out: &mut [[f64; 2]]) {
        let (b, _) = b.as_chunks::<B>();
        let (out, _) = out.as_chunks_mut::<B>();
        out.par_iter_mut().enumerate().for_each(|(r, g)| {
            let mut acc = [[0.0; 2]; B];
            for k in self.count[r] as usize..self.count[r + 1] as usize {
                let [fs, ft] = self.slope[k];
                let v = &b[self.src[k] as usize];
                for c in 0..B {
                    acc[c][0] += fs as f64 * v[c];
                    acc[c][1] += ft as f64 * v[c];
                }
            }
            *g = acc;
        });
    }
}

/// Centre of each child of a quad node in the parent's (s, t), less the parent's centre (the
/// order of [`Node::children`], whose children keep the parent's directions of s and t).
pub(super) const CHILD_OFFSET: [(f64, f64); 4] = [(-0.25, -0.25), (0.25, -0.25), (0.25, 0.25), (-0.25, 0.25)];

/// The slopes over (s, t) of the least-squares linear function of the values at the points
/// [`AT`], relative to their mean, limited so that the function stays non-negative over the
/// node (|s slope| + |t slope| ≤ 2); zero where the mean is not positive.
pub(super) fn relative_slopes(f: &[f64; 5]) -> (f64, f64) {
    let (mean, ds, dt) = linear_fit(f);
    if mean <= 0.0 || !mean.is_finite() {
        return (0.0, 0.0);
    }
    let (rs, rt) = (ds / (1.6 * mean), dt / (1.6 * mean));
    let l = rs.abs() + rt.abs();
    if l > 2.0 {
        (2.0 * rs / l, 2.0 * rt / l)
    } else {
        (rs, rt)
    }
}

/// The solver's numbering of the nodes: root by root (in index order), each root's subtree
/// breadth first, so that every subtree is one block and a node's four children stay adjacent.
pub(super) struct SolveOrder {
    /// New index of each node.
    pub(super) new_of: Vec<u32>,
    /// Node of each new index.
    pub(super) old_of: Vec<u32>,
    /// First new index of each root's block, and the number of patch nodes at the end (the
    /// clusters come after them).
    pub(super) starts: Vec<u32>,
    /// New index of the first child of each new index ([`NONE`] for a leaf).
    pub(super) first_child: Vec<u32>,
}

impl SolveOrder {
    pub(super) fn new(tree: &Tree) -> SolveOrder {
        let n = tree.nodes.len();
        let mut old_of = Vec::with_capacity(n);
        let mut starts = Vec::new();
        for r in 0..n {
            if tree.nodes[r].depth != 0 || tree.clusters.is_cluster(r as u32) {
                continue;
            }
            starts.push(old_of.len() as u32);
            old_of.push(r as u32);
            let mut k = old_of.len() - 1;
            while k < old_of.len() {
                let first = tree.nodes[old_of[k] as usize].first_child;
                if first != NONE {
                    old_of.extend(first..first + 4);
                }
                k += 1;
            }
        }
        starts.push(old_of.len() as u32);
        // the clusters last, each its own (they are pushed and pulled apart from the roots)
        let first_cluster = tree.clusters.first_node;
        old_of.extend(first_cluster..first_cluster + tree.clusters.list.len() as u32);
        assert_eq!(old_of.len(), n, "every node lies below one root or is a cluster");
        let mut new_of = vec![0u32; n];
        for (k, &o) in old_of.iter().enumerate() {
            new_of[o as usize] = k as u32;
        }
        let first_child = old_of
            .iter()
            .map(|&o| match tree.nodes[o as usize].first_child {
                _ if tree.clusters.is_cluster(o) => NONE,
                NONE => NONE,
                c => new_of[c as usize],
            })
            .collect();
        SolveOrder {
            new_of,
            old_of,
            starts,
            first_child,
        }
    }

    /// Per-node values (`bands` each) from the tree's numbering into the solver's.
    pub(super) fn to_new(&self, old: &[f64], new: &mut [f64], bands: usize) {
        new.par_chunks_mut(bands)
            .zip(&self.old_of)
            .for_each(|(v, &o)| v.copy_from_slice(&old[o as usize * bands..(o as usize + 1) * bands]));
    }

    /// Per-node values from the solver's numbering back into the tree's.
    pub(super) fn to_old(&self, new: &[f64], old: &mut [f64], bands: usize) {
        old.par_chunks_mut(bands)
            .zip(&self.new_of)
            .for_each(|(v, &k)| v.copy_from_slice(&new[k as usize * bands..(k as usize + 1) * bands]));
    }
}

/// One root's push-pull, in the solver's numbering: the irradiance gathered above a node is
/// pushed down to its leaves, and radiosity pulled up as the exposed-area mean, into the root's
/// block of the new radiosity.
pub(super) struct PushPull<'a, L> {
    pub(super) tree: &'a Tree,
    pub(super) order: &'a SolveOrder,
    pub(super) gathered: &'a [f64],
    /// Slopes of the gathered irradiance, per row of [`SlopeRows`] and band.
    pub(super) slopes: &'a [[f64; 2]],
    /// The row of each new index in `slopes` ([`NONE`]: no slope gathered).
    pub(super) slope_row: &'a [u32],
    /// The radiosity of the sweep before.
    pub(super) b: &'a [f64],
    /// The root's first new index, and its block of the new radiosity and source values.
    pub(super) start: u32,
    pub(super) out: &'a mut [f64],
    pub(super) out_src: &'a mut [f64],
    /// A leaf's new value and source value from (new index, tree index, irradiance).
    pub(super) leaf: &'a L,
    /// Largest change and largest value at exposed leaves.
    pub(super) change: f64,
    pub(super) bmax: f64,
    /// The first leaf (new index) whose value is not finite.
    pub(super) bad: Option<u32>,
}

impl<L> PushPull<'_, L>
where
    L: Fn(u32, usize, &[f64; MAX_BANDS]) -> ([f64; MAX_BANDS], [f64; MAX_BANDS]) + Sync,
{
    /// The new value and source value of new index `k`, `down` being the irradiance gathered
    /// above it (at the node's centre) and `down_slope` its slopes over the node's (s, t), if any.
    pub(super) fn node(
        &mut self,
        k: u32,
        down: &[f64; MAX_BANDS],
        down_slope: Option<&[[f64; 2]; MAX_BANDS]>,
    ) -> ([f64; MAX_BANDS], [f64; MAX_BANDS]) {
        let tree = self.tree;
        let bands = tree.bands;
        let old = self.order.old_of[k as usize] as usize;
        let node = &tree.nodes[old];
        let mut acc = [0.0; MAX_BANDS];
        for c in 0..bands {
            acc[c] = down[c] + self.gathered[k as usize * bands + c];
        }
        let mut up = [0.0; MAX_BANDS];
        let mut up_src = [0.0; MAX_BANDS];
        let first = self.order.first_child[k as usize];
        if first == NONE {
            (up, up_src) = (self.leaf)(k, old, &acc);
            if self.bad.is_none() && !up[..bands].iter().chain(&up_src[..bands]).all(|v| v.is_finite()) {
                self.bad = Some(k);
            }
            if tree.exposed[old] > 0.0 {
                for c in 0..bands {
                    self.change = self.change.max((up[c] - self.b[k as usize * bands + c]).abs());
                    self.bmax = self.bmax.max(up[c].abs());
                }
            }
        } else {
            // the slopes of the light over this node (pushed from above and gathered here), half
            // of them for the children, and the children's centre of area in (s, t), so that the
            // linear function keeps the node's mean over unequal children (a trapezoid): zero
            // for a parallelogram's four equal children, exactly
            let row = self.slope_row[k as usize];
            let sloped = !node.triangle && (down_slope.is_some() || row != NONE);
            let mut slope = [[0.0; 2]; MAX_BANDS];
            let mut half = [[0.0; 2]; MAX_BANDS];
            let mut centre = (0.0, 0.0);
            if sloped {
                for c in 0..bands {
                    let d = down_slope.map_or([0.0; 2], |d| d[c]);
                    let g = if row == NONE {
                        [0.0; 2]
                    } else {
                        self.slopes[row as usize * bands + c]
                    };
                    slope[c] = [d[0] + g[0], d[1] + g[1]];
                    half[c] = [0.5 * slope[c][0], 0.5 * slope[c][1]];
                }
                let mut w_all = 0.0;
                for (j, c) in (first..first + 4).enumerate() {
                    let co = self.order.old_of[c as usize] as usize;
                    let w = tree.nodes[co].area * tree.exposed[co];
                    centre.0 += w * CHILD_OFFSET[j].0;
                    centre.1 += w * CHILD_OFFSET[j].1;
                    w_all += w;
                }
                centre = if w_all > 0.0 {
                    (centre.0 / w_all, centre.1 / w_all)
                } else {
                    (0.0, 0.0)
                };
            }
            let mut wsum = 0.0;
            let mut plain = [0.0; MAX_BANDS];
            let mut plain_src = [0.0; MAX_BANDS];
            for (j, c) in (first..first + 4).enumerate() {
                let co = self.order.old_of[c as usize] as usize;
                let w = tree.nodes[co].area * tree.exposed[co];
                let (v, v_src) = if sloped {
                    // the linear function at the child's centre, its slopes halved with its size
                    let (ds, dt) = (CHILD_OFFSET[j].0 - centre.0, CHILD_OFFSET[j].1 - centre.1);
                    let mut mean = [0.0; MAX_BANDS];
                    for b in 0..bands {
                        mean[b] = acc[b] + slope[b][0] * ds + slope[b][1] * dt;
                    }
                    self.node(c, &mean, Some(&half))
                } else {
                    self.node(c, &acc, None)
                };
                for j in 0..bands {
                    up[j] += w * v[j];
                    plain[j] += 0.25 * v[j];
                    up_src[j] += w * v_src[j];
                    plain_src[j] += 0.25 * v_src[j];
                }
                wsum += w;
            }
            if wsum > 0.0 {
                for j in 0..bands {
                    up[j] /= wsum;
                    up_src[j] /= wsum;
                }
            } else {
                up = plain;
                up_src = plain_src;
            }
        }
        let at = (k - self.start) as usize * bands;
        self.out[at..at + bands].copy_from_slice(&up[..bands]);
        self.out_src[at..at + bands].copy_from_slice(&up_src[..bands]);
        (up, up_src)
    }
}
