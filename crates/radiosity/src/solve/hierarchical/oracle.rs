//! The refinement oracle: the error a link would make at each end (the BF oracle of Hanrahan,
//! Salzman & Aupperle, with the spread of the factor over the receiver and of the source's
//! radiosity over its children), the coupling a link carries, and the decision for one pair.

use super::links::{EndFactors, Links};
use super::refiner::Refiner;
use super::tree::{Node, Tree, AT, NONE};
use super::visibility::{Few, InShaft};
use crate::error::{Error, Result};
use crate::formfactor::analytic::{point_to_polygon, point_to_polygon_4};
use crate::geometry::sampling::gauss_legendre_unit;
use glam::DVec3;

/// How much more finely partly visible links are refined.
pub(super) const PARTIAL_BOOST: f64 = 4.0;

/// Rays per side of the visibility probe of a pair that the oracle splits anyway (it only has to
/// tell a wholly hidden pair, which is dropped with its subtree, from one that is not).
pub(super) const PROBE: usize = 2;

/// Fewest rays per side of the second look at a pair that looks wholly hidden, where the pair
/// is one the oracle splits or one that a shadow could make it refine.
pub(super) const RELOOK: usize = 8;

/// How far over the threshold the light of a wholly hidden pair may be, per ray of its second
/// look, for the pair to be dropped rather than split: a pair of visible fraction v escapes N
/// rays with probability (1 − v)^N, so the light a hidden verdict loses on average, v (1 − v)^N
/// times what the pair carries were it wholly visible, is at most 1 / (e N) of it: under a 64th
/// of the threshold when that is at most N / 64 times the threshold. A pair that may carry more
/// is split instead, and its parts are looked at one by one. The loss is a bias, the same sign
/// at every pair, so it is held far under the threshold that random errors get: with a whole
/// threshold per ray (the bound cluster pairs had) and 64 rays for every patch pair to split, a
/// floor under a wide sky seen through a slot lost 4.4% of its light (test
/// `a_floor_lit_through_a_slot_under_a_wide_sky_gets_the_light_the_slot_lets_through`; with
/// 3 × 3 rays on every link, a 16th lost 0.8% and a 64th 0.1%): each large piece of sky whose
/// sliver seen through the slot the rays missed was dropped.
pub(super) const HIDDEN_SHARE: f64 = 1.0 / 64.0;

/// Most rays per side of the second look at a pair to split (see [`hidden_look`]).
pub(super) const MAX_LOOK: usize = 32;

/// Rays per side of the second look that a pair to split gets before it may be dropped as
/// wholly hidden, given `over`, the light it would carry were it wholly visible over the
/// threshold: at least [`RELOOK`], and enough that [`HIDDEN_SHARE`] bounds what a hidden
/// verdict loses on average; `None` (split it without a look) where that would take more than
/// [`MAX_LOOK`].
pub(super) fn hidden_look(over: f64) -> Option<usize> {
    let rays = over / HIDDEN_SHARE;
    (rays <= (MAX_LOOK * MAX_LOOK) as f64).then(|| (rays.sqrt().ceil() as usize).max(RELOOK))
}

/// Darkest radiosity, relative to the scene mean, that errors are measured against.
pub(super) const DARK_FLOOR: f64 = 0.1;

/// What refinement decided for one candidate pair.
#[derive(Debug, Clone, Copy)]
pub(super) enum Decision {
    /// Cannot exchange light (facing away or wholly occluded).
    Drop,
    /// Link with coupling G = A_p F_pq (visibility included) and the visible fraction; and
    /// whether the pair is known to be wholly visible (its shaft, or an ancestor's, is empty).
    Link(f32, f32, bool),
    /// Split this node (one of the pair) and examine its children with the other (wholly
    /// visible if the pair is known to be).
    Split(u32, bool),
    /// A cluster paired with itself: examine the pairs of its children (each with itself, and
    /// the two together).
    SplitSelf(u32),
}

impl Refiner<'_> {
    /// Unoccluded coupling A_p F_pq by Gauss–Legendre quadrature of the point-to-polygon factor
    /// over the smaller node toward the larger one.
    pub(super) fn coupling(p: &Node, q: &Node) -> f64 {
        let (r, s) = if p.area <= q.area { (p, q) } else { (q, p) };
        let dist = (r.centroid - s.centroid).length() - 0.5 * s.size;
        let ratio = r.size / dist.max(1e-300);
        // Gauss–Legendre points per direction: the centre alone errs by about 0.2·ratio²
        let m = if dist <= 0.0 || ratio > 1.0 {
            5
        } else if ratio > 0.4 {
            3
        } else if ratio > 0.08 {
            2
        } else {
            1
        };
        if m == 1 {
            // the one-point rule: the centre of the unit square, weight 1
            let (x, jac) = r.point(0.5, 0.5);
            return jac * point_to_polygon(x, r.normal, s.polygon(), s.normal);
        }
        // the m × m points, four at a time through the 4-lane kernel (bit for bit the single one)
        let g = gauss_legendre_unit(m);
        let mut pts = [(DVec3::ZERO, 0.0); 25];
        let count = m * m;
        for (k, pt) in pts.iter_mut().enumerate().take(count) {
            let (a, c) = (g[k % m], g[k / m]);
            let (x, jac) = r.point(a.0, c.0);
            *pt = (x, a.1 * c.1 * jac);
        }
        let mut sum = 0.0;
        let mut k = 0;
        while k + 4 <= count {
            let xs = [pts[k].0, pts[k + 1].0, pts[k + 2].0, pts[k + 3].0];
            let f = point_to_polygon_4(&xs, r.normal, s.polygon(), s.normal);
            for l in 0..4 {
                sum += pts[k + l].1 * f[l];
            }
            k += 4;
        }
        for &(x, w) in &pts[k..count] {
            sum += w * point_to_polygon(x, r.normal, s.polygon(), s.normal);
        }
        sum
    }

    /// Spread of radiosity over the children of `n` (0 for a leaf: not known yet).
    pub(super) fn b_spread(&self, n: &Node) -> f64 {
        if n.first_child == NONE {
            return 0.0;
        }
        let k = self.tree.bands;
        let mut spread: f64 = 0.0;
        for band in 0..k {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for c in n.first_child..n.first_child + 4 {
                if self.tree.exposed[c as usize] > 0.0 {
                    let v = self.b[c as usize * k + band];
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
            if hi >= lo {
                spread = spread.max(hi - lo);
            }
        }
        spread
    }

    /// Oracle terms of the link (p, q) at the level of p and q: at the receiver p, light from q
    /// falls unevenly (the most the link brings to any point of p, with the spread of F over
    /// p), and q's radiosity varies over its children; likewise at q. See [`Self::errors`].
    pub(super) fn link_terms(&self, pi: u32, qi: u32) -> LinkTerms {
        let (p, q) = (&self.tree.nodes[pi as usize], &self.tree.nodes[qi as usize]);
        self.terms_from(pi, qi, [p.factors_toward(q), q.factors_toward(p)])
    }

    /// [`Self::link_terms`] from the factors at p's points toward q and at q's toward p.
    pub(super) fn terms_from(&self, pi: u32, qi: u32, [at_p, at_q]: [[f64; 5]; 2]) -> LinkTerms {
        let (p, q) = (&self.tree.nodes[pi as usize], &self.tree.nodes[qi as usize]);
        let (sp, fp) = spread_mean(&at_p);
        let (sq, fq) = spread_mean(&at_q);
        let (bp, bq) = (self.bmax(pi), self.bmax(qi));
        let (rp, rq) = (self.rho_max[p.root as usize], self.rho_max[q.root as usize]);
        LinkTerms {
            factors: [at_p, at_q],
            at_p: rp * bq * (fp + 0.5 * sp),
            at_q: rq * bp * (fq + 0.5 * sq),
            // source side: radiosity of q varies over q (known once q has children)
            from_q: rp * fp * self.b_spread(q),
            from_p: rq * fq * self.b_spread(p),
        }
    }

    /// The end to split for a link with visible fraction `vis`, or `None` to link: errors
    /// relative to each receiver's own radiosity (dark surfaces need absolute accuracy to match
    /// relatively), never tighter than a tenth of the scene's mean; a partly hidden source (a
    /// shadow boundary crosses the pair) is refined further.
    pub(super) fn choose(&self, pi: u32, qi: u32, t: &LinkTerms, vis: f64) -> Option<u32> {
        self.choose_with(pi, qi, t, if vis < 1.0 { PARTIAL_BOOST } else { 1.0 })
            .0
    }

    /// [`Self::choose`] with the boost given, and the larger relative error of the two ends.
    pub(super) fn choose_with(&self, pi: u32, qi: u32, t: &LinkTerms, boost: f64) -> (Option<u32>, f64) {
        let ep = (boost * t.at_p).max(t.from_q) / self.scale(pi);
        let eq = (boost * t.at_q).max(t.from_p) / self.scale(qi);
        let (p, q) = (&self.tree.nodes[pi as usize], &self.tree.nodes[qi as usize]);
        let (sp, sq) = (self.can_split(p), self.can_split(q));
        let split = if ep.max(eq) <= self.threshold || (!sp && !sq) {
            None
        } else if (eq > ep && sq) || !sp {
            Some(qi)
        } else {
            Some(pi)
        };
        (split, ep.max(eq))
    }

    /// What to do with the pair, given the occluders its parent pair handed down (if any); for
    /// a link, also its [`EndFactors`] (zero otherwise); for a split, the occluders to hand down
    /// to its parts ([`Few::NONE`] if the shaft held more).
    pub(super) fn decide(&self, pi: u32, qi: u32, clear: bool, parent: Option<&[u32]>) -> (Decision, EndFactors, Few) {
        if self.is_cluster(pi) || self.is_cluster(qi) {
            return self.decide_cluster(pi, qi, clear);
        }
        let mut factors = EndFactors::default();
        let mut few = Few::NONE;
        let d = self.decide_with(pi, qi, clear, parent, &mut factors, &mut few);
        if !matches!(d, Decision::Split(..)) {
            few = Few::NONE;
        }
        (d, factors, few)
    }

    /// Whether link `k` of an earlier pass is to be split now that the radiosity has been solved:
    /// the end to split, or `None` to keep it. Its factors and visible fraction are the link's
    /// own (the geometry has not changed; only the radiosity that weighs them has).
    pub(super) fn redecide(&self, links: &Links, k: usize) -> Option<u32> {
        let (pi, qi, _) = links.ends[k];
        if self.is_cluster(pi) || self.is_cluster(qi) {
            return self.redecide_cluster(pi, qi, links.vis[k] as f64);
        }
        let f = &links.factors[k];
        let terms = self.terms_from(pi, qi, [f.end(0), f.end(1)]);
        self.choose(pi, qi, &terms, links.vis[k] as f64)
    }

    pub(super) fn decide_with(
        &self,
        pi: u32,
        qi: u32,
        clear: bool,
        parent: Option<&[u32]>,
        factors: &mut EndFactors,
        few: &mut Few,
    ) -> Decision {
        let (p, q) = (&self.tree.nodes[pi as usize], &self.tree.nodes[qi as usize]);
        // a node whose every burial point is buried is dropped only when it cannot be split (its
        // children may be partly exposed); rays from its buried part are blocked anyway
        let buried = |i: u32, n: &Node| self.tree.exposed_points[i as usize] <= 0.0 && !self.can_split(n);
        if buried(pi, p) || buried(qi, q) || !self.facing(p, q) {
            return Decision::Drop;
        }
        let terms = self.link_terms(pi, qi);
        *factors = EndFactors::pack(&terms.factors);
        // root pairs get as many rays as the pairs below them: twice the side (4× the rays) costs
        // 5% of the 1M row's time and 40 M of its 181 M rays, with no measured gain in accuracy
        // (the office's error against the fine reference moves both ways; docs/validation.md)
        let g = self.rays;
        // Step: a pair the oracle splits even if wholly visible needs its visibility only to be
        // dropped when wholly hidden (then neither linked nor refined): a few rays settle it
        let (split, error) = self.choose_with(pi, qi, &terms, 1.0);
        // a pair known to be wholly visible needs no rays, nor do the pairs of its parts; with a
        // few occluders in its shaft, rays test only those
        let mut list = Vec::new();
        let (clear, among) = if clear {
            (true, None)
        } else {
            match self.occluders(pi, qi, parent, &mut list) {
                InShaft::None => (true, None),
                InShaft::Few => {
                    *few = Few::of(&list);
                    (false, Some(&list[..]))
                }
                InShaft::Many => (false, None),
            }
        };
        if let Some(n) = split {
            // a pair that may carry more than its second look can bound, were it visible, is
            // split without a look (as cluster pairs: see `HIDDEN_SHARE`)
            let again = hidden_look(error / self.threshold).map(|side| side.max(g));
            return if clear || again.is_none_or(|again| self.seen_at_all(pi, qi, PROBE, again, among)) {
                Decision::Split(n, clear)
            } else {
                Decision::Drop
            };
        }
        // Step: a pair to link: its visible fraction, and a finer look where it is partly hidden.
        // Only a pair whose error a shadow would push over the threshold (and that can still be
        // split) needs the full count of rays, to tell partly from wholly visible; the others
        // need the visible fraction only for the light they carry, and a quarter of the rays
        // keeps its noise under an eighth of the threshold.
        // Likewise for the second look: a pair wrongly dropped as hidden loses on average at
        // most 1/(e·N) of its light after N rays that all missed (the worst visible fraction is
        // 1/N), so the pairs that carry the most light get the most rays.
        let shadow_matters = error * PARTIAL_BOOST > self.threshold && (self.can_split(p) || self.can_split(q));
        let (first, again) = if shadow_matters {
            (g, (2 * g).max(RELOOK))
        } else {
            (g.div_ceil(2), g)
        };
        // a clear pair's only hidden part is what is buried of its ends (rays that test no
        // triangle count it: see `sample_visibility`)
        let vis = if clear && self.exposure(pi).min(self.exposure(qi)) >= 1.0 {
            1.0
        } else if clear {
            self.visibility(pi, qi, first, Some(&[]))
        } else {
            self.seen(pi, qi, first, again, among)
        };
        if vis <= 0.0 {
            return Decision::Drop;
        }
        if vis < 1.0 {
            if let Some(n) = self.choose(pi, qi, &terms, vis) {
                return Decision::Split(n, false);
            }
        }
        let c = Self::coupling(p, q) * vis;
        if c > 0.0 {
            Decision::Link(c as f32, vis as f32, clear)
        } else {
            Decision::Drop
        }
    }
}

/// The oracle's terms for one link (see [`Refiner::link_terms`]).
pub(super) struct LinkTerms {
    /// Factors at the points of p toward q, and at the points of q toward p.
    pub(super) factors: [[f64; 5]; 2],
    pub(super) at_p: f64,
    pub(super) at_q: f64,
    pub(super) from_p: f64,
    pub(super) from_q: f64,
}

/// The spread (largest minus smallest) of factors from the points [`AT`] of a node toward
/// another, and their mean: how unevenly light from the other falls on the node.
pub(super) fn spread_mean(f: &[f64; 5]) -> (f64, f64) {
    let (mut lo, mut hi, mut sum) = (f64::INFINITY, 0.0f64, 0.0);
    for &x in f {
        lo = lo.min(x);
        hi = hi.max(x);
        sum += x;
    }
    (hi - lo, sum / AT.len() as f64)
}

/// The least-squares linear function of (s, t) through the values at the points [`AT`]: their
/// mean (its value at the centre) and 1.6 × its slopes along s and t (the points lie 0.4 from
/// the centre along each, so the slopes are these differences over 1.6).
#[inline]
pub(super) fn linear_fit(f: &[f64; 5]) -> (f64, f64, f64) {
    let mean = f.iter().sum::<f64>() / 5.0;
    (mean, f[1] + f[2] - f[0] - f[3], f[2] + f[3] - f[0] - f[1])
}

/// The spread of what is left of the values at the points [`AT`] once their least-squares
/// linear function of (s, t) is taken away.
pub(super) fn linear_residual_spread(f: &[f64; 5]) -> f64 {
    let (a, ds, dt) = linear_fit(f);
    let (gs, gt) = (ds / 1.6, dt / 1.6);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (x, &(s, t)) in f.iter().zip(&AT) {
        let r = x - a - gs * (s - 0.5) - gt * (t - 0.5);
        lo = lo.min(r);
        hi = hi.max(r);
    }
    hi - lo
}

/// The oracle's reference radiosity: mean E + ρH (emission and the luminaires' first shot
/// reflected) / (1 − mean reflectance) over the roots (area-weighted; the mean reflectance capped
/// at 0.99); an error when nothing emits and no luminaire lights anything.
pub(super) fn reference_radiosity(tree: &Tree) -> Result<f64> {
    let bands = tree.bands;
    let (mut ea, mut ra, mut at) = (0.0, 0.0, 0.0);
    for i in 0..tree.roots.len() {
        let a = tree.nodes[i].area;
        let r = &tree.roots[i];
        let h = tree.lit.at(i);
        let own = (0..bands)
            .map(|k| r.emission[k] + r.reflectance[k] * h)
            .fold(0.0, f64::max);
        ea += a * own;
        ra += a * r.reflectance.iter().sum::<f64>() / bands as f64;
        at += a;
    }
    if at <= 0.0 || ea <= 0.0 {
        let message = if tree.lit.is_lit() {
            "the scene emits no light, and its luminaires light no surface that reflects".into()
        } else {
            "the scene emits no light".into()
        };
        return Err(Error::Invalid {
            message,
            hint: "give at least one material an emission above zero, or aim a luminaire at a surface of \
                   reflectance above zero"
                .into(),
        });
    }
    Ok((ea / at) / (1.0 - (ra / at).min(0.99)))
}

/// Node radiosity for the first pass's oracle: emission and the reflected first shot, plus the
/// light a surface would reflect in a uniformly lit scene (irradiance `b_ref`), so that
/// reflectors are refined from the first pass on and the later passes only correct the estimate.
pub(super) fn first_estimate(tree: &Tree, b_ref: f64) -> Vec<f64> {
    let bands = tree.bands;
    let mut b = vec![0.0; tree.nodes.len() * bands];
    for (i, n) in tree.nodes.iter().enumerate() {
        if tree.clusters.is_cluster(i as u32) {
            continue;
        }
        let r = &tree.roots[n.root as usize];
        let h = tree.lit.at(i);
        for k in 0..bands {
            b[i * bands + k] = r.emission[k] + r.reflectance[k] * (h + b_ref);
        }
    }
    tree.pull_clusters(&mut b);
    b
}
