//! Push-pull, one root's tree per task: the irradiance gathered at a node pushed down to its
//! leaves, as a linear function where the link's light is (the slopes of rows.rs), and
//! radiosity pulled up as the exposed-area mean. The sweep that runs it is sweep.rs.

use super::oracle::linear_fit;
use super::rows::SolveOrder;
use super::tree::{Tree, NONE};

/// Most colour bands (values are kept on the stack during push-pull).
pub(super) const MAX_BANDS: usize = 16;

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
