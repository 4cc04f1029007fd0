//! Bounding-volume hierarchy over triangles, used for every visibility query of the engine.
//!
//! # Method and sources
//!
//! * **Cost model** — the surface area heuristic (SAH) of MacDonald & Booth, "Heuristics for ray
//!   tracing using space subdivision", *The Visual Computer* 6(3), 1990: the expected cost of a
//!   split is `C_trav + (A_L·N_L + A_R·N_R)/A · C_isect`.
//! * **Construction** — binned SAH over the centroid bounds, as in Wald, "On fast construction of
//!   SAH-based bounding volume hierarchies", IEEE Symposium on Interactive Ray Tracing 2007: each
//!   node's primitives are dropped into K equal-width bins along each axis of their *centroid*
//!   bounds, the K−1 planes between bins are scored with two sweeps, and the primitives are
//!   partitioned in place at the cheapest plane.
//! * **Box test** — the slab test with the conservative far-distance enlargement of Ize,
//!   "Robust BVH ray traversal", *Journal of Computer Graphics Techniques* 2(2), 2013: the far
//!   distance is multiplied by `1 + 2γ₃` so that rounding can never cull a box that the exact ray
//!   touches, including rays that graze a box face.
//! * **Triangle test** — the watertight ray/triangle test of Woop, Benthin & Wald, "Watertight
//!   ray/triangle intersection", *Journal of Computer Graphics Techniques* 2(1), 2013: the
//!   vertices are translated to the ray origin, sheared so that the ray becomes the +z axis, and
//!   tested with 2-D edge functions. Each edge function depends only on the two vertices of its
//!   edge, so the two triangles sharing an edge evaluate it bit-for-bit identically (up to
//!   sign) and a ray through the edge, or through a vertex, cannot slip between them.
//!
//! # Departures from those papers
//!
//! * Wald 2007 bins with a fixed K and parallelises with a horizontal/vertical scheme; here K is
//!   32 (fewer, down to 4, for nodes with fewer primitives), the tree is built in parallel with
//!   `rayon::join` on large subtrees plus a parallel map-reduce of the bins on very large nodes,
//!   and leaves hold at most 4 triangles (a node with ≤ 4 triangles becomes a leaf only when the
//!   SAH says so). Below depth 48, or when all centroids coincide, the split is an object median
//!   instead, which bounds the depth (and the traversal stack) for any input. Child bounds are
//!   taken from the bins, child centroid bounds from the partition pass.
//! * The tree is binary but every node stores the boxes of its *two children* (64 bytes, one
//!   cache line), and leaves are stored in their parent's child slot rather than as nodes, so a
//!   node visit tests both children at once and no cache line is fetched for a child that is
//!   missed. The node array is flattened depth first: an inner left child directly follows its
//!   parent.
//! * Boxes are stored in f32, rounded outward from the exact f64 bounds and padded by
//!   2⁻³⁶ × (largest coordinate magnitude of the scene), which absorbs the rounding of the
//!   triangle test so that a triangle the test would accept is never culled by its box. The slab
//!   test itself runs in f64 (f32 box coordinates convert exactly), so Ize's bound is used with
//!   the f64 γ₃; a negative far distance is enlarged by `|t|·2γ₃` rather than scaled.
//! * The watertight test runs in f64 on the input's own f64 vertices, so the paper's fallback to
//!   double precision for edge functions that evaluate to exactly zero is not needed (zero is
//!   accepted, so a ray exactly through an edge hits both triangles); the distance is one
//!   division after the edge test has passed instead of the paper's division-free comparison.
//! * Traversal is stack based. `closest_hit` visits the near child first by the sign of the ray
//!   direction along the node's split axis, skips popped nodes whose entry distance is beyond the
//!   best hit so far, and intersects leaves as soon as their box is hit; `occluded` is any-hit
//!   and returns at the first accepted triangle.
//! * Triangles that are degenerate (a NaN or infinite coordinate, or an edge cross product that
//!   is zero up to rounding) are left out of the tree and can never be returned.
//!
//! Everything is deterministic: the same input gives the same tree and the same answers whatever
//! the size of the rayon pool, because every parallel step either splits disjoint work whose
//! results are combined in a fixed order or reduces with exact, order-independent operations
//! (min, max and integer sums).

use glam::DVec3;
use rayon::prelude::*;

/// A ray hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the (not necessarily unit) direction: point = origin + t·dir.
    pub t: f64,
    /// Index of the triangle in the build input.
    pub prim: u32,
    /// Barycentric coordinate of vertex 1: point = (1−u−v)·v0 + u·v1 + v·v2.
    pub u: f64,
    /// Barycentric coordinate of vertex 2: point = (1−u−v)·v0 + u·v1 + v·v2.
    pub v: f64,
    /// True when the ray hit the front (counter-clockwise) side: dot(dir, (v1−v0)×(v2−v0)) < 0.
    pub front: bool,
}

/// Marks an unused slot of [`Ray::ignore`]. Triangles tagged `NO_TAG` cannot be ignored by
/// batch queries (they can by the slice-taking queries).
pub const NO_TAG: u32 = u32::MAX;

/// A ray segment for the batch queries [`Bvh::occluded_batch`] and [`Bvh::closest_hit_batch`].
///
/// Points are `origin + t·dir` for t in the open interval (`t_min`, `t_max`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Start point (t = 0).
    pub origin: DVec3,
    /// Direction; need not be unit length.
    pub dir: DVec3,
    /// Lower end of the open t interval.
    pub t_min: f64,
    /// Upper end of the open t interval (may be `f64::INFINITY`).
    pub t_max: f64,
    /// Up to two tags whose triangles the ray skips; unused slots hold [`NO_TAG`].
    pub ignore: [u32; 2],
}

impl Ray {
    /// A ray that ignores nothing.
    pub fn new(origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> Ray {
        Ray { origin, dir, t_min, t_max, ignore: [NO_TAG; 2] }
    }

    /// The segment from `a` (t = 0) to `b` (t = 1), open at both ends, skipping the triangles
    /// tagged `tag_a` and `tag_b` (pass [`NO_TAG`] for none).
    pub fn segment(a: DVec3, b: DVec3, tag_a: u32, tag_b: u32) -> Ray {
        Ray { origin: a, dir: b - a, t_min: 0.0, t_max: 1.0, ignore: [tag_a, tag_b] }
    }

    /// The same ray skipping the tags in `tags` (at most two; panics on more).
    pub fn ignoring(mut self, tags: &[u32]) -> Ray {
        assert!(tags.len() <= 2, "a Ray ignores at most two tags");
        self.ignore = [NO_TAG; 2];
        self.ignore[..tags.len()].copy_from_slice(tags);
        self
    }

    /// The used slots of [`Ray::ignore`].
    pub fn ignored(&self) -> &[u32] {
        let n = self.ignore.iter().position(|&t| t == NO_TAG).unwrap_or(2);
        &self.ignore[..n]
    }
}

/// BVH over triangles; each triangle carries a `tag` (its input polygon) so that queries can
/// ignore the surfaces a ray starts and ends on.
///
/// Immutable after [`Bvh::build`]; `Send + Sync`, so one BVH serves all threads.
#[derive(Clone)]
pub struct Bvh {
    /// Flattened inner nodes, depth first; empty when no triangle is valid.
    nodes: Vec<Node>,
    /// Valid triangles in leaf order.
    tris: Vec<Tri>,
    /// Tag of every input triangle, by input index.
    tags: Vec<u32>,
    /// Position of every input triangle in `tris`, or `EMPTY` for a degenerate one.
    slot_of: Vec<u32>,
}

impl std::fmt::Debug for Bvh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bvh")
            .field("triangles", &self.tags.len())
            .field("in_tree", &self.tris.len())
            .field("nodes", &self.nodes.len())
            .finish()
    }
}

// ---------------------------------------------------------------------------------------------
// Storage
// ---------------------------------------------------------------------------------------------

/// Most triangles in a leaf.
const MAX_LEAF: usize = 4;
/// Most bins per axis.
const MAX_BINS: usize = 32;
/// Depth from which splits are object medians (bounds depth, hence the traversal stack).
const MEDIAN_DEPTH: u32 = 48;
/// Traversal stack size: at most one entry per level, and the depth is below 48 + 32 + 1.
const STACK_SIZE: usize = 128;
/// Subtrees at least this large are built with `rayon::join`.
const PAR_SPLIT: usize = 4096;
/// Nodes at least this large are binned in parallel, in chunks of `BIN_CHUNK`.
const PAR_BIN: usize = 1 << 17;
const BIN_CHUNK: usize = 1 << 14;
/// SAH constants (MacDonald & Booth): one node visit (two box tests) vs one triangle test.
const C_TRAV: f64 = 1.0;
const C_ISECT: f64 = 1.0;
/// Child index of a missing child (only the single-leaf root has one).
const EMPTY: u32 = u32::MAX;
/// Ize 2013: 2γ₃ for f64, γₙ = nu/(1−nu), u = 2⁻⁵³.
const ROBUST: f64 = 2.0 * (3.0 * (f64::EPSILON * 0.5)) / (1.0 - 3.0 * (f64::EPSILON * 0.5));
/// Box padding relative to the largest coordinate magnitude in the scene.
const PAD_REL: f64 = 1.0 / (1u64 << 36) as f64;

/// Inner node: the boxes of both children (one cache line).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node {
    /// `b[side][axis][child]`, side 0 = min, 1 = max.
    b: [[[f32; 2]; 3]; 2],
    /// Inner child: node index; leaf child: first slot in `tris`.
    child: [u32; 2],
    /// 0 for an inner (or missing) child, else the number of triangles of the leaf.
    count: [u16; 2],
    /// Split axis (0, 1, 2): child 0 holds the smaller centroids.
    axis: u16,
    _pad: u16,
}

/// A valid triangle in leaf order with its tag and input index.
#[derive(Clone, Copy, Debug)]
struct Tri {
    v: [[f64; 3]; 3],
    tag: u32,
    prim: u32,
}

/// Axis-aligned box in f32; empty when `lo > hi`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Aabb {
    lo: [f32; 3],
    hi: [f32; 3],
}

impl Aabb {
    const EMPTY: Aabb = Aabb { lo: [f32::INFINITY; 3], hi: [f32::NEG_INFINITY; 3] };

    #[inline(always)]
    fn grow(&mut self, o: &Aabb) {
        for a in 0..3 {
            self.lo[a] = self.lo[a].min(o.lo[a]);
            self.hi[a] = self.hi[a].max(o.hi[a]);
        }
    }

    #[inline(always)]
    fn grow_point(&mut self, p: &[f32; 3]) {
        for a in 0..3 {
            self.lo[a] = self.lo[a].min(p[a]);
            self.hi[a] = self.hi[a].max(p[a]);
        }
    }

    fn union(mut self, o: &Aabb) -> Aabb {
        self.grow(o);
        self
    }

    /// Half the surface area (0 for an empty box), in f64 so that large boxes do not overflow.
    fn half_area(&self) -> f64 {
        let d: [f64; 3] = std::array::from_fn(|a| (self.hi[a] as f64 - self.lo[a] as f64).max(0.0));
        d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
    }
}

/// Primitive reference used during the build.
#[derive(Clone, Copy, Debug)]
struct PrimRef {
    b: Aabb,
    idx: u32,
}

impl PrimRef {
    #[inline(always)]
    fn centroid(&self) -> [f32; 3] {
        std::array::from_fn(|a| self.b.lo[a] * 0.5 + self.b.hi[a] * 0.5)
    }
}

/// Largest f32 not above `x`.
fn f32_down(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) > x {
        next_toward_neg_inf(f)
    } else {
        f
    }
}

/// Smallest f32 not below `x`.
fn f32_up(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) < x {
        -next_toward_neg_inf(-f)
    } else {
        f
    }
}

/// The next f32 toward −∞ (for finite `f`; ±∞ are returned as they are).
fn next_toward_neg_inf(f: f32) -> f32 {
    if f.is_infinite() {
        f
    } else if f == 0.0 {
        -f32::from_bits(1)
    } else if f > 0.0 {
        f32::from_bits(f.to_bits() - 1)
    } else {
        f32::from_bits(f.to_bits() + 1)
    }
}

/// Whether a triangle can be hit at all: finite coordinates and an edge cross product that is
/// not zero up to its own rounding error (|e1×e2| > 8ε·|e1|·|e2|, i.e. the triangle is not a
/// sliver with an angle below ~2·10⁻¹⁵ rad, which only rounding can make non-degenerate).
fn is_valid(t: &[DVec3; 3]) -> bool {
    if !(t[0].is_finite() && t[1].is_finite() && t[2].is_finite()) {
        return false;
    }
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let n = e1.cross(e2).length();
    n.is_finite() && n > 8.0 * f64::EPSILON * e1.length() * e2.length()
}

// ---------------------------------------------------------------------------------------------
// Build
// ---------------------------------------------------------------------------------------------

/// Temporary tree produced by the recursive build and flattened afterwards.
enum BuildNode {
    Leaf { first: u32, count: u32 },
    Inner { axis: u16, boxes: [Aabb; 2], kids: Box<[BuildNode; 2]> },
}

/// Maps centroid coordinates to bins.
#[derive(Clone, Copy)]
struct Binner {
    cmin: [f32; 3],
    scale: [f32; 3],
    nb: usize,
}

impl Binner {
    fn new(cb: &Aabb, nb: usize) -> Binner {
        let mut scale = [0.0f32; 3];
        for a in 0..3 {
            let ext = cb.hi[a] - cb.lo[a];
            if ext > 0.0 && ext.is_finite() {
                scale[a] = nb as f32 / ext;
            }
        }
        Binner { cmin: cb.lo, scale, nb }
    }

    #[inline(always)]
    fn bin(&self, c: f32, a: usize) -> usize {
        // `as` saturates (NaN → 0), so every input maps to a valid bin.
        (((c - self.cmin[a]) * self.scale[a]) as usize).min(self.nb - 1)
    }
}

#[derive(Clone, Copy)]
struct Bin {
    b: Aabb,
    n: u32,
}

#[derive(Clone, Copy)]
struct Bins([[Bin; MAX_BINS]; 3]);

impl Bins {
    fn empty() -> Bins {
        Bins([[Bin { b: Aabb::EMPTY, n: 0 }; MAX_BINS]; 3])
    }

    fn merge(mut self, o: &Bins) -> Bins {
        for a in 0..3 {
            for k in 0..MAX_BINS {
                self.0[a][k].b.grow(&o.0[a][k].b);
                self.0[a][k].n += o.0[a][k].n;
            }
        }
        self
    }
}

fn bin_seq(prims: &[PrimRef], binner: &Binner) -> Bins {
    let mut bins = Bins::empty();
    for p in prims {
        let c = p.centroid();
        for (a, axis_bins) in bins.0.iter_mut().enumerate() {
            let bin = &mut axis_bins[binner.bin(c[a], a)];
            bin.b.grow(&p.b);
            bin.n += 1;
        }
    }
    bins
}

/// A chosen SAH split.
struct Split {
    axis: usize,
    /// Last bin of the left side.
    bin: usize,
    /// `A_L·N_L + A_R·N_R`.
    cost: f64,
    boxes: [Aabb; 2],
}

/// Best binned-SAH split of `prims` (Wald 2007), or `None` when no plane separates them.
#[inline(never)]
fn sah_split(prims: &[PrimRef], binner: &Binner) -> Option<Split> {
    // Step 1: bin (in parallel for very large nodes; the merge is exact, hence deterministic).
    let bins = if prims.len() >= PAR_BIN {
        prims
            .par_chunks(BIN_CHUNK)
            .map(|c| bin_seq(c, binner))
            .reduce(Bins::empty, |a, b| a.merge(&b))
    } else {
        bin_seq(prims, binner)
    };

    // Step 2: per axis, sweep from the right for suffix areas and counts, then from the left.
    let nb = binner.nb;
    let mut best: Option<Split> = None;
    for a in 0..3 {
        if binner.scale[a] == 0.0 {
            continue;
        }
        let ab = &bins.0[a];
        let mut right_area = [0.0f64; MAX_BINS];
        let mut right_n = [0u32; MAX_BINS];
        let mut acc = Aabb::EMPTY;
        let mut n = 0;
        for k in (1..nb).rev() {
            acc.grow(&ab[k].b);
            n += ab[k].n;
            right_area[k] = acc.half_area();
            right_n[k] = n;
        }
        let mut acc = Aabb::EMPTY;
        let mut n = 0;
        for k in 0..nb - 1 {
            acc.grow(&ab[k].b);
            n += ab[k].n;
            if n == 0 || right_n[k + 1] == 0 {
                continue;
            }
            let cost = n as f64 * acc.half_area() + right_n[k + 1] as f64 * right_area[k + 1];
            // Strict `<` and a fixed visiting order make ties deterministic.
            if cost < best.as_ref().map_or(f64::INFINITY, |b| b.cost) {
                best = Some(Split { axis: a, bin: k, cost, boxes: [Aabb::EMPTY; 2] });
            }
        }
    }

    // Step 3: the children's boxes are the unions of their bins.
    let mut s = best?;
    let ab = &bins.0[s.axis];
    s.boxes[0] = ab[..=s.bin].iter().fold(Aabb::EMPTY, |acc, b| acc.union(&b.b));
    s.boxes[1] = ab[s.bin + 1..nb].iter().fold(Aabb::EMPTY, |acc, b| acc.union(&b.b));
    Some(s)
}

/// Box and centroid box of `prims`.
fn bounds_of(prims: &[PrimRef]) -> (Aabb, Aabb) {
    let fold = |(mut b, mut cb): (Aabb, Aabb), p: &PrimRef| {
        b.grow(&p.b);
        cb.grow_point(&p.centroid());
        (b, cb)
    };
    if prims.len() >= PAR_BIN {
        prims
            .par_chunks(BIN_CHUNK)
            .map(|c| c.iter().fold((Aabb::EMPTY, Aabb::EMPTY), fold))
            .reduce(|| (Aabb::EMPTY, Aabb::EMPTY), |a, b| (a.0.union(&b.0), a.1.union(&b.1)))
    } else {
        prims.iter().fold((Aabb::EMPTY, Aabb::EMPTY), fold)
    }
}

/// Builds the subtree over `prims`, which occupy slots `offset..` of the final order.
fn build_rec(prims: &mut [PrimRef], offset: u32, bounds: &Aabb, cb: &Aabb, depth: u32) -> BuildNode {
    let n = prims.len();
    let leaf = BuildNode::Leaf { first: offset, count: n as u32 };
    if n == 1 {
        return leaf;
    }

    // Step 1: choose a split: binned SAH, or an object median deep down / for equal centroids.
    let nb = n.clamp(4, MAX_BINS);
    let binner = Binner::new(cb, nb);
    let split = if depth < MEDIAN_DEPTH { sah_split(prims, &binner) } else { None };
    if n <= MAX_LEAF {
        let leaf_cost = C_ISECT * n as f64;
        let area = bounds.half_area();
        let keep_leaf = match &split {
            None => true,
            Some(s) if area > 0.0 => leaf_cost <= C_TRAV + C_ISECT * s.cost / area,
            Some(_) => true,
        };
        if keep_leaf {
            return leaf;
        }
    }

    // Step 2: partition in place and find the children's boxes and centroid boxes.
    let (mid, axis, boxes, cboxes) = match split {
        Some(s) => {
            let (mut i, mut j) = (0, n);
            let mut cbs = [Aabb::EMPTY; 2];
            while i < j {
                let c = prims[i].centroid();
                if binner.bin(c[s.axis], s.axis) <= s.bin {
                    cbs[0].grow_point(&c);
                    i += 1;
                } else {
                    cbs[1].grow_point(&c);
                    j -= 1;
                    prims.swap(i, j);
                }
            }
            (i, s.axis, s.boxes, cbs)
        }
        None => {
            let axis = (0..3)
                .max_by(|&a, &b| (cb.hi[a] - cb.lo[a]).total_cmp(&(cb.hi[b] - cb.lo[b])).then(b.cmp(&a)))
                .unwrap_or(0);
            let mid = n / 2;
            prims.select_nth_unstable_by(mid, |p, q| {
                p.centroid()[axis].total_cmp(&q.centroid()[axis]).then(p.idx.cmp(&q.idx))
            });
            let (l, r) = (bounds_of(&prims[..mid]), bounds_of(&prims[mid..]));
            (mid, axis, [l.0, r.0], [l.1, r.1])
        }
    };
    debug_assert!(mid > 0 && mid < n);

    // Step 3: recurse, in parallel for large subtrees (results are combined in a fixed order).
    let (lp, rp) = prims.split_at_mut(mid);
    let roff = offset + mid as u32;
    let (l, r) = if n >= PAR_SPLIT {
        rayon::join(
            || build_rec(lp, offset, &boxes[0], &cboxes[0], depth + 1),
            || build_rec(rp, roff, &boxes[1], &cboxes[1], depth + 1),
        )
    } else {
        (
            build_rec(lp, offset, &boxes[0], &cboxes[0], depth + 1),
            build_rec(rp, roff, &boxes[1], &cboxes[1], depth + 1),
        )
    };
    BuildNode::Inner { axis: axis as u16, boxes, kids: Box::new([l, r]) }
}

/// Appends the inner node `node` and its inner descendants depth first; returns its index.
fn flatten(node: &BuildNode, nodes: &mut Vec<Node>) -> u32 {
    let BuildNode::Inner { axis, boxes, kids } = node else {
        unreachable!("flatten is called on inner nodes only")
    };
    let idx = nodes.len();
    nodes.push(Node::new(boxes, [EMPTY; 2], [0; 2], *axis));
    let mut child = [EMPTY; 2];
    let mut count = [0u16; 2];
    for c in 0..2 {
        match &kids[c] {
            BuildNode::Leaf { first, count: k } => {
                child[c] = *first;
                count[c] = *k as u16;
            }
            inner => child[c] = flatten(inner, nodes),
        }
    }
    nodes[idx] = Node::new(boxes, child, count, *axis);
    idx as u32
}

impl Node {
    fn new(boxes: &[Aabb; 2], child: [u32; 2], count: [u16; 2], axis: u16) -> Node {
        let mut b = [[[0.0f32; 2]; 3]; 2];
        for c in 0..2 {
            for a in 0..3 {
                b[0][a][c] = boxes[c].lo[a];
                b[1][a][c] = boxes[c].hi[a];
            }
        }
        Node { b, child, count, axis, _pad: 0 }
    }
}

// ---------------------------------------------------------------------------------------------
// Traversal
// ---------------------------------------------------------------------------------------------

/// Per-ray constants for the slab test and the watertight triangle test.
struct Prepared {
    o: [f64; 3],
    d: [f64; 3],
    inv: [f64; 3],
    /// Per axis: 1 when the direction is negative (the near plane is the box maximum).
    neg: [usize; 3],
    /// Woop et al.: kz is the dominant axis; (kx, ky) keep the winding.
    k: [usize; 3],
    sx: f64,
    sy: f64,
    t_min: f64,
    /// `t_max`, clamped to `f64::MAX` so that boxes at infinite distance are missed.
    t_max: f64,
}

impl Prepared {
    /// `None` for rays that cannot hit anything (non-finite or zero input, empty interval).
    #[inline(always)]
    fn new(origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> Option<Prepared> {
        if !(origin.is_finite() && dir.is_finite()) || dir == DVec3::ZERO || t_min.is_nan() || t_max.is_nan() {
            return None;
        }
        let t_max = t_max.min(f64::MAX);
        if t_min >= t_max {
            return None;
        }
        let o = origin.to_array();
        let d = dir.to_array();
        let ad = dir.abs();
        let kz = if ad.x >= ad.y && ad.x >= ad.z {
            0
        } else if ad.y >= ad.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        Some(Prepared {
            o,
            d,
            // 1/±0 = ±∞: the slab test below handles it.
            inv: std::array::from_fn(|a| 1.0 / d[a]),
            neg: std::array::from_fn(|a| d[a].is_sign_negative() as usize),
            k: [kx, ky, kz],
            sx: d[kx] / d[kz],
            sy: d[ky] / d[kz],
            t_min,
            t_max,
        })
    }

    /// Slab test of both children of `n` against (t_min, t_max): hit flags and entry distances.
    ///
    /// `(plane − o)·inv` is NaN only when the origin lies on a plane parallel to the ray; the
    /// comparisons are written so that NaN leaves the interval unchanged (conservative).
    #[inline(always)]
    fn slab2(&self, n: &Node, t_max: f64) -> ([bool; 2], [f64; 2]) {
        let mut tn = [self.t_min; 2];
        let mut tf = [f64::INFINITY; 2];
        for a in 0..3 {
            let near = &n.b[self.neg[a]][a];
            let far = &n.b[1 - self.neg[a]][a];
            for c in 0..2 {
                let t0 = (near[c] as f64 - self.o[a]) * self.inv[a];
                let t1 = (far[c] as f64 - self.o[a]) * self.inv[a];
                tn[c] = if t0 > tn[c] { t0 } else { tn[c] };
                tf[c] = if t1 < tf[c] { t1 } else { tf[c] };
            }
        }
        let mut hit = [false; 2];
        for c in 0..2 {
            // Ize 2013: enlarge the far distance by 2γ₃ relative.
            let f = tf[c] + tf[c].abs() * ROBUST;
            let f = if f < t_max { f } else { t_max };
            hit[c] = tn[c] <= f;
        }
        (hit, tn)
    }

    /// Watertight ray/triangle test (Woop, Benthin & Wald 2013) on (t_min, t_max):
    /// `(t, u, v)` with point = (1−u−v)·v0 + u·v1 + v·v2.
    #[inline(always)]
    fn triangle(&self, tri: &[[f64; 3]; 3], t_max: f64) -> Option<(f64, f64, f64)> {
        let [kx, ky, kz] = self.k;
        let o = &self.o;
        // Step 1: translate to the origin and shear so that the ray is the +z axis.
        let p = |v: &[f64; 3]| {
            let z = v[kz] - o[kz];
            ((v[kx] - o[kx]) - self.sx * z, (v[ky] - o[ky]) - self.sy * z, z)
        };
        let (ax, ay, az) = p(&tri[0]);
        let (bx, by, bz) = p(&tri[1]);
        let (cx, cy, cz) = p(&tri[2]);
        // Step 2: edge functions; each depends on its own edge only (watertight).
        let e0 = cx * by - cy * bx;
        let e1 = ax * cy - ay * cx;
        let e2 = bx * ay - by * ax;
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return None;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 {
            return None;
        }
        // Step 3: distance, undoing the shear's 1/d[kz] scale of z.
        let t = (e0 * az + e1 * bz + e2 * cz) / (det * self.d[kz]);
        if !(t > self.t_min && t < t_max) {
            return None;
        }
        let inv = 1.0 / det;
        Some((t, e1 * inv, e2 * inv))
    }
}

impl Bvh {
    /// Builds over `triangles` with one tag each (`tags.len() == triangles.len()`, else panics).
    ///
    /// Degenerate triangles (NaN or infinite coordinates, zero area) are kept out of the tree
    /// and never hit. Large inputs are built in parallel on the current rayon pool; the tree does
    /// not depend on the pool size.
    pub fn build(triangles: &[[DVec3; 3]], tags: &[u32]) -> Bvh {
        assert_eq!(triangles.len(), tags.len(), "Bvh::build needs one tag per triangle");
        assert!(triangles.len() < EMPTY as usize, "Bvh::build supports fewer than 2^32 - 1 triangles");
        let n = triangles.len();

        // Step 1: validity and the scene's largest coordinate (for the box padding).
        let valid: Vec<bool> = triangles.par_iter().with_min_len(4096).map(is_valid).collect();
        let max_abs = triangles
            .par_iter()
            .zip(valid.par_iter())
            .with_min_len(4096)
            .filter(|(_, ok)| **ok)
            .map(|(t, _)| t.iter().map(|v| v.abs().max_element()).fold(0.0, f64::max))
            .reduce(|| 0.0, f64::max);
        let pad = max_abs * PAD_REL;

        // Step 2: primitive references with outward-rounded, padded f32 boxes.
        let mut prims: Vec<PrimRef> = (0..n)
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&i| valid[i])
            .map(|i| {
                let t = &triangles[i];
                let lo = t[0].min(t[1]).min(t[2]) - DVec3::splat(pad);
                let hi = t[0].max(t[1]).max(t[2]) + DVec3::splat(pad);
                PrimRef {
                    b: Aabb {
                        lo: [f32_down(lo.x), f32_down(lo.y), f32_down(lo.z)],
                        hi: [f32_up(hi.x), f32_up(hi.y), f32_up(hi.z)],
                    },
                    idx: i as u32,
                }
            })
            .collect();

        // Step 3: build the temporary tree and flatten it depth first.
        let mut nodes = Vec::new();
        if !prims.is_empty() {
            let (bounds, cb) = bounds_of(&prims);
            match build_rec(&mut prims, 0, &bounds, &cb, 0) {
                BuildNode::Leaf { first, count } => {
                    // A single leaf hangs under a root with a missing second child.
                    let node = Node::new(&[bounds, Aabb::EMPTY], [first, EMPTY], [count as u16, 0], 0);
                    nodes.push(node);
                }
                root => {
                    nodes.reserve(prims.len() / 2);
                    flatten(&root, &mut nodes);
                }
            }
        }

        // Step 4: triangles in leaf order, and the input → slot map.
        let tris: Vec<Tri> = prims
            .par_iter()
            .with_min_len(4096)
            .map(|p| {
                let t = &triangles[p.idx as usize];
                Tri { v: [t[0].to_array(), t[1].to_array(), t[2].to_array()], tag: tags[p.idx as usize], prim: p.idx }
            })
            .collect();
        let mut slot_of = vec![EMPTY; n];
        for (s, p) in prims.iter().enumerate() {
            slot_of[p.idx as usize] = s as u32;
        }
        Bvh { nodes, tris, tags: tags.to_vec(), slot_of }
    }

    /// Number of triangles given to `build` (degenerate ones included).
    pub fn len(&self) -> usize {
        self.tags.len()
    }

    /// Whether `build` was given no triangles at all.
    pub fn is_empty(&self) -> bool {
        self.tags.is_empty()
    }

    /// Number of (valid) triangles in the tree; the others can never be hit.
    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    /// Number of inner nodes (each holds the boxes of its two children).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The tag of triangle `prim` (an input index; panics when out of range).
    pub fn tag(&self, prim: u32) -> u32 {
        self.tags[prim as usize]
    }

    /// The vertices of input triangle `prim`, or `None` if it was degenerate and left out.
    pub fn triangle(&self, prim: u32) -> Option<[DVec3; 3]> {
        let s = *self.slot_of.get(prim as usize)?;
        (s != EMPTY).then(|| self.tris[s as usize].v.map(DVec3::from_array))
    }

    /// Conservative box around all valid triangles (`None` when there are none).
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let n = self.nodes.first()?;
        let lo = DVec3::from_array(std::array::from_fn(|a| n.b[0][a][0].min(n.b[0][a][1]) as f64));
        let hi = DVec3::from_array(std::array::from_fn(|a| n.b[1][a][0].max(n.b[1][a][1]) as f64));
        Some((lo, hi))
    }

    /// Closest hit with t in the open interval (t_min, t_max), skipping triangles whose tag is in
    /// `ignore`. Ties between equally distant triangles are broken deterministically.
    pub fn closest_hit(&self, origin: DVec3, dir: DVec3, t_min: f64, t_max: f64, ignore: &[u32]) -> Option<Hit> {
        let ray = Prepared::new(origin, dir, t_min, t_max)?;
        self.closest_prepared(&ray, ignore)
    }

    /// Whether anything (not ignored) lies on the segment t in the open interval (t_min, t_max).
    /// Any-hit: returns at the first triangle found.
    pub fn occluded(&self, origin: DVec3, dir: DVec3, t_min: f64, t_max: f64, ignore: &[u32]) -> bool {
        match Prepared::new(origin, dir, t_min, t_max) {
            Some(ray) => self.occluded_prepared(&ray, ignore),
            None => false,
        }
    }

    /// [`Bvh::occluded`] for each ray, in parallel on the current rayon pool
    /// (`out.len() == rays.len()`, else panics).
    pub fn occluded_batch(&self, rays: &[Ray], out: &mut [bool]) {
        assert_eq!(rays.len(), out.len(), "occluded_batch needs one output per ray");
        rays.par_iter().zip(out.par_iter_mut()).with_min_len(256).for_each(|(r, o)| {
            *o = self.occluded(r.origin, r.dir, r.t_min, r.t_max, r.ignored());
        });
    }

    /// [`Bvh::closest_hit`] for each ray, in parallel on the current rayon pool
    /// (`out.len() == rays.len()`, else panics).
    pub fn closest_hit_batch(&self, rays: &[Ray], out: &mut [Option<Hit>]) {
        assert_eq!(rays.len(), out.len(), "closest_hit_batch needs one output per ray");
        rays.par_iter().zip(out.par_iter_mut()).with_min_len(256).for_each(|(r, o)| {
            *o = self.closest_hit(r.origin, r.dir, r.t_min, r.t_max, r.ignored());
        });
    }

    fn closest_prepared(&self, ray: &Prepared, ignore: &[u32]) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut stack = [0u32; STACK_SIZE];
        let mut stack_t = [0.0f64; STACK_SIZE];
        let mut sp = 0usize;
        let mut best_t = ray.t_max;
        let mut best: Option<(u32, f64, f64)> = None;
        let mut ni = 0u32;
        loop {
            // Step 1: test both children; intersect hit leaves at once, near first.
            let node = &self.nodes[ni as usize];
            let (hit, tn) = ray.slab2(node, best_t);
            let first = ray.neg[node.axis as usize];
            let order = [first, 1 - first];
            for &c in &order {
                let cnt = node.count[c] as usize;
                if hit[c] && cnt > 0 {
                    let start = node.child[c] as usize;
                    for (s, tri) in self.tris[start..start + cnt].iter().enumerate() {
                        if ignore.contains(&tri.tag) {
                            continue;
                        }
                        if let Some((t, u, v)) = ray.triangle(&tri.v, best_t) {
                            best_t = t;
                            best = Some(((start + s) as u32, u, v));
                        }
                    }
                }
            }
            // Step 2: descend into the near inner child, push the far one.
            let go = |c: usize| hit[c] && node.count[c] == 0 && node.child[c] != EMPTY && tn[c] <= best_t;
            let (g0, g1) = (go(order[0]), go(order[1]));
            if g0 {
                if g1 {
                    stack[sp] = node.child[order[1]];
                    stack_t[sp] = tn[order[1]];
                    sp += 1;
                }
                ni = node.child[order[0]];
                continue;
            }
            if g1 {
                ni = node.child[order[1]];
                continue;
            }
            // Step 3: pop the next node that can still hold a closer hit.
            loop {
                if sp == 0 {
                    return best.map(|(slot, u, v)| self.make_hit(slot, best_t, u, v, ray));
                }
                sp -= 1;
                if stack_t[sp] <= best_t {
                    ni = stack[sp];
                    break;
                }
            }
        }
    }

    fn make_hit(&self, slot: u32, t: f64, u: f64, v: f64, ray: &Prepared) -> Hit {
        let tri = &self.tris[slot as usize];
        let [a, b, c] = tri.v.map(DVec3::from_array);
        let front = DVec3::from_array(ray.d).dot((b - a).cross(c - a)) < 0.0;
        Hit { t, prim: tri.prim, u, v, front }
    }

    fn occluded_prepared(&self, ray: &Prepared, ignore: &[u32]) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let mut stack = [0u32; STACK_SIZE];
        let mut sp = 0usize;
        let mut ni = 0u32;
        loop {
            // Step 1: test both children; any accepted triangle in a hit leaf ends the query.
            let node = &self.nodes[ni as usize];
            let (hit, _) = ray.slab2(node, ray.t_max);
            let first = ray.neg[node.axis as usize];
            let order = [first, 1 - first];
            for &c in &order {
                let cnt = node.count[c] as usize;
                if hit[c] && cnt > 0 {
                    let start = node.child[c] as usize;
                    for tri in &self.tris[start..start + cnt] {
                        if !ignore.contains(&tri.tag) && ray.triangle(&tri.v, ray.t_max).is_some() {
                            return true;
                        }
                    }
                }
            }
            // Step 2: descend into the near inner child, push the far one, or pop.
            let go = |c: usize| hit[c] && node.count[c] == 0 && node.child[c] != EMPTY;
            let (g0, g1) = (go(order[0]), go(order[1]));
            if g0 {
                if g1 {
                    stack[sp] = node.child[order[1]];
                    sp += 1;
                }
                ni = node.child[order[0]];
            } else if g1 {
                ni = node.child[order[1]];
            } else if sp == 0 {
                return false;
            } else {
                sp -= 1;
                ni = stack[sp];
            }
        }
    }
}
