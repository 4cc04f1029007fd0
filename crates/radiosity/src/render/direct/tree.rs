//! The emitter tree: a scene's emitting polygons grouped by luminaire (the scene object they
//! belong to) and, within one luminaire, split in two at the median area centroid along the
//! longest axis, down to single polygons. Every node carries its power, its bounds (box, a
//! sphere about its area centroid, a cone of normals) and the moments of its far field.
//!
//! Sources: the light tree of Walter, Fernandez, Arbree, Bala, Donikian & Greenberg (2005),
//! "Lightcuts: a scalable approach to illumination" (a binary tree whose nodes stand in for their
//! lights where a bound says they may), with the cone of normals of Conty Estevez & Kulla (2018),
//! "Importance sampling of many lights with adaptive tree splitting", for the orientation bounds.
//!
//! Notation: polygon i has area A_i, area centroid c_i, unit normal n_i, emitted radiosity E_i
//! per band and power Φ_i = E_i A_i; a node has area centroid p̄ and radius r (the farthest vertex
//! from p̄), S = Σ Φ_i n_i and M = Σ Φ_i (c_i − p̄) n_iᵀ per band.
//!
//! Far field ([`Node::far_field`]): with v = p̄ − x, ρ = |v|, the irradiance at x (normal n) of
//! the node's polygons as points at their centroids is Σ Φ_i (n·(v+δ_i)) (−n_i·(v+δ_i)) /
//! (π |v+δ_i|⁴), δ_i = c_i − p̄; to first order in δ_i/ρ it is
//! [−(n·v)(S·v) − n·(Mv) − (n·v) tr M + 4 (n·v)(v·Mv)/ρ²] / (π ρ⁴). Each polygon as a point at
//! its centroid is itself exact to first order (a flat polygon of uniform emission), so what is
//! left is of order (r/ρ)² of the node's bound Φ / (π (ρ − r)²). The form holds only where no
//! clamp is active: every point of the node above x's tangent plane and every polygon facing x
//! ([`Node::relation`] says when); elsewhere the node is opened.
//!
//! Invariants: the tree and the order of its polygons depend only on the polygons (ties broken by
//! index), never on threads; a leaf is one polygon; a node's polygons are one range of
//! [`Tree::order`]; a node below a luminaire's root has that luminaire's group, one above none.

use super::Luminaire;
use glam::{DMat3, DVec3};
use std::f64::consts::PI;

/// The group of a node whose polygons belong to more than one luminaire.
pub const MIXED: u32 = u32::MAX;

/// The most polygons of a luminaire whose convexity is checked (every vertex against every
/// polygon's plane, a quadratic cost); a larger one counts as not convex.
pub const CONVEX_CHECK_MAX: usize = 4096;

/// One node of the tree.
#[derive(Debug, Clone)]
pub struct Node {
    /// Box of the polygons' vertices.
    pub lo: DVec3,
    pub hi: DVec3,
    /// Area centroid p̄ and the farthest vertex's distance from it.
    pub centre: DVec3,
    pub radius: f64,
    /// Σ Φ_i per band, Σ Φ_i n_i and Σ Φ_i (c_i − p̄) n_iᵀ per band.
    pub power: [f64; 3],
    s: [DVec3; 3],
    m: [DMat3; 3],
    /// The cone of normals: axis and the cosine and sine of its half angle (π when the normals
    /// fill every direction).
    axis: DVec3,
    cos_cone: f64,
    sin_cone: f64,
    /// The polygons: positions first..first + count of [`Tree::order`].
    pub first: u32,
    pub count: u32,
    /// Children, or none for a leaf (one polygon).
    pub children: Option<[u32; 2]>,
    /// The luminaire (scene object) of every polygon, or [`MIXED`].
    pub group: u32,
    /// Whether that luminaire is convex: every vertex of it on or behind every polygon's plane
    /// (then no polygon of it shadows another from any point).
    pub convex: bool,
}

/// How a node lies as seen from a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Relation {
    /// Nothing of the node can light the point: all of it below the tangent plane, or every
    /// polygon facing away.
    pub dark: bool,
    /// The node's radius over its distance (infinite when the point is within its sphere).
    pub ratio: f64,
    /// All of it above the tangent plane and every polygon facing the point: the far field
    /// holds.
    pub clamp_free: bool,
}

impl Node {
    /// How the node lies from x (unit normal n).
    pub fn relation(&self, x: DVec3, n: DVec3) -> Relation {
        let v = self.centre - x;
        let (rho, r) = (v.length(), self.radius);
        let height = n.dot(v);
        if height + r <= 0.0 {
            return Relation {
                dark: true,
                ratio: f64::INFINITY,
                clamp_free: false,
            };
        }
        if rho <= r {
            return Relation {
                dark: false,
                ratio: f64::INFINITY,
                clamp_free: false,
            };
        }
        // the directions from the node's points to x lie within δ of u, the normals within α
        // of the axis: with β the angle from the axis to u, every polygon faces x when
        // β + α + δ < 90°, and none does when β − α − δ ≥ 90° (cosines and sines, no angles)
        let (sin_d, cos_d) = (r / rho, (1.0 - (r / rho) * (r / rho)).max(0.0).sqrt());
        let cos_b = -self.axis.dot(v) / rho;
        let sin_ad = self.sin_cone * cos_d + self.cos_cone * sin_d;
        let acute = self.cos_cone * cos_d - self.sin_cone * sin_d > 0.0;
        Relation {
            dark: acute && cos_b <= -sin_ad,
            ratio: sin_d,
            clamp_free: acute && height - r > 0.0 && cos_b > sin_ad,
        }
    }

    /// The node's unoccluded irradiance per band at x (unit normal n) in the far field (module
    /// documentation); meaningful where [`Node::relation`] says `clamp_free`.
    pub fn far_field(&self, x: DVec3, n: DVec3) -> [f64; 3] {
        let v = self.centre - x;
        let rho2 = v.length_squared();
        let nv = n.dot(v);
        let k = 1.0 / (PI * rho2 * rho2);
        std::array::from_fn(|b| {
            let (s, m) = (self.s[b], &self.m[b]);
            let mv = *m * v;
            let tr = m.x_axis.x + m.y_axis.y + m.z_axis.z;
            let e = -nv * s.dot(v) - n.dot(mv) - nv * tr + 4.0 * nv * v.dot(mv) / rho2;
            (e * k).max(0.0)
        })
    }
}

/// The emitter tree of a set of polygons.
#[derive(Debug, Clone, Default)]
pub struct Tree {
    /// Nodes, the root first (none for no polygons).
    pub nodes: Vec<Node>,
    /// Polygon (index into the luminaires) at each position.
    pub order: Vec<u32>,
}

/// A polygon's share of the tree's sums.
struct Item {
    centroid: DVec3,
    area: f64,
    normal: DVec3,
    power: [f64; 3],
    group: u32,
}

impl Tree {
    /// The tree over `lums`, grouped by [`Luminaire::group`].
    pub fn build(lums: &[Luminaire]) -> Tree {
        let items: Vec<Item> = lums
            .iter()
            .map(|l| {
                let (centroid, area) = area_centroid(&l.source.polygon);
                Item {
                    centroid,
                    area,
                    normal: l.source.normal,
                    power: l.emission.map(|e| e * area),
                    group: l.group,
                }
            })
            .collect();
        let mut tree = Tree::default();
        if items.is_empty() {
            return tree;
        }
        let convex = convex_groups(lums);
        let mut order: Vec<u32> = (0..lums.len() as u32).collect();
        tree.split(&mut order, 0, lums, &items, &convex);
        tree.order = order;
        tree
    }

    /// Makes the node of `range` (positions from `first`) and its subtree; returns its index.
    fn split(
        &mut self,
        range: &mut [u32],
        first: usize,
        lums: &[Luminaire],
        items: &[Item],
        convex: &std::collections::HashMap<u32, bool>,
    ) -> u32 {
        let index = self.nodes.len() as u32;
        let group = items[range[0] as usize].group;
        let group = if range.iter().all(|&i| items[i as usize].group == group) {
            group
        } else {
            MIXED
        };
        self.nodes.push(summary(range, lums, items));
        let node = &mut self.nodes[index as usize];
        node.first = first as u32;
        node.group = group;
        node.convex = group != MIXED && convex.get(&group).copied().unwrap_or(false);
        if range.len() == 1 {
            return index;
        }
        // Step: the split: whole luminaires apart first, then at the median centroid
        let mid = if group == MIXED {
            split_groups(range, items)
        } else {
            let axis = longest_axis(range.iter().map(|&i| items[i as usize].centroid));
            let mid = range.len() / 2;
            range.select_nth_unstable_by(mid, |&a, &b| {
                let (ca, cb) = (items[a as usize].centroid[axis], items[b as usize].centroid[axis]);
                ca.total_cmp(&cb).then(a.cmp(&b))
            });
            mid
        };
        let (left, right) = range.split_at_mut(mid);
        let l = self.split(left, first, lums, items, convex);
        let r = self.split(right, first + mid, lums, items, convex);
        self.nodes[index as usize].children = Some([l, r]);
        index
    }
}

/// Puts the polygons of `range` in two halves of whole luminaires (by their centroids along the
/// longest axis), returns where the second starts.
fn split_groups(range: &mut [u32], items: &[Item]) -> usize {
    let mut groups: Vec<(u32, DVec3, f64)> = Vec::new();
    let mut index: std::collections::HashMap<u32, usize> = std::collections::HashMap::new();
    for &i in range.iter() {
        let it = &items[i as usize];
        let k = *index.entry(it.group).or_insert_with(|| {
            groups.push((it.group, DVec3::ZERO, 0.0));
            groups.len() - 1
        });
        groups[k].1 += it.centroid * it.area;
        groups[k].2 += it.area;
    }
    let centre = |g: &(u32, DVec3, f64)| g.1 / g.2.max(1e-300);
    let axis = longest_axis(groups.iter().map(centre));
    groups.sort_by(|a, b| centre(a)[axis].total_cmp(&centre(b)[axis]).then(a.0.cmp(&b.0)));
    let half = groups.len() / 2;
    let second: std::collections::HashMap<u32, bool> =
        groups.iter().enumerate().map(|(k, g)| (g.0, k >= half)).collect();
    let upper = |i: u32| second.get(&items[i as usize].group).copied().unwrap_or(false);
    range.sort_by_key(|&i| (upper(i), i));
    range.iter().position(|&i| upper(i)).unwrap_or(range.len() / 2)
}

/// The sums and bounds of the polygons of `range` (first, children and group left to the caller).
fn summary(range: &[u32], lums: &[Luminaire], items: &[Item]) -> Node {
    let area: f64 = range.iter().map(|&i| items[i as usize].area).sum();
    let centre = range
        .iter()
        .map(|&i| items[i as usize].centroid * items[i as usize].area)
        .sum::<DVec3>()
        / area.max(1e-300);
    let (mut lo, mut hi, mut radius) = (DVec3::INFINITY, DVec3::NEG_INFINITY, 0.0f64);
    let mut power = [0.0; 3];
    let mut s = [DVec3::ZERO; 3];
    let mut m = [DMat3::ZERO; 3];
    let mut mean_normal = DVec3::ZERO;
    for &i in range {
        let it = &items[i as usize];
        for p in &lums[i as usize].source.polygon {
            lo = lo.min(*p);
            hi = hi.max(*p);
            radius = radius.max((*p - centre).length());
        }
        let d = it.centroid - centre;
        for b in 0..3 {
            power[b] += it.power[b];
            s[b] += it.normal * it.power[b];
            m[b] += DMat3::from_cols(d * it.normal.x, d * it.normal.y, d * it.normal.z) * it.power[b];
        }
        mean_normal += it.normal * it.area;
    }
    let axis = mean_normal.normalize_or_zero();
    let cone = if axis == DVec3::ZERO {
        PI
    } else {
        range
            .iter()
            .map(|&i| axis.dot(items[i as usize].normal).clamp(-1.0, 1.0).acos())
            .fold(0.0, f64::max)
    };
    Node {
        lo,
        hi,
        centre,
        radius,
        power,
        s,
        m,
        axis: if axis == DVec3::ZERO { DVec3::Z } else { axis },
        cos_cone: cone.cos(),
        sin_cone: cone.sin(),
        first: 0,
        count: range.len() as u32,
        children: None,
        group: MIXED,
        convex: false,
    }
}

/// The axis along which the points spread the most.
fn longest_axis(points: impl Iterator<Item = DVec3>) -> usize {
    let (lo, hi) = points.fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), p| (l.min(p), h.max(p)));
    let e = hi - lo;
    if e.x >= e.y && e.x >= e.z {
        0
    } else if e.y >= e.z {
        1
    } else {
        2
    }
}

/// The area centroid and area of a planar polygon (a fan from its first vertex).
fn area_centroid(poly: &[DVec3]) -> (DVec3, f64) {
    let (mut c, mut a) = (DVec3::ZERO, 0.0);
    for k in 1..poly.len() - 1 {
        let t = 0.5 * (poly[k] - poly[0]).cross(poly[k + 1] - poly[0]).length();
        c += (poly[0] + poly[k] + poly[k + 1]) / 3.0 * t;
        a += t;
    }
    if a > 0.0 {
        (c / a, a)
    } else {
        (poly.iter().sum::<DVec3>() / poly.len() as f64, 0.0)
    }
}

/// Whether each luminaire (group) is convex: every vertex of its polygons on or behind every one
/// of their planes, within 1e-9 of its size (up to [`CONVEX_CHECK_MAX`] polygons).
fn convex_groups(lums: &[Luminaire]) -> std::collections::HashMap<u32, bool> {
    let mut members: std::collections::HashMap<u32, Vec<usize>> = std::collections::HashMap::new();
    for (i, l) in lums.iter().enumerate() {
        members.entry(l.group).or_default().push(i);
    }
    members
        .into_iter()
        .map(|(g, list)| {
            if list.len() > CONVEX_CHECK_MAX {
                return (g, false);
            }
            let verts: Vec<DVec3> = list
                .iter()
                .flat_map(|&i| lums[i].source.polygon.iter().copied())
                .collect();
            let (lo, hi) = verts.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), p| {
                (l.min(*p), h.max(*p))
            });
            let tol = 1e-9 * (hi - lo).length();
            let convex = list
                .iter()
                .all(|&i| verts.iter().all(|&p| lums[i].source.height(p) <= tol));
            (g, convex)
        })
        .collect()
}
