//! The gather's rows: both directions of every link grouped by receiver (CSR) in the solver's
//! numbering ([`SolveOrder`]), the slopes of the light at inner quad nodes in rows of their own,
//! and the gather along them.

use super::links::{both_ends, EndFactors};
use super::push_pull::relative_slopes;
use super::tree::{Tree, NONE};
use rayon::prelude::*;

/// The gather's rows: both directions of every link grouped by receiver (CSR) in the solver's
/// numbering, each entry a source and its factor per unit of the receiver's exposed area.
pub(super) struct Rows {
    pub(super) count: Vec<u32>,
    pub(super) from: Vec<u32>,
    pub(super) fac: Vec<f32>,
}

impl Rows {
    /// Irradiance gathered along the rows from the source values `src` (`bands` per node).
    pub(super) fn gather(&self, src: &[f64], bands: usize, out: &mut [f64]) {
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

/// Both directions of every link between patches, grouped by receiver (CSR) in the solver's
/// numbering, with factors per unit of the receiver's exposed area (each node's own burial
/// estimate, by which its links' rays decide which ends to test for burial: visibility.rs); a
/// wholly buried end receives nothing. Links with a cluster end carry their light apart
/// (cluster_solve.rs).
pub(super) fn patch_rows(tree: &Tree, links: &[(u32, u32, f32)], order: &SolveOrder) -> Rows {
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

/// The slopes over (s, t) of the light that links bring to inner quad nodes (from the link's
/// factors at the receiver's five points), for the linear push of push-pull, in rows by receiver
/// in the solver's numbering; leaves and triangles take their light as even. Only the links
/// with such an end are grouped. None without `factors`.
pub(super) fn slope_rows(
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
