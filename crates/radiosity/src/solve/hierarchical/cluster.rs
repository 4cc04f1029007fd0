//! Volume clusters above the root patches (Smits, Arvo & Greenberg 1994; Sillion 1995): a binary
//! tree over the roots, so that refinement starts from one pair (the whole scene with itself)
//! instead of every pair of roots, and a thousand small triangles far from a wall are linked to
//! it as one cluster until the error of doing so needs their parts.
//!
//! The tree splits the roots' centroids at the median of the longest axis of their bounds, down
//! to single roots. A cluster is a node of the hierarchy like a patch (its centroid the area
//! mean of its roots', its size its bounding box's diagonal), and a link may join two clusters or
//! a cluster and a patch. Light crosses such a link between the two centroids: from a point of
//! a receiver R with normal n, a source S of elements j (radiosity B_j, exposed area A_j, normal
//! n_j) seen in the direction ω from S to R at distance d gives the irradiance
//!
//!   H = V · I_S(ω) · max(0, −n·ω) / d²,   I_S(ω) = Σ_j B_j A_j max(0, n_j·ω) / π,
//!
//! V being the visible fraction of the pair. This is the kernel of two points at the clusters'
//! centres, each element keeping its own orientation (neither end is taken as isotropic, as in
//! Sillion's first clusters). Two departures make it cheap:
//!
//! * The receiving end is exact: each root below a receiving cluster takes max(0, −n·ω) with its
//!   own normal, summed over the links of all its ancestors when the irradiance is pushed down.
//! * The sending end keeps its geometry exact and its radiosity approximate: I_S(ω) is written
//!   as P_S(ω) · B̃_S(ω), the projected area P_S(ω) = Σ_j A_j max(0, n_j·ω) / π summed exactly
//!   when the link is made, and the direction-weighted radiosity B̃_S(ω) as the ratio of two
//!   order-2 spherical-harmonic fits (Ramamoorthi & Hanrahan 2001) of Σ_j B_j A_j max(0, n_j·ω)
//!   and of Σ_j A_j max(0, n_j·ω), pulled up the tree every sweep. For even radiosity, or a
//!   cluster whose elements face one way, the ratio is exact; a teapot lit from one side sends
//!   more light from that side. Where the fit of the area is small beside the cluster's area
//!   (directions that only grazing elements face), the area mean of B stands in.

use super::tree::{Node, Tree, NONE};
use glam::DVec3;

/// Order-2 real spherical harmonics: 9 coefficients.
pub(super) type Sh = [f64; 9];

/// The order-2 real spherical harmonics at the unit vector `w`.
#[inline]
pub(super) fn sh_basis(w: DVec3) -> Sh {
    let (x, y, z) = (w.x, w.y, w.z);
    [
        0.282_094_791_773_878_14,
        0.488_602_511_902_919_9 * y,
        0.488_602_511_902_919_9 * z,
        0.488_602_511_902_919_9 * x,
        1.092_548_430_592_079_2 * x * y,
        1.092_548_430_592_079_2 * y * z,
        0.315_391_565_252_520_05 * (3.0 * z * z - 1.0),
        1.092_548_430_592_079_2 * x * z,
        0.546_274_215_296_039_6 * (x * x - y * y),
    ]
}

/// The fit of the clamped cosine max(0, n·ω) (as a function of ω) about the unit normal `n`,
/// times `weight`: the basis at n scaled band by band by π, 2π/3 and π/4 (the clamped cosine's
/// zonal coefficients, Ramamoorthi & Hanrahan 2001).
#[inline]
pub(super) fn clamped_cosine(n: DVec3, weight: f64) -> Sh {
    const BAND: [f64; 9] = [
        std::f64::consts::PI,
        2.0 * std::f64::consts::FRAC_PI_3,
        2.0 * std::f64::consts::FRAC_PI_3,
        2.0 * std::f64::consts::FRAC_PI_3,
        std::f64::consts::FRAC_PI_4,
        std::f64::consts::FRAC_PI_4,
        std::f64::consts::FRAC_PI_4,
        std::f64::consts::FRAC_PI_4,
        std::f64::consts::FRAC_PI_4,
    ];
    let y = sh_basis(n);
    let mut out = [0.0; 9];
    for k in 0..9 {
        out[k] = weight * BAND[k] * y[k];
    }
    out
}

/// The fit `c` at the unit vector `w`.
#[inline]
pub(super) fn sh_eval(c: &Sh, w: DVec3) -> f64 {
    let y = sh_basis(w);
    (0..9).map(|k| c[k] * y[k]).sum()
}

/// Fits of the projected area below which the direction-weighted radiosity falls back to the
/// area mean, as a share of what a cluster all of whose area faced ω would give.
const GRAZING: f64 = 0.05;

/// The direction-weighted radiosity B̃(ω) of a cluster from the fits of Σ B A max(0, n·ω)
/// (`light`) and of Σ A max(0, n·ω) (`area`), and the cluster's exposed area `total`.
#[inline]
pub(super) fn directed_radiosity(light: &Sh, area: &Sh, total: f64, w: DVec3) -> f64 {
    let den = sh_eval(area, w);
    if den > GRAZING * total {
        (sh_eval(light, w) / den).max(0.0)
    } else if area[0] > 0.0 {
        (light[0] / area[0]).max(0.0)
    } else {
        0.0
    }
}

/// A cluster: a node of the binary tree over the roots.
#[derive(Debug, Clone)]
pub(super) struct Cluster {
    /// Its two children (node indices: clusters or roots).
    pub(super) children: [u32; 2],
    /// The parent cluster (node index), or [`NONE`] at the top.
    pub(super) parent: u32,
    /// The bounds of its roots.
    pub(super) lo: DVec3,
    pub(super) hi: DVec3,
    /// Its roots are `Clusters::roots[first..first + count]`.
    pub(super) first: u32,
    pub(super) count: u32,
    /// Largest reflectance of its roots over bands.
    pub(super) rho_max: f64,
    /// Fit of its projected exposed area Σ A max(0, n·ω) (see [`clamped_cosine`]).
    pub(super) area_fit: Sh,
    /// Its exposed area.
    pub(super) exposed_area: f64,
    /// A cone holding the normals of its roots: every normal is within `cone.1` radians of the
    /// unit axis `cone.0` (π: any direction).
    pub(super) cone: (DVec3, f64),
}

/// The smallest cone (axis, half-angle) holding cones `a` and `b` (Shirley's bounding-cone
/// union); half-angle π when they together point every way.
pub(super) fn cone_union(a: (DVec3, f64), b: (DVec3, f64)) -> (DVec3, f64) {
    use std::f64::consts::PI;
    if a.1 >= PI || b.1 >= PI {
        return (a.0, PI);
    }
    let phi = a.0.dot(b.0).clamp(-1.0, 1.0).acos();
    if phi + b.1 <= a.1 {
        return a;
    }
    if phi + a.1 <= b.1 {
        return b;
    }
    let half = 0.5 * (phi + a.1 + b.1);
    if half >= PI || phi.sin() < 1e-12 {
        return (a.0, PI);
    }
    // the axis turned from a's toward b's by (half − a's half-angle), in their plane
    let turn = half - a.1;
    let axis = (a.0 * (phi - turn).sin() + b.0 * turn.sin()) / phi.sin();
    (axis.normalize_or_zero(), half)
}

/// Whether every normal of a cone (axis, half-angle) at any point of the sphere (c, r) faces
/// away from every point of the sphere (c_other, r_other): the directions between the spheres
/// lie within asin((r + r_other) / d) of the line of centres, so none is in front of any normal
/// when the cone's axis is at least 90° plus both half-angles from that line.
pub(super) fn cone_faces_away(cone: (DVec3, f64), c: DVec3, r: f64, c_other: DVec3, r_other: f64) -> bool {
    let d = c_other - c;
    let dist = d.length();
    if cone.1 >= std::f64::consts::FRAC_PI_2 || dist <= r + r_other {
        return false;
    }
    let spread = ((r + r_other) / dist).min(1.0).asin();
    let phi = cone.0.dot(d / dist).clamp(-1.0, 1.0).acos();
    // a margin of a millionth of a radian against rounding
    phi >= std::f64::consts::FRAC_PI_2 + cone.1 + spread + 1e-6
}

/// The clusters of a tree, its roots in cluster order, and how to find them.
#[derive(Debug, Clone, Default)]
pub(super) struct Clusters {
    /// Cluster k is node `first_node + k`; clusters are in preorder (a parent before its
    /// children), the top one first.
    pub(super) list: Vec<Cluster>,
    pub(super) first_node: u32,
    /// The roots in cluster order: every cluster's roots are consecutive.
    pub(super) roots: Vec<u32>,
    /// Running sum of the roots' exposed area in that order (`area_sum[k]`: before root k),
    /// for drawing roots in proportion to their area.
    pub(super) area_sum: Vec<f64>,
    /// The cluster (node index) right above each root, [`NONE`] for a lone root.
    pub(super) root_parent: Vec<u32>,
    /// Each cluster's depth below the top one (0 at the top); with the two below, filled by
    /// `Tree::cluster_openness` (cluster_openness.rs), empty until then.
    pub(super) depth: Vec<u16>,
    /// Root r's openness in the clusters above it, nearest first: `open[open_at[r]..open_at[r + 1]]`.
    pub(super) open_at: Vec<u32>,
    pub(super) open: Vec<f32>,
}

impl Clusters {
    /// Whether node `n` is a cluster.
    #[inline]
    pub(super) fn is_cluster(&self, n: u32) -> bool {
        n >= self.first_node && ((n - self.first_node) as usize) < self.list.len()
    }

    /// The cluster of node `n` (which must be one).
    #[inline]
    pub(super) fn of(&self, n: u32) -> &Cluster {
        &self.list[(n - self.first_node) as usize]
    }

    /// The root drawn by `u` ∈ [0, 1) in proportion to exposed area among the roots of cluster
    /// `c` (falls back to uniform when they have none).
    pub(super) fn draw_root(&self, c: &Cluster, u: f64) -> u32 {
        let (a, b) = (c.first as usize, (c.first + c.count) as usize);
        let (lo, hi) = (self.area_sum[a], self.area_sum[b]);
        if hi <= lo {
            return self.roots[a + ((u * c.count as f64) as usize).min(c.count as usize - 1)];
        }
        let target = lo + u * (hi - lo);
        // the last k in a..b with area_sum[k] <= target
        let k = a + self.area_sum[a + 1..=b].partition_point(|&s| s <= target);
        self.roots[k.min(b - 1)]
    }
}

impl Tree {
    /// Builds the clusters over the roots (nodes 0..roots), appending one node per cluster; to be
    /// called before any root is split and after the roots' exposure is known.
    pub(super) fn build_clusters(&mut self, rho_max: &[f64]) {
        let nroots = self.roots.len();
        if nroots < 2 {
            return;
        }
        let mut order: Vec<u32> = (0..nroots as u32).collect();
        let first_node = self.nodes.len() as u32;
        let mut list: Vec<Cluster> = Vec::with_capacity(nroots - 1);
        let mut root_parent = vec![NONE; nroots];
        // Step: the tree, top down in preorder; a range of the root order per cluster
        let mut stack = vec![(0usize, nroots, NONE, 0usize)];
        while let Some((a, b, parent, parent_slot)) = stack.pop() {
            let node = first_node + list.len() as u32;
            if parent != NONE {
                list[(parent - first_node) as usize].children[parent_slot] = node;
            }
            let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
            for &r in &order[a..b] {
                lo = lo.min(self.nodes[r as usize].centroid);
                hi = hi.max(self.nodes[r as usize].centroid);
            }
            let axis = (hi - lo).max_position();
            let mid = (a + b) / 2;
            let key = |r: &u32| self.nodes[*r as usize].centroid[axis];
            order[a..b].select_nth_unstable_by(mid - a, |x, y| key(x).total_cmp(&key(y)).then(x.cmp(y)));
            list.push(Cluster {
                children: [NONE; 2],
                parent,
                lo: DVec3::ZERO,
                hi: DVec3::ZERO,
                first: a as u32,
                count: (b - a) as u32,
                rho_max: 0.0,
                area_fit: [0.0; 9],
                exposed_area: 0.0,
                cone: (DVec3::Z, std::f64::consts::PI),
            });
            // the right half is pushed first so that the left one is built next (preorder)
            for (slot, (x, y)) in [(1, (mid, b)), (0, (a, mid))] {
                if y - x == 1 {
                    let r = order[x];
                    list[(node - first_node) as usize].children[slot] = r;
                    root_parent[r as usize] = node;
                } else {
                    stack.push((x, y, node, slot));
                }
            }
        }
        // Step: bounds, reflectance, area fits and the cluster nodes, bottom up
        let mut area_sum = Vec::with_capacity(nroots + 1);
        area_sum.push(0.0);
        for &r in &order {
            let a = self.nodes[r as usize].area * self.exposed[r as usize];
            area_sum.push(area_sum.last().copied().unwrap_or(0.0) + a);
        }
        let mut nodes = vec![None; list.len()];
        for k in (0..list.len()).rev() {
            let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
            let (mut rho, mut fit, mut exposed) = (0.0f64, [0.0; 9], 0.0);
            let (mut area, mut centre) = (0.0, DVec3::ZERO);
            let mut cone: Option<(DVec3, f64)> = None;
            let mut widen = |c: (DVec3, f64)| cone = Some(cone.map_or(c, |a| cone_union(a, c)));
            for &c in &list[k].children {
                if c >= first_node {
                    let child = &list[(c - first_node) as usize];
                    let cn: &Node = nodes[(c - first_node) as usize].as_ref().expect("children first");
                    lo = lo.min(child.lo);
                    hi = hi.max(child.hi);
                    rho = rho.max(child.rho_max);
                    for i in 0..9 {
                        fit[i] += child.area_fit[i];
                    }
                    exposed += child.exposed_area;
                    widen(child.cone);
                    area += cn.area;
                    centre += cn.centroid * cn.area;
                } else {
                    let n = &self.nodes[c as usize];
                    for v in n.polygon() {
                        lo = lo.min(*v);
                        hi = hi.max(*v);
                    }
                    rho = rho.max(rho_max[c as usize]);
                    let a = n.area * self.exposed[c as usize];
                    let f = clamped_cosine(n.normal, a);
                    for i in 0..9 {
                        fit[i] += f[i];
                    }
                    exposed += a;
                    widen((n.normal, 0.0));
                    area += n.area;
                    centre += n.centroid * n.area;
                }
            }
            let cone = cone.unwrap_or((DVec3::Z, std::f64::consts::PI));
            list[k].cone = cone;
            let c = &mut list[k];
            (c.lo, c.hi, c.rho_max, c.area_fit, c.exposed_area) = (lo, hi, rho, fit, exposed);
            nodes[k] = Some(Node::cluster(
                if area > 0.0 { centre / area } else { 0.5 * (lo + hi) },
                area,
                (hi - lo).length(),
                k as u32,
            ));
        }
        for (n, c) in nodes.into_iter().zip(&list) {
            let n = n.expect("every cluster made");
            let exposed = if n.area > 0.0 { c.exposed_area / n.area } else { 0.0 };
            self.nodes.push(n);
            self.exposed.push(exposed);
            self.exposed_points.push(exposed);
        }
        self.clusters = Clusters {
            list,
            first_node,
            roots: order,
            area_sum,
            root_parent,
            ..Clusters::default()
        };
    }

    /// The clusters' exposed areas, area fits and exposed fractions from their children's, bottom
    /// up (after the roots' exposure has changed).
    pub(super) fn refresh_clusters(&mut self) {
        let first = self.clusters.first_node;
        for k in (0..self.clusters.list.len()).rev() {
            let (mut fit, mut exposed) = ([0.0; 9], 0.0);
            for c in self.clusters.list[k].children {
                if self.clusters.is_cluster(c) {
                    let child = self.clusters.of(c);
                    for i in 0..9 {
                        fit[i] += child.area_fit[i];
                    }
                    exposed += child.exposed_area;
                } else {
                    let n = &self.nodes[c as usize];
                    let a = n.area * self.exposed[c as usize];
                    let f = clamped_cosine(n.normal, a);
                    for i in 0..9 {
                        fit[i] += f[i];
                    }
                    exposed += a;
                }
            }
            let node = first as usize + k;
            let area = self.nodes[node].area;
            self.exposed[node] = if area > 0.0 { exposed / area } else { 0.0 };
            self.exposed_points[node] = self.exposed[node];
            let c = &mut self.clusters.list[k];
            c.area_fit = fit;
            c.exposed_area = exposed;
        }
    }

    /// The children of node `n`: a cluster's two, or a split patch's four; `count` 0 for a leaf.
    #[inline]
    pub(super) fn children_of(&self, n: u32) -> ([u32; 4], usize) {
        if self.clusters.is_cluster(n) {
            let [a, b] = self.clusters.of(n).children;
            return ([a, b, NONE, NONE], 2);
        }
        let first = self.nodes[n as usize].first_child;
        if first == NONE {
            ([NONE; 4], 0)
        } else {
            ([first, first + 1, first + 2, first + 3], 4)
        }
    }

    /// The area-weighted mean of the children of every cluster, bottom up, in `b` (`bands`
    /// values per node): the oracle's radiosity of the clusters.
    pub(super) fn pull_clusters(&self, b: &mut [f64]) {
        let bands = self.bands;
        let cl = &self.clusters;
        for k in (0..cl.list.len()).rev() {
            let node = cl.first_node as usize + k;
            let (mut w, mut v) = (0.0, [0.0; 16]);
            for &c in &cl.list[k].children {
                let wc = self.nodes[c as usize].area * self.exposed[c as usize];
                w += wc;
                for j in 0..bands {
                    v[j] += wc * b[c as usize * bands + j];
                }
            }
            for j in 0..bands {
                b[node * bands + j] = if w > 0.0 { v[j] / w } else { 0.0 };
            }
        }
    }
}

impl Node {
    /// The node of cluster `index`: no polygon, the given centroid, area and size.
    pub(super) fn cluster(centroid: DVec3, area: f64, size: f64, index: u32) -> Node {
        Node {
            quad: [centroid; 4],
            normal: DVec3::ZERO,
            centroid,
            area,
            size,
            root: NONE,
            first_child: index,
            depth: 0,
            triangle: false,
        }
    }
}

/// The projected exposed area Σ A max(0, n·ω) / π of the roots of cluster `c` toward `w`,
/// summed exactly.
pub(super) fn projected_area(tree: &Tree, c: &Cluster, w: DVec3) -> f64 {
    let cl = &tree.clusters;
    cl.roots[c.first as usize..(c.first + c.count) as usize]
        .iter()
        .map(|&r| {
            let n = &tree.nodes[r as usize];
            n.area * tree.exposed[r as usize] * n.normal.dot(w).max(0.0)
        })
        .sum::<f64>()
        / std::f64::consts::PI
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The union of two cones holds every normal of both, and is no wider than it must be.
    #[test]
    fn a_cone_union_holds_both_cones() {
        let mut rng = crate::geometry::sampling::Rng::keyed(&[7]);
        let mut dir = || DVec3::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5, rng.next_f64() - 0.5).normalize();
        for _ in 0..200 {
            let (a, b) = ((dir(), 0.3), (dir(), 0.1));
            let u = cone_union(a, b);
            for c in [a, b] {
                let off = u.0.dot(c.0).clamp(-1.0, 1.0).acos() + c.1;
                assert!(off <= u.1 + 1e-6 || u.1 >= std::f64::consts::PI, "{a:?} {b:?} → {u:?}");
            }
            let phi = a.0.dot(b.0).clamp(-1.0, 1.0).acos();
            assert!(u.1 <= (0.5 * (phi + a.1 + b.1)).max(a.1).max(b.1) + 1e-9);
        }
        // opposite normals point every way
        assert_eq!(cone_union((DVec3::Z, 0.0), (-DVec3::Z, 0.0)).1, std::f64::consts::PI);
    }

    /// Two caps on opposite sides of a ball face away from each other; a cap and a point in
    /// front of it do not; a cone of half-angle 90° or more faces nothing away.
    #[test]
    fn caps_of_a_convex_ball_face_away_from_each_other() {
        let up = (DVec3::Y, 0.2);
        assert!(cone_faces_away(up, DVec3::Y, 0.1, -DVec3::Y, 0.1));
        assert!(!cone_faces_away(up, DVec3::Y, 0.1, DVec3::new(0.0, 3.0, 0.0), 0.1));
        assert!(!cone_faces_away((DVec3::Y, 1.6), DVec3::Y, 0.1, -DVec3::Y, 0.1));
        // overlapping spheres: no claim
        assert!(!cone_faces_away(up, DVec3::Y, 1.0, -DVec3::Y, 1.0));
        // every sampled direction between the spheres is behind every normal of the cone
        let mut rng = crate::geometry::sampling::Rng::keyed(&[8]);
        let (c, r, co, ro) = (DVec3::new(0.0, 1.0, 0.0), 0.2, DVec3::new(0.3, -1.0, 0.2), 0.3);
        assert!(cone_faces_away(up, c, r, co, ro));
        for _ in 0..1000 {
            let mut ball = |centre: DVec3, radius: f64| loop {
                let v = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 2.0 - DVec3::ONE;
                if v.length_squared() <= 1.0 {
                    return centre + radius * v;
                }
            };
            let (x, y) = (ball(c, r), ball(co, ro));
            let tilt = DVec3::new(0.19, 0.98, 0.0).normalize();
            assert!(tilt.dot(y - x) <= 0.0 && DVec3::Y.dot(y - x) <= 0.0);
        }
    }

    /// The fit of a clamped cosine keeps its mean and first moments exactly: integrated over the
    /// sphere against 1 and against ω, the fit and the function agree.
    #[test]
    fn clamped_cosine_fit_keeps_the_mean_and_the_first_moment() {
        let n = DVec3::new(0.3, -0.5, 0.8).normalize();
        let fit = clamped_cosine(n, 1.0);
        let (mut f0, mut g0, mut f1, mut g1) = (0.0, 0.0, DVec3::ZERO, DVec3::ZERO);
        let m = 200;
        for i in 0..m {
            for j in 0..2 * m {
                let th = (i as f64 + 0.5) / m as f64 * std::f64::consts::PI;
                let ph = (j as f64 + 0.5) / (2 * m) as f64 * std::f64::consts::TAU;
                let w = DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
                let da = th.sin();
                let (f, g) = (n.dot(w).max(0.0), sh_eval(&fit, w));
                f0 += f * da;
                g0 += g * da;
                f1 += w * f * da;
                g1 += w * g * da;
            }
        }
        assert!((f0 - g0).abs() < 1e-3 * f0, "{f0} {g0}");
        assert!((f1 - g1).length() < 1e-3 * f1.length(), "{f1} {g1}");
        // facing and grazing: 1.0625 and 0.094 of the peak (the fit's known error)
        assert!((sh_eval(&fit, n) - 1.0625).abs() < 1e-9);
    }

    /// Even radiosity gives itself in every direction, and the fallback below grazing is the mean.
    #[test]
    fn directed_radiosity_of_even_light_is_that_light() {
        let mut area = [0.0; 9];
        let mut light = [0.0; 9];
        for n in [DVec3::X, DVec3::Y, DVec3::new(0.0, 0.6, 0.8)] {
            let a = clamped_cosine(n, 2.0);
            for k in 0..9 {
                area[k] += a[k];
                light[k] += 3.5 * a[k];
            }
        }
        for w in [DVec3::X, -DVec3::Z, DVec3::new(0.5, 0.5, 0.7).normalize()] {
            assert!((directed_radiosity(&light, &area, 6.0, w) - 3.5).abs() < 1e-9);
        }
    }
}
