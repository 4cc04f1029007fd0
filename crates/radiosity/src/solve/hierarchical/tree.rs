//! The quadtree over the root patches: nodes (quads and triangles cut at their edge midpoints),
//! per-root data, splitting in a fixed order, and the exposed fraction of each node.

use super::cluster::Clusters;
use super::first_shot::Lit;
use crate::formfactor::analytic::point_to_polygon_5;
use crate::geometry::burial::{burial_directions, burial_mask, buried_at, pure_emitter};
use crate::geometry::bvh::Bvh;
use crate::geometry::polygon::{area_centroid, bilinear, polygon_area, unit_normal};
use crate::geometry::sampling::gauss_legendre_unit;
use crate::mesh::Elements;
use crate::modeling::Surfaces;
use crate::progress::Progress;
use crate::scene::Material;
use glam::DVec3;
use rayon::prelude::*;

pub(super) const NONE: u32 = u32::MAX;

/// Deepest subdivision below a root.
pub(super) const MAX_DEPTH: u8 = 24;

/// A node is "far" from another when its size is below this fraction of their distance; the
/// oracle (never the coupling a link carries) then uses the differential (point-to-point)
/// factor, within about 10% of the contour integral at this ratio (a disc of diameter 0.6 d
/// seen face on from distance d: 9%; the relative error falls as (size / distance)²), which is
/// all an estimate that decides where to refine needs. Against 0.4 the office refines in 6% less
/// time to the same error and the Cornell box's worst surface is 0.89% instead of 0.87%; at 1.0
/// it passes the test's 1%.
pub(super) const FAR_RATIO: f64 = 0.6;

/// The five points at which the oracles sample how light falls over a node: near its corners
/// (the first four, evaluated together) and its centre.
pub(super) const AT: [(f64, f64); 5] = [(0.1, 0.1), (0.9, 0.1), (0.9, 0.9), (0.1, 0.9), (0.5, 0.5)];

/// One quadtree node.
#[derive(Debug, Clone)]
pub(super) struct Node {
    pub(super) quad: [DVec3; 4],
    pub(super) normal: DVec3,
    pub(super) centroid: DVec3,
    pub(super) area: f64,
    /// Largest distance between two corners.
    pub(super) size: f64,
    pub(super) root: u32,
    pub(super) first_child: u32,
    pub(super) depth: u8,
    pub(super) triangle: bool,
}

impl Node {
    pub(super) fn new(quad: [DVec3; 4], triangle: bool, root: u32, depth: u8, fallback_normal: DVec3) -> Node {
        let poly: &[DVec3] = if triangle { &quad[..3] } else { &quad[..] };
        let mut size: f64 = 0.0;
        for a in 0..4 {
            for b in a + 1..4 {
                size = size.max((quad[a] - quad[b]).length());
            }
        }
        Node {
            quad,
            normal: unit_normal(poly).unwrap_or(fallback_normal),
            centroid: area_centroid(poly),
            area: polygon_area(poly),
            size,
            root,
            first_child: NONE,
            depth,
            triangle,
        }
    }

    pub(super) fn polygon(&self) -> &[DVec3] {
        if self.triangle {
            &self.quad[..3]
        } else {
            &self.quad[..]
        }
    }

    pub(super) fn children(&self) -> [([DVec3; 4], bool); 4] {
        let q = &self.quad;
        if self.triangle {
            let (a, b, c) = (q[0], q[1], q[2]);
            let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
            [
                ([a, ab, ca, ca], true),
                ([ab, b, bc, bc], true),
                ([ca, bc, c, c], true),
                ([ab, bc, ca, ca], true),
            ]
        } else {
            let m01 = (q[0] + q[1]) * 0.5;
            let m12 = (q[1] + q[2]) * 0.5;
            let m23 = (q[2] + q[3]) * 0.5;
            let m30 = (q[3] + q[0]) * 0.5;
            let c = bilinear(q, 0.5, 0.5).0;
            [
                ([q[0], m01, c, m30], false),
                ([m01, q[1], m12, c], false),
                ([c, m12, q[2], m23], false),
                ([m30, c, m23, q[3]], false),
            ]
        }
    }

    /// A point at (s, t) of the unit square: bilinear for a quad, Duffy's collapsed square for a
    /// triangle (its last two corners coincide).
    #[inline]
    pub(super) fn point(&self, s: f64, t: f64) -> (DVec3, f64) {
        bilinear(&self.quad, s, t)
    }

    /// Whether this node is far from every point of `r` in the sense of [`FAR_RATIO`] (no point
    /// of r is farther than r.size from r's centroid).
    #[inline]
    pub(super) fn is_far_from_node(&self, r: &Node) -> bool {
        let d = (self.centroid - r.centroid).length() - r.size;
        d > 0.0 && self.size < FAR_RATIO * d
    }

    /// The differential factor from the point x (normal nx) toward this node, its area taken as
    /// concentrated at its centroid.
    #[inline]
    pub(super) fn differential_from(&self, x: DVec3, nx: DVec3) -> f64 {
        let d = self.centroid - x;
        let r2 = d.length_squared();
        self.area * nx.dot(d).max(0.0) * (-self.normal.dot(d)).max(0.0) / (std::f64::consts::PI * r2 * r2).max(1e-300)
    }

    /// The factor toward `s` at the five points [`AT`] of this node.
    pub(super) fn factors_toward(&self, s: &Node) -> [f64; 5] {
        // plain loops: the compiler does not always inline array maps here (measured 6%)
        let mut xs = [DVec3::ZERO; 5];
        for (x, &(u, v)) in xs.iter_mut().zip(&AT) {
            *x = self.point(u, v).0;
        }
        if s.is_far_from_node(self) {
            let mut f = [0.0; 5];
            for (f, &x) in f.iter_mut().zip(&xs) {
                *f = s.differential_from(x, self.normal);
            }
            return f;
        }
        point_to_polygon_5(&xs, self.normal, s.polygon(), s.normal)
    }
}

/// Points of a node by (s, t) of the unit square, with the area scale there, for visibility
/// rays: a parallelogram (most quads of a quadtree over rectangles) as its origin plus s and t
/// times two edges, with one scale for all points; any other node by [`Node::point`].
pub(super) enum Points<'a> {
    Flat {
        origin: DVec3,
        u: DVec3,
        v: DVec3,
        scale: f64,
    },
    Other(&'a Node),
}

impl Points<'_> {
    pub(super) fn of(n: &Node) -> Points<'_> {
        let q = &n.quad;
        let skew = (q[0] + q[2] - q[1] - q[3]).length();
        if !n.triangle && skew <= 1e-12 * n.size {
            let (u, v) = (q[1] - q[0], q[3] - q[0]);
            Points::Flat {
                origin: q[0],
                u,
                v,
                scale: u.cross(v).length(),
            }
        } else {
            Points::Other(n)
        }
    }

    #[inline]
    pub(super) fn at(&self, s: f64, t: f64) -> (DVec3, f64) {
        match self {
            Points::Flat { origin, u, v, scale } => (*origin + *u * s + *v * t, *scale),
            Points::Other(n) => n.point(s, t),
        }
    }
}

/// Per-root data.
pub(super) struct Root {
    pub(super) geometry: u32,
    pub(super) reflectance: Vec<f64>,
    pub(super) emission: Vec<f64>,
    /// Whether part of the root is buried inside an object (then its nodes test burial).
    pub(super) may_be_buried: bool,
    /// Nodes are not split below this size (the surface's element size).
    pub(super) min_size: f64,
}

pub(super) struct Tree {
    pub(super) nodes: Vec<Node>,
    /// Exposed fraction of each node (0: buried inside an object): for leaves, burial votes at
    /// 2×2 points; for inner nodes, the area mean of their children's (see `Tree::pull_exposure`).
    pub(super) exposed: Vec<f64>,
    /// The 2×2-point estimate of every node, kept for when a node becomes a leaf again.
    pub(super) exposed_points: Vec<f64>,
    pub(super) roots: Vec<Root>,
    pub(super) bands: usize,
    /// The clusters above the roots (none when the hierarchy starts from root pairs).
    pub(super) clusters: Clusters,
    /// The photometric luminaires and each node's first shot from them (first_shot.rs).
    pub(super) lit: Lit,
}

impl Tree {
    /// Whether the light of a link from `source` is taken as linear over `receiver` (by the
    /// aggregate oracle and the solve's push): a wholly exposed quad node, small beside its
    /// distance to the source (see [`FAR_RATIO`]).
    pub(super) fn linear_light(&self, receiver: u32, source: u32) -> bool {
        let (r, s) = (&self.nodes[receiver as usize], &self.nodes[source as usize]);
        !r.triangle && self.exposed_points[receiver as usize] >= 1.0 && r.is_far_from_node(s)
    }

    /// Exposure of inner nodes as the area mean of their children's, from the leaves up
    /// (children always come after their parent in the arena).
    pub(super) fn pull_exposure(&mut self) {
        for i in (0..self.nodes.len()).rev() {
            let n = &self.nodes[i];
            if self.clusters.is_cluster(i as u32) {
                continue;
            }
            if n.first_child == NONE {
                self.exposed[i] = self.exposed_points[i];
            } else {
                let (mut w, mut a) = (0.0, 0.0);
                for c in n.first_child..n.first_child + 4 {
                    let ac = self.nodes[c as usize].area;
                    w += ac * self.exposed[c as usize];
                    a += ac;
                }
                self.exposed[i] = if a > 0.0 { w / a } else { 0.0 };
            }
        }
        self.refresh_clusters();
    }

    pub(super) fn ensure_children(&mut self, n: u32) {
        if self.nodes[n as usize].first_child != NONE {
            return;
        }
        let first = self.nodes.len() as u32;
        let parent = self.nodes[n as usize].clone();
        for (quad, tri) in parent.children() {
            self.nodes
                .push(Node::new(quad, tri, parent.root, parent.depth + 1, parent.normal));
        }
        self.nodes[n as usize].first_child = first;
    }
}

/// Splits the nodes listed (in any order, repeats allowed) in increasing order, so that the
/// numbering of the new nodes is deterministic, and gives the new nodes their data.
pub(super) fn split_nodes(
    tree: &mut Tree,
    b: &mut Vec<f64>,
    mut nodes: Vec<u32>,
    bvh: &Bvh,
    two_sided: &[bool],
    eps: f64,
    rays_total: &mut u64,
) {
    nodes.par_sort_unstable();
    nodes.dedup();
    let before = tree.nodes.len();
    for &n in &nodes {
        tree.ensure_children(n);
    }
    grow_node_data(tree, b, before, &nodes, bvh, two_sided, eps, rays_total);
}

/// Exposure, first shot and oracle radiosity of the nodes made since `before` (children of
/// `split`).
#[allow(clippy::too_many_arguments)]
pub(super) fn grow_node_data(
    tree: &mut Tree,
    b: &mut Vec<f64>,
    before: usize,
    split: &[u32],
    bvh: &Bvh,
    two_sided: &[bool],
    eps: f64,
    rays_total: &mut u64,
) {
    let bands = tree.bands;
    let new_exposed: Vec<(f64, u64)> = (before..tree.nodes.len())
        .into_par_iter()
        .map(|i| {
            let n = &tree.nodes[i];
            let root = &tree.roots[n.root as usize];
            if root.may_be_buried {
                leaf_exposure(bvh, two_sided, n, root.geometry, eps)
            } else {
                (1.0, 0)
            }
        })
        .collect();
    *rays_total += new_exposed.iter().map(|e| e.1).sum::<u64>();
    tree.exposed.extend(new_exposed.iter().map(|e| e.0));
    tree.exposed_points.extend(new_exposed.iter().map(|e| e.0));
    tree.light_new_nodes(bvh);
    // new nodes inherit their parent's radiosity for the oracle, plus the light their own first
    // shot reflects beyond their parent's
    b.resize(tree.nodes.len() * bands, 0.0);
    for &n in split {
        let first = tree.nodes[n as usize].first_child as usize;
        if first >= before {
            let rho = &tree.roots[tree.nodes[n as usize].root as usize].reflectance;
            let parent = tree.lit.at(n as usize);
            for ci in first..first + 4 {
                let more = tree.lit.at(ci) - parent;
                for k in 0..bands {
                    b[ci * bands + k] = (b[n as usize * bands + k] + rho[k] * more).max(0.0);
                }
            }
        }
    }
}

pub(super) fn collect_leaves(tree: &Tree, n: u32, out: &mut Vec<u32>) {
    let node = &tree.nodes[n as usize];
    if node.first_child == NONE {
        out.push(n);
    } else {
        for c in node.first_child..node.first_child + 4 {
            collect_leaves(tree, c, out);
        }
    }
}

/// Exposed fraction of a leaf: burial votes at 2×2 points (see `formfactor::buried_at`), and
/// the rays cast.
pub(super) fn leaf_exposure(bvh: &Bvh, two_sided: &[bool], n: &Node, own: u32, eps: f64) -> (f64, u64) {
    let dirs = burial_directions(n.normal);
    let (mut open, mut total, mut rays) = (0.0, 0.0, 0);
    for &(s, ws) in gauss_legendre_unit(2) {
        for &(t, wt) in gauss_legendre_unit(2) {
            let (x, jac) = n.point(s, t);
            let w = ws * wt * jac;
            total += w;
            let (buried, cast) = buried_at(bvh, two_sided, x, &dirs, own, eps);
            rays += cast;
            if !buried {
                open += w;
            }
        }
    }
    (if total > 0.0 { open / total } else { 1.0 }, rays)
}

/// Largest radiosity of node `i` over its bands (`b` holds `bands` values per node).
#[inline]
pub(super) fn band_max(b: &[f64], bands: usize, i: u32) -> f64 {
    b[i as usize * bands..(i as usize + 1) * bands]
        .iter()
        .fold(0.0f64, |m, &x| m.max(x))
}

impl Tree {
    /// The tree of the root patches `roots` (elements of `surfaces`, each root's material from
    /// `materials`), before any split: every root a leaf, exposures not yet known.
    pub(super) fn of_roots(roots: &Elements, surfaces: &Surfaces, materials: &[Material], bands: usize) -> Tree {
        let nroots = roots.len();
        let mut tree = Tree {
            nodes: Vec::with_capacity(nroots * 8),
            exposed: Vec::with_capacity(nroots * 8),
            exposed_points: Vec::with_capacity(nroots * 8),
            roots: Vec::with_capacity(nroots),
            bands,
            clusters: Clusters::default(),
            lit: Lit::default(),
        };
        for i in 0..nroots {
            let surf = &surfaces.surfaces[roots.surface[i] as usize];
            let quad = roots.quad(i);
            tree.nodes
                .push(Node::new(quad, roots.is_triangle(i), i as u32, 0, roots.normal[i]));
            let m = &materials[surf.material];
            tree.roots.push(Root {
                geometry: surf.geometry,
                reflectance: m.reflectance.clone(),
                emission: m.emission.clone(),
                may_be_buried: false,
                min_size: surf.element_size,
            });
        }
        tree
    }

    /// Which roots are partly buried inside objects (the burial mask of each root), their
    /// exposed fractions; returns the rays cast.
    pub(super) fn bury_roots(&mut self, bvh: &Bvh, two_sided: &[bool], eps: f64, progress: &dyn Progress) -> u64 {
        let nroots = self.roots.len();
        progress.start("burial test", nroots as u64);
        let buried_roots: Vec<(bool, f64, u64)> = (0..nroots)
            .into_par_iter()
            .map(|i| {
                let n = &self.nodes[i];
                progress.advance(1);
                // a pure emitter is never buried (see `geometry::burial`)
                let r = &self.roots[i];
                if pure_emitter(&r.emission, &r.reflectance) {
                    return (false, 1.0, 0);
                }
                let (frac, mask, rays) = burial_mask(bvh, two_sided, &n.quad, n.normal, self.roots[i].geometry, eps);
                (mask.is_some() || frac < 1.0, frac, rays)
            })
            .collect();
        progress.finish();
        let mut rays_total = 0;
        for (r, &(b, frac, rays)) in self.roots.iter_mut().zip(&buried_roots) {
            r.may_be_buried = b;
            self.exposed.push(frac);
            self.exposed_points.push(frac);
            rays_total += rays;
        }
        rays_total
    }
}
