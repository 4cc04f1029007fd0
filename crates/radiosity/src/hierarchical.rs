//! Hierarchical radiosity (Hanrahan, Salzman & Aupperle 1991).
//!
//! Each root patch (a surface cut at a coarse size) is the top of a quadtree: a quad splits at its
//! edge midpoints and centre into four quads, a triangle at its edge midpoints into four
//! triangles. Light moves along *links* between nodes at any level. Refinement starts from every
//! pair of roots that face each other and are not wholly occluded; a pair is linked where its
//! estimated contribution ρ·B·F (the "BF oracle") is below the tolerance, and otherwise the node
//! that subtends the larger solid angle from the other is split, down to the finest element
//! size. Visibility of every candidate pair is estimated with rays between stratified points;
//! wholly occluded pairs are dropped, which is what keeps the link count of a building of closed
//! rooms near linear. The system is solved by Jacobi gathering over the links with push-pull
//! (irradiance gathered at a node is pushed down to its leaves, radiosity pulled up as area
//! means), and refinement is repeated with the solved radiosity so that links from bright
//! reflectors are refined too.
//!
//! What keeps it fast (each measured on the office scenes; docs/performance.md):
//!
//! * **Candidate roots by a potentially visible set.** Roots are grouped along a Morton curve;
//!   rays from every root find which groups may see each other, and root pairs in groups that
//!   do not are never examined ([`GroupVisibility`]), so a building of closed rooms has candidate
//!   root pairs in proportion to its rooms, not to the square of its roots.
//! * **Visibility only as fine as the decision.** The oracle is evaluated unoccluded first. A
//!   pair it splits anyway needs to know only whether it is wholly hidden (then it is dropped
//!   with its subtree): a probe of 4 rays. A pair to be linked gets the full `visibility_rays`
//!   only where a shadow could push its error over the threshold (partly hidden pairs are refined
//!   [`PARTIAL_BOOST`] times more finely); the others get half as many per side. Before any pair is
//!   dropped as hidden it is looked at again with more rays.
//! * **No rays where nothing can block.** Before casting rays for a pair, the shaft of the two
//!   nodes' boxes ([`Shaft`], Haines & Wallace) is tested against the scene BVH; if it holds no
//!   occluder the pair is wholly visible, and so is every pair of their parts (their shafts lie
//!   inside), which then need neither rays nor shafts. With at most [`FEW_OCCLUDERS`] triangles
//!   in the shaft, the pair's rays are tested against those alone (the same triangle test, so
//!   the same answers) instead of walking the BVH, and the pair's parts inherit the list
//!   ([`Few`]): their shafts are found by filtering it. Probes stop at their first unblocked ray.
//! * **A cheaper oracle.** Far nodes (size under [`FAR_RATIO`] of the distance) are estimated
//!   with the differential factor; near ones with the contour integral at four points at once.
//!   The couplings that links carry always use the contour integral.
//! * **The aggregate oracle pushes down only what is uneven.** When all the links of a node
//!   together bring light that varies over it too much, only the links with the largest spread
//!   move to its children; far sources keep their one link instead of becoming four. Only nodes
//!   whose links changed are looked at again.
//! * **Light pushed down as a linear function.** For wholly visible links from far sources to
//!   wholly exposed quad nodes, the solve carries the slope of their light over the receiver
//!   (from the kept factors at its five points) and push-pull hands each child the linear
//!   function's value at its centre ([`SlopeRows`], [`CHILD_OFFSET`]); the aggregate oracle then
//!   counts only what such links leave once linear, so light that falls off steadily across a
//!   node keeps its links instead of splitting it.
//! * **Factors kept with the links.** The oracle's factors of every link ([`EndFactors`], in
//!   bfloat16) are kept, so the aggregate oracle sums them instead of integrating again, and a
//!   later pass re-examines each link with its own factors and the new radiosity.
//! * **Early passes solve loosely.** A pass before the last solves to 1e-3 only: its solution
//!   steers the next pass's oracle and is then refined.
//! * **A first pass from an estimate.** The first refinement uses emission plus the light a
//!   surface would reflect under the scene's mean radiosity, so two passes do what three did.
//!
//! The leaves become [`Elements`] (with the hanging vertices of the quadtree listed, so that the
//! display is continuous across T-junctions) and the solution a [`Solution`] over them: the
//! renderer and the exporters treat a hierarchical solution like any other.

use crate::error::{Error, Result};
use crate::formfactor::analytic::{point_to_polygon, point_to_polygon_4, point_to_polygon_5};
use crate::formfactor::{burial_directions, burial_mask, buried_at, scene_triangles};
use crate::geometry::bvh::Bvh;
use crate::geometry::polygon::{area_centroid, polygon_area, unit_normal};
use crate::geometry::sampling::{gauss_legendre_unit, Rng};
use crate::geometry::shaft::Shaft;
use crate::mesh::{self, bilinear, Cell, Elements};
use crate::modeling::Surfaces;
use crate::progress::Progress;
use crate::scene::{Scene, SolverMethod};
use crate::solve::{IterationRecord, Solution};
use glam::DVec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

const NONE: u32 = u32::MAX;

/// Called after every Jacobi sweep with (iteration, elapsed seconds, residual, tree, radiosity).
type OnSweep<'a> = dyn FnMut(u64, f64, f64, &Tree, &[f64]) + 'a;
/// A pair of nodes to examine; whether it is known to see itself wholly (an ancestor pair's
/// shaft was empty); and the occluder list of its parent pair ([`Few`], an index into the
/// round's lists, or [`NONE`]), which holds every occluder of its own shaft.
type Candidate = (u32, u32, bool, u32);
/// Deepest subdivision below a root.
const MAX_DEPTH: u8 = 24;
/// Most colour bands (values are kept on the stack during push-pull).
const MAX_BANDS: usize = 16;
/// How much more finely partly visible links are refined.
const PARTIAL_BOOST: f64 = 4.0;
/// Rays per side of the visibility probe of a pair that the oracle splits anyway (it only has to
/// tell a wholly hidden pair, which is dropped with its subtree, from one that is not).
const PROBE: usize = 2;
/// Share of the allowance that the links a flagged node keeps may spend (see [`aggregate_pushes`]).
/// A larger share pushes fewer links down (each push makes four) and leaves more of the node's
/// light uneven. Measured (docs/performance.md, docs/validation.md): from 0.25 to 0.4 the 1M-element
/// office has 22% fewer links, the one-room office's error against the fine dense reference rises
/// by 2–8% of itself at tolerances 0.05–0.2 but is lower than 0.25 gives with as many links, and
/// the Cornell box's worst surface moves from 0.86% to 0.92% (0.5: 1.00%, at the test's limit).
const KEEP_SHARE: f64 = 0.4;
/// Fewest rays per side of the second look at a pair that looks wholly hidden, where the pair
/// is one the oracle splits or one that a shadow could make it refine.
const RELOOK: usize = 8;
/// Candidate pairs decided together (see the refinement loop).
const DECIDE_BLOCK: usize = 1 << 18;
/// Solver tolerance of the passes before the last (their solutions only steer the next pass's
/// oracle; the last pass solves to the scene's tolerance).
const EARLY_PASS_TOLERANCE: f64 = 1e-3;
/// Darkest radiosity, relative to the scene mean, that errors are measured against.
const DARK_FLOOR: f64 = 0.1;
/// A node is "far" from another when its size is below this fraction of their distance; the
/// oracle (never the coupling a link carries) then uses the differential (point-to-point)
/// factor, within about 10% of the contour integral at this ratio (a disc of diameter 0.6 d
/// seen face on from distance d: 9%; the relative error falls as (size / distance)²), which is
/// all an estimate that decides where to refine needs. Measured: from 0.4 to 0.6 the office
/// refines in 6% less time to the same error, the Cornell box's worst surface moves from
/// 0.87% to 0.89%; at 1.0 it passes 1%.
const FAR_RATIO: f64 = 0.6;
/// The five points at which the oracles sample how light falls over a node: near its corners
/// (the first four, evaluated together) and its centre.
const AT: [(f64, f64); 5] = [(0.1, 0.1), (0.9, 0.1), (0.9, 0.9), (0.1, 0.9), (0.5, 0.5)];

/// Hierarchical radiosity settings with defaults filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct HierarchicalSettings {
    /// Largest contribution ρ·B·F a single link may carry, relative to the scene's mean
    /// radiosity (estimated as mean emission / (1 − mean reflectance)).
    pub tolerance: f64,
    /// Largest root patch edge; `None`: 8 × the element size.
    pub root_size: Option<f64>,
    /// Rays per link for visibility (rounded up to a square) where a shadow could make the oracle
    /// refine the link (root pairs too); other links get half as many per side of the square
    /// (rounded up: 4 of 9 or of 16), pairs the oracle splits anyway a probe of 4; a pair that
    /// looks wholly hidden is looked at again (with at least 64 rays where it matters) before it
    /// is dropped. 9 by default: as accurate as 16 for the links they make (docs/validation.md).
    pub visibility_rays: u32,
    /// Refinement passes (each followed by a solve); the first uses an estimate: emission plus
    /// reflectance × the scene's mean radiosity.
    pub refinements: u32,
}

impl Default for HierarchicalSettings {
    fn default() -> Self {
        Self {
            tolerance: 0.05,
            root_size: None,
            visibility_rays: 9,
            refinements: 2,
        }
    }
}

/// What a hierarchical solve built.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HierarchyStats {
    pub roots: u64,
    pub nodes: u64,
    pub leaves: u64,
    pub links: u64,
    /// Candidate node pairs examined over all passes.
    pub pairs: u64,
    pub rays: u64,
    /// Shafts tested for occluders (pairs with an empty shaft, and all pairs of their parts,
    /// need no visibility rays).
    pub shafts: u64,
    /// Bytes held by nodes and links at the end.
    pub bytes: u64,
    pub refine_seconds: f64,
    pub solve_seconds: f64,
}

/// The result of [`solve`]: leaves as elements, a solution over them and the exposed fraction
/// of each leaf.
#[derive(Debug, Clone)]
pub struct Hierarchical {
    pub elements: Elements,
    pub solution: Solution,
    pub exposed: Vec<f64>,
    pub stats: HierarchyStats,
}

/// One quadtree node.
#[derive(Debug, Clone)]
struct Node {
    quad: [DVec3; 4],
    normal: DVec3,
    centroid: DVec3,
    area: f64,
    /// Largest distance between two corners.
    size: f64,
    root: u32,
    first_child: u32,
    depth: u8,
    triangle: bool,
}

impl Node {
    fn new(quad: [DVec3; 4], triangle: bool, root: u32, depth: u8, fallback_normal: DVec3) -> Node {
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

    fn polygon(&self) -> &[DVec3] {
        if self.triangle {
            &self.quad[..3]
        } else {
            &self.quad[..]
        }
    }

    fn children(&self) -> [([DVec3; 4], bool); 4] {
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
    fn point(&self, s: f64, t: f64) -> (DVec3, f64) {
        bilinear(&self.quad, s, t)
    }

    /// Whether this node is far from every point of `r` in the sense of [`FAR_RATIO`] (no point
    /// of r is farther than r.size from r's centroid).
    #[inline]
    fn is_far_from_node(&self, r: &Node) -> bool {
        let d = (self.centroid - r.centroid).length() - r.size;
        d > 0.0 && self.size < FAR_RATIO * d
    }

    /// The differential factor from the point x (normal nx) toward this node, its area taken as
    /// concentrated at its centroid.
    #[inline]
    fn differential_from(&self, x: DVec3, nx: DVec3) -> f64 {
        let d = self.centroid - x;
        let r2 = d.length_squared();
        self.area * nx.dot(d).max(0.0) * (-self.normal.dot(d)).max(0.0) / (std::f64::consts::PI * r2 * r2).max(1e-300)
    }

    /// The factor toward `s` at the five points [`AT`] of this node.
    fn factors_toward(&self, s: &Node) -> [f64; 5] {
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
enum Points<'a> {
    Flat {
        origin: DVec3,
        u: DVec3,
        v: DVec3,
        scale: f64,
    },
    Other(&'a Node),
}

impl Points<'_> {
    fn of(n: &Node) -> Points<'_> {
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
    fn at(&self, s: f64, t: f64) -> (DVec3, f64) {
        match self {
            Points::Flat { origin, u, v, scale } => (*origin + *u * s + *v * t, *scale),
            Points::Other(n) => n.point(s, t),
        }
    }
}

/// Per-root data.
struct Root {
    geometry: u32,
    reflectance: Vec<f64>,
    emission: Vec<f64>,
    /// Whether part of the root is buried inside an object (then its nodes test burial).
    may_be_buried: bool,
    /// Nodes are not split below this size (the surface's element size).
    min_size: f64,
}

/// Triangles that rays of a pair test instead of the whole BVH (`None`: the BVH).
type Among<'a> = Option<&'a [u32]>;

/// Most occluders in a pair's shaft for its rays to test them alone instead of the BVH.
const FEW_OCCLUDERS: usize = 12;

/// The occluders in a pair's shaft when there are at most [`FEW_OCCLUDERS`] (`len` of them;
/// [`Few::NONE`] when the pair hands none down). A pair's parts inherit it: every segment
/// between two parts lies between the two wholes, so every triangle it can hit is on this list,
/// and filtering the list by the part's own shaft replaces a walk of the BVH (same links, rays
/// and image on the office; test `a_parts_occluders_are_the_filtered_list_of_the_whole`).
#[derive(Debug, Clone, Copy)]
struct Few {
    len: u8,
    tri: [u32; FEW_OCCLUDERS],
}

impl Few {
    const NONE: Few = Few {
        len: u8::MAX,
        tri: [0; FEW_OCCLUDERS],
    };

    fn of(list: &[u32]) -> Few {
        let mut f = Few {
            len: list.len() as u8,
            tri: [0; FEW_OCCLUDERS],
        };
        f.tri[..list.len()].copy_from_slice(list);
        f
    }

    fn list(&self) -> Option<&[u32]> {
        (self.len != u8::MAX).then(|| &self.tri[..self.len as usize])
    }
}

/// What a pair's shaft holds.
enum InShaft {
    None,
    Few,
    Many,
}

/// What refinement decided for one candidate pair.
#[derive(Debug, Clone, Copy)]
enum Decision {
    /// Cannot exchange light (facing away or wholly occluded).
    Drop,
    /// Link with coupling G = A_p F_pq (visibility included) and the visible fraction; and
    /// whether the pair is known to be wholly visible (its shaft, or an ancestor's, is empty).
    Link(f32, f32, bool),
    /// Split this node (one of the pair) and examine its children with the other (wholly
    /// visible if the pair is known to be).
    Split(u32, bool),
}

struct Tree {
    nodes: Vec<Node>,
    /// Exposed fraction of each node (0: buried inside an object): for leaves, burial votes at
    /// 2×2 points; for inner nodes, the area mean of their children's (see `Tree::pull_exposure`).
    exposed: Vec<f64>,
    /// The 2×2-point estimate of every node, kept for when a node becomes a leaf again.
    exposed_points: Vec<f64>,
    roots: Vec<Root>,
    bands: usize,
}

impl Tree {
    /// Whether the light of a link from `source` is taken as linear over `receiver` (by the
    /// aggregate oracle and the solve's push): a wholly exposed quad node, small beside its
    /// distance to the source (see [`FAR_RATIO`]).
    fn linear_light(&self, receiver: u32, source: u32) -> bool {
        let (r, s) = (&self.nodes[receiver as usize], &self.nodes[source as usize]);
        !r.triangle && self.exposed_points[receiver as usize] >= 1.0 && r.is_far_from_node(s)
    }

    /// Exposure of inner nodes as the area mean of their children's, from the leaves up
    /// (children always come after their parent in the arena).
    fn pull_exposure(&mut self) {
        for i in (0..self.nodes.len()).rev() {
            let n = &self.nodes[i];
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
    }

    fn ensure_children(&mut self, n: u32) {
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

/// Shared state of refinement.
struct Refiner<'a> {
    tree: &'a Tree,
    bvh: &'a Bvh,
    /// Radiosity per node and band (the oracle's B).
    b: &'a [f64],
    /// Largest reflectance of each root over bands.
    rho_max: &'a [f64],
    threshold: f64,
    b_ref: f64,
    rays: usize,
    seed: u64,
    rays_cast: AtomicU64,
    /// Shafts tested for occluders.
    shafts: AtomicU64,
    /// Distance within which something on a shaft's boundary counts as outside it.
    eps: f64,
}

impl Refiner<'_> {
    fn bmax(&self, n: u32) -> f64 {
        band_max(self.b, self.tree.bands, n)
    }

    /// The radiosity an error at node `n` is measured against.
    fn scale(&self, n: u32) -> f64 {
        (self.bmax(n) / self.b_ref).clamp(DARK_FLOOR, 1.0)
    }

    fn can_split(&self, n: &Node) -> bool {
        n.size > self.tree.roots[n.root as usize].min_size * (1.0 + 1e-9) && n.depth < MAX_DEPTH
    }

    /// Whether any corner of `poly` lies in front of the plane through `x` with normal `n`.
    fn any_in_front(poly: &[DVec3], x: DVec3, n: DVec3, eps: f64) -> bool {
        poly.iter().any(|&v| (v - x).dot(n) > eps)
    }

    fn facing(&self, p: &Node, q: &Node) -> bool {
        let eps = 1e-9 * (p.size + q.size);
        Self::any_in_front(q.polygon(), p.centroid, p.normal, eps)
            && Self::any_in_front(p.polygon(), q.centroid, q.normal, eps)
    }

    /// Visible fraction of the pair by `g`×`g` stratified, shuffled point pairs, kernel weighted;
    /// rays are tested against the triangles `among` when given (every triangle that may meet
    /// the pair's shaft), else against the whole BVH.
    fn visibility(&self, pi: u32, qi: u32, g: usize, among: Among<'_>) -> f64 {
        self.sample_visibility(pi, qi, g, false, among)
    }

    /// Whether any of the rays of [`Self::visibility`] (same points, same order) is unblocked,
    /// stopping at the first that is: `visibility(pi, qi, g) > 0`, with fewer rays.
    fn any_visible(&self, pi: u32, qi: u32, g: usize, among: Among<'_>) -> bool {
        self.sample_visibility(pi, qi, g, true, among) > 0.0
    }

    /// Whether the segment from `x` by `d` (t in (1e-9, 1 − 1e-9)) is blocked.
    #[inline]
    fn blocked(&self, x: DVec3, d: DVec3, ignore: &[u32; 2], among: Among<'_>) -> bool {
        match among {
            Some(list) => self.bvh.occluded_among(list, x, d, 1e-9, 1.0 - 1e-9),
            None => self.bvh.occluded(x, d, 1e-9, 1.0 - 1e-9, ignore),
        }
    }

    /// [`Self::visibility`]; with `first_only`, any positive value once a weighted ray is unblocked.
    fn sample_visibility(&self, pi: u32, qi: u32, g: usize, first_only: bool, among: Among<'_>) -> f64 {
        let (p, q) = (&self.tree.nodes[pi as usize], &self.tree.nodes[qi as usize]);
        let ignore = [
            self.tree.roots[p.root as usize].geometry,
            self.tree.roots[q.root as usize].geometry,
        ];
        let mut rng = Rng::keyed(&[self.seed, 0x4852, pi as u64, qi as u64, g as u64]);
        // the permutation lives on the stack for up to 8 × 8 rays (zeroing a larger array cost
        // 2% of the first pass: most looks are of 2 × 2 or 4 × 4 rays)
        let mut small = [0u32; 64];
        let mut large = Vec::new();
        let perm: &mut [u32] = if g * g <= small.len() {
            &mut small[..g * g]
        } else {
            large.resize(g * g, 0);
            &mut large
        };
        for (k, v) in perm.iter_mut().enumerate() {
            *v = k as u32;
        }
        rng.shuffle(perm);
        let perm = &*perm;
        let (sp, sq) = (Points::of(p), Points::of(q));
        let (mut wv, mut wt) = (0.0, 0.0);
        let mut cast = 0;
        let cell = 1.0 / g as f64;
        for (k, &pk) in perm.iter().enumerate() {
            let pk = pk as usize;
            // the four jitters within the strata from one draw, 16 bits each (a 65,536th of a
            // stratum is finer than any shadow the rays resolve)
            let bits = rng.next_u64();
            let jitter = |i: u32| (((bits >> (16 * i)) & 0xFFFF) as f64 + 0.5) * (1.0 / 65_536.0);
            let (xp, jp) = sp.at(((k % g) as f64 + jitter(0)) * cell, ((k / g) as f64 + jitter(1)) * cell);
            let (xq, jq) = sq.at(
                ((pk % g) as f64 + jitter(2)) * cell,
                ((pk / g) as f64 + jitter(3)) * cell,
            );
            let d = xq - xp;
            let r2 = d.length_squared();
            let w = jp * jq * p.normal.dot(d).max(0.0) * (-q.normal.dot(d)).max(0.0) / (r2 * r2).max(1e-300);
            if w <= 0.0 {
                continue;
            }
            cast += 1;
            wt += w;
            if !self.blocked(xp, d, &ignore, among) {
                wv += w;
                if first_only {
                    break;
                }
            }
        }
        self.rays_cast.fetch_add(cast, Ordering::Relaxed);
        if wt > 0.0 {
            wv / wt
        } else {
            // no point pair faces: the pair is grazing; count it as seen if the centres are
            let d = q.centroid - p.centroid;
            self.rays_cast.fetch_add(1, Ordering::Relaxed);
            if self.blocked(p.centroid, d, &ignore, among) {
                0.0
            } else {
                1.0
            }
        }
    }

    /// Unoccluded coupling A_p F_pq by Gauss–Legendre quadrature of the point-to-polygon factor
    /// over the smaller node toward the larger one.
    fn coupling(p: &Node, q: &Node) -> f64 {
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
    fn b_spread(&self, n: &Node) -> f64 {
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
    fn link_terms(&self, pi: u32, qi: u32) -> LinkTerms {
        let (p, q) = (&self.tree.nodes[pi as usize], &self.tree.nodes[qi as usize]);
        self.terms_from(pi, qi, [p.factors_toward(q), q.factors_toward(p)])
    }

    /// [`Self::link_terms`] from the factors at p's points toward q and at q's toward p.
    fn terms_from(&self, pi: u32, qi: u32, [at_p, at_q]: [[f64; 5]; 2]) -> LinkTerms {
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
    fn choose(&self, pi: u32, qi: u32, t: &LinkTerms, vis: f64) -> Option<u32> {
        self.choose_with(pi, qi, t, if vis < 1.0 { PARTIAL_BOOST } else { 1.0 })
            .0
    }

    /// [`Self::choose`] with the boost given, and the larger relative error of the two ends.
    fn choose_with(&self, pi: u32, qi: u32, t: &LinkTerms, boost: f64) -> (Option<u32>, f64) {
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

    /// The visible fraction of the pair by `first`² rays; before the pair is given up as wholly
    /// hidden, a second look with `again`² rays (a partly hidden pair that the first look missed
    /// would otherwise lose its light).
    fn seen(&self, pi: u32, qi: u32, first: usize, again: usize, among: Among<'_>) -> f64 {
        let v = self.visibility(pi, qi, first, among);
        if v > 0.0 {
            v
        } else {
            self.visibility(pi, qi, again, among)
        }
    }

    /// `seen(pi, qi, first, again) > 0`, each look stopping at its first unblocked ray.
    fn seen_at_all(&self, pi: u32, qi: u32, first: usize, again: usize, among: Among<'_>) -> bool {
        self.any_visible(pi, qi, first, among) || self.any_visible(pi, qi, again, among)
    }

    /// The occluders in the pair's shaft (see [`Shaft`]): none (the pair and all pairs of its
    /// parts see themselves wholly), a few (listed in `out`, for rays to test alone), or more
    /// than [`FEW_OCCLUDERS`]. With `parent` (the occluders of a pair whose shaft holds this
    /// one's), that list is filtered instead of walking the BVH. Counted in `shafts`.
    fn occluders(&self, pi: u32, qi: u32, parent: Option<&[u32]>, out: &mut Vec<u32>) -> InShaft {
        let (p, q) = (&self.tree.nodes[pi as usize], &self.tree.nodes[qi as usize]);
        let ignore = [
            self.tree.roots[p.root as usize].geometry,
            self.tree.roots[q.root as usize].geometry,
        ];
        let bounds = |n: &Node| {
            let poly = n.polygon();
            poly.iter()
                .fold((poly[0], poly[0]), |(lo, hi), &v| (lo.min(v), hi.max(v)))
        };
        let shaft = Shaft::between(bounds(p), bounds(q), self.eps);
        self.shafts.fetch_add(1, Ordering::Relaxed);
        if let Some(parent) = parent {
            self.bvh
                .region_triangles_among(parent, |v| shaft.may_meet_triangle(v), out);
            return if out.is_empty() { InShaft::None } else { InShaft::Few };
        }
        let few = self.bvh.region_triangles(
            &ignore,
            |lo, hi| shaft.may_meet_box(lo, hi),
            |v| shaft.may_meet_triangle(v),
            FEW_OCCLUDERS,
            out,
        );
        match (few, out.is_empty()) {
            (true, true) => InShaft::None,
            (true, false) => InShaft::Few,
            (false, _) => InShaft::Many,
        }
    }

    /// What to do with the pair, given the occluders its parent pair handed down (if any); for
    /// a link, also its [`EndFactors`] (zero otherwise); for a split, the occluders to hand down
    /// to its parts ([`Few::NONE`] if the shaft held more).
    fn decide(&self, pi: u32, qi: u32, clear: bool, parent: Option<&[u32]>) -> (Decision, EndFactors, Few) {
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
    fn redecide(&self, links: &Links, k: usize) -> Option<u32> {
        let (pi, qi, _) = links.ends[k];
        let f = &links.factors[k];
        let terms = self.terms_from(pi, qi, [f.end(0), f.end(1)]);
        self.choose(pi, qi, &terms, links.vis[k] as f64)
    }

    fn decide_with(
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
        // root pairs get as many rays as the pairs below them: twice the side (4× the rays) cost
        // 5% of the 1M row's time and 40 M of its 181 M rays, with no accuracy measured for it
        // (the office's error against the fine reference moved both ways; docs/validation.md)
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
            return if clear || self.seen_at_all(pi, qi, PROBE, g.max(RELOOK), among) {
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
        let vis = if clear {
            1.0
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

/// The spread (largest minus smallest) of factors from the points [`AT`] of a node toward
/// another, and their mean: how unevenly light from the other falls on the node.
fn spread_mean(f: &[f64; 5]) -> (f64, f64) {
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
fn linear_fit(f: &[f64; 5]) -> (f64, f64, f64) {
    let mean = f.iter().sum::<f64>() / 5.0;
    (mean, f[1] + f[2] - f[0] - f[3], f[2] + f[3] - f[0] - f[1])
}

/// The spread of what is left of the values at the points [`AT`] once their least-squares
/// linear function of (s, t) is taken away.
fn linear_residual_spread(f: &[f64; 5]) -> f64 {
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

/// Factors from the points [`AT`] of each end of a link toward the other (at p's five, then at
/// q's five), in bfloat16: kept with the link, so that neither the aggregate oracle nor the next
/// pass integrates them again. Eight bits of mantissa (0.4%) are more than an oracle that
/// decides where to refine needs, and at 20 bytes a link they cost half of what f32 would (38 M
/// links at a million elements).
#[derive(Debug, Clone, Copy, Default)]
struct EndFactors([u16; 10]);

impl EndFactors {
    fn pack(f: &[[f64; 5]; 2]) -> EndFactors {
        let mut out = [0u16; 10];
        for (o, &x) in out.iter_mut().zip(f.iter().flatten()) {
            *o = to_bf16(x);
        }
        EndFactors(out)
    }

    /// The factors at end `e` (0: p, 1: q).
    #[inline]
    fn end(&self, e: usize) -> [f64; 5] {
        let mut f = [0.0; 5];
        for (f, &h) in f.iter_mut().zip(&self.0[5 * e..5 * e + 5]) {
            *f = from_bf16(h);
        }
        f
    }
}

/// `x` rounded to bfloat16 (to nearest, ties to even); factors are finite and small.
#[inline]
fn to_bf16(x: f64) -> u16 {
    let bits = (x as f32).to_bits();
    ((bits + 0x7fff + ((bits >> 16) & 1)) >> 16) as u16
}

#[inline]
fn from_bf16(h: u16) -> f64 {
    f32::from_bits((h as u32) << 16) as f64
}

/// The visible fraction of a dead link (see [`Links::bury`]); a live one's is in [0, 1].
const DEAD: f32 = -1.0;

/// The links of the hierarchy, one entry per link in each vector.
#[derive(Default)]
struct Links {
    /// (p, q, coupling G = A_p F_pq with visibility).
    ends: Vec<(u32, u32, f32)>,
    /// Visible fraction.
    vis: Vec<f32>,
    /// Known to be wholly visible (its shaft, or an ancestor pair's, was empty).
    clear: Vec<bool>,
    /// The oracle's factors (emptied once the last pass is refined).
    factors: Vec<EndFactors>,
}

impl Links {
    fn len(&self) -> usize {
        self.ends.len()
    }

    /// Marks link `k` dead (its visible fraction negative): the aggregate oracle skips it and
    /// [`Links::retain_live`] removes it.
    fn bury(&mut self, k: usize) {
        self.vis[k] = DEAD;
    }

    fn is_live(&self, k: usize) -> bool {
        self.vis[k] >= 0.0
    }

    /// Removes the dead links, keeping the others in order.
    fn retain_live(&mut self) {
        let live: Vec<bool> = self.vis.par_iter().map(|&v| v >= 0.0).collect();
        if live.iter().all(|&l| l) {
            return;
        }
        self.retain(|k| live[k]);
    }

    /// Keeps the links for which `keep(k)` holds, in order, in place (a copy would hold the
    /// links twice at the peak of refinement).
    fn retain(&mut self, keep: impl Fn(usize) -> bool + Sync) {
        par_retain(&mut self.ends, &keep);
        par_retain(&mut self.vis, &keep);
        par_retain(&mut self.clear, &keep);
        par_retain(&mut self.factors, &keep);
    }
}

/// `v.retain` by index, in place and in order, on all threads: every block of [`RETAIN_BLOCK`]
/// compacts itself in parallel, then the blocks' kept runs are moved down one after another (a
/// `memmove` per block). The result does not depend on the thread count.
fn par_retain<T: Copy + Send>(v: &mut Vec<T>, keep: &(impl Fn(usize) -> bool + Sync)) {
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
const RETAIN_BLOCK: usize = 1 << 16;

/// The oracle's terms for one link (see [`Refiner::link_terms`]).
struct LinkTerms {
    /// Factors at the points of p toward q, and at the points of q toward p.
    factors: [[f64; 5]; 2],
    at_p: f64,
    at_q: f64,
    from_p: f64,
    from_q: f64,
}

/// Solves the scene by hierarchical radiosity over the given surfaces.
pub fn solve(scene: &Scene, surfaces: &Surfaces, progress: &dyn Progress) -> Result<Hierarchical> {
    solve_observed(scene, surfaces, progress, &mut crate::solve::NoObserver)
}

/// [`solve`], handing the solution over the current leaves to `observer` after the Jacobi sweeps
/// it asks for ([`crate::solve::Observer::observe_mesh`]: the leaves change between passes).
pub fn solve_observed(
    scene: &Scene,
    surfaces: &Surfaces,
    progress: &dyn Progress,
    observer: &mut dyn crate::solve::Observer,
) -> Result<Hierarchical> {
    let started = Instant::now();
    let hs = &scene.hierarchical;
    let bands = scene.bands;
    if !(hs.tolerance > 0.0 && hs.tolerance.is_finite()) {
        return Err(Error::Invalid {
            message: format!("hierarchical tolerance {} is not a positive number", hs.tolerance),
            hint: "e.g. hierarchical.tolerance = 0.05".into(),
        });
    }
    if hs.visibility_rays == 0 {
        return Err(Error::Invalid {
            message: "hierarchical visibility rays must be at least 1".into(),
            hint: "leave hierarchical.visibility_rays at its default (9)".into(),
        });
    }

    // Step: roots — the surfaces cut at the root size
    let mut root_surfaces = surfaces.clone();
    for s in &mut root_surfaces.surfaces {
        let own = s.element_size;
        s.element_size = hs.root_size.unwrap_or(8.0 * own).max(own);
    }
    let roots_el = mesh::discretize(scene, &root_surfaces)?;
    let nroots = roots_el.len();
    let (tris, tags) = scene_triangles(surfaces);
    let bvh = Bvh::build(&tris, &tags);
    let eps = 1e-7 * surfaces.diagonal.max(1e-300);
    if bands > MAX_BANDS {
        return Err(Error::Invalid {
            message: format!("hierarchical radiosity handles up to {MAX_BANDS} colour bands, the scene has {bands}"),
            hint: "use solver.method = \"gauss-seidel\" for many bands".into(),
        });
    }
    let mut tree = Tree {
        nodes: Vec::with_capacity(nroots * 8),
        exposed: Vec::with_capacity(nroots * 8),
        exposed_points: Vec::with_capacity(nroots * 8),
        roots: Vec::with_capacity(nroots),
        bands,
    };
    for i in 0..nroots {
        let surf = &surfaces.surfaces[roots_el.surface[i] as usize];
        let quad = roots_el.quad(i);
        tree.nodes.push(Node::new(
            quad,
            roots_el.is_triangle(i),
            i as u32,
            0,
            roots_el.normal[i],
        ));
        let m = &scene.materials[surf.material];
        tree.roots.push(Root {
            geometry: surf.geometry,
            reflectance: m.reflectance.clone(),
            emission: m.emission.clone(),
            may_be_buried: false,
            min_size: surf.element_size,
        });
    }
    // Step: which roots are partly buried inside objects
    progress.start("burial test", nroots as u64);
    let buried_roots: Vec<(bool, f64, u64)> = (0..nroots)
        .into_par_iter()
        .map(|i| {
            let n = &tree.nodes[i];
            let (frac, mask, rays) = burial_mask(
                &bvh,
                &surfaces.two_sided,
                &n.quad,
                n.normal,
                tree.roots[i].geometry,
                eps,
            );
            progress.advance(1);
            (mask.is_some() || frac < 1.0, frac, rays)
        })
        .collect();
    progress.finish();
    let mut rays_total = 0;
    for (r, &(b, frac, rays)) in tree.roots.iter_mut().zip(&buried_roots) {
        r.may_be_buried = b;
        tree.exposed.push(frac);
        tree.exposed_points.push(frac);
        rays_total += rays;
    }

    // Step: the oracle's reference radiosity: mean emission / (1 − mean reflectance)
    let (mut ea, mut ra, mut at) = (0.0, 0.0, 0.0);
    for i in 0..nroots {
        let a = tree.nodes[i].area;
        let r = &tree.roots[i];
        ea += a * r.emission.iter().cloned().fold(0.0, f64::max);
        ra += a * r.reflectance.iter().sum::<f64>() / bands as f64;
        at += a;
    }
    if at <= 0.0 || ea <= 0.0 {
        return Err(Error::Invalid {
            message: "the scene emits no light".into(),
            hint: "give at least one material an emission above zero".into(),
        });
    }
    let b_ref = (ea / at) / (1.0 - (ra / at).min(0.99));
    let threshold = hs.tolerance * b_ref;
    let rho_max: Vec<f64> = tree
        .roots
        .iter()
        .map(|r| r.reflectance.iter().cloned().fold(0.0, f64::max))
        .collect();

    // Step: candidate root pairs (facing each other, in groups that may see each other)
    progress.start("root visibility", nroots as u64);
    let pvs = GroupVisibility::discover(&tree.nodes[..nroots], GROUP, scene.form_factors.seed, progress);
    progress.finish();
    rays_total += pvs.rays;
    let mut frontier: Vec<Candidate> = (0..nroots as u32)
        .into_par_iter()
        .flat_map_iter(|p| {
            let nodes = &tree.nodes;
            let roots = &tree.roots;
            let pvs = &pvs;
            (p + 1..nroots as u32).filter_map(move |q| {
                let (a, b) = (&nodes[p as usize], &nodes[q as usize]);
                if roots[a.root as usize].geometry == roots[b.root as usize].geometry || !pvs.may_see(p, q) {
                    return None;
                }
                let eps = 1e-9 * (a.size + b.size);
                (Refiner::any_in_front(b.polygon(), a.centroid, a.normal, eps)
                    && Refiner::any_in_front(a.polygon(), b.centroid, b.normal, eps))
                .then_some((p, q, false, NONE))
            })
        })
        .collect();

    // node radiosity for the first pass's oracle: emission plus the light a surface would
    // reflect in a uniformly lit scene (irradiance b_ref), so that reflectors are refined from
    // the first pass on and the later passes only correct the estimate
    let mut b = vec![0.0; tree.nodes.len() * bands];
    for (i, n) in tree.nodes.iter().enumerate() {
        let r = &tree.roots[n.root as usize];
        for k in 0..bands {
            b[i * bands + k] = r.emission[k] + r.reflectance[k] * b_ref;
        }
    }
    let mut links = Links::default();
    let mut stats = HierarchyStats {
        roots: nroots as u64,
        ..Default::default()
    };
    let mut history = Vec::new();
    let mut iterations = 0u64;
    let mut converged = false;
    let mut cancelled = false;
    let passes = hs.refinements.max(1);
    let rays = crate::geometry::sampling::grid_side(hs.visibility_rays) as usize;
    for pass in 0..passes {
        // Step: refine links with the current radiosity
        let t_refine = Instant::now();
        progress.start(&format!("refine links (pass {} of {passes})", pass + 1), 0);
        macro_rules! refiner {
            () => {
                Refiner {
                    tree: &tree,
                    bvh: &bvh,
                    b: &b,
                    rho_max: &rho_max,
                    threshold,
                    b_ref,
                    rays,
                    seed: scene.form_factors.seed,
                    rays_cast: AtomicU64::new(0),
                    shafts: AtomicU64::new(0),
                    eps,
                }
            };
        }
        // nodes whose links changed since the aggregate oracle last looked at them
        let mut changed = vec![false; tree.nodes.len()];
        let mut rounds = 0;
        // the occluder lists the frontier's pairs inherit (see `Few`)
        let mut inherited: Vec<Few> = Vec::new();
        if pass > 0 {
            // Step: a later pass re-examines every link with the solved radiosity (the same
            // factors and visibility, weighed by the new radiosity): kept, or split at one end
            rounds += 1;
            let split_at: Vec<u32> = {
                let r = refiner!();
                (0..links.len())
                    .into_par_iter()
                    .map(|k| r.redecide(&links, k).unwrap_or(NONE))
                    .collect()
            };
            stats.pairs += links.len() as u64;
            progress.advance(links.len() as u64);
            let to_split = split_at.iter().copied().filter(|&n| n != NONE).collect();
            split_nodes(
                &mut tree,
                &mut b,
                to_split,
                &bvh,
                &surfaces.two_sided,
                eps,
                &mut rays_total,
            );
            frontier = children_pairs(&tree, &links.ends, &links.clear, &split_at);
            changed.resize(tree.nodes.len(), false);
            for (&(p, q, _), &n) in links.ends.iter().zip(&split_at) {
                if n == NONE {
                    changed[p as usize] = true;
                    changed[q as usize] = true;
                }
            }
            links.retain(|k| split_at[k] == NONE);
        }
        loop {
            while !frontier.is_empty() {
                if progress.cancelled() {
                    return Err(Error::Cancelled);
                }
                rounds += 1;
                let refiner = refiner!();
                // decided a block at a time, so that the factors of pairs that are not linked are
                // held for one block only; the new links are appended in the frontier's order
                let mut decisions: Vec<Decision> = Vec::with_capacity(frontier.len());
                // per decision, the occluders its parts inherit (an index into `handed`)
                let mut hand_down: Vec<u32> = Vec::with_capacity(frontier.len());
                let mut handed: Vec<Few> = Vec::new();
                for block in frontier.chunks(DECIDE_BLOCK) {
                    let out: Vec<(Decision, EndFactors, Few)> = block
                        .par_iter()
                        .map(|&(p, q, clear, from)| {
                            let parent = (from != NONE).then(|| inherited[from as usize].list()).flatten();
                            refiner.decide(p, q, clear, parent)
                        })
                        .collect();
                    // the new links and the handed-down lists, in the frontier's order, on all threads
                    let first = links.len();
                    let linked = || {
                        block
                            .par_iter()
                            .zip(&out)
                            .filter_map(|(&(p, q, _, _), &(d, f, _))| match d {
                                Decision::Link(g, v, clear) => Some((p, q, g, v, clear, f)),
                                _ => None,
                            })
                    };
                    links.ends.par_extend(linked().map(|(p, q, g, ..)| (p, q, g)));
                    links.vis.par_extend(linked().map(|(_, _, _, v, ..)| v));
                    links.clear.par_extend(linked().map(|(.., clear, _)| clear));
                    links.factors.par_extend(linked().map(|(.., f)| f));
                    let mut next = handed.len() as u32;
                    hand_down.extend(out.iter().map(|(_, _, few)| {
                        if few.list().is_some() {
                            next += 1;
                            next - 1
                        } else {
                            NONE
                        }
                    }));
                    handed.par_extend(
                        out.par_iter()
                            .filter_map(|(_, _, few)| few.list().is_some().then_some(*few)),
                    );
                    for &(p, q, _) in &links.ends[first..] {
                        changed[p as usize] = true;
                        changed[q as usize] = true;
                    }
                    decisions.par_extend(out.into_par_iter().map(|(d, _, _)| d));
                }
                stats.pairs += frontier.len() as u64;
                rays_total += refiner.rays_cast.into_inner();
                stats.shafts += refiner.shafts.into_inner();
                progress.advance(frontier.len() as u64);
                // Step: split the chosen nodes in a fixed order (deterministic numbering)
                let to_split = decisions
                    .par_iter()
                    .filter_map(|d| match d {
                        Decision::Split(n, _) => Some(*n),
                        _ => None,
                    })
                    .collect();
                split_nodes(
                    &mut tree,
                    &mut b,
                    to_split,
                    &bvh,
                    &surfaces.two_sided,
                    eps,
                    &mut rays_total,
                );
                let nodes = &tree.nodes;
                frontier = frontier
                    .par_iter()
                    .zip(&decisions)
                    .zip(&hand_down)
                    .flat_map_iter(|((&(p, q, _, _), d), &few)| {
                        let (n, clear) = match *d {
                            Decision::Split(n, clear) => (n, clear),
                            _ => (NONE, false),
                        };
                        split_pair(nodes, p, q, n, clear, few)
                    })
                    .collect();
                inherited = handed;
                changed.resize(tree.nodes.len(), false);
            }
            // Step: aggregate oracle — the light of all a node's links together must fall evenly on it
            // (many small links that each pass the oracle can together vary strongly, as at a
            // concave corner); nodes where it does not are split and their links re-examined
            let (split, pushes) = aggregate_pushes(&tree, &b, &links, &changed, &rho_max, threshold, hs.tolerance);
            changed.fill(false);
            if split.is_empty() {
                break;
            }
            split_nodes(
                &mut tree,
                &mut b,
                split,
                &bvh,
                &surfaces.two_sided,
                eps,
                &mut rays_total,
            );
            // the pushed links are replaced by pairs of the children at the end they go down at
            // (`pushes` is in link order, as the pairs of a scan of all links would be), and
            // marked dead: removed once the pass is refined, not by moving all links each round
            let nodes = &tree.nodes;
            frontier = pushes
                .par_iter()
                .flat_map_iter(|&(k, n)| {
                    let (p, q, _) = links.ends[k as usize];
                    split_pair(nodes, p, q, n, links.clear[k as usize], NONE)
                })
                .collect();
            changed.resize(tree.nodes.len(), false);
            for &(k, _) in &pushes {
                let (p, q, _) = links.ends[k as usize];
                changed[p as usize] = true;
                changed[q as usize] = true;
                links.bury(k as usize);
            }
        }
        links.retain_live();
        progress.finish();
        stats.refine_seconds += t_refine.elapsed().as_secs_f64();
        progress.message(&format!(
            "hierarchical pass {}: {} nodes, {} links ({} rounds; so far {} pairs examined, {} shafts, {} rays; {:.1} s)",
            pass + 1,
            tree.nodes.len(),
            links.len(),
            rounds,
            stats.pairs,
            stats.shafts,
            rays_total,
            t_refine.elapsed().as_secs_f64()
        ));

        tree.pull_exposure();
        // Step: solve by Jacobi gathering with push-pull
        let t_solve = Instant::now();
        let mut on_sweep = |iteration: u64, elapsed: f64, residual: f64, tree: &Tree, b: &[f64]| {
            observer.measure(iteration, residual);
            if observer.wants(iteration, elapsed) {
                // a snapshot that cannot be meshed is skipped; the final result reports the error
                if let Ok((elements, exposed, radiosity)) = leaf_solution(tree, &roots_el, scene, surfaces, b) {
                    observer.observe_mesh(iteration, elapsed, &elements, &exposed, &radiosity);
                }
            }
        };
        // a pass before the last solves only for the next pass's oracle, which needs its
        // radiosity to within about a per cent, not to the solver's tolerance
        let mut settings = scene.solver.clone();
        if pass + 1 < passes {
            settings.tolerance = settings.tolerance.max(EARLY_PASS_TOLERANCE);
        }
        let out = gather_solve(
            &tree,
            &links.ends,
            &links.vis,
            // a pass before the last pushes light down as even (its solution steers the next
            // pass only; measured on 49 rooms: the image moves by 0.03%)
            if pass + 1 < passes { &[] } else { &links.factors },
            &mut b,
            &settings,
            progress,
            started,
            iterations,
            &mut history,
            &mut on_sweep,
        );
        iterations = out.0;
        converged = out.1;
        cancelled = out.2;
        if pass + 1 == passes {
            // the factors steer refinement and give the slopes of the solve's gather only
            links.factors = Vec::new();
        }
        stats.solve_seconds += t_solve.elapsed().as_secs_f64();
        if cancelled {
            break;
        }
    }

    // Step: leaves → elements, exposure of possibly buried leaves
    let (elements, exposed, radiosity) = leaf_solution(&tree, &roots_el, scene, surfaces, &b)?;
    stats.nodes = tree.nodes.len() as u64;
    stats.leaves = elements.len() as u64;
    stats.links = links.len() as u64;
    stats.rays = rays_total;
    stats.bytes = (tree.nodes.len() * (std::mem::size_of::<Node>() + 8 + 16 * bands)) as u64
        + (links.len() * (std::mem::size_of::<(u32, u32, f32)>() + 16)) as u64;
    let solution = Solution {
        bands,
        radiosity,
        ambient: vec![0.0; bands],
        active: exposed.iter().map(|&e| e > 0.0).collect(),
        method: SolverMethod::Hierarchical,
        iterations,
        converged,
        cancelled,
        history,
        seconds: started.elapsed().as_secs_f64(),
    };
    Ok(Hierarchical {
        elements,
        solution,
        exposed,
        stats,
    })
}

/// Which groups of nearby roots may see each other: a potentially visible set found by rays, so
/// that the candidate root pairs of a building of closed rooms grow with the rooms and their
/// neighbours rather than with the square of the number of roots.
///
/// Roots are ordered along a Morton curve of their centroids and cut into groups of
/// [`GROUP`]; from every root [`PVS_RAYS`] cosine-distributed rays (stratified over the root
/// and over directions) find the first root they hit, and a hit marks the two groups as
/// possibly visible to each other (both ways). Root pairs in unmarked groups are never examined.
/// A pair of groups is missed only when none of the 2 × `GROUP` × `PVS_RAYS` rays between them
/// finds the other, which takes a form factor between the groups of order 1 / (`GROUP` ×
/// `PVS_RAYS`) or less; its light is then lost. Scenes where every root sees thousands of others
/// (a large open hall) gain nothing and lose nothing but the rays.
///
/// Smaller groups with more rays keep that bound and cut the candidate pairs that are wholly
/// hidden (in the office, pairs in neighbouring rooms whose groups straddle a wall; each costs
/// a full look and a second look before it is dropped). Measured on 49 rooms: from 32 roots
/// and 64 rays to 8 and 256, the rays of refinement fall from 58.5 M to 44.9 M and the image
/// moves by 0.011% (mean ratio 0.99999); at 4 and 512 it loses 0.04% of the light (more group
/// pairs, each a chance to miss).
struct GroupVisibility {
    group: Vec<u32>,
    groups: usize,
    /// groups × groups bits.
    bits: Vec<u64>,
    rays: u64,
}

/// Roots per group of the potentially visible set.
const GROUP: usize = 8;
/// Rays from each root for the potentially visible set.
const PVS_RAYS: usize = 256;

impl GroupVisibility {
    fn discover(roots: &[Node], group_size: usize, seed: u64, progress: &dyn Progress) -> GroupVisibility {
        let n = roots.len();
        // Step: groups along a Morton curve of the centroids
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for r in roots {
            lo = lo.min(r.centroid);
            hi = hi.max(r.centroid);
        }
        let extent = (hi - lo).max_element().max(1e-300);
        let spread = |x: u64| {
            // 21 bits → every third bit of 63
            let mut x = x & 0x1f_ffff;
            x = (x | x << 32) & 0x1f_0000_0000_ffff;
            x = (x | x << 16) & 0x1f_0000_ff00_00ff;
            x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
            x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
            (x | x << 2) & 0x1249_2492_4924_9249
        };
        let mut order: Vec<(u64, u32)> = roots
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let c = (r.centroid - lo) / extent * 2_097_151.0;
                let key = spread(c.x as u64) | spread(c.y as u64) << 1 | spread(c.z as u64) << 2;
                (key, i as u32)
            })
            .collect();
        order.sort_unstable();
        let mut group = vec![0u32; n];
        for (k, &(_, i)) in order.iter().enumerate() {
            group[i as usize] = (k / group_size) as u32;
        }
        let groups = n.div_ceil(group_size).max(1);
        let words = (groups * groups).div_ceil(64);
        let mut bits = vec![0u64; words];
        let set = |bits: &mut [u64], a: u32, b: u32| {
            let k = a as usize * groups + b as usize;
            bits[k / 64] |= 1 << (k % 64);
        };
        for g in 0..groups as u32 {
            set(&mut bits, g, g);
        }
        if groups == 1 {
            return GroupVisibility {
                group,
                groups,
                bits,
                rays: 0,
            };
        }
        // Step: rays from every root against the roots themselves (each tagged by its index)
        let mut tris = Vec::with_capacity(2 * n);
        let mut tags = Vec::with_capacity(2 * n);
        for (i, r) in roots.iter().enumerate() {
            let q = &r.quad;
            tris.push([q[0], q[1], q[2]]);
            tags.push(i as u32);
            if !r.triangle {
                tris.push([q[0], q[2], q[3]]);
                tags.push(i as u32);
            }
        }
        let bvh = Bvh::build(&tris, &tags);
        let side = crate::geometry::sampling::grid_side(PVS_RAYS as u32) as usize;
        let hits: Vec<Vec<u32>> = (0..n)
            .into_par_iter()
            .map(|i| {
                let r = &roots[i];
                let (u, v) = crate::geometry::polygon::plane_basis(r.normal);
                let mut rng = Rng::keyed(&[seed, 0x5056_5321, i as u64]);
                let mut seen = Vec::new();
                for k in 0..side * side {
                    let (x, _) = r.point(
                        ((k % side) as f64 + rng.next_f64()) / side as f64,
                        ((k / side) as f64 + rng.next_f64()) / side as f64,
                    );
                    let l = crate::geometry::sampling::sample_cosine_hemisphere(rng.next_f64(), rng.next_f64());
                    let d = u * l.x + v * l.y + r.normal * l.z;
                    let eps = 1e-9 * r.size.max(1e-300);
                    if let Some(h) = bvh.closest_hit(x, d, eps, f64::INFINITY, &[i as u32]) {
                        seen.push(bvh.tag(h.prim));
                    }
                }
                progress.advance(1);
                seen
            })
            .collect();
        let rays = (n * side * side) as u64;
        for (i, seen) in hits.iter().enumerate() {
            for &j in seen {
                let (a, b) = (group[i], group[j as usize]);
                set(&mut bits, a, b);
                set(&mut bits, b, a);
            }
        }
        GroupVisibility {
            group,
            groups,
            bits,
            rays,
        }
    }

    fn may_see(&self, p: u32, q: u32) -> bool {
        let k = self.group[p as usize] as usize * self.groups + self.group[q as usize] as usize;
        self.bits[k / 64] & (1 << (k % 64)) != 0
    }
}

/// The leaves as elements, their exposed fractions and their radiosity (element × band).
fn leaf_solution(
    tree: &Tree,
    roots_el: &Elements,
    scene: &Scene,
    surfaces: &Surfaces,
    b: &[f64],
) -> Result<(Elements, Vec<f64>, Vec<f64>)> {
    let bands = tree.bands;
    let mut leaves: Vec<u32> = Vec::new();
    for r in 0..tree.roots.len() as u32 {
        collect_leaves(tree, r, &mut leaves);
    }
    let cells: Vec<Cell> = leaves
        .iter()
        .map(|&l| {
            let n = &tree.nodes[l as usize];
            Cell {
                surface: roots_el.surface[n.root as usize],
                quad: n.quad,
                triangle: n.triangle,
            }
        })
        .collect();
    let elements = mesh::from_cells(scene, surfaces, &cells)?;
    let exposed: Vec<f64> = leaves.iter().map(|&l| tree.exposed[l as usize]).collect();
    let mut radiosity = Vec::with_capacity(leaves.len() * bands);
    for &l in &leaves {
        radiosity.extend_from_slice(&b[l as usize * bands..(l as usize + 1) * bands]);
    }
    Ok((elements, exposed, radiosity))
}

/// Splits the nodes listed (in any order, repeats allowed) in increasing order, so that the
/// numbering of the new nodes is deterministic, and gives the new nodes their data.
fn split_nodes(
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

/// Exposure and oracle radiosity of the nodes made since `before` (children of `split`).
#[allow(clippy::too_many_arguments)]
fn grow_node_data(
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
    // new nodes inherit their parent's radiosity for the oracle
    b.resize(tree.nodes.len() * bands, 0.0);
    for &n in split {
        let first = tree.nodes[n as usize].first_child as usize;
        if first >= before {
            for ci in first..first + 4 {
                for k in 0..bands {
                    b[ci * bands + k] = b[n as usize * bands + k];
                }
            }
        }
    }
}

/// Nodes whose links together bring light that varies over them by more than the threshold
/// (the spread over 5 points of Σ_links ρ B_source F(point → source) × visibility), beyond what
/// the solve represents, and which of their links to hand down to their children.
///
/// The solve pushes the light of a wholly visible link whose source is far from the receiver
/// (see [`Tree::linear_light`]) down as a linear function of the receiver's (s, t), fitted to
/// the five points; so for those links only what is left of their sum once linear counts
/// ([`linear_residual_spread`]), and for the others the whole spread of their sum. Light that
/// falls off steadily over a wall from a far lamp then keeps its link instead of becoming four.
///
/// Only the links that make the light uneven need the finer level: the links of a flagged node
/// are taken by their own spread (likewise residual or whole), smallest first, and those whose
/// spreads sum to at most [`KEEP_SHARE`] of the allowance stay (the spread of a sum is at most
/// the sum of the spreads, so what stays cannot flag the node again); the rest are pushed to the
/// children.
///
/// Only the nodes marked in `changed` are examined: within a pass the radiosity is fixed, so a
/// node whose links have not changed since it was last examined (and not flagged) would give the
/// same answer again. The light at a node's points is `sums`, kept by the caller as links come
/// and go.
///
/// Returns the nodes to split and, sorted by link, `(link, node)`: link `link` is to be replaced
/// by links from the children of `node` (one of its ends).
fn aggregate_pushes(
    tree: &Tree,
    b: &[f64],
    links: &Links,
    changed: &[bool],
    rho_max: &[f64],
    threshold: f64,
    tolerance: f64,
) -> (Vec<u32>, Vec<(u32, u32)>) {
    let n = tree.nodes.len();
    let bands = tree.bands;
    // the links of the nodes to examine (in link order), grouped by either end (compressed rows)
    let touches = |k: usize| {
        let (p, q, _) = links.ends[k];
        (changed[p as usize] || changed[q as usize]) && links.is_live(k)
    };
    let (count, by_node) = if (0..links.len()).into_par_iter().all(touches) {
        // all of them (the first look of a pass): no list of indices
        both_ends(n, links.len(), |k| links.ends[k], |i| i, |k, _, _, _| k as u32)
    } else {
        let touched: Vec<u32> = (0..links.len() as u32)
            .into_par_iter()
            .filter(|&k| touches(k as usize))
            .collect();
        both_ends(
            n,
            touched.len(),
            |j| links.ends[touched[j] as usize],
            |i| i,
            |j, _, _, _| touched[j],
        )
    };
    let bmax = |i: u32| band_max(b, bands, i);
    let b_ref = threshold / tolerance;
    let flagged: Vec<(u32, Vec<u32>)> = (0..n as u32)
        .into_par_iter()
        .filter_map(|i| {
            let node = &tree.nodes[i as usize];
            if !changed[i as usize]
                || node.depth >= MAX_DEPTH
                || node.size <= tree.roots[node.root as usize].min_size * (1.0 + 1e-9)
            {
                return None;
            }
            let own_links = &by_node[count[i as usize] as usize..count[i as usize + 1] as usize];
            if own_links.len() < 2 {
                return None;
            }
            // the light of link k at the points of this node: its weight and factors
            let light = |k: u32| {
                let (p, q, _) = links.ends[k as usize];
                let (y, end) = if p == i { (q, 0) } else { (p, 1) };
                let w = bmax(y) * links.vis[k as usize] as f64;
                let lin = links.vis[k as usize] >= 1.0 && tree.linear_light(i, y);
                (w, links.factors[k as usize].end(end), lin)
            };
            let mut sums = [[0.0f64; 5]; 2];
            for &k in own_links {
                let (w, f, lin) = light(k);
                for (s, x) in sums[lin as usize].iter_mut().zip(f) {
                    *s += w * x;
                }
            }
            // how unevenly light falls beyond what the solve's push represents: the spread of
            // the even links' sum, and what the linear links' sum leaves once linear
            let spread_of = |f: &[f64; 5], lin: bool| {
                if lin {
                    linear_residual_spread(f)
                } else {
                    spread_mean(f).0
                }
            };
            let uneven = spread_of(&sums[0], false) + spread_of(&sums[1], true);
            let scale = (bmax(i) / b_ref).clamp(DARK_FLOOR, 1.0);
            let rho = rho_max[node.root as usize];
            let allowance = threshold * scale;
            if rho * uneven <= allowance {
                return None;
            }
            // keep the evenest links while their spreads sum to a share of the allowance
            let mut own: Vec<(f64, u32)> = own_links
                .iter()
                .filter_map(|&k| {
                    let (w, f, lin) = light(k);
                    (w > 0.0).then(|| (w * spread_of(&f, lin), k))
                })
                .collect();
            own.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let mut kept = 0.0;
            let mut cut = own.len();
            for (j, &(sp, _)) in own.iter().enumerate() {
                if rho * (kept + sp) > KEEP_SHARE * allowance {
                    cut = j;
                    break;
                }
                kept += sp;
            }
            let pushed: Vec<u32> = own[cut..].iter().map(|&(_, k)| k).collect();
            (!pushed.is_empty()).then_some((i, pushed))
        })
        .collect();
    // a link flagged at both ends goes down at the first (by node index); the other end looks
    // again in the next round
    let split: Vec<u32> = flagged.iter().map(|&(i, _)| i).collect();
    let mut pushes: Vec<(u32, u32)> = flagged
        .iter()
        .flat_map(|(i, ks)| ks.iter().map(move |&k| (k, *i)))
        .collect();
    pushes.par_sort_unstable();
    pushes.dedup_by_key(|&mut (k, _)| k);
    (split, pushes)
}

/// The four pairs of the children of `n` (one end of the pair (p, q)) with the other end, handed
/// the occluder list `few`; none when `n` is [`NONE`].
#[inline]
fn split_pair(nodes: &[Node], p: u32, q: u32, n: u32, clear: bool, few: u32) -> impl Iterator<Item = Candidate> {
    let first = if n == NONE { 0 } else { nodes[n as usize].first_child };
    let count = if n == NONE { 0 } else { 4 };
    (first..first + count).map(move |c| if n == p { (c, q, clear, few) } else { (p, c, clear, few) })
}

/// The pairs that replace the links marked in `split_at` (the end each is split at, or
/// [`NONE`]), in link order.
fn children_pairs(tree: &Tree, ends: &[(u32, u32, f32)], clear: &[bool], split_at: &[u32]) -> Vec<Candidate> {
    ends.par_iter()
        .zip(clear)
        .zip(split_at)
        .flat_map_iter(|((&(p, q, _), &c), &n)| split_pair(&tree.nodes, p, q, n, c, NONE))
        .collect()
}

/// Largest radiosity of node `i` over its bands (`b` holds `bands` values per node).
#[inline]
fn band_max(b: &[f64], bands: usize, i: u32) -> f64 {
    b[i as usize * bands..(i as usize + 1) * bands]
        .iter()
        .fold(0.0f64, |m, &x| m.max(x))
}

/// Both directions of the links `link(0..len)` grouped by receiver (compressed rows):
/// `count[m(i)]..count[m(i) + 1]` are the entries of node i, in link order, each made by
/// `entry(link index, receiver, source, coupling)`; `m` renumbers the nodes (a permutation of 0..n).
///
/// Built on all threads: the receivers are cut into ranges, one per task, and each task scans
/// all links for the entries of its own range (counting, then filling its part of the rows).
/// Each row is in link order however the ranges are cut, so the result does not depend on the
/// thread count.
fn both_ends<T: Copy + Default + Send>(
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

fn collect_leaves(tree: &Tree, n: u32, out: &mut Vec<u32>) {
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
fn leaf_exposure(bvh: &Bvh, two_sided: &[bool], n: &Node, own: u32, eps: f64) -> (f64, u64) {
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

/// Jacobi gathering over the links with push-pull, warm-started from `b`. Returns (iterations
/// so far, converged, cancelled).
#[allow(clippy::too_many_arguments)]
fn gather_solve(
    tree: &Tree,
    links: &[(u32, u32, f32)],
    vis: &[f32],
    factors: &[EndFactors],
    b: &mut [f64],
    settings: &crate::scene::SolverSettings,
    progress: &dyn Progress,
    started: Instant,
    mut iterations: u64,
    history: &mut Vec<IterationRecord>,
    on_sweep: &mut OnSweep<'_>,
) -> (u64, bool, bool) {
    let bands = tree.bands;
    let n = tree.nodes.len();
    // Step: the nodes renumbered root by root, each root's subtree in one block: push-pull
    // then writes disjoint blocks in parallel, and the gather reads the radiosity of nearby
    // nodes from nearby memory (a room's roots are numbered together)
    let order = SolveOrder::new(tree);
    // Step: both directions of every link, grouped by receiver (CSR), in the new numbering;
    // gathering factors per unit of exposed area (rays from buried points were blocked); a
    // wholly buried end receives nothing
    let exposed_area = |i: u32| tree.nodes[i as usize].area * tree.exposed[i as usize];
    let (count, entries) = both_ends(
        n,
        links.len(),
        |k| links[k],
        |i| order.new_of[i as usize],
        |_, receiver, source, g| {
            let a = exposed_area(receiver);
            (
                order.new_of[source as usize],
                if a > 0.0 { (g as f64 / a) as f32 } else { 0.0 },
            )
        },
    );
    let (src, fac): (Vec<u32>, Vec<f32>) = entries.into_iter().unzip();
    // Step: the slopes over (s, t) of the light that links bring to inner quad nodes (from the
    // link's factors at the receiver's five points), for the linear push of push-pull; leaves
    // and triangles take their light as even. Only the links with such an end are grouped.
    let slope_end = |k: usize, receiver: u32, source: u32| {
        !factors.is_empty()
            && vis[k] >= 1.0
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
    let slopes = SlopeRows::compact(&slope_count, &slope_entries);
    drop(slope_entries);
    let cap = settings.max_iterations.unwrap_or(10_000);
    let tol = settings.tolerance;
    progress.start("solve (hierarchical)", 0);
    let mut cur = vec![0.0; n * bands];
    order.to_new(b, &mut cur, bands);
    let mut next = vec![0.0; n * bands];
    let mut gathered = vec![0.0; n * bands];
    let mut gathered_slopes = vec![[0.0; 2]; slopes.rows.len() * bands];
    let mut sweeps = 0u64;
    loop {
        if progress.cancelled() {
            progress.finish();
            return (iterations, false, true);
        }
        // Step: gather irradiance along links
        match bands {
            1 => gather::<1>(&count, &src, &fac, &cur, &mut gathered),
            3 => gather::<3>(&count, &src, &fac, &cur, &mut gathered),
            _ => gathered.par_chunks_mut(bands).enumerate().for_each(|(i, g)| {
                g.iter_mut().for_each(|x| *x = 0.0);
                for k in count[i] as usize..count[i + 1] as usize {
                    let s = src[k] as usize;
                    let f = fac[k] as f64;
                    for c in 0..bands {
                        g[c] += f * cur[s * bands + c];
                    }
                }
            }),
        }
        slopes.gather(&cur, bands, &mut gathered_slopes);
        // Step: push-pull per root, each into its own block of the new radiosity
        let mut blocks = Vec::with_capacity(order.starts.len() - 1);
        let mut rest = &mut next[..];
        for w in order.starts.windows(2) {
            let (block, tail) = rest.split_at_mut((w[1] - w[0]) as usize * bands);
            blocks.push((w[0], block));
            rest = tail;
        }
        let (change, bmax) = blocks
            .into_par_iter()
            .map(|(start, out)| {
                let mut walk = PushPull {
                    tree,
                    order: &order,
                    gathered: &gathered,
                    slopes: &gathered_slopes,
                    slope_row: &slopes.row_of,
                    b: &cur,
                    start,
                    out,
                    change: 0.0,
                    bmax: 0.0,
                };
                walk.node(start, &[0.0; MAX_BANDS], None);
                (walk.change, walk.bmax)
            })
            .reduce(|| (0.0, 0.0), |x, y| (x.0.max(y.0), x.1.max(y.1)));
        std::mem::swap(&mut cur, &mut next);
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
            progress.finish();
            return (iterations, true, false);
        }
        if sweeps >= cap {
            progress.finish();
            return (iterations, false, false);
        }
    }
}

/// The gather of [`gather_solve`] for `B` bands known at compile time (the common one and
/// three): the band loop unrolled and one bounds check per entry. The same sums in the same
/// order as the general loop, so the same bits.
fn gather<const B: usize>(count: &[u32], src: &[u32], fac: &[f32], b: &[f64], out: &mut [f64]) {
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
struct SlopeRows {
    /// The receiver (new index) of each row.
    rows: Vec<u32>,
    /// The row of each new index ([`NONE`]: none).
    row_of: Vec<u32>,
    /// `count[r]..count[r + 1]` are the entries of row r.
    count: Vec<u32>,
    src: Vec<u32>,
    /// Slopes along s and t of the factor (per unit of exposed area).
    slope: Vec<[f32; 2]>,
}

impl SlopeRows {
    /// From rows of (source, slope) entries (source [`NONE`] or slope zero: none).
    fn compact(count: &[u32], entries: &[(u32, [f32; 2])]) -> SlopeRows {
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
    fn gather(&self, b: &[f64], bands: usize, out: &mut [[f64; 2]]) {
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
    fn gather_for<const B: usize>(&self, b: &[f64], out: &mut [[f64; 2]]) {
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
const CHILD_OFFSET: [(f64, f64); 4] = [(-0.25, -0.25), (0.25, -0.25), (0.25, 0.25), (-0.25, 0.25)];

/// The slopes over (s, t) of the least-squares linear function of the values at the points
/// [`AT`], relative to their mean, limited so that the function stays non-negative over the
/// node (|s slope| + |t slope| ≤ 2); zero where the mean is not positive.
fn relative_slopes(f: &[f64; 5]) -> (f64, f64) {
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
struct SolveOrder {
    /// New index of each node.
    new_of: Vec<u32>,
    /// Node of each new index.
    old_of: Vec<u32>,
    /// First new index of each root's block, and the node count at the end.
    starts: Vec<u32>,
    /// New index of the first child of each new index ([`NONE`] for a leaf).
    first_child: Vec<u32>,
}

impl SolveOrder {
    fn new(tree: &Tree) -> SolveOrder {
        let n = tree.nodes.len();
        let mut old_of = Vec::with_capacity(n);
        let mut starts = Vec::new();
        for r in 0..n {
            if tree.nodes[r].depth != 0 {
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
        assert_eq!(old_of.len(), n, "every node lies below one root");
        let mut new_of = vec![0u32; n];
        for (k, &o) in old_of.iter().enumerate() {
            new_of[o as usize] = k as u32;
        }
        let first_child = old_of
            .iter()
            .map(|&o| match tree.nodes[o as usize].first_child {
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
    fn to_new(&self, old: &[f64], new: &mut [f64], bands: usize) {
        new.par_chunks_mut(bands)
            .zip(&self.old_of)
            .for_each(|(v, &o)| v.copy_from_slice(&old[o as usize * bands..(o as usize + 1) * bands]));
    }

    /// Per-node values from the solver's numbering back into the tree's.
    fn to_old(&self, new: &[f64], old: &mut [f64], bands: usize) {
        old.par_chunks_mut(bands)
            .zip(&self.new_of)
            .for_each(|(v, &k)| v.copy_from_slice(&new[k as usize * bands..(k as usize + 1) * bands]));
    }
}

/// One root's push-pull, in the solver's numbering: the irradiance gathered above a node is
/// pushed down to its leaves, and radiosity pulled up as the exposed-area mean, into the root's
/// block of the new radiosity.
struct PushPull<'a> {
    tree: &'a Tree,
    order: &'a SolveOrder,
    gathered: &'a [f64],
    /// Slopes of the gathered irradiance, per row of [`SlopeRows`] and band.
    slopes: &'a [[f64; 2]],
    /// The row of each new index in `slopes` ([`NONE`]: no slope gathered).
    slope_row: &'a [u32],
    /// The radiosity of the sweep before.
    b: &'a [f64],
    /// The root's first new index, and its block of the new radiosity.
    start: u32,
    out: &'a mut [f64],
    /// Largest change and largest value at exposed leaves.
    change: f64,
    bmax: f64,
}

impl PushPull<'_> {
    /// The new radiosity of new index `k`, `down` being the irradiance gathered above it (at
    /// the node's centre) and `down_slope` its slopes over the node's (s, t), if any.
    fn node(
        &mut self,
        k: u32,
        down: &[f64; MAX_BANDS],
        down_slope: Option<&[[f64; 2]; MAX_BANDS]>,
    ) -> [f64; MAX_BANDS] {
        let tree = self.tree;
        let bands = tree.bands;
        let old = self.order.old_of[k as usize] as usize;
        let node = &tree.nodes[old];
        let mut acc = [0.0; MAX_BANDS];
        for c in 0..bands {
            acc[c] = down[c] + self.gathered[k as usize * bands + c];
        }
        let mut up = [0.0; MAX_BANDS];
        let first = self.order.first_child[k as usize];
        if first == NONE {
            let root = &tree.roots[node.root as usize];
            for c in 0..bands {
                up[c] = root.emission[c] + root.reflectance[c] * acc[c];
                if tree.exposed[old] > 0.0 {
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
            for (j, c) in (first..first + 4).enumerate() {
                let co = self.order.old_of[c as usize] as usize;
                let w = tree.nodes[co].area * tree.exposed[co];
                let v = if sloped {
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
                }
                wsum += w;
            }
            if wsum > 0.0 {
                for v in up.iter_mut().take(bands) {
                    *v /= wsum;
                }
            } else {
                up = plain;
            }
        }
        let at = (k - self.start) as usize * bands;
        self.out[at..at + bands].copy_from_slice(&up[..bands]);
        up
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;

    /// The six faces of an axis-aligned cube of side 1 at `at`, facing inward.
    fn cube(at: DVec3, first_root: u32) -> Vec<Node> {
        let p = |x: f64, y: f64, z: f64| at + DVec3::new(x, y, z);
        let faces = [
            [p(0., 0., 0.), p(1., 0., 0.), p(1., 0., 1.), p(0., 0., 1.)],
            [p(0., 1., 0.), p(0., 1., 1.), p(1., 1., 1.), p(1., 1., 0.)],
            [p(0., 0., 0.), p(0., 0., 1.), p(0., 1., 1.), p(0., 1., 0.)],
            [p(1., 0., 0.), p(1., 1., 0.), p(1., 1., 1.), p(1., 0., 1.)],
            [p(0., 0., 0.), p(0., 1., 0.), p(1., 1., 0.), p(1., 0., 0.)],
            [p(0., 0., 1.), p(1., 0., 1.), p(1., 1., 1.), p(0., 1., 1.)],
        ];
        let centre = at + DVec3::splat(0.5);
        faces
            .iter()
            .enumerate()
            .map(|(k, q)| {
                let n = Node::new(*q, false, first_root + k as u32, 0, DVec3::Y);
                if (centre - n.centroid).dot(n.normal) > 0.0 {
                    n
                } else {
                    Node::new([q[3], q[2], q[1], q[0]], false, first_root + k as u32, 0, DVec3::Y)
                }
            })
            .collect()
    }

    /// The linear push's geometry: child j of a quad node is the part of the parent's (s, t)
    /// square centred at (0.5, 0.5) + `CHILD_OFFSET[j]`, with s and t running the parent's way
    /// at half the scale, whatever the quad's shape (here not a parallelogram).
    #[test]
    fn child_offsets_are_the_children_in_the_parents_coordinates() {
        let quad = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(2.5, 1.5, 0.3),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        let n = Node::new(quad, false, 0, 0, DVec3::Z);
        for (j, &(cq, triangle)) in n.children().iter().enumerate() {
            assert!(!triangle);
            let child = Node::new(cq, false, 0, 1, DVec3::Z);
            let (ds, dt) = CHILD_OFFSET[j];
            for &(s, t) in &[(0.5, 0.5), (0.0, 0.0), (1.0, 0.2), (0.3, 0.9)] {
                let got = child.point(s, t).0;
                let want = n.point(0.5 + ds + 0.5 * (s - 0.5), 0.5 + dt + 0.5 * (t - 0.5)).0;
                assert!(
                    (got - want).length() < 1e-12,
                    "child {j} at ({s}, {t}): {got} against {want}"
                );
            }
        }
    }

    /// The fit behind the linear push: a linear function of (s, t) leaves nothing and gives its
    /// own slopes; a curved one leaves its curvature; a steep one is limited to stay ≥ 0.
    #[test]
    fn linear_fit_of_the_five_points() {
        let at = |g: &dyn Fn(f64, f64) -> f64| {
            let mut f = [0.0; 5];
            for (f, &(s, t)) in f.iter_mut().zip(&AT) {
                *f = g(s, t);
            }
            f
        };
        let lin = at(&|s, t| 2.0 + 0.6 * (s - 0.5) - 0.3 * (t - 0.5));
        assert!(linear_residual_spread(&lin) < 1e-12);
        let (rs, rt) = relative_slopes(&lin);
        assert!((rs - 0.3).abs() < 1e-12 && (rt + 0.15).abs() < 1e-12, "{rs} {rt}");
        let curved = at(&|s, t| 1.0 + (s - 0.5).powi(2) + (t - 0.5).powi(2));
        let left = linear_residual_spread(&curved);
        assert!((left - 0.32).abs() < 1e-12, "{left}");
        assert!(spread_mean(&curved).0 > 0.3);
        let steep = at(&|s, _| 10.0 * s);
        let (rs, rt) = relative_slopes(&steep);
        assert!((rs.abs() + rt.abs() - 2.0).abs() < 1e-12 && rs > 0.0);
        assert_eq!(relative_slopes(&[0.0; 5]), (0.0, 0.0));
    }

    /// Light from a small far source off one side of a square, then off one corner: the slopes
    /// from the factors at the five points point toward it, and the linear function gives the
    /// children means much nearer their exact mean factors than the parent's mean does (off a
    /// side, each child; off a corner, in sum: the linear fit leaves the twist out).
    #[test]
    fn linear_push_brings_the_children_nearer_their_own_light() {
        let square = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        let n = Node::new(square, false, 0, 0, DVec3::Z);
        let d = 0.05;
        for (c, each) in [(DVec3::new(2.0, 0.475, 2.0), true), (DVec3::new(1.5, -0.5, 2.5), false)] {
            let lamp = Node::new(
                [
                    c,
                    c + DVec3::new(0.0, d, 0.0),
                    c + DVec3::new(d, d, 0.0),
                    c + DVec3::new(d, 0.0, 0.0),
                ],
                false,
                1,
                0,
                -DVec3::Z,
            );
            assert!(lamp.normal.z < 0.0 && n.is_far_from_node(&lamp));
            let (rs, rt) = relative_slopes(&n.factors_toward(&lamp));
            assert!(rs > 0.0 && if each { rt.abs() < 1e-9 } else { rt < 0.0 }, "{rs} {rt}");
            let mean = Refiner::coupling(&n, &lamp) / n.area;
            let (mut off_linear, mut off_even) = (0.0, 0.0);
            for (j, &(cq, _)) in n.children().iter().enumerate() {
                let child = Node::new(cq, false, 0, 1, DVec3::Z);
                let exact = Refiner::coupling(&child, &lamp) / child.area;
                let (ds, dt) = CHILD_OFFSET[j];
                let linear = mean * (1.0 + rs * ds + rt * dt);
                eprintln!("lamp at {c}, child {j}: linear {linear}, even {mean}, exact {exact}");
                assert!(
                    !each || (linear - exact).abs() < 0.2 * (mean - exact).abs(),
                    "child {j}"
                );
                off_linear += (linear - exact).abs();
                off_even += (mean - exact).abs();
            }
            assert!(off_linear < 0.3 * off_even, "{off_linear} against {off_even}");
        }
    }

    /// Push-pull with a slope keeps the light of a node: over a trapezoid, whose four children
    /// have unequal areas, the children's area-weighted mean irradiance is the node's, and the
    /// children follow the slope.
    #[test]
    fn linear_push_keeps_a_trapezoids_light() {
        let quad = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(3.0, 0.0, 0.0),
            DVec3::new(2.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
        ];
        let mut tree = Tree {
            nodes: vec![Node::new(quad, false, 0, 0, DVec3::Z)],
            exposed: vec![1.0],
            exposed_points: vec![1.0],
            roots: vec![Root {
                geometry: 0,
                reflectance: vec![1.0],
                emission: vec![0.0],
                may_be_buried: false,
                min_size: 0.1,
            }],
            bands: 1,
        };
        tree.ensure_children(0);
        tree.exposed = vec![1.0; 5];
        tree.exposed_points = vec![1.0; 5];
        let areas: Vec<f64> = tree.nodes[1..].iter().map(|n| n.area).collect();
        assert!(areas[0] > 1.5 * areas[3], "{areas:?}");
        let order = SolveOrder::new(&tree);
        let slopes = SlopeRows {
            rows: vec![0],
            row_of: vec![0, NONE, NONE, NONE, NONE],
            count: vec![0, 1],
            src: vec![0],
            slope: vec![[0.8, -0.4]],
        };
        let gathered = [1.0, 0.0, 0.0, 0.0, 0.0];
        let mut gathered_slopes = vec![[0.0; 2]; 1];
        slopes.gather(&[1.0; 5], 1, &mut gathered_slopes);
        let (mut out, b) = (vec![0.0; 5], vec![0.0; 5]);
        let mut walk = PushPull {
            tree: &tree,
            order: &order,
            gathered: &gathered,
            slopes: &gathered_slopes,
            slope_row: &slopes.row_of,
            b: &b,
            start: 0,
            out: &mut out,
            change: 0.0,
            bmax: 0.0,
        };
        let top = walk.node(0, &[0.0; MAX_BANDS], None);
        assert!((top[0] - 1.0).abs() < 1e-12, "{}", top[0]);
        let leaf = |j: usize| out[order.new_of[1 + j] as usize];
        let kept: f64 = (0..4).map(|j| areas[j] * leaf(j)).sum::<f64>() / areas.iter().sum::<f64>();
        assert!((kept - 1.0).abs() < 1e-12, "{kept}");
        // child 1 lies at larger s and smaller t than child 3: brighter by the slopes
        assert!(
            leaf(1) - leaf(3) > 0.5 * (0.8 * 0.5 + 0.4 * 0.5),
            "{} {}",
            leaf(1),
            leaf(3)
        );
    }

    #[test]
    fn closed_rooms_do_not_see_each_other_and_their_faces_see_each_other() {
        let mut roots = cube(DVec3::ZERO, 0);
        roots.extend(cube(DVec3::new(3.0, 0.0, 0.0), 6));
        for n in &roots {
            // inward: every face's normal points to its cube's centre
            let centre = if n.centroid.x < 2.0 { 0.5 } else { 3.5 };
            assert!((DVec3::new(centre, 0.5, 0.5) - n.centroid).dot(n.normal) > 0.0);
        }
        // one root per group: the set is exact at the level of roots
        let pvs = GroupVisibility::discover(&roots, 1, 7, &Silent);
        assert_eq!(pvs.rays, 12 * PVS_RAYS as u64);
        for p in 0..12u32 {
            for q in 0..12u32 {
                let same_room = (p < 6) == (q < 6);
                // within a room every face sees the five others (form factor ≈ 0.2 each)
                assert_eq!(pvs.may_see(p, q), same_room, "faces {p} and {q}");
            }
        }
        // groups are symmetric and always see themselves
        let pvs = GroupVisibility::discover(&roots, 4, 7, &Silent);
        for p in 0..12u32 {
            assert!(pvs.may_see(p, p));
            for q in 0..12u32 {
                assert_eq!(pvs.may_see(p, q), pvs.may_see(q, p));
            }
        }
    }

    /// Links between random nodes, enough of them for [`both_ends`] to split the work.
    fn random_links(n: u32, count: usize) -> Vec<(u32, u32, f32)> {
        let mut rng = Rng::keyed(&[11]);
        (0..count)
            .map(|k| (rng.below(n as usize) as u32, rng.below(n as usize) as u32, k as f32))
            .collect()
    }

    #[test]
    fn both_ends_rows_are_in_link_order_whatever_the_thread_count() {
        let n = 5_000;
        let links = random_links(n as u32, 200_000);
        // reference: one pass in link order
        let mut rows: Vec<Vec<(usize, u32)>> = vec![Vec::new(); n];
        for (k, &(p, q, _)) in links.iter().enumerate() {
            rows[p as usize].push((k, q));
            rows[q as usize].push((k, p));
        }
        // a renumbering, so that ranges of new indices are not ranges of old ones
        let m = |i: u32| (i * 7919) % n as u32;
        for threads in [1, 2, 3, 8] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let (count, out) =
                pool.install(|| both_ends(n, links.len(), |k| links[k], m, |k, _, source, _| (k, source)));
            assert_eq!(count.len(), n + 1);
            for i in 0..n as u32 {
                let mi = m(i) as usize;
                let row = &out[count[mi] as usize..count[mi + 1] as usize];
                assert_eq!(row, &rows[i as usize][..], "node {i}, {threads} threads");
            }
        }
    }

    #[test]
    fn par_retain_keeps_what_retain_keeps_in_order() {
        for len in [0, 1, RETAIN_BLOCK - 1, RETAIN_BLOCK, 3 * RETAIN_BLOCK + 17] {
            let v: Vec<u64> = (0..len as u64).map(|i| i * 3 + 1).collect();
            let keep = |k: usize| (k * 2_654_435_761) % 7 < 3 || k == len / 2;
            let mut want = v.clone();
            let mut k = 0;
            want.retain(|_| {
                k += 1;
                keep(k - 1)
            });
            let mut got = v.clone();
            par_retain(&mut got, &keep);
            assert_eq!(got, want, "length {len}");
        }
    }

    /// Buried links are skipped by `is_live` and removed by `retain_live`, the others kept in
    /// order with all four of their vectors.
    #[test]
    fn buried_links_are_removed_in_order() {
        let n = 3 * RETAIN_BLOCK + 5;
        let mut links = Links::default();
        for k in 0..n as u32 {
            links.ends.push((k, k + 1, k as f32));
            links.vis.push((k % 5) as f32 / 4.0);
            links.clear.push(k % 3 == 0);
            links.factors.push(EndFactors::default());
        }
        let dead = |k: usize| k % 7 == 2 || k == n - 1;
        for k in (0..n).filter(|&k| dead(k)) {
            links.bury(k);
        }
        assert!((0..n).all(|k| links.is_live(k) != dead(k)));
        links.retain_live();
        let want: Vec<u32> = (0..n as u32).filter(|&k| !dead(k as usize)).collect();
        assert_eq!(links.ends.iter().map(|e| e.0).collect::<Vec<_>>(), want);
        assert!(links
            .ends
            .iter()
            .zip(&links.vis)
            .zip(&links.clear)
            .all(|((e, &v), &c)| { v == (e.0 % 5) as f32 / 4.0 && c == (e.0 % 3 == 0) && e.2 == e.0 as f32 }));
        assert_eq!(links.factors.len(), want.len());
    }
}
