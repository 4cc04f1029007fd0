//! The links of the hierarchy and their bookkeeping: the oracle's factors kept with each link
//! (bfloat16), in-place removal in order on all threads, and the links grouped by node.

use super::tree::{Tree, NONE};
use rayon::prelude::*;

/// A pair of nodes to examine; whether it is known to see itself wholly (an ancestor pair's
/// shaft was empty); and the occluder list of its parent pair ([`Few`], an index into the
/// round's lists, or [`NONE`]), which holds every occluder of its own shaft.
pub(super) type Candidate = (u32, u32, bool, u32);

/// Factors from the points [`AT`] of each end of a link toward the other (at p's five, then at
/// q's five), in bfloat16: kept with the link, so that neither the aggregate oracle nor the next
/// pass integrates them again. Eight bits of mantissa (0.4%) are more than an oracle that
/// decides where to refine needs, and at 20 bytes a link they cost half of what f32 would (38 M
/// links at a million elements).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct EndFactors([u16; 10]);

impl EndFactors {
    pub(super) fn pack(f: &[[f64; 5]; 2]) -> EndFactors {
        let mut out = [0u16; 10];
        for (o, &x) in out.iter_mut().zip(f.iter().flatten()) {
            *o = to_bf16(x);
        }
        EndFactors(out)
    }

    /// The factors at end `e` (0: p, 1: q).
    #[inline]
    pub(super) fn end(&self, e: usize) -> [f64; 5] {
        let mut f = [0.0; 5];
        for (f, &h) in f.iter_mut().zip(&self.0[5 * e..5 * e + 5]) {
            *f = from_bf16(h);
        }
        f
    }
}

/// `x` rounded to bfloat16 (to nearest, ties to even); factors are finite and small.
#[inline]
pub(super) fn to_bf16(x: f64) -> u16 {
    let bits = (x as f32).to_bits();
    ((bits + 0x7fff + ((bits >> 16) & 1)) >> 16) as u16
}

#[inline]
pub(super) fn from_bf16(h: u16) -> f64 {
    f32::from_bits((h as u32) << 16) as f64
}

/// The visible fraction of a dead link (see [`Links::bury`]); a live one's is in [0, 1].
pub(super) const DEAD: f32 = -1.0;

/// The links of the hierarchy, one entry per link in each vector.
#[derive(Default)]
pub(super) struct Links {
    /// (p, q, coupling G = A_p F_pq with visibility).
    pub(super) ends: Vec<(u32, u32, f32)>,
    /// Visible fraction.
    pub(super) vis: Vec<f32>,
    /// Known to be wholly visible (its shaft, or an ancestor pair's, was empty).
    pub(super) clear: Vec<bool>,
    /// The oracle's factors (emptied once the last pass is refined).
    pub(super) factors: Vec<EndFactors>,
}

impl Links {
    pub(super) fn len(&self) -> usize {
        self.ends.len()
    }

    /// Marks link `k` dead (its visible fraction negative): the aggregate oracle skips it and
    /// [`Links::retain_live`] removes it.
    pub(super) fn bury(&mut self, k: usize) {
        self.vis[k] = DEAD;
    }

    pub(super) fn is_live(&self, k: usize) -> bool {
        self.vis[k] >= 0.0
    }

    /// Removes the dead links, keeping the others in order.
    pub(super) fn retain_live(&mut self) {
        let live: Vec<bool> = self.vis.par_iter().map(|&v| v >= 0.0).collect();
        if live.iter().all(|&l| l) {
            return;
        }
        self.retain(|k| live[k]);
    }

    /// Keeps the links for which `keep(k)` holds, in order, in place (a copy would hold the
    /// links twice at the peak of refinement).
    pub(super) fn retain(&mut self, keep: impl Fn(usize) -> bool + Sync) {
        par_retain(&mut self.ends, &keep);
        par_retain(&mut self.vis, &keep);
        par_retain(&mut self.clear, &keep);
        par_retain(&mut self.factors, &keep);
    }
}

/// `v.retain` by index, in place and in order, on all threads: every block of [`RETAIN_BLOCK`]
/// compacts itself in parallel, then the blocks' kept runs are moved down one after another (a
/// `memmove` per block). The result does not depend on the thread count.
pub(super) fn par_retain<T: Copy + Send>(v: &mut Vec<T>, keep: &(impl Fn(usize) -> bool + Sync)) {
    let kept: Vec<usize> = v
        .par_chunks_mut(RETAIN_BLOCK)
        .enumerate()
        .map(|(c, block)| {
            let base = c * RETAIN_BLOCK;
            let mut w = 0;
            for r in 0..block.len() {
                if keep(base + r) {
                    block[w] = block[r];
                    w += 1;
                }
            }
            w
        })
        .collect();
    let mut to = 0;
    for (c, &w) in kept.iter().enumerate() {
        let from = c * RETAIN_BLOCK;
        if from != to {
            v.copy_within(from..from + w, to);
        }
        to += w;
    }
    v.truncate(to);
}

/// Elements per block of [`par_retain`].
pub(super) const RETAIN_BLOCK: usize = 1 << 16;

/// The pairs of the children of `n` (one end of the pair (p, q): a patch's four, a cluster's
/// two) with the other end, handed the occluder list `few`; none when `n` is [`NONE`].
#[inline]
pub(super) fn split_pair(
    tree: &Tree,
    p: u32,
    q: u32,
    n: u32,
    clear: bool,
    few: u32,
) -> impl Iterator<Item = Candidate> {
    let (children, count) = if n == NONE { ([NONE; 4], 0) } else { tree.children_of(n) };
    children
        .into_iter()
        .take(count)
        .map(move |c| if n == p { (c, q, clear, few) } else { (p, c, clear, few) })
}

/// The pairs of the two children of cluster `n` (each with itself where it is a cluster, and
/// the two together).
pub(super) fn self_pairs(tree: &Tree, n: u32) -> impl Iterator<Item = Candidate> {
    let ([a, b, ..], _) = tree.children_of(n);
    let (sa, sb) = (tree.clusters.is_cluster(a), tree.clusters.is_cluster(b));
    [(sa, (a, a)), (sb, (b, b)), (true, (a, b))]
        .into_iter()
        .filter(|&(keep, _)| keep)
        .map(|(_, (p, q))| (p, q, false, NONE))
}

/// The pairs that replace the links marked in `split_at` (the end each is split at, or
/// [`NONE`]), in link order.
pub(super) fn children_pairs(
    tree: &Tree,
    ends: &[(u32, u32, f32)],
    clear: &[bool],
    split_at: &[u32],
) -> Vec<Candidate> {
    ends.par_iter()
        .zip(clear)
        .zip(split_at)
        .flat_map_iter(|((&(p, q, _), &c), &n)| split_pair(tree, p, q, n, c, NONE))
        .collect()
}

/// Both directions of the links `link(0..len)` grouped by receiver (compressed rows):
/// `count[m(i)]..count[m(i) + 1]` are the entries of node i, in link order, each made by
/// `entry(link index, receiver, source, coupling)`; `m` renumbers the nodes (a permutation of 0..n).
///
/// Built on all threads: the receivers are cut into ranges, one per task, and each task scans
/// all links for the entries of its own range (counting, then filling its part of the rows).
/// Each row is in link order however the ranges are cut, so the result does not depend on the
/// thread count.
pub(super) fn both_ends<T: Copy + Default + Send>(
    n: usize,
    len: usize,
    link: impl Fn(usize) -> (u32, u32, f32) + Sync,
    m: impl Fn(u32) -> u32 + Sync,
    entry: impl Fn(usize, u32, u32, f32) -> T + Sync,
) -> (Vec<u32>, Vec<T>) {
    let parts = if len < 1 << 16 {
        1
    } else {
        rayon::current_num_threads().clamp(1, 8)
    };
    let cut = |j: usize| n * j / parts;
    // Step: entries per receiver, each task counting its range (count[i + 1] for receiver i)
    let mut count = vec![0u32; n + 1];
    {
        let mut slices = Vec::with_capacity(parts);
        let mut rest = &mut count[1..];
        for j in 0..parts {
            let (head, tail) = rest.split_at_mut(cut(j + 1) - cut(j));
            slices.push((cut(j), head));
            rest = tail;
        }
        slices.into_par_iter().for_each(|(lo, c)| {
            let hi = lo + c.len();
            for k in 0..len {
                let (p, q, _) = link(k);
                for r in [m(p) as usize, m(q) as usize] {
                    if (lo..hi).contains(&r) {
                        c[r - lo] += 1;
                    }
                }
            }
        });
    }
    for i in 0..n {
        count[i + 1] += count[i];
    }
    // Step: the rows, each task filling the rows of its range in link order
    let total = count[n] as usize;
    let mut out: Vec<T> = (0..total).into_par_iter().map(|_| T::default()).collect();
    {
        let mut slices = Vec::with_capacity(parts);
        let mut rest = &mut out[..];
        for j in 0..parts {
            let (lo, hi) = (count[cut(j)] as usize, count[cut(j + 1)] as usize);
            let (head, tail) = rest.split_at_mut(hi - lo);
            slices.push((cut(j), cut(j + 1), head));
            rest = tail;
        }
        let count = &count;
        slices.into_par_iter().for_each(|(lo, hi, rows)| {
            let base = count[lo] as usize;
            let mut fill: Vec<u32> = count[lo..hi].to_vec();
            for k in 0..len {
                let (p, q, g) = link(k);
                let (mp, mq) = (m(p) as usize, m(q) as usize);
                if (lo..hi).contains(&mp) {
                    let at = &mut fill[mp - lo];
                    rows[*at as usize - base] = entry(k, p, q, g);
                    *at += 1;
                }
                if (lo..hi).contains(&mq) {
                    let at = &mut fill[mq - lo];
                    rows[*at as usize - base] = entry(k, q, p, g);
                    *at += 1;
                }
            }
        });
    }
    (count, out)
}
