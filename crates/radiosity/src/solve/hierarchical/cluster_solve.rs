//! The light of cluster links in the solve (see cluster.rs for the kernel): the links with a
//! cluster end become entries of a receiver and a source with a geometric weight and the
//! direction between their centroids; every sweep fits the clusters' light, sends it along the
//! entries, and pushes what clusters receive down to the roots below them, each with its own
//! normal.

use super::cluster::{clamped_cosine, directed_radiosity, projected_area, Sh};
use super::cluster_openness::MIN_MEAN_OPENNESS;
use super::push_pull::MAX_BANDS;
use super::rows::SolveOrder;
use super::tree::{Tree, NONE};
use glam::DVec3;
use rayon::prelude::*;

/// One direction of a link with a cluster end.
#[derive(Debug, Clone, Copy)]
struct Entry {
    /// The source node (tree numbering).
    source: u32,
    /// The geometric weight: the receiver's irradiance per unit of the source's (direction-
    /// weighted) radiosity, before the receiving roots' own cosines where the receiver is a
    /// cluster.
    k: f64,
    /// Unit direction from the source's centroid to the receiver's.
    w: DVec3,
    /// Whether the source is a cluster (its radiosity is then direction-weighted).
    from_cluster: bool,
    /// For a cluster receiver, 1 / ō(w), the inverse of its roots' mean openness toward the
    /// source (cluster_openness.rs): each root takes its openness times this as its share; 0
    /// where they share by projected area alone.
    inv_open: f64,
}

/// The entries of the cluster links of one solve, and what every sweep needs of the clusters.
pub(super) struct ClusterLight {
    /// Entries to patch receivers, grouped by receiver in the solver's numbering: receiver i
    /// has `to_patch[to_patch_at[i]..to_patch_at[i + 1]]` (an empty table when no cluster link
    /// reaches a patch).
    to_patch_at: Vec<u32>,
    to_patch: Vec<Entry>,
    /// Entries to clusters, grouped by cluster: cluster c has `to_cluster[to_cluster_at[c]..]`.
    to_cluster_at: Vec<u32>,
    to_cluster: Vec<Entry>,
    /// The fit of each root's exposed area Σ A max(0, n·ω), in root order.
    root_fit: Vec<Sh>,
}

impl ClusterLight {
    /// The entries of the links `links` (with their visible fractions `vis`) that have a cluster
    /// at one end or both.
    pub(super) fn new(tree: &Tree, links: &[(u32, u32, f32)], vis: &[f32], order: &SolveOrder) -> ClusterLight {
        let cl = &tree.clusters;
        let n = tree.nodes.len();
        let mut to_patch: Vec<(u32, Entry)> = Vec::new();
        let mut to_cluster: Vec<(u32, Entry)> = Vec::new();
        if !cl.list.is_empty() {
            let made: Vec<[Option<(u32, Entry)>; 2]> = links
                .par_iter()
                .zip(vis)
                .map(|(&(p, q, _), &v)| {
                    if !cl.is_cluster(p) && !cl.is_cluster(q) {
                        return [None, None];
                    }
                    [entry(tree, p, q, v as f64), entry(tree, q, p, v as f64)]
                })
                .collect();
            for (receiver, e) in made.into_iter().flatten().flatten() {
                if cl.is_cluster(receiver) {
                    to_cluster.push((receiver - cl.first_node, e));
                } else {
                    to_patch.push((order.new_of[receiver as usize], e));
                }
            }
        }
        let group = |mut v: Vec<(u32, Entry)>, rows: usize| {
            v.sort_by_key(|&(r, _)| r);
            let mut at = vec![0u32; rows + 1];
            for &(r, _) in &v {
                at[r as usize + 1] += 1;
            }
            for i in 0..rows {
                at[i + 1] += at[i];
            }
            (at, v.into_iter().map(|(_, e)| e).collect::<Vec<_>>())
        };
        let (to_patch_at, to_patch) = if to_patch.is_empty() {
            (Vec::new(), Vec::new())
        } else {
            group(to_patch, n)
        };
        let (to_cluster_at, to_cluster) = group(to_cluster, cl.list.len());
        let root_fit = cl
            .roots
            .iter()
            .map(|&r| {
                let node = &tree.nodes[r as usize];
                clamped_cosine(node.normal, node.area * tree.exposed[r as usize])
            })
            .collect();
        ClusterLight {
            to_patch_at,
            to_patch,
            to_cluster_at,
            to_cluster,
            root_fit,
        }
    }

    /// Whether there are no cluster links.
    pub(super) fn is_empty(&self) -> bool {
        self.to_patch.is_empty() && self.to_cluster.is_empty()
    }

    /// The fits of every cluster's light Σ B A max(0, n·ω) from the source values `src` (solver
    /// numbering, `bands` per node), `bands` fits per cluster.
    fn light_fits(&self, tree: &Tree, order: &SolveOrder, src: &[f64]) -> Vec<Sh> {
        let (cl, bands) = (&tree.clusters, tree.bands);
        let mut fits = vec![[0.0; 9]; cl.list.len() * bands];
        for k in (0..cl.list.len()).rev() {
            let mut acc = [[0.0; 9]; MAX_BANDS];
            for &c in &cl.list[k].children {
                if cl.is_cluster(c) {
                    let j = (c - cl.first_node) as usize;
                    for b in 0..bands {
                        add(&mut acc[b], &fits[j * bands + b], 1.0);
                    }
                } else {
                    let at = order.new_of[c as usize] as usize * bands;
                    let fit = &self.root_fit[root_position(tree, k, c)];
                    for b in 0..bands {
                        add(&mut acc[b], fit, src[at + b]);
                    }
                }
            }
            fits[k * bands..(k + 1) * bands].copy_from_slice(&acc[..bands]);
        }
        fits
    }

    /// What entry `e` brings per band: its weight times the source's radiosity toward the
    /// receiver (direction-weighted for a cluster).
    fn value(&self, tree: &Tree, order: &SolveOrder, src: &[f64], fits: &[Sh], e: &Entry) -> [f64; MAX_BANDS] {
        let bands = tree.bands;
        let mut v = [0.0; MAX_BANDS];
        if e.from_cluster {
            let cl = &tree.clusters;
            let j = (e.source - cl.first_node) as usize;
            let c = &cl.list[j];
            for b in 0..bands {
                v[b] = e.k * directed_radiosity(&fits[j * bands + b], &c.area_fit, c.exposed_area, e.w);
            }
        } else {
            let at = order.new_of[e.source as usize] as usize * bands;
            for b in 0..bands {
                v[b] = e.k * src[at + b];
            }
        }
        v
    }

    /// Adds the irradiance that cluster sources bring to patches into `gathered`, and returns
    /// the irradiance that cluster receivers bring to each root (uniform over the root, `bands`
    /// per root, solver numbering of the roots: indexed by the root's new index).
    pub(super) fn gather(&self, tree: &Tree, order: &SolveOrder, src: &[f64], gathered: &mut [f64]) -> Vec<f64> {
        let bands = tree.bands;
        let n = tree.nodes.len();
        let mut down = vec![0.0; n * bands];
        if self.is_empty() {
            return down;
        }
        let fits = self.light_fits(tree, order, src);
        // Step: cluster sources to patches
        if !self.to_patch.is_empty() {
            gathered.par_chunks_mut(bands).enumerate().for_each(|(i, g)| {
                for e in &self.to_patch[self.to_patch_at[i] as usize..self.to_patch_at[i + 1] as usize] {
                    let v = self.value(tree, order, src, &fits, e);
                    for b in 0..bands {
                        g[b] += v[b];
                    }
                }
            });
        }
        // Step: what every cluster receives, then each root's share through its own normal
        let values: Vec<[f64; MAX_BANDS]> = self
            .to_cluster
            .par_iter()
            .map(|e| self.value(tree, order, src, &fits, e))
            .collect();
        let cl = &tree.clusters;
        let per_root: Vec<(u32, [f64; MAX_BANDS])> = cl
            .roots
            .par_iter()
            .map(|&r| {
                let normal = tree.nodes[r as usize].normal;
                let mut acc = [0.0; MAX_BANDS];
                let mut c = cl.root_parent[r as usize];
                let mut level = 0;
                while c != NONE {
                    let k = (c - cl.first_node) as usize;
                    let open = cl.openness(r, level);
                    let range = self.to_cluster_at[k] as usize..self.to_cluster_at[k + 1] as usize;
                    for (e, v) in self.to_cluster[range.clone()].iter().zip(&values[range]) {
                        let cos = (-normal.dot(e.w)).max(0.0);
                        if cos > 0.0 {
                            let share = if e.inv_open > 0.0 { cos * open * e.inv_open } else { cos };
                            for b in 0..bands {
                                acc[b] += v[b] * share;
                            }
                        }
                    }
                    c = cl.list[k].parent;
                    level += 1;
                }
                (order.new_of[r as usize], acc)
            })
            .collect();
        for (at, acc) in per_root {
            down[at as usize * bands..(at as usize + 1) * bands].copy_from_slice(&acc[..bands]);
        }
        down
    }
}

/// The position of root `r` (a child of cluster `k`) in the cluster root order.
#[inline]
fn root_position(tree: &Tree, k: usize, r: u32) -> usize {
    let c = &tree.clusters.list[k];
    let roots = &tree.clusters.roots[c.first as usize..(c.first + c.count) as usize];
    // a cluster's root children are the first or the last of its roots
    if roots[0] == r {
        c.first as usize
    } else {
        (c.first + c.count - 1) as usize
    }
}

#[inline]
fn add(acc: &mut Sh, fit: &Sh, weight: f64) {
    for k in 0..9 {
        acc[k] += weight * fit[k];
    }
}

/// The entry of the light from `source` to `receiver` along a link of visible fraction `vis`,
/// with the receiver (tree numbering); `None` where it carries nothing.
fn entry(tree: &Tree, receiver: u32, source: u32, vis: f64) -> Option<(u32, Entry)> {
    let cl = &tree.clusters;
    let (r, s) = (&tree.nodes[receiver as usize], &tree.nodes[source as usize]);
    let d = r.centroid - s.centroid;
    let d2 = d.length_squared();
    if d2 <= 0.0 || vis <= 0.0 {
        return None;
    }
    let w = d / d2.sqrt();
    let from_cluster = cl.is_cluster(source);
    // the source's projected exposed area toward w (over π)
    let sent = if from_cluster {
        projected_area(tree, cl.of(source), w)
    } else {
        s.area * tree.exposed[source as usize] * s.normal.dot(w).max(0.0) / std::f64::consts::PI
    };
    // a patch receiver takes its own cosine now; a cluster's roots each take theirs when pushed
    let received = if cl.is_cluster(receiver) {
        1.0
    } else {
        (-r.normal.dot(w)).max(0.0)
    };
    let k = vis * sent * received / d2;
    let inv_open = if cl.is_cluster(receiver) {
        inverse_mean_openness(tree, receiver, w)
    } else {
        0.0
    };
    (k > 0.0).then_some((
        receiver,
        Entry {
            source,
            k,
            w,
            from_cluster,
            inv_open,
        },
    ))
}

/// 1 / ō(w) for cluster node `c` receiving along `w` (see cluster_openness.rs), summed over
/// its roots; 0 where the openness is unknown or ō is below [`MIN_MEAN_OPENNESS`].
fn inverse_mean_openness(tree: &Tree, c: u32, w: DVec3) -> f64 {
    let cl = &tree.clusters;
    if !cl.has_openness() {
        return 0.0;
    }
    let k = (c - cl.first_node) as usize;
    let cluster = cl.of(c);
    let (mut open, mut all) = (0.0, 0.0);
    for &r in &cl.roots[cluster.first as usize..(cluster.first + cluster.count) as usize] {
        let n = &tree.nodes[r as usize];
        let a = n.area * tree.exposed[r as usize] * (-n.normal.dot(w)).max(0.0);
        if a > 0.0 {
            all += a;
            open += a * cl.openness(r, cl.level_of(r, k));
        }
    }
    if all > 0.0 && open >= MIN_MEAN_OPENNESS * all {
        all / open
    } else {
        0.0
    }
}
