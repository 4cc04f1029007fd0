//! Bounding-volume hierarchy over triangles, used for every visibility query of the engine.
//!
//! # Method and sources
//!
//! * **Cost model**: the surface area heuristic (SAH) of MacDonald & Booth, "Heuristics for ray
//!   tracing using space subdivision", *The Visual Computer* 6(3), 1990: the expected cost of a
//!   split is `C_trav + (A_L·N_L + A_R·N_R)/A · C_isect`.
//! * **Construction**: binned SAH over the centroid bounds, as in Wald, "On fast construction of
//!   SAH-based bounding volume hierarchies", IEEE Symposium on Interactive Ray Tracing 2007: a
//!   node's primitives are dropped into K equal-width bins along each axis of their *centroid*
//!   bounds, the K−1 planes between bins are scored with two sweeps, and the primitives are
//!   partitioned in place at the cheapest plane.
//! * **Wide nodes**: the binary tree is collapsed into 8-wide nodes, traversed near-first by the
//!   signs of the ray direction along the binary split axes, as in Dammertz, Hanika & Keller,
//!   "Shallow bounding volume hierarchies for fast SIMD ray tracing of incoherent rays", EGSR
//!   2008. Child boxes are quantized to 8 bits relative to the node's box, and the binary tree is
//!   collapsed into wide nodes by the cost-optimal dynamic program of Ylitie, Karras & Laine,
//!   "Efficient incoherent ray traversal on GPUs through compressed wide BVHs", HPG 2017.
//! * **Box test**: the slab test with the conservative far-distance enlargement of Ize, "Robust
//!   BVH ray traversal", *Journal of Computer Graphics Techniques* 2(2), 2013, so that rounding
//!   never culls a box that the exact ray touches, including rays that graze a box face.
//! * **Triangle test**: the watertight ray/triangle test of Woop, Benthin & Wald, "Watertight
//!   ray/triangle intersection", *Journal of Computer Graphics Techniques* 2(1), 2013: the
//!   vertices are translated to the ray origin, sheared so that the ray becomes the +z axis, and
//!   tested with 2-D edge functions. Each edge function depends only on the two vertices of its
//!   edge, so the two triangles sharing an edge evaluate it bit-for-bit identically (up to sign)
//!   and a ray through an edge or a vertex cannot slip between them.
//!
//! # Departures from those papers
//!
//! * Wald 2007 bins with one K and parallelises with a horizontal/vertical scheme. Here nodes of
//!   more than 12 primitives use 32 bins, smaller ones an exact sweep over the sorted centroids;
//!   large subtrees are built in parallel with `rayon::join` and very large nodes are binned with
//!   a parallel map-reduce. Every node of at most 4 triangles becomes a leaf: a leaf's
//!   triangles are tested four at once (below), so with a leaf cost of `C_isect·⌈n/4⌉` no split
//!   of such a node is cheaper than the leaf. From binary depth 40 on, or when all centroids
//!   coincide, the split is an object median, which bounds the depth, hence the traversal
//!   stack, for any input.
//! * Dammertz et al. store f32 child boxes; Ylitie et al. quantize 8-wide nodes for GPUs. Here an
//!   8-wide node is two 64-byte cache lines (the first holds everything the slab test reads):
//!   the node box's f32 minimum, a power-of-two quantum per axis and 8-bit child sides, then the
//!   children, leaf sizes and visiting orders. The build checks, with the exact f32 arithmetic
//!   the traversal uses, that every decoded child box encloses its f32 box. The slots of a wide
//!   node are the binary descendants that Ylitie et al.'s dynamic program chooses: bottom-up,
//!   the least SAH cost of every binary subtree spread over at most 1..=8 slots, the cost being
//!   the sum of the areas of the wide nodes (leaves cost the same in every collapse, since a
//!   binary leaf cannot be merged with another here); for the visiting order, a near-first walk of those opened
//!   binary nodes by the ray's direction signs, computed at build time for the 4 octants of
//!   positive z and stored as 3-bit slot indices (a negative-z octant visits in the reverse
//!   order of the opposite octant). Nodes are flattened depth first: a node's first inner child
//!   directly follows it. The traversal stacks take 7 entries per wide level and 8 at the last;
//!   since a wide level goes down at least one binary level, 512 entries cover any tree.
//! * Boxes are rounded outward from the exact f64 bounds and padded by 2⁻³⁶ × the largest
//!   coordinate magnitude of the scene; the padding absorbs the rounding of the f64 triangle test
//!   (for rays starting within some 10⁴ scene radii), so that a triangle the test would accept is
//!   never culled by its box. The slab test runs in f32, all 8 slots in one AVX register in the
//!   AVX2 builds, else in two SSE2 halves of 4 (the same operations lane by lane): the
//!   ray origin is rounded to f32 toward the side that makes each near distance smaller and each
//!   far distance larger, and instead of Ize's scaling of the far distance by `1 + 2γ₃` it is
//!   enlarged by `|t|·16ε` (≥ 2γ₃, and conservative also for boxes at negative t).
//! * The watertight test runs in f64 on the input's own f64 vertices, so the paper's fallback to
//!   double precision for edge functions that evaluate to exactly zero is not needed (zero is
//!   accepted, so a ray exactly through an edge hits both triangles); the distance takes one
//!   division after the edge test has passed instead of the paper's division-free comparison.
//! * Leaves are stored as structures of arrays: the f64 vertices of a leaf of `k` triangles are
//!   nine runs of `k` values (vertex, axis), in leaf order, with the tags and input indices in
//!   arrays of their own (read only on a hit or with an ignore list). The any-hit walks test a
//!   leaf's triangles at once: two SSE2 lanes at a time, or all four in one AVX register in the
//!   AVX2 builds, with the same IEEE operations in the same order as the scalar test (so the
//!   same decisions); lanes past `k` load the next leaf's values and are masked off, and the
//!   division for t comes only when a lane passes the edge test. 72 bytes of vertices per
//!   triangle as before (no spare lanes), plus one byte giving each triangle its place in its
//!   leaf. `closest_hit` runs the scalar test lane by lane.
//! * Traversal is stack based and prefetches every node it pushes (both lines) and every leaf;
//!   the interleaved batch loops over the hit slots only (far first onto the stack, by their
//!   place in the visiting order), the single-ray walks push over all eight slots branch-free. `closest_hit` visits the near
//!   slots first, skips popped nodes whose entry distance is beyond the best hit so far, and
//!   intersects leaves as soon as their box is hit; among equally distant triangles it reports the
//!   first found in that order (near-first slots, then the lanes of a leaf in order), which is
//!   deterministic but depends on the tree shape (it changed with the leaves of up to four on
//!   branch `bvh8` and with the 8-wide nodes on `bvh9`). `occluded` is any-hit and returns at the first accepted triangle.
//!   `occluded_batch` additionally interleaves 16 rays per thread, one traversal step each in turn,
//!   so that the cache misses of different rays overlap (a single incoherent ray on a large scene
//!   is a chain of dependent misses).
//! * Small scenes (at most `FLAT_MAX` = 64 valid triangles) answer any-hit queries, single and
//!   batch, without the tree: the triangles are also stored four to a group as structures of
//!   arrays, each with its own f32 box (the padded, outward-rounded box the build gives it, so
//!   the culling argument above holds unchanged and is tighter than the quantized slot boxes).
//!   All the boxes are slab-tested first, four per SSE test and with no branch per group, then
//!   the groups with a box hit run the watertight test on their four triangles at once (SSE2,
//!   two lanes at a time, the same IEEE operations in the same order as the scalar test, so the
//!   same decisions); the division for t comes only after one of the four passes the edge test.
//!   On a scene this small nothing misses the cache and the cost per ray is fixed work: on the
//!   32-triangle Cornell box the tree walk spent it on quantized-box decoding, a stack and
//!   unpredictable branches, and the interleaved batch on lane bookkeeping that hides no misses
//!   there, so the batch query runs the same flat path ray after ray. `closest_hit` keeps the
//!   tree walk (its tie-breaking follows the tree order). The flat path is checked ray by ray
//!   against the tree walk, including rays aimed exactly at shared vertices and edges.
//! * Ray set-up rounds the origin to f32 in both directions for all three coordinates at once
//!   (SSE2) and without branches: for an f64 origin each rounding goes either way at random,
//!   which a branch mispredicts. The results are those of the scalar roundings, bit for bit.
//!   Splatted set-up values are stored as whole 16-byte vectors, so that loading them does not
//!   stall store-to-load forwarding.
//! * The any-hit queries (`occluded`, flat path and tree walk, and the batch, interleaved or
//!   flat) are compiled a second time with AVX2 enabled and chosen at run time when the CPU
//!   has it (`is_x86_feature_detected!`, cached). The source and the IEEE operations are the
//!   same (Rust never contracts a multiply and an add into an FMA, and FMA is not enabled), so
//!   the answers are the same bit for bit; the compiler gets the three-operand VEX encodings
//!   (fewer register copies). On the icosphere it measured 2–5% faster, batch and single ray,
//!   about what building the whole program with `-C target-cpu=native` gives; on the Cornell
//!   box the batch went from 12.4 to 13.2 M rays/s per thread, while the single-ray query lost
//!   1.5–2.5% (cause not found).
//! * Leaves of up to four as structures of arrays, tested at once (branch `bvh8`), measured on the
//!   1.3M-triangle icosphere against the scalar leaves of the same tree shape and of the SAH
//!   leaves: every node of ≤ 4 a leaf gives 236k instead of 355k wide nodes; in A/B runs of the
//!   example binaries (alternating, medians, machine loaded) the single-ray query was 5–16% faster
//!   and the batch −2 to +5% (within noise; +2–4% per CPU-second), the build 0–15% faster and the
//!   memory 100 instead of 105 bytes per triangle; the SoA leaves alone on the old SAH tree (leaves
//!   of mostly 1–2) gave +11–12% single ray and −2 to +2% batch. Answers are unchanged (the 3M
//!   benchmark rays agree bit for bit). A first layout in blocks of two lanes padded to even sizes
//!   cost 15% more memory and was slower in batch; it was replaced by the runs of exactly `k`
//!   values. Tried and dropped before, since they measured no faster on the icosphere: larger
//!   leaves with scalar tests (SAH traversal cost 2, 3 or 8 instead of 1: 236k instead of 355k wide
//!   nodes, but the extra scalar triangle tests cost more than the saved node visits: 5–9% slower
//!   in batch, single ray within noise), f32 triangle storage when every coordinate is exactly an
//!   f32 (half the bytes; slower, as the widening costs more than the cache lines saved), a
//!   single-ray walk that pops and tests two nodes at once so that their misses overlap, 8 or 32
//!   lanes instead of 16 in the batch, and the batch's leaf triangles gathered two by two into SSE2
//!   registers for the four-at-once test (within noise; the SoA leaves above needed no gather).
//! * 8-wide nodes (branch `bvh9`), measured on the icosphere against the 4-wide nodes of `bvh8`
//!   (A/B runs of the example binaries, alternating, 3 rounds, medians, machine loaded): the
//!   great-grandchildren of a binary node as the slots (fixed positions, order from the 7 split
//!   axes) with the branch-free pushes over all 8 slots gave single ray +12–18% but batch −15 to
//!   −20% (the branch-free loops issue up to 56 prefetches per node, most of them dummies);
//!   with the greedy collapse and loops over the hit slots only, single ray +3–16% and batch
//!   +5–13%, kept; then the single-ray walk's pushes branch-free again (the batch keeping the
//!   loops over the hit slots): single ray a further +9–14% (5 alternating rounds). The greedy collapse gives 186,807 nodes against 186,486 for the fixed one
//!   (on this tree the bottom nodes, of subtrees with fewer than 8 leaves, dominate either way)
//!   and 236,409 4-wide nodes; memory 107 instead of 100.5 bytes per triangle. Not tried for lack
//!   of time: sorting the hit slots by entry distance.
//! * Cost-optimal collapse (2026-12-22), against the greedy one (open the inner slot of largest
//!   area until there are eight slots or only leaves): the greedy collapse spread a subtree of,
//!   say, 16 leaves over 8 slots of 2 leaves each, hence 8 nodes of 2 used slots below it, and
//!   left the bottom of the tree sparse (186,807 nodes, about 3 used slots per node, on the
//!   1.3M-triangle icosphere). The dynamic program gives 80,298 nodes, 10 MB of nodes instead of
//!   24, and fewer wide levels per ray: in alternating runs of the example binaries the single-ray
//!   query was 8–23% faster and the batch 5–13% faster on the icosphere, the same answers ray by
//!   ray, the build 4% slower (the program's pass over the binary tree), the hierarchical solver
//!   on a 49-room office the same (median CPU 25.0 s both, image bit for bit the same).
//! * The nodes and the leaf vertices are asked for transparent huge pages (`madvise`, Linux) before
//!   they are written, as Embree does for its BVHs: on the icosphere (105 MB of them) nearly
//!   every random access with 4 KiB pages also missed the TLB. In 3 alternating rounds, medians:
//!   single ray 1.78 against 1.54 M rays/s on the random segments and 1.40 against 1.33 on the
//!   inside-out rays, batch 2.31 against 2.03 and 1.94 against 1.93 (same answers).
//! * Triangles that are degenerate (a NaN or infinite coordinate, a coordinate beyond 2¹⁰⁰, or
//!   an edge cross product that is zero up to rounding) are left out of the tree and never hit.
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
        Ray {
            origin,
            dir,
            t_min,
            t_max,
            ignore: [NO_TAG; 2],
        }
    }

    /// The segment from `a` (t = 0) to `b` (t = 1), open at both ends, skipping the triangles
    /// tagged `tag_a` and `tag_b` (pass [`NO_TAG`] for none).
    pub fn segment(a: DVec3, b: DVec3, tag_a: u32, tag_b: u32) -> Ray {
        Ray {
            origin: a,
            dir: b - a,
            t_min: 0.0,
            t_max: 1.0,
            ignore: [tag_a, tag_b],
        }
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
    /// The f64 vertices of the valid triangles in leaf order, each leaf as a structure of
    /// arrays: the leaf of the `k` triangles from position `f` on holds `verts[9f..9(f + k)]`,
    /// vertex `i`, axis `a` of its triangle `l` at `9f + (3i + a)·k + l`. Followed by
    /// `VERTS_PAD` zeros, so that the SIMD tests may load a few lanes past a leaf's end.
    verts: Vec<f64>,
    /// Tag and input index of every triangle in leaf order.
    lane_tag: Vec<u32>,
    lane_prim: Vec<u32>,
    /// Number of valid triangles.
    valid: usize,
    /// Tag of every input triangle, by input index.
    tags: Vec<u32>,
    /// Position of every input triangle in leaf order, or `EMPTY` for a degenerate one.
    slot_of: Vec<u32>,
    /// Per triangle in leaf order, `l << 4 | k`: its lane `l` in its leaf of `k` (to find its
    /// vertices in `verts`).
    leaf_of: Vec<u8>,
    /// Small scenes (at most `FLAT_MAX` valid triangles): the triangles of `tris` for the flat
    /// any-hit path; empty for larger scenes.
    flat: Flat,
}

impl std::fmt::Debug for Bvh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bvh")
            .field("triangles", &self.tags.len())
            .field("in_tree", &self.valid)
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
/// Binary depth from which splits are object medians (bounds the depth for any input: at most
/// 40 + 31 binary levels, hence at most 71 wide levels and 7·71 + 8 stack entries).
const MEDIAN_DEPTH: u32 = 40;
/// Traversal stack size (see `MEDIAN_DEPTH`).
const STACK_SIZE: usize = 512;
/// A traversal stack of at most `N` items that is not zeroed when made: zeroing the 2 KiB of
/// a single-ray query's stack cost 2% of the hierarchical solver, which casts hundreds of
/// millions of short rays. Safe: only items below the length, all written, are ever read.
struct Stack<T: Copy, const N: usize> {
    items: [std::mem::MaybeUninit<T>; N],
    len: usize,
}

impl<T: Copy, const N: usize> Stack<T, N> {
    #[inline(always)]
    fn new() -> Self {
        Stack {
            items: [std::mem::MaybeUninit::uninit(); N],
            len: 0,
        }
    }

    /// Writes `v` on top and keeps it only if `keep` (branch-free pushes). Panics when full.
    #[inline(always)]
    fn offer(&mut self, v: T, keep: bool) {
        self.items[self.len] = std::mem::MaybeUninit::new(v);
        self.len += keep as usize;
    }

    #[inline(always)]
    fn push(&mut self, v: T) {
        self.offer(v, true);
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<T> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: every item below the old length was written by `offer` (lengths grow only there).
        Some(unsafe { self.items[self.len].assume_init() })
    }
}

/// Subtrees at least this large are built with `rayon::join`.
const PAR_SPLIT: usize = 4096;
/// Nodes at least this large are binned in parallel, in chunks of `BIN_CHUNK`.
const PAR_BIN: usize = 1 << 16;
const BIN_CHUNK: usize = 1 << 14;
/// Child index of an unused slot.
const EMPTY: u32 = u32::MAX;
/// Ize 2013: the far distance t is enlarged to t + |t|·ROBUST, with ROBUST ≥ 2γ₃ for f32
/// (γₙ = nu/(1−nu), u = 2⁻²⁴); we take 16 ulps of 1, which also covers the rounding of 1/d.
/// Enlarging by |t| rather than scaling by 1 + 2γ₃ keeps the test conservative for boxes at
/// negative t too (rays with a negative `t_min`).
const ROBUST: f32 = 16.0 * f32::EPSILON;
/// Box padding relative to the largest coordinate magnitude in the scene.
const PAD_REL: f64 = 1.0 / (1u64 << 36) as f64;

/// Wide node: the boxes of up to eight children, quantized to 8 bits per side and axis so that
/// the node fills exactly two cache lines.
///
/// The slots are descendants of one node of the binary SAH tree (see [`flatten`]), in binary
/// left-to-right order, the used ones first. A slot's box side along axis `a` is
/// `origin[a] + q·2^exp[a]`, evaluated in f32 exactly as in [`dequant`]; the build checks that
/// this encloses the slot's f32 box, so quantization only ever enlarges boxes.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node {
    /// Minimum corner of the union of the slot boxes.
    origin: [f32; 3],
    /// Per axis: the quantum is 2^(exp − 127), a normal f32 (`exp` is its biased exponent).
    exp: [u8; 3],
    /// Bit `s` set when slot `s` is used.
    used: u8,
    /// `q[side][axis][slot]`, side 0 = min, 1 = max.
    q: [[[u8; 8]; 3]; 2],
    /// Inner slot: node index; leaf slot: first position in leaf order; unused: `EMPTY`.
    child: [u32; 8],
    /// Near-first visiting order of the slots for the direction octants `o` = 0..4 (bit `a`
    /// set when the direction is negative along axis `a`): 3 bits per slot, the slot visited
    /// `p`-th at bits `3p..3p + 3`. Octant `o` ≥ 4 visits in the reverse order of `7 − o`.
    perm: [u32; 4],
    /// Triangles in a leaf slot; 0 for inner and unused slots.
    count: [u8; 8],
    /// Bit `s` set when slot `s` is a leaf.
    leaves: u8,
}

const _: () = assert!(std::mem::size_of::<Node>() == 128);

/// The f32 with biased exponent `b` (1..=254) and zero mantissa: 2^(b − 127).
#[inline(always)]
fn quantum(b: u8) -> f32 {
    f32::from_bits((b as u32) << 23)
}

/// A quantized box side: `origin + q·scale` in f32 (the product is exact, the sum rounds once).
#[inline(always)]
fn dequant(origin: f32, q: u8, scale: f32) -> f32 {
    origin + q as f32 * scale
}

/// Largest coordinate magnitude accepted: beyond it f32 boxes and their quantization could
/// overflow, so such triangles are left out like degenerate ones.
const MAX_COORD: f64 = (1u128 << 100) as f64;

/// The slot bits of `mask` moved to their positions in `order`: bit `p` set when slot
/// `order[p]` is set in `mask`.
#[inline(always)]
fn ordered(order: &[usize; 8], mask: u32) -> u32 {
    let mut out = 0;
    for (p, &s) in order.iter().enumerate() {
        out |= ((mask >> s) & 1) << p;
    }
    out
}

/// Asks the kernel to back the buffer of `v` with transparent huge pages (2 MiB), where it
/// spans at least two of them: on a large scene every node visit and leaf test is a random
/// access, and with 4 KiB pages nearly each one also misses the TLB (its 3,072 entries cover
/// 12 MiB; the 1.3M-triangle icosphere's nodes and vertices take 105 MB). Call it before the
/// buffer is written: pages already touched keep their size. Only a hint (Linux with THP in
/// `madvise` or `always` mode; elsewhere, or if refused, nothing changes). Embree does the
/// same for its BVHs on Linux.
fn advise_huge_pages<T>(v: &Vec<T>) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let start = v.as_ptr() as usize;
        let end = start + v.capacity() * std::mem::size_of::<T>();
        let (lo, hi) = (start.next_multiple_of(HUGE), end / HUGE * HUGE);
        if hi > lo {
            // SAFETY: [lo, hi) lies within the allocation of `v`; MADV_HUGEPAGE changes only
            // how the kernel backs those pages, never their contents or validity.
            unsafe {
                libc::madvise(lo as *mut libc::c_void, hi - lo, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}

/// Zeros after the last leaf of `Bvh::verts` (the SIMD leaf tests load at most 1 past a leaf).
const VERTS_PAD: usize = 4;

/// Scenes of at most this many valid triangles answer `occluded` with the flat path: every
/// triangle box is slab-tested, four at a time, and the triangles of each group whose boxes
/// the ray hits are tested together, instead of walking the tree.
const FLAT_MAX: usize = 4 * 16;

/// Four f32 boxes, `[side][axis][box]`, side 0 = min, 1 = max.
type Boxes4 = [[[f32; 4]; 3]; 2];

/// The flat any-hit path's data: the triangles four at a time.
#[derive(Clone, Debug, Default)]
struct Flat {
    groups: Vec<Tri4>,
}

/// Four triangles of a small scene, as structures of arrays, for the flat any-hit path.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Tri4 {
    /// `b[side][axis][lane]`: each triangle's padded, outward-rounded f32 box (the box it has
    /// in the tree), side 0 = min, 1 = max.
    b: Boxes4,
    /// `v[vertex][axis][lane]`: the f64 vertices.
    v: [[[f64; 4]; 3]; 3],
    /// Tags of the four triangles.
    tag: [u32; 4],
    /// Bit `l` set when lane `l` holds a triangle (the last group may be partly empty).
    used: u32,
}

/// `a < b ? a : b` (one instruction; the inputs of the build are never NaN).
#[inline(always)]
fn fmin(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

#[inline(always)]
fn fmax(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// Axis-aligned box in f32; empty when `lo > hi`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Aabb {
    lo: [f32; 3],
    hi: [f32; 3],
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        lo: [f32::INFINITY; 3],
        hi: [f32::NEG_INFINITY; 3],
    };

    #[inline(always)]
    fn grow(&mut self, o: &Aabb) {
        for a in 0..3 {
            self.lo[a] = fmin(self.lo[a], o.lo[a]);
            self.hi[a] = fmax(self.hi[a], o.hi[a]);
        }
    }

    #[inline(always)]
    fn grow_point(&mut self, p: &[f32; 3]) {
        for a in 0..3 {
            self.lo[a] = fmin(self.lo[a], p[a]);
            self.hi[a] = fmax(self.hi[a], p[a]);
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
    /// Triangle `idx`, `t`, with its box padded by `pad` and rounded outward to f32.
    fn of(t: &[DVec3; 3], idx: usize, pad: DVec3) -> PrimRef {
        let lo = t[0].min(t[1]).min(t[2]) - pad;
        let hi = t[0].max(t[1]).max(t[2]) + pad;
        PrimRef {
            b: Aabb {
                lo: [f32_down(lo.x), f32_down(lo.y), f32_down(lo.z)],
                hi: [f32_up(hi.x), f32_up(hi.y), f32_up(hi.z)],
            },
            idx: idx as u32,
        }
    }

    /// Box centre (finite: coordinates are below `MAX_COORD`).
    #[inline(always)]
    fn centroid(&self) -> [f32; 3] {
        std::array::from_fn(|a| self.b.lo[a] * 0.5 + self.b.hi[a] * 0.5)
    }
}

/// Largest f32 not above `x` (x itself when `x as f32` is infinite). Branch-free: rounding a
/// ray's f64 origin goes either way at random, which a branch would mispredict.
#[inline(always)]
fn f32_down(x: f64) -> f32 {
    let f = x as f32;
    // One step toward −∞ when the rounding went up: −1 on the bits of a positive f, +1 on those
    // of a negative one. (f = +0 never needs it: +0 > x would make x negative, and a negative x
    // rounds to −0.)
    let step = ((f as f64) > x && f.is_finite()) as u32;
    let b = f.to_bits();
    let delta = ((b >> 31) << 1).wrapping_sub(1);
    f32::from_bits(b.wrapping_add(delta & step.wrapping_neg()))
}

/// Smallest f32 not below `x` (x itself when `x as f32` is infinite); branch-free as
/// [`f32_down`].
#[inline(always)]
fn f32_up(x: f64) -> f32 {
    let f = x as f32;
    // One step toward +∞ when the rounding went down: +1 on the bits of a non-negative f (+0
    // becomes the smallest subnormal), −1 on those of a negative one (f = −0 never needs it).
    let step = ((f as f64) < x && f.is_finite()) as u32;
    let b = f.to_bits();
    let delta = 1u32.wrapping_sub((b >> 31) << 1);
    f32::from_bits(b.wrapping_add(delta & step.wrapping_neg()))
}

/// `(o.map(f32_down), o.map(f32_up))`, the three coordinates at once (SSE2 on x86_64; same
/// results): part of every ray's set-up.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn round_out3(o: &[f64; 3]) -> ([f32; 3], [f32; 3]) {
    use std::arch::x86_64::*;
    // SAFETY: SSE2 is part of the x86_64 baseline; the loads read two and one f64 of `o` and
    // the stores write `[f32; 4]` arrays, all through valid references.
    #[allow(unused_unsafe)]
    unsafe {
        let (lo, hi) = (_mm_loadu_pd(o.as_ptr()), _mm_load_sd(o.as_ptr().add(2)));
        // Round to nearest, back to f64, and compare: which lanes went up, which down.
        let f = _mm_movelh_ps(_mm_cvtpd_ps(lo), _mm_cvtpd_ps(hi));
        let (back_lo, back_hi) = (_mm_cvtps_pd(f), _mm_cvtps_pd(_mm_movehl_ps(f, f)));
        let pack = |a: __m128d, b: __m128d| {
            _mm_castps_si128(_mm_shuffle_ps(_mm_castpd_ps(a), _mm_castpd_ps(b), 0b10_00_10_00))
        };
        let went_up = pack(_mm_cmpgt_pd(back_lo, lo), _mm_cmpgt_pd(back_hi, hi));
        let went_down = pack(_mm_cmplt_pd(back_lo, lo), _mm_cmplt_pd(back_hi, hi));
        // As in f32_down / f32_up: ±1 on the bits, never on an infinite f.
        let bits = _mm_castps_si128(f);
        let one = _mm_set1_epi32(1);
        let finite = _mm_cmplt_epi32(
            _mm_and_si128(bits, _mm_set1_epi32(0x7fff_ffff)),
            _mm_set1_epi32(0x7f80_0000),
        );
        let neg2 = _mm_slli_epi32(_mm_srli_epi32(bits, 31), 1);
        let (d_down, d_up) = (_mm_sub_epi32(neg2, one), _mm_sub_epi32(one, neg2));
        let down = _mm_add_epi32(bits, _mm_and_si128(d_down, _mm_and_si128(went_up, finite)));
        let up = _mm_add_epi32(bits, _mm_and_si128(d_up, _mm_and_si128(went_down, finite)));
        let (mut a, mut b) = ([0.0f32; 4], [0.0f32; 4]);
        _mm_storeu_ps(a.as_mut_ptr(), _mm_castsi128_ps(down));
        _mm_storeu_ps(b.as_mut_ptr(), _mm_castsi128_ps(up));
        ([a[0], a[1], a[2]], [b[0], b[1], b[2]])
    }
}

/// Portable version of the x86_64 rounding above.
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn round_out3(o: &[f64; 3]) -> ([f32; 3], [f32; 3]) {
    (o.map(f32_down), o.map(f32_up))
}

/// Whether a triangle can be hit at all: coordinates below `MAX_COORD` in magnitude (so not NaN
/// or infinite) and an edge cross product that is not zero up to its own rounding error
/// (|e1×e2| > 8ε·|e1|·|e2|: not a sliver with an angle below ~2·10⁻¹⁵ rad, which only rounding
/// can make non-degenerate).
fn is_valid(t: &[DVec3; 3]) -> bool {
    if !t.iter().all(|v| v.abs().max_element() < MAX_COORD) {
        return false;
    }
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let n = e1.cross(e2).length();
    n.is_finite() && n > 8.0 * f64::EPSILON * e1.length() * e2.length()
}

/// Hints the cache to load the line holding `p` (no effect on results; never faults).
#[inline(always)]
fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: prefetching is a hint and never faults, whatever the address.
    unsafe {
        std::arch::x86_64::_mm_prefetch(p as *const i8, std::arch::x86_64::_MM_HINT_T0);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

// ---------------------------------------------------------------------------------------------
// Build
// ---------------------------------------------------------------------------------------------

/// Temporary binary tree produced by the recursive build and flattened afterwards.
enum BuildNode {
    Leaf {
        first: u32,
        count: u32,
    },
    Inner {
        axis: u8,
        boxes: [Aabb; 2],
        kids: Box<[BuildNode; 2]>,
    },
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

/// Per axis and bin: the box and the number of the primitives whose centroid falls in it.
#[derive(Clone, Copy)]
struct Bins {
    b: [[Aabb; MAX_BINS]; 3],
    n: [[u32; MAX_BINS]; 3],
}

impl Bins {
    fn empty() -> Bins {
        Bins {
            b: [[Aabb::EMPTY; MAX_BINS]; 3],
            n: [[0; MAX_BINS]; 3],
        }
    }

    fn merge(mut self, o: &Bins) -> Bins {
        for a in 0..3 {
            for k in 0..MAX_BINS {
                self.b[a][k].grow(&o.b[a][k]);
                self.n[a][k] += o.n[a][k];
            }
        }
        self
    }
}

fn bin_seq(prims: &[PrimRef], binner: &Binner) -> Bins {
    let mut bins = Bins::empty();
    for p in prims {
        let c = p.centroid();
        for a in 0..3 {
            let k = binner.bin(c[a], a);
            bins.b[a][k].grow(&p.b);
            bins.n[a][k] += 1;
        }
    }
    bins
}

/// A split that has been applied: `prims[..mid]` and `prims[mid..]` are the two children.
struct Applied {
    mid: usize,
    axis: usize,
    /// Boxes and centroid boxes of the two children.
    boxes: [Aabb; 2],
    cboxes: [Aabb; 2],
}

/// Binned SAH (Wald 2007) over `prims` with centroid box `cb`, applied by an in-place
/// partition; `None` when no bin plane separates the centroids.
#[inline(never)]
fn binned_split(prims: &mut [PrimRef], cb: &Aabb) -> Option<Applied> {
    let n = prims.len();
    let binner = Binner::new(cb, MAX_BINS);

    // Step 1: bin (in parallel for very large nodes; the merge is exact, hence deterministic).
    let bins = if n >= PAR_BIN {
        prims
            .par_chunks(BIN_CHUNK)
            .map(|c| bin_seq(c, &binner))
            .reduce(Bins::empty, |a, b| a.merge(&b))
    } else {
        bin_seq(prims, &binner)
    };

    // Step 2: per axis, sweep from the right for suffix areas and counts, then from the left.
    let nb = binner.nb;
    let mut best: Option<(usize, usize, f64)> = None;
    for a in 0..3 {
        if binner.scale[a] == 0.0 {
            continue;
        }
        let (ab, an) = (&bins.b[a], &bins.n[a]);
        let mut right_area = [0.0f64; MAX_BINS];
        let mut right_n = [0u32; MAX_BINS];
        let mut acc = Aabb::EMPTY;
        let mut count = 0;
        for k in (1..nb).rev() {
            acc.grow(&ab[k]);
            count += an[k];
            right_area[k] = acc.half_area();
            right_n[k] = count;
        }
        let mut acc = Aabb::EMPTY;
        let mut count = 0;
        for k in 0..nb - 1 {
            acc.grow(&ab[k]);
            count += an[k];
            if count == 0 || right_n[k + 1] == 0 {
                continue;
            }
            let cost = count as f64 * acc.half_area() + right_n[k + 1] as f64 * right_area[k + 1];
            // Strict `<` and a fixed visiting order make ties deterministic.
            if cost < best.map_or(f64::INFINITY, |b| b.2) {
                best = Some((a, k, cost));
            }
        }
    }
    let (axis, bin, _) = best?;

    // Step 3: partition in place; child boxes are unions of bins, centroid boxes come along.
    let (mut i, mut j) = (0, n);
    let mut cboxes = [Aabb::EMPTY; 2];
    while i < j {
        let c = prims[i].centroid();
        if binner.bin(c[axis], axis) <= bin {
            cboxes[0].grow_point(&c);
            i += 1;
        } else {
            cboxes[1].grow_point(&c);
            j -= 1;
            prims.swap(i, j);
        }
    }
    let ab = &bins.b[axis];
    let boxes = [
        ab[..=bin].iter().fold(Aabb::EMPTY, |acc, b| acc.union(b)),
        ab[bin + 1..nb].iter().fold(Aabb::EMPTY, |acc, b| acc.union(b)),
    ];
    Some(Applied {
        mid: i,
        axis,
        boxes,
        cboxes,
    })
}

/// Nodes with at most this many primitives get an exact (sorted) SAH sweep instead of bins.
const SMALL: usize = 12;

/// Order-preserving u64 key of a centroid coordinate (as `f32::total_cmp`), with `pos` (the
/// position in the node) below it to break ties deterministically.
#[inline(always)]
fn sort_key(c: f32, pos: usize) -> u64 {
    let b = c.to_bits();
    let k = if b >> 31 != 0 { !b } else { b | 0x8000_0000 };
    (k as u64) << 32 | pos as u64
}

/// Exact SAH for a small node (at most `SMALL` primitives): every split of the centroid order
/// along every axis is scored; applied by reordering. `None` when all centroids coincide.
#[inline(never)]
fn sorted_split(prims: &mut [PrimRef]) -> Option<Applied> {
    let n = prims.len();
    debug_assert!((2..=SMALL).contains(&n));
    // Step 1: per axis, the centroid order (insertion sort of ≤ SMALL keys).
    let mut keys = [[0u64; SMALL]; 3];
    for (i, p) in prims.iter().enumerate() {
        let c = p.centroid();
        for a in 0..3 {
            keys[a][i] = sort_key(c[a], i);
        }
    }
    let mut best: Option<(usize, usize, f64)> = None;
    let mut right_area = [0.0f64; SMALL];
    for (a, k) in keys.iter_mut().enumerate() {
        let k = &mut k[..n];
        for i in 1..n {
            let mut j = i;
            while j > 0 && k[j - 1] > k[j] {
                k.swap(j - 1, j);
                j -= 1;
            }
        }
        if k[0] >> 32 == k[n - 1] >> 32 {
            continue;
        }
        // Step 2: sweep: suffix areas, then prefix costs.
        let at = |i: usize| &prims[(k[i] & 0xFFFF_FFFF) as usize].b;
        let mut acc = Aabb::EMPTY;
        for i in (1..n).rev() {
            acc.grow(at(i));
            right_area[i] = acc.half_area();
        }
        let mut acc = Aabb::EMPTY;
        for i in 1..n {
            acc.grow(at(i - 1));
            let cost = i as f64 * acc.half_area() + (n - i) as f64 * right_area[i];
            if cost < best.map_or(f64::INFINITY, |b| b.2) {
                best = Some((a, i, cost));
            }
        }
    }
    // Step 3: reorder along the best axis.
    let (axis, mid, _) = best?;
    let mut tmp = [prims[0]; SMALL];
    for (i, &k) in keys[axis][..n].iter().enumerate() {
        tmp[i] = prims[(k & 0xFFFF_FFFF) as usize];
    }
    prims.copy_from_slice(&tmp[..n]);
    let (l, r) = (bounds_of(&prims[..mid]), bounds_of(&prims[mid..]));
    Some(Applied {
        mid,
        axis,
        boxes: [l.0, r.0],
        cboxes: [l.1, r.1],
    })
}

/// Object median along the widest centroid axis (for deep nodes and coincident centroids).
fn median_split(prims: &mut [PrimRef], cb: &Aabb) -> Applied {
    let ext = |a: usize| cb.hi[a] - cb.lo[a];
    let axis = (0..3).fold(0, |best, a| if ext(a) > ext(best) { a } else { best });
    let mid = prims.len() / 2;
    prims.select_nth_unstable_by(mid, |p, q| {
        p.centroid()[axis]
            .total_cmp(&q.centroid()[axis])
            .then(p.idx.cmp(&q.idx))
    });
    let (l, r) = (bounds_of(&prims[..mid]), bounds_of(&prims[mid..]));
    Applied {
        mid,
        axis,
        boxes: [l.0, r.0],
        cboxes: [l.1, r.1],
    }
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

/// Builds the binary subtree over `prims`, which occupy slots `offset..` of the final order.
fn build_rec(prims: &mut [PrimRef], offset: u32, cb: &Aabb, depth: u32) -> BuildNode {
    let n = prims.len();
    let leaf = BuildNode::Leaf {
        first: offset,
        count: n as u32,
    };
    // A leaf's triangles are tested four at once, so a leaf of up to four costs one test, as
    // little as any split of it (SAH with a leaf cost of C_isect·⌈n/4⌉).
    if n <= MAX_LEAF {
        return leaf;
    }

    // Step 1: choose and apply a split: exact SAH for small nodes, binned SAH for larger ones,
    // an object median deep down or when no plane separates the centroids.
    let split = if depth >= MEDIAN_DEPTH {
        None
    } else if n <= SMALL {
        sorted_split(prims)
    } else {
        binned_split(prims, cb)
    };
    let Applied {
        mid,
        axis,
        boxes,
        cboxes,
        ..
    } = match split {
        Some(s) => s,
        None => median_split(prims, cb),
    };
    debug_assert!(mid > 0 && mid < n);

    // Step 2: recurse, in parallel for large subtrees (results are combined in a fixed order).
    let (lp, rp) = prims.split_at_mut(mid);
    let roff = offset + mid as u32;
    let (l, r) = if n >= PAR_SPLIT {
        rayon::join(
            || build_rec(lp, offset, &cboxes[0], depth + 1),
            || build_rec(rp, roff, &cboxes[1], depth + 1),
        )
    } else {
        (
            build_rec(lp, offset, &cboxes[0], depth + 1),
            build_rec(rp, roff, &cboxes[1], depth + 1),
        )
    };
    BuildNode::Inner {
        axis: axis as u8,
        boxes,
        kids: Box::new([l, r]),
    }
}

/// One slot of a wide node while flattening.
#[derive(Clone, Copy)]
enum Slot<'a> {
    Unused,
    Leaf { first: u32, count: u32, b: Aabb },
    Inner { node: &'a BuildNode, b: Aabb },
}

impl<'a> Slot<'a> {
    fn of(node: &'a BuildNode, b: Aabb) -> Slot<'a> {
        match node {
            BuildNode::Leaf { count: 0, .. } => Slot::Unused,
            BuildNode::Leaf { first, count } => Slot::Leaf {
                first: *first,
                count: *count,
                b,
            },
            inner => Slot::Inner { node: inner, b },
        }
    }
}

/// Near-first visit, for direction octant `o`, of the binary subtree below `n` whose inner
/// nodes are those of `opened`: appends the indices in `slots` of its leaves (the slots).
fn visit_slots(n: &BuildNode, opened: &[*const BuildNode], slots: &[Planned], o: usize, out: &mut Vec<usize>) {
    match n {
        BuildNode::Inner { axis, kids, .. } if opened.contains(&(n as *const BuildNode)) => {
            let near = (o >> axis) & 1;
            visit_slots(&kids[near], opened, slots, o, out);
            visit_slots(&kids[1 - near], opened, slots, o, out);
        }
        _ => out.push(
            slots
                .iter()
                .position(|(m, ..)| std::ptr::eq(*m, n))
                .expect("every unopened node of the subtree is a slot"),
        ),
    }
}

/// The cost-optimal collapse of a binary subtree into slots of wide nodes (Ylitie, Karras &
/// Laine 2017), computed bottom-up by [`plan`].
enum Plan {
    /// A binary leaf: always one slot.
    Leaf,
    /// A binary inner node. `cost[i − 1]`: the least SAH cost of the subtree as at most `i`
    /// slots of a wide node; `choice[i − 1]`: how those slots are made, 0 for the subtree as
    /// one slot (a wide node of its own), else the number `j` ≥ 2 of slots it is spread over,
    /// `split[j − 2]` of them for the left child.
    Inner {
        cost: [f64; 8],
        choice: [u8; 8],
        split: [u8; 7],
        kids: Box<[Plan; 2]>,
    },
}

impl Plan {
    /// The least cost as at most `i` slots (1..=8).
    fn cost(&self, i: usize) -> f64 {
        match self {
            Plan::Leaf => 0.0,
            Plan::Inner { cost, .. } => cost[i - 1],
        }
    }
}

/// [`Plan`] of the binary subtree `node`, whose box has half area `area`.
///
/// The cost is the SAH cost of the wide nodes: the sum of their box areas, each proportional to
/// the chance that a ray visits it. A wide node costs its area plus the best distribution of its
/// two binary children over at most 8 slots; spreading a subtree over `j` slots costs the best
/// split of `j` between its two children (the dynamic program of Ylitie et al.). Leaves add
/// nothing to choose between: a binary leaf is a slot in any collapse (it cannot be merged with
/// another, since it already holds as many triangles as one leaf test takes), so every
/// collapse tests about the same leaves for a ray (but for quantization, and for where an any-hit
/// walk stops), and the wide nodes it visits make the difference.
fn plan(node: &BuildNode, area: f64) -> Plan {
    let BuildNode::Inner { boxes, kids, .. } = node else {
        return Plan::Leaf;
    };
    let (l, r) = (
        plan(&kids[0], boxes[0].half_area()),
        plan(&kids[1], boxes[1].half_area()),
    );
    // Spread over at most j slots, j = 2..=8: the best k for the left child.
    let mut dist = [0.0; 7];
    let mut split = [0u8; 7];
    for j in 2..=8 {
        let (mut best, mut bk) = (f64::INFINITY, 1);
        for k in 1..j {
            let c = l.cost(k) + r.cost(j - k);
            if c < best {
                (best, bk) = (c, k);
            }
        }
        dist[j - 2] = best;
        split[j - 2] = bk as u8;
    }
    let mut cost = [0.0; 8];
    let mut choice = [0u8; 8];
    cost[0] = area + dist[6];
    for i in 2..=8 {
        (cost[i - 1], choice[i - 1]) = if dist[i - 2] < cost[i - 2] {
            (dist[i - 2], i as u8)
        } else {
            (cost[i - 2], choice[i - 2])
        };
    }
    Plan::Inner {
        cost,
        choice,
        split,
        kids: Box::new([l, r]),
    }
}

/// A slot of a wide node while flattening: a binary node, its box and its plan.
type Planned<'a> = (&'a BuildNode, Aabb, &'a Plan);

/// The slots of the wide node made from the binary inner node `node` by its plan `p` (`node`
/// opened, its two children spread over at most eight slots), and the binary nodes opened.
fn wide_slots<'a>(node: &'a BuildNode, p: &'a Plan) -> (Vec<*const BuildNode>, Vec<Planned<'a>>) {
    let (BuildNode::Inner { boxes, kids, .. }, Plan::Inner { split, kids: pk, .. }) = (node, p) else {
        unreachable!("wide nodes are made of binary inner nodes only")
    };
    let mut opened: Vec<*const BuildNode> = vec![node];
    let mut slots = Vec::with_capacity(8);
    let k = split[6] as usize;
    collect_slots(&kids[0], boxes[0], &pk[0], k, &mut opened, &mut slots);
    collect_slots(&kids[1], boxes[1], &pk[1], 8 - k, &mut opened, &mut slots);
    (opened, slots)
}

/// Appends to `slots` the slots of the binary subtree `node` (box `b`, plan `p`) spread over at
/// most `i` slots by the plan, in binary left-to-right order, and to `opened` the binary nodes
/// opened on the way.
fn collect_slots<'a>(
    node: &'a BuildNode,
    b: Aabb,
    p: &'a Plan,
    i: usize,
    opened: &mut Vec<*const BuildNode>,
    slots: &mut Vec<Planned<'a>>,
) {
    match (node, p) {
        (
            BuildNode::Inner { boxes, kids, .. },
            Plan::Inner {
                choice,
                split,
                kids: pk,
                ..
            },
        ) if choice[i - 1] != 0 => {
            let j = choice[i - 1] as usize;
            let k = split[j - 2] as usize;
            opened.push(node);
            collect_slots(&kids[0], boxes[0], &pk[0], k, opened, slots);
            collect_slots(&kids[1], boxes[1], &pk[1], j - k, opened, slots);
        }
        _ => slots.push((node, b, p)),
    }
}

/// Appends the wide node made of up to eight descendants of the binary inner node `node`, then
/// its inner descendants, depth first (so its first inner slot is the next node); returns its
/// index. `leaves` collects the `(first, count)` of every leaf.
///
/// The slots are those of the cost-optimal collapse `p` (see [`plan`]): `node` opened, its
/// subtree spread over at most eight slots, in binary left-to-right order. `depth` is the wide
/// depth of this node (root 1); `max_depth` collects the largest (at most the binary depth:
/// every wide level goes down at least one binary level).
fn flatten(
    node: &BuildNode,
    p: &Plan,
    nodes: &mut Vec<Node>,
    leaves: &mut Vec<(u32, u32)>,
    depth: usize,
    max_depth: &mut usize,
) -> u32 {
    *max_depth = (*max_depth).max(depth);
    // Step 1: the slots: `node` opened, its children spread over at most 8 slots.
    let (opened, planned) = wide_slots(node, p);
    // Step 2: the near-first orders of the slots for octants 0..4 (unused slots last).
    let perm = std::array::from_fn(|o| {
        let mut seq = Vec::with_capacity(8);
        visit_slots(node, &opened, &planned, o, &mut seq);
        seq.extend(planned.len()..8);
        seq.iter().enumerate().map(|(p, &s)| (s as u32) << (3 * p)).sum::<u32>()
    });
    // Step 3: reserve this node, then flatten the inner slots in order.
    let idx = nodes.len();
    let mut out = Node {
        origin: [0.0; 3],
        exp: [0; 3],
        used: 0,
        q: [[[0; 8]; 3]; 2],
        child: [EMPTY; 8],
        perm,
        count: [0; 8],
        leaves: 0,
    };
    nodes.push(out);
    let mut boxes = [None; 8];
    for (s, &(n, b, sp)) in planned.iter().enumerate() {
        boxes[s] = match Slot::of(n, b) {
            Slot::Unused => continue,
            Slot::Leaf { first, count, b } => {
                out.child[s] = first;
                out.count[s] = count as u8;
                leaves.push((first, count));
                out.leaves |= 1 << s;
                Some(b)
            }
            Slot::Inner { node, b } => {
                out.child[s] = flatten(node, sp, nodes, leaves, depth + 1, max_depth);
                Some(b)
            }
        };
        out.used |= 1 << s;
    }
    // Step 4: quantize the slot boxes.
    quantize(&mut out, &boxes);
    nodes[idx] = out;
    idx as u32
}

/// Sets `origin`, `exp` and `q` of `node` so that every used slot's decoded box encloses its box.
fn quantize(node: &mut Node, boxes: &[Option<Aabb>; 8]) {
    let union = boxes.iter().flatten().fold(Aabb::EMPTY, |acc, b| acc.union(b));
    for a in 0..3 {
        // Step 1: the smallest quantum 2^e with 255·2^e ≥ the extent (all exact in f64).
        let origin = union.lo[a];
        let ext = union.hi[a] as f64 - origin as f64;
        let mut e: i32 = if ext > 0.0 {
            ((ext / 255.0).log2().ceil() as i32).clamp(-126, 127)
        } else {
            -126
        };
        while e > -126 && 255.0 * ((e - 1) as f64).exp2() >= ext {
            e -= 1;
        }
        while 255.0 * (e as f64).exp2() < ext {
            e += 1;
        }
        let scale = quantum((e + 127) as u8);
        node.origin[a] = origin;
        node.exp[a] = (e + 127) as u8;
        // Step 2: round each side outward, then step until the f32 decoding encloses it.
        // dequant(0) = origin ≤ lo and dequant(255) ≥ union.hi ≥ hi, so both loops end.
        for (s, b) in boxes.iter().enumerate() {
            let Some(b) = b else { continue };
            let step = scale as f64;
            let mut lo = ((b.lo[a] as f64 - origin as f64) / step).floor().clamp(0.0, 255.0) as u8;
            while dequant(origin, lo, scale) > b.lo[a] {
                lo -= 1;
            }
            let mut hi = ((b.hi[a] as f64 - origin as f64) / step).ceil().clamp(0.0, 255.0) as u8;
            while dequant(origin, hi, scale) < b.hi[a] {
                hi += 1;
            }
            node.q[0][a][s] = lo;
            node.q[1][a][s] = hi;
        }
    }
}

/// The triangles of `prims` (with their boxes), in leaf order, as groups of four for the flat
/// path. Unused lanes have an empty box and all-zero (degenerate) vertices.
fn flat_groups(triangles: &[[DVec3; 3]], tags: &[u32], prims: &[PrimRef]) -> Flat {
    let groups = prims
        .chunks(4)
        .map(|p| {
            let mut g = Tri4 {
                b: [[[f32::INFINITY; 4]; 3], [[f32::NEG_INFINITY; 4]; 3]],
                v: [[[0.0; 4]; 3]; 3],
                tag: [NO_TAG; 4],
                used: 0,
            };
            for (l, p) in p.iter().enumerate() {
                let t = &triangles[p.idx as usize];
                for a in 0..3 {
                    g.b[0][a][l] = p.b.lo[a];
                    g.b[1][a][l] = p.b.hi[a];
                    for vi in 0..3 {
                        g.v[vi][a][l] = t[vi][a];
                    }
                }
                g.tag[l] = tags[p.idx as usize];
                g.used |= 1 << l;
            }
            g
        })
        .collect();
    Flat { groups }
}

// ---------------------------------------------------------------------------------------------
// Traversal
// ---------------------------------------------------------------------------------------------

/// Per-ray constants for the slab test (f32) and the watertight triangle test (f64).
#[derive(Clone, Copy)]
struct Prepared {
    o: [f64; 3],
    d: [f64; 3],
    /// Per axis (each repeated 8 times, for the 8 slots): the origin rounded to f32 toward the
    /// side that makes the near distance smaller and the far distance larger, so that the
    /// rounding is conservative.
    o_near: [[f32; 8]; 3],
    o_far: [[f32; 8]; 3],
    /// 1/d in f32 (±∞ for a zero component), repeated 8 times.
    inv: [[f32; 8]; 3],
    /// Per axis: 1 when the direction is negative (the near plane is the box maximum).
    neg: [usize; 3],
    /// Bit `a` set when the direction is negative along axis `a`.
    neg_bits: u8,
    /// Woop et al.: kz is the dominant axis; (kx, ky) keep the winding.
    k: [usize; 3],
    sx: f64,
    sy: f64,
    t_min: f64,
    /// `t_max`, clamped to `f64::MAX` so that boxes at infinite distance are missed.
    t_max: f64,
    /// `t_min` rounded down and `t_max` rounded up to f32, for the slab test.
    /// (Repeated 8 times, and stored whole: loading a 16- or 32-byte splat from separately
    /// stored 4-byte fields would stall store-to-load forwarding.)
    t_min32: [f32; 8],
    t_max32: f32,
    t_max32x8: [f32; 8],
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
        let inv: [f32; 3] = std::array::from_fn(|a| (1.0 / d[a]) as f32);
        let neg: [usize; 3] = std::array::from_fn(|a| d[a].is_sign_negative() as usize);
        // Positive direction: near = (lo − o)/d wants o rounded up, far = (hi − o)/d down;
        // negative direction: the other way round.
        let (down, up) = round_out3(&o);
        Some(Prepared {
            o,
            d,
            o_near: std::array::from_fn(|a| [if neg[a] == 0 { up[a] } else { down[a] }; 8]),
            o_far: std::array::from_fn(|a| [if neg[a] == 0 { down[a] } else { up[a] }; 8]),
            inv: inv.map(|i| [i; 8]),
            neg,
            neg_bits: (neg[0] | neg[1] << 1 | neg[2] << 2) as u8,
            k: [kx, ky, kz],
            sx: d[kx] / d[kz],
            sy: d[ky] / d[kz],
            t_min,
            t_max,
            t_min32: [f32_down(t_min); 8],
            t_max32: f32_up(t_max),
            t_max32x8: [f32_up(t_max); 8],
        })
    }

    /// Slab test of the eight slots of `n` against [t_min, t_max] (f32): hit bits and entry
    /// distances. With `AVX` (only in the AVX2 builds) the eight slots go through one AVX
    /// register, else through two SSE halves; the operations are the same lane by lane.
    ///
    /// `(plane − o)·(1/d)` is NaN only when the origin lies exactly on a box plane parallel to
    /// the ray; since every box is padded, no triangle of the box touches such a plane, so
    /// whatever NaN makes of the test is harmless. (All versions below treat NaN alike: a NaN
    /// distance leaves the interval as it was.)
    #[inline(always)]
    fn slab8<const AVX: bool>(&self, n: &Node, t_max: &[f32; 8]) -> (u32, [f32; 8]) {
        #[cfg(target_arch = "x86_64")]
        {
            if AVX {
                // SAFETY: `AVX` is true only in the AVX2 builds, which run only on CPUs with
                // AVX2.
                return unsafe { self.slab8_avx2(n, t_max) };
            }
            let mut out = [0.0f32; 8];
            let mask = self.slab_half(n, t_max, 0, &mut out) | self.slab_half(n, t_max, 1, &mut out) << 4;
            (mask & n.used as u32, out)
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let mut tn = self.t_min32;
            let mut tf = *t_max;
            for a in 0..3 {
                let (origin, scale) = (n.origin[a], quantum(n.exp[a]));
                let near = &n.q[self.neg[a]][a];
                let far = &n.q[1 - self.neg[a]][a];
                for s in 0..8 {
                    let t0 = (dequant(origin, near[s], scale) - self.o_near[a][s]) * self.inv[a][s];
                    let t1 = (dequant(origin, far[s], scale) - self.o_far[a][s]) * self.inv[a][s];
                    tn[s] = if t0 > tn[s] { t0 } else { tn[s] };
                    tf[s] = if t1 < tf[s] { t1 } else { tf[s] };
                }
            }
            let mut mask = 0;
            for s in 0..8 {
                let tf = tf[s] + tf[s].abs() * ROBUST;
                mask |= ((tn[s] <= tf) as u32) << s;
            }
            (mask & n.used as u32, tn)
        }
    }

    /// Slots `4h..4h + 4` of [`Prepared::slab8`] in SSE: hit bits (not masked by `used`), entry
    /// distances into `out[4h..4h + 4]`.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn slab_half(&self, n: &Node, t_max: &[f32; 8], h: usize, out: &mut [f32; 8]) -> u32 {
        use std::arch::x86_64::*;
        // SAFETY: SSE and SSE2 are part of the x86_64 baseline; the loads read the first four
        // f32 of `[f32; 8]` arrays and the store writes four f32 at offset 4h ≤ 4 of one, all
        // through valid references.
        #[allow(unused_unsafe)]
        unsafe {
            let zero = _mm_setzero_si128();
            let widen = |q: &[u8; 8]| {
                let v = _mm_cvtsi32_si128(i32::from_le_bytes([q[4 * h], q[4 * h + 1], q[4 * h + 2], q[4 * h + 3]]));
                _mm_cvtepi32_ps(_mm_unpacklo_epi16(_mm_unpacklo_epi8(v, zero), zero))
            };
            let mut tn = _mm_loadu_ps(self.t_min32.as_ptr());
            let mut tf = _mm_loadu_ps(t_max.as_ptr());
            for a in 0..3 {
                let origin = _mm_set1_ps(n.origin[a]);
                let scale = _mm_set1_ps(quantum(n.exp[a]));
                let near = _mm_add_ps(origin, _mm_mul_ps(widen(&n.q[self.neg[a]][a]), scale));
                let far = _mm_add_ps(origin, _mm_mul_ps(widen(&n.q[1 - self.neg[a]][a]), scale));
                let inv = _mm_loadu_ps(self.inv[a].as_ptr());
                let t0 = _mm_mul_ps(_mm_sub_ps(near, _mm_loadu_ps(self.o_near[a].as_ptr())), inv);
                let t1 = _mm_mul_ps(_mm_sub_ps(far, _mm_loadu_ps(self.o_far[a].as_ptr())), inv);
                // maxps/minps return the second operand when either is NaN.
                tn = _mm_max_ps(t0, tn);
                tf = _mm_min_ps(t1, tf);
            }
            // Ize 2013: tf + |tf|·ROBUST.
            let abs = _mm_andnot_ps(_mm_set1_ps(-0.0), tf);
            let tf = _mm_add_ps(tf, _mm_mul_ps(abs, _mm_set1_ps(ROBUST)));
            _mm_storeu_ps(out.as_mut_ptr().add(4 * h), tn);
            _mm_movemask_ps(_mm_cmple_ps(tn, tf)) as u32
        }
    }

    /// [`Prepared::slab8`] in one AVX register (the same IEEE operations lane by lane).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    fn slab8_avx2(&self, n: &Node, t_max: &[f32; 8]) -> (u32, [f32; 8]) {
        use std::arch::x86_64::*;
        // SAFETY: the loads read `[f32; 8]` arrays and 8 bytes of `[u8; 8]` arrays, the store
        // writes one `[f32; 8]`, all through valid references.
        unsafe {
            let (q_near, q_far) = (&n.q[0], &n.q[1]);
            let mut tn = _mm256_loadu_ps(self.t_min32.as_ptr());
            let mut tf = _mm256_loadu_ps(t_max.as_ptr());
            for a in 0..3 {
                let (qn, qf) = if self.neg[a] == 0 {
                    (&q_near[a], &q_far[a])
                } else {
                    (&q_far[a], &q_near[a])
                };
                let qn = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(qn.as_ptr() as *const __m128i)));
                let qf = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(qf.as_ptr() as *const __m128i)));
                let origin = _mm256_set1_ps(n.origin[a]);
                let scale = _mm256_set1_ps(quantum(n.exp[a]));
                let near = _mm256_add_ps(origin, _mm256_mul_ps(qn, scale));
                let far = _mm256_add_ps(origin, _mm256_mul_ps(qf, scale));
                let inv = _mm256_loadu_ps(self.inv[a].as_ptr());
                let t0 = _mm256_mul_ps(_mm256_sub_ps(near, _mm256_loadu_ps(self.o_near[a].as_ptr())), inv);
                let t1 = _mm256_mul_ps(_mm256_sub_ps(far, _mm256_loadu_ps(self.o_far[a].as_ptr())), inv);
                // vmaxps/vminps return the second operand when either is NaN.
                tn = _mm256_max_ps(t0, tn);
                tf = _mm256_min_ps(t1, tf);
            }
            let abs = _mm256_andnot_ps(_mm256_set1_ps(-0.0), tf);
            let tf = _mm256_add_ps(tf, _mm256_mul_ps(abs, _mm256_set1_ps(ROBUST)));
            let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(tn, tf)) as u32;
            let mut out = [0.0f32; 8];
            _mm256_storeu_ps(out.as_mut_ptr(), tn);
            (mask & n.used as u32, out)
        }
    }

    /// The near-to-far visiting order of the slots of `n` for this ray's direction signs.
    #[inline(always)]
    fn order(&self, n: &Node) -> [usize; 8] {
        let o = self.neg_bits as usize;
        let (perm, flip) = if o < 4 { (n.perm[o], 0) } else { (n.perm[7 - o], 7) };
        std::array::from_fn(|p| ((perm >> (3 * (p ^ flip))) & 7) as usize)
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

    /// Slab test of four f32 boxes against [t_min, t_max] (the arithmetic of
    /// [`Prepared::slab4`] on unquantized boxes): one bit per hit box (empty boxes are missed).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn slab_boxes(&self, b: &Boxes4, t_max: &[f32; 8]) -> u32 {
        use std::arch::x86_64::*;
        // SAFETY: SSE is part of the x86_64 baseline; the loads read `[f32; 4]` arrays through
        // valid references.
        #[allow(unused_unsafe)]
        unsafe {
            let mut tn = _mm_loadu_ps(self.t_min32.as_ptr());
            let mut tf = _mm_loadu_ps(t_max.as_ptr());
            for a in 0..3 {
                let near = _mm_loadu_ps(b[self.neg[a]][a].as_ptr());
                let far = _mm_loadu_ps(b[1 - self.neg[a]][a].as_ptr());
                let inv = _mm_loadu_ps(self.inv[a].as_ptr());
                let t0 = _mm_mul_ps(_mm_sub_ps(near, _mm_loadu_ps(self.o_near[a].as_ptr())), inv);
                let t1 = _mm_mul_ps(_mm_sub_ps(far, _mm_loadu_ps(self.o_far[a].as_ptr())), inv);
                tn = _mm_max_ps(t0, tn);
                tf = _mm_min_ps(t1, tf);
            }
            let abs = _mm_andnot_ps(_mm_set1_ps(-0.0), tf);
            let tf = _mm_add_ps(tf, _mm_mul_ps(abs, _mm_set1_ps(ROBUST)));
            _mm_movemask_ps(_mm_cmple_ps(tn, tf)) as u32
        }
    }

    /// Portable version of the x86_64 box test above (same arithmetic, same results).
    #[cfg(not(target_arch = "x86_64"))]
    #[inline(always)]
    fn slab_boxes(&self, b: &Boxes4, t_max: &[f32; 8]) -> u32 {
        let mut tn = [self.t_min32[0]; 4];
        let mut tf = [t_max[0]; 4];
        for a in 0..3 {
            let (near, far) = (&b[self.neg[a]][a], &b[1 - self.neg[a]][a]);
            for l in 0..4 {
                let t0 = (near[l] - self.o_near[a][l]) * self.inv[a][l];
                let t1 = (far[l] - self.o_far[a][l]) * self.inv[a][l];
                tn[l] = if t0 > tn[l] { t0 } else { tn[l] };
                tf[l] = if t1 < tf[l] { t1 } else { tf[l] };
            }
        }
        let mut mask = 0;
        for l in 0..4 {
            let tf = tf[l] + tf[l].abs() * ROBUST;
            mask |= ((tn[l] <= tf) as u32) << l;
        }
        mask
    }

    /// [`Prepared::triangle`]'s accept/reject decision for the four triangles of `g` at once:
    /// their vertices are laid out as those of a leaf of four, so this is
    /// [`Prepared::triangles_leaf`] (one bit per accepted lane; unused lanes are degenerate and
    /// never accepted).
    #[inline(always)]
    fn triangles4(&self, g: &Tri4, t_max: f64) -> u32 {
        self.triangles_leaf(g.v.as_flattened().as_flattened(), 4, t_max)
    }

    /// [`Prepared::triangle`]'s accept/reject decision for the `count` triangles (1..=4) of a
    /// leaf, `v` its vertices (the leaf's part of `Bvh::verts` and at least one more value),
    /// two SSE2 lanes at a time (the scalar test's IEEE operations in the same order, so the
    /// same answers): one bit per accepted triangle. Lanes past `count` load neighbouring
    /// values and are masked off.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn triangles_leaf(&self, v: &[f64], count: u32, t_max: f64) -> u32 {
        use std::arch::x86_64::*;
        let [kx, ky, kz] = self.k;
        let k = count as usize;
        assert!(v.len() >= 8 * k + if k >= 3 { 4 } else { 2 });
        // SAFETY: SSE2 is part of the x86_64 baseline; the loads read two f64 at offsets up
        // to 8k + 2·h + 1 (h = 1 only for k ≥ 3), within `v` (checked above).
        #[allow(unused_unsafe)]
        unsafe {
            let (ox, oy, oz) = (
                _mm_set1_pd(self.o[kx]),
                _mm_set1_pd(self.o[ky]),
                _mm_set1_pd(self.o[kz]),
            );
            let (sx, sy) = (_mm_set1_pd(self.sx), _mm_set1_pd(self.sy));
            let zero = _mm_setzero_pd();
            // Step 1: per block, the sheared vertices and the edge functions.
            let base = v.as_ptr();
            let block = |h: usize| {
                let p = |vi: usize| {
                    let ld = |a: usize| _mm_loadu_pd(base.add((3 * vi + a) * k + 2 * h));
                    let z = _mm_sub_pd(ld(kz), oz);
                    let x = _mm_sub_pd(_mm_sub_pd(ld(kx), ox), _mm_mul_pd(sx, z));
                    let y = _mm_sub_pd(_mm_sub_pd(ld(ky), oy), _mm_mul_pd(sy, z));
                    (x, y, z)
                };
                let (ax, ay, az) = p(0);
                let (bx, by, bz) = p(1);
                let (cx, cy, cz) = p(2);
                let e0 = _mm_sub_pd(_mm_mul_pd(cx, by), _mm_mul_pd(cy, bx));
                let e1 = _mm_sub_pd(_mm_mul_pd(ax, cy), _mm_mul_pd(ay, cx));
                let e2 = _mm_sub_pd(_mm_mul_pd(bx, ay), _mm_mul_pd(by, ax));
                let neg = _mm_or_pd(
                    _mm_or_pd(_mm_cmplt_pd(e0, zero), _mm_cmplt_pd(e1, zero)),
                    _mm_cmplt_pd(e2, zero),
                );
                let pos = _mm_or_pd(
                    _mm_or_pd(_mm_cmpgt_pd(e0, zero), _mm_cmpgt_pd(e1, zero)),
                    _mm_cmpgt_pd(e2, zero),
                );
                ([e0, e1, e2], [az, bz, cz], _mm_and_pd(neg, pos))
            };
            // Step 2: the determinant and the distance, only when a lane passed the edges.
            let finish = |[e0, e1, e2]: [__m128d; 3], [az, bz, cz]: [__m128d; 3], out: __m128d| {
                let dz = _mm_set1_pd(self.d[kz]);
                let (tmin, tmax) = (_mm_set1_pd(self.t_min), _mm_set1_pd(t_max));
                let det = _mm_add_pd(_mm_add_pd(e0, e1), e2);
                let num = _mm_add_pd(_mm_add_pd(_mm_mul_pd(e0, az), _mm_mul_pd(e1, bz)), _mm_mul_pd(e2, cz));
                let t = _mm_div_pd(num, _mm_mul_pd(det, dz));
                let inside = _mm_and_pd(_mm_cmpgt_pd(t, tmin), _mm_cmplt_pd(t, tmax));
                let reject = _mm_or_pd(out, _mm_cmpeq_pd(det, zero));
                _mm_movemask_pd(_mm_andnot_pd(reject, inside)) as u32
            };
            let valid = (1u32 << count) - 1;
            let (e_lo, z_lo, out_lo) = block(0);
            if k <= 2 {
                if (_mm_movemask_pd(out_lo) as u32 | !valid) & 3 == 3 {
                    return 0;
                }
                return finish(e_lo, z_lo, out_lo) & valid;
            }
            let (e_hi, z_hi, out_hi) = block(1);
            let out = _mm_movemask_pd(out_lo) as u32 | (_mm_movemask_pd(out_hi) as u32) << 2;
            if (out | !valid) & 0xF == 0xF {
                return 0;
            }
            (finish(e_lo, z_lo, out_lo) | finish(e_hi, z_hi, out_hi) << 2) & valid
        }
    }

    /// [`Prepared::triangles_leaf`] for a leaf of 3 or 4 triangles, four lanes at once in AVX
    /// registers: the same IEEE operations lane by lane, so the same answers.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    fn triangles_leaf4_avx2(&self, v: &[f64], count: u32, t_max: f64) -> u32 {
        use std::arch::x86_64::*;
        let [kx, ky, kz] = self.k;
        let k = count as usize;
        assert!((3..=4).contains(&k) && v.len() >= 8 * k + 4);
        // SAFETY: the loads read four f64 at offsets up to 8k + 3, within `v` (checked above).
        unsafe {
            let (ox, oy, oz) = (
                _mm256_set1_pd(self.o[kx]),
                _mm256_set1_pd(self.o[ky]),
                _mm256_set1_pd(self.o[kz]),
            );
            let (sx, sy) = (_mm256_set1_pd(self.sx), _mm256_set1_pd(self.sy));
            let zero = _mm256_setzero_pd();
            let base = v.as_ptr();
            let ld = |vi: usize, a: usize| _mm256_loadu_pd(base.add((3 * vi + a) * k));
            let p = |vi: usize| {
                let z = _mm256_sub_pd(ld(vi, kz), oz);
                let x = _mm256_sub_pd(_mm256_sub_pd(ld(vi, kx), ox), _mm256_mul_pd(sx, z));
                let y = _mm256_sub_pd(_mm256_sub_pd(ld(vi, ky), oy), _mm256_mul_pd(sy, z));
                (x, y, z)
            };
            let (ax, ay, az) = p(0);
            let (bx, by, bz) = p(1);
            let (cx, cy, cz) = p(2);
            let e0 = _mm256_sub_pd(_mm256_mul_pd(cx, by), _mm256_mul_pd(cy, bx));
            let e1 = _mm256_sub_pd(_mm256_mul_pd(ax, cy), _mm256_mul_pd(ay, cx));
            let e2 = _mm256_sub_pd(_mm256_mul_pd(bx, ay), _mm256_mul_pd(by, ax));
            let lt = |e| _mm256_cmp_pd::<_CMP_LT_OQ>(e, zero);
            let gt = |e| _mm256_cmp_pd::<_CMP_GT_OQ>(e, zero);
            let neg = _mm256_or_pd(_mm256_or_pd(lt(e0), lt(e1)), lt(e2));
            let pos = _mm256_or_pd(_mm256_or_pd(gt(e0), gt(e1)), gt(e2));
            let out = _mm256_and_pd(neg, pos);
            let valid = (1u32 << count) - 1;
            if (_mm256_movemask_pd(out) as u32 | !valid) & 0xF == 0xF {
                return 0;
            }
            let det = _mm256_add_pd(_mm256_add_pd(e0, e1), e2);
            let num = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(e0, az), _mm256_mul_pd(e1, bz)),
                _mm256_mul_pd(e2, cz),
            );
            let t = _mm256_div_pd(num, _mm256_mul_pd(det, _mm256_set1_pd(self.d[kz])));
            let inside = _mm256_and_pd(
                _mm256_cmp_pd::<_CMP_GT_OQ>(t, _mm256_set1_pd(self.t_min)),
                _mm256_cmp_pd::<_CMP_LT_OQ>(t, _mm256_set1_pd(t_max)),
            );
            let reject = _mm256_or_pd(out, _mm256_cmp_pd::<_CMP_EQ_OQ>(det, zero));
            _mm256_movemask_pd(_mm256_andnot_pd(reject, inside)) as u32 & valid
        }
    }

    /// Portable version of the x86_64 test above: [`Prepared::triangle`] lane by lane.
    #[cfg(not(target_arch = "x86_64"))]
    #[inline(always)]
    fn triangles_leaf(&self, v: &[f64], count: u32, t_max: f64) -> u32 {
        let k = count as usize;
        let mut mask = 0;
        for l in 0..k {
            let tri = std::array::from_fn(|vi| std::array::from_fn(|a| v[(3 * vi + a) * k + l]));
            mask |= (self.triangle(&tri, t_max).is_some() as u32) << l;
        }
        mask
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
        assert!(
            triangles.len() <= LEAF_FIRST as usize,
            "Bvh::build supports fewer than 2^29 triangles"
        );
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
        let pad = DVec3::splat(max_abs * PAD_REL);

        // Step 2: primitive references with outward-rounded, padded f32 boxes.
        let mut prims: Vec<PrimRef> = (0..n)
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&i| valid[i])
            .map(|i| PrimRef::of(&triangles[i], i, pad))
            .collect();

        // Step 3: build the binary tree and flatten it into wide nodes, depth first.
        let mut nodes = Vec::new();
        let mut leaves = Vec::new();
        if !prims.is_empty() {
            let (bounds, cb) = bounds_of(&prims);
            let root = build_rec(&mut prims, 0, &cb, 0);
            // A root leaf hangs under a node whose other child is empty (an unused slot).
            let root = match root {
                leaf @ BuildNode::Leaf { .. } => {
                    let empty = BuildNode::Leaf { first: 0, count: 0 };
                    BuildNode::Inner {
                        axis: 0,
                        boxes: [bounds, Aabb::EMPTY],
                        kids: Box::new([leaf, empty]),
                    }
                }
                inner => inner,
            };
            nodes.reserve(prims.len() / 3 + 1);
            advise_huge_pages(&nodes);
            leaves.reserve(prims.len() / 2 + 1);
            // The traversal stacks take 7 entries per wide level and 8 at the last.
            let mut depth = 0;
            let root_plan = plan(&root, bounds.half_area());
            flatten(&root, &root_plan, &mut nodes, &mut leaves, 1, &mut depth);
            assert!(7 * depth + 8 <= STACK_SIZE);
        }

        // Step 4: the triangles in leaf order, leaf by leaf as structures of arrays; tags,
        // input indices and the input → position map.
        let nv = prims.len();
        let mut verts = vec![0.0f64; 9 * nv + VERTS_PAD];
        advise_huge_pages(&verts);
        let mut leaf_of = vec![0u8; nv];
        {
            leaves.sort_unstable();
            let mut jobs = Vec::with_capacity(leaves.len());
            let (mut v_rest, mut k_rest) = (&mut verts[..9 * nv], &mut leaf_of[..]);
            for &(first, count) in &leaves {
                let (v, vr) = v_rest.split_at_mut(9 * count as usize);
                let (k, kr) = k_rest.split_at_mut(count as usize);
                (v_rest, k_rest) = (vr, kr);
                jobs.push((first as usize, count as usize, v, k));
            }
            jobs.par_iter_mut().with_min_len(1024).for_each(|(first, count, v, k)| {
                for l in 0..*count {
                    let tri = &triangles[prims[*first + l].idx as usize];
                    for vi in 0..3 {
                        for a in 0..3 {
                            v[(3 * vi + a) * *count + l] = tri[vi][a];
                        }
                    }
                    k[l] = (l << 4 | *count) as u8;
                }
            });
        }
        let lane_prim: Vec<u32> = prims.iter().map(|p| p.idx).collect();
        let lane_tag: Vec<u32> = prims.iter().map(|p| tags[p.idx as usize]).collect();
        let mut slot_of = vec![EMPTY; n];
        for (s, p) in prims.iter().enumerate() {
            slot_of[p.idx as usize] = s as u32;
        }

        // Step 5: for small scenes, the same triangles and boxes four at a time.
        let flat = if prims.len() <= FLAT_MAX {
            flat_groups(triangles, tags, &prims)
        } else {
            Flat::default()
        };
        Bvh {
            nodes,
            verts,
            leaf_of,
            lane_tag,
            lane_prim,
            valid: prims.len(),
            tags: tags.to_vec(),
            slot_of,
            flat,
        }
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
        self.valid
    }

    /// Number of nodes (each holds the quantized boxes of up to four children).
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
        (s != EMPTY).then(|| self.lane_tri(s).map(DVec3::from_array))
    }

    /// Conservative box around all valid triangles (`None` when there are none).
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let n = self.nodes.first()?;
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for s in (0..8).filter(|s| n.used & (1 << s) != 0) {
            for a in 0..3 {
                let scale = quantum(n.exp[a]);
                lo[a] = lo[a].min(dequant(n.origin[a], n.q[0][a][s], scale) as f64);
                hi[a] = hi[a].max(dequant(n.origin[a], n.q[1][a][s], scale) as f64);
            }
        }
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
        rays.par_chunks(STREAM_CHUNK)
            .zip(out.par_chunks_mut(STREAM_CHUNK))
            .for_each(|(r, o)| self.occluded_stream_dispatch(r, o));
    }

    /// Whether some triangle whose tag is not in `ignore` may lie in a region, as two
    /// conservative tests tell: `may_box(min, max)` whether a subtree's box may meet it (false
    /// only when no point of the box is in the region) and `may_tri(vertices)` whether a
    /// triangle may. Returns at the first triangle `may_tri` accepts.
    pub fn any_in_region(
        &self,
        ignore: &[u32],
        may_box: impl Fn(DVec3, DVec3) -> bool,
        may_tri: impl Fn(&[DVec3; 3]) -> bool,
    ) -> bool {
        self.walk_region(ignore, may_box, |_, v| may_tri(v))
    }

    /// The triangles of [`Bvh::any_in_region`], as handles for [`Bvh::occluded_among`], into
    /// `out` (cleared first): true when there are at most `max`; false, with `out` holding
    /// `max + 1` of them, when there are more.
    pub fn region_triangles(
        &self,
        ignore: &[u32],
        may_box: impl Fn(DVec3, DVec3) -> bool,
        may_tri: impl Fn(&[DVec3; 3]) -> bool,
        max: usize,
        out: &mut Vec<u32>,
    ) -> bool {
        out.clear();
        !self.walk_region(ignore, may_box, |lane, v| {
            if may_tri(v) {
                out.push(lane);
            }
            out.len() > max
        })
    }

    /// The triangles of `among` (handles from [`Bvh::region_triangles`]) that `may_tri` accepts,
    /// into `out` (cleared first), in order: for a region within the one `among` was found for,
    /// every triangle that may meet it, without walking the tree again.
    pub fn region_triangles_among(&self, among: &[u32], may_tri: impl Fn(&[DVec3; 3]) -> bool, out: &mut Vec<u32>) {
        out.clear();
        for &lane in among {
            let t = self.lane_tri(lane);
            let v = t.map(|p| DVec3::new(p[0], p[1], p[2]));
            if may_tri(&v) {
                out.push(lane);
            }
        }
    }

    /// Whether the segment t in (t_min, t_max) hits one of the triangles `among` (handles from
    /// [`Bvh::region_triangles`]), by the test of [`Bvh::occluded`]: the same answer as
    /// `occluded` whenever `among` holds every triangle the segment may hit.
    pub fn occluded_among(&self, among: &[u32], origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> bool {
        match Prepared::new(origin, dir, t_min, t_max) {
            Some(ray) => among
                .iter()
                .any(|&lane| ray.triangle(&self.lane_tri(lane), ray.t_max).is_some()),
            None => false,
        }
    }

    /// Walks the subtrees whose boxes `may_box` accepts and calls `visit(handle, vertices)` for
    /// each of their triangles not tagged in `ignore`, until it returns true (then true).
    fn walk_region(
        &self,
        ignore: &[u32],
        may_box: impl Fn(DVec3, DVec3) -> bool,
        mut visit: impl FnMut(u32, &[DVec3; 3]) -> bool,
    ) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let mut stack = Stack::<u32, STACK_SIZE>::new();
        let mut ni = 0u32;
        loop {
            let n = &self.nodes[ni as usize];
            let scale = n.exp.map(quantum);
            for s in 0..8 {
                if n.used & (1 << s) == 0 {
                    continue;
                }
                let side = |k: usize, a: usize| dequant(n.origin[a], n.q[k][a][s], scale[a]) as f64;
                let lo = DVec3::new(side(0, 0), side(0, 1), side(0, 2));
                let hi = DVec3::new(side(1, 0), side(1, 1), side(1, 2));
                if !may_box(lo, hi) {
                    continue;
                }
                if n.leaves & (1 << s) != 0 {
                    let (first, k) = (n.child[s] as usize, n.count[s] as usize);
                    let verts = &self.verts[9 * first..9 * (first + k)];
                    for l in 0..k {
                        if ignore.contains(&self.lane_tag[first + l]) {
                            continue;
                        }
                        let v: [DVec3; 3] = std::array::from_fn(|vi| {
                            DVec3::new(
                                verts[3 * vi * k + l],
                                verts[(3 * vi + 1) * k + l],
                                verts[(3 * vi + 2) * k + l],
                            )
                        });
                        if visit((first + l) as u32, &v) {
                            return true;
                        }
                    }
                } else {
                    stack.push(n.child[s]);
                }
            }
            match stack.pop() {
                Some(c) => ni = c,
                None => return false,
            }
        }
    }

    /// [`Bvh::closest_hit`] for each ray, in parallel on the current rayon pool
    /// (`out.len() == rays.len()`, else panics).
    pub fn closest_hit_batch(&self, rays: &[Ray], out: &mut [Option<Hit>]) {
        assert_eq!(rays.len(), out.len(), "closest_hit_batch needs one output per ray");
        rays.par_iter()
            .zip(out.par_iter_mut())
            .with_min_len(256)
            .for_each(|(r, o)| {
                *o = self.closest_hit(r.origin, r.dir, r.t_min, r.t_max, r.ignored());
            });
    }

    /// Prefetches node `i` (both its cache lines).
    #[inline(always)]
    fn prefetch_node(&self, i: u32) {
        let p = self.nodes.as_ptr().wrapping_add(i as usize) as *const u8;
        prefetch(p);
        prefetch(p.wrapping_add(64));
    }

    /// Prefetches the vertices of a leaf (every line of them, up to 5 for 288 bytes).
    #[inline(always)]
    fn prefetch_leaf(&self, first: u32, count: u8) {
        let p = self.verts.as_ptr().wrapping_add(9 * first as usize) as *const u8;
        let last = 72 * count as usize - 1;
        prefetch(p);
        prefetch(p.wrapping_add(64.min(last)));
        prefetch(p.wrapping_add(128.min(last)));
        prefetch(p.wrapping_add(192.min(last)));
        prefetch(p.wrapping_add(last));
    }

    /// The vertices of the triangle at position `lane` in leaf order.
    #[inline(always)]
    fn lane_tri(&self, lane: u32) -> [[f64; 3]; 3] {
        let code = self.leaf_of[lane as usize] as usize;
        let (l, k) = (code >> 4, code & 0xF);
        let first = lane as usize - l;
        let v = &self.verts[9 * first..9 * (first + k)];
        std::array::from_fn(|vi| std::array::from_fn(|a| v[(3 * vi + a) * k + l]))
    }

    fn closest_prepared(&self, ray: &Prepared, ignore: &[u32]) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut stack = Stack::<(u32, f32), STACK_SIZE>::new();
        let mut best_t = ray.t_max;
        let mut best_t32 = ray.t_max32;
        let mut best: Option<(u32, f64, f64)> = None;
        let mut ni = 0u32;
        loop {
            let node = &self.nodes[ni as usize];
            let (mask, tn) = ray.slab8::<false>(node, &[best_t32; 8]);
            if mask != 0 {
                let order = &ray.order(node);
                // Step 1: intersect the hit leaves at once, near first (prefetching them all).
                let leaf_hits = mask & node.leaves as u32;
                if leaf_hits != 0 {
                    for &s in order {
                        if leaf_hits & (1 << s) != 0 {
                            self.prefetch_leaf(node.child[s], node.count[s]);
                        }
                    }
                    for &s in order {
                        if leaf_hits & (1 << s) == 0 {
                            continue;
                        }
                        let (first, k) = (node.child[s], node.count[s] as usize);
                        let verts = &self.verts[9 * first as usize..9 * (first as usize + k)];
                        for l in 0..k {
                            let lane = first + l as u32;
                            if ignore.contains(&self.lane_tag[lane as usize]) {
                                continue;
                            }
                            let tri = std::array::from_fn(|vi| std::array::from_fn(|a| verts[(3 * vi + a) * k + l]));
                            if let Some((t, u, v)) = ray.triangle(&tri, best_t) {
                                best_t = t;
                                best_t32 = f32_up(t);
                                best = Some((lane, u, v));
                            }
                        }
                    }
                }
                // Step 2: push the hit inner slots that may still hold a closer hit, far first
                // (branch-free, as in the stream).
                let inner_hits = mask & !(node.leaves as u32);
                if inner_hits != 0 {
                    for &s in order.iter().rev() {
                        let bit = ((inner_hits >> s) & 1) & (tn[s] <= best_t32) as u32;
                        let c = node.child[s];
                        self.prefetch_node(if bit != 0 { c } else { ni });
                        stack.offer((c, tn[s]), bit != 0);
                    }
                }
            }
            // Step 3: pop the nearest pending node that can still hold a closer hit.
            loop {
                match stack.pop() {
                    None => return best.map(|(slot, u, v)| self.make_hit(slot, best_t, u, v, ray)),
                    Some((c, t)) if t <= best_t32 => {
                        ni = c;
                        break;
                    }
                    Some(_) => {}
                }
            }
        }
    }

    fn make_hit(&self, lane: u32, t: f64, u: f64, v: f64, ray: &Prepared) -> Hit {
        let [a, b, c] = self.lane_tri(lane).map(DVec3::from_array);
        let front = DVec3::from_array(ray.d).dot((b - a).cross(c - a)) < 0.0;
        Hit {
            t,
            prim: self.lane_prim[lane as usize],
            u,
            v,
            front,
        }
    }

    fn occluded_prepared(&self, ray: &Prepared, ignore: &[u32]) -> bool {
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the CPU supports AVX2 (checked at run time).
            return unsafe { self.occluded_any_avx2(ray, ignore) };
        }
        self.occluded_any::<false>(ray, ignore)
    }

    /// The flat path for small scenes, the tree walk for the others.
    #[inline(always)]
    fn occluded_any<const AVX: bool>(&self, ray: &Prepared, ignore: &[u32]) -> bool {
        if self.flat.groups.is_empty() {
            self.occluded_tree::<AVX>(ray, ignore)
        } else {
            self.occluded_flat(ray, ignore)
        }
    }

    /// Any-hit for small scenes: every group's boxes, then the group's triangles where a box is
    /// hit. Same answers as the tree (the same boxes, the same triangle test).
    #[inline(always)]
    fn occluded_flat(&self, ray: &Prepared, ignore: &[u32]) -> bool {
        // Step 1: all the triangle boxes, branch-free (at most 16 groups: 4 bits each).
        let mut boxes = 0u64;
        for (i, g) in self.flat.groups.iter().enumerate() {
            boxes |= ((ray.slab_boxes(&g.b, &ray.t_max32x8) & g.used) as u64) << (4 * i);
        }
        // Step 2: the triangles of the groups with a box hit.
        while boxes != 0 {
            let i = boxes.trailing_zeros() as usize / 4;
            let g = &self.flat.groups[i];
            let mut hit = (boxes >> (4 * i)) as u32 & 0xF & ray.triangles4(g, ray.t_max);
            boxes &= !(0xF << (4 * i));
            if hit != 0 && !ignore.is_empty() {
                for l in 0..4 {
                    if ignore.contains(&g.tag[l]) {
                        hit &= !(1 << l);
                    }
                }
            }
            if hit != 0 {
                return true;
            }
        }
        false
    }

    /// [`Bvh::occluded_any`] compiled for AVX2 (the same IEEE operations, so the same answers;
    /// only the instruction encoding and register allocation differ).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn occluded_any_avx2(&self, ray: &Prepared, ignore: &[u32]) -> bool {
        self.occluded_any::<true>(ray, ignore)
    }

    /// [`Bvh::occluded_stream`] compiled for AVX2 where the CPU has it.
    fn occluded_stream_dispatch(&self, rays: &[Ray], out: &mut [bool]) {
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the CPU supports AVX2 (checked at run time).
            return unsafe { self.occluded_stream_avx2(rays, out) };
        }
        self.occluded_stream::<false>(rays, out)
    }

    /// [`Bvh::occluded_stream`] compiled for AVX2 (same operations, same answers).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn occluded_stream_avx2(&self, rays: &[Ray], out: &mut [bool]) {
        self.occluded_stream::<true>(rays, out)
    }

    /// Whether the leaf of `count` triangles from block `first` on holds an accepted triangle
    /// not ignored.
    #[inline(always)]
    fn leaf_occluded<const AVX: bool>(&self, ray: &Prepared, first: u32, count: u32, ignore: &[u32]) -> bool {
        let v = &self.verts[9 * first as usize..];
        #[cfg(target_arch = "x86_64")]
        let mut hit = if AVX && count > 2 {
            // SAFETY: `AVX` is true only in the AVX2 builds, which run only on CPUs with AVX2.
            unsafe { ray.triangles_leaf4_avx2(v, count, ray.t_max) }
        } else {
            ray.triangles_leaf(v, count, ray.t_max)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let mut hit = ray.triangles_leaf(v, count, ray.t_max);
        if hit != 0 && !ignore.is_empty() {
            let tags = &self.lane_tag[first as usize..];
            for l in 0..count as usize {
                if ignore.contains(&tags[l]) {
                    hit &= !(1 << l);
                }
            }
        }
        hit != 0
    }

    #[inline(always)]
    fn occluded_tree<const AVX: bool>(&self, ray: &Prepared, ignore: &[u32]) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let mut stack = Stack::<u32, STACK_SIZE>::new();
        let mut ni = 0u32;
        loop {
            let node = &self.nodes[ni as usize];
            let (mask, _) = ray.slab8::<AVX>(node, &ray.t_max32x8);
            if mask != 0 {
                let order = &ray.order(node);
                // Step 1: any accepted triangle in a hit leaf ends the query.
                let leaf_hits = mask & node.leaves as u32;
                if leaf_hits != 0 {
                    for &s in order {
                        if leaf_hits & (1 << s) != 0 {
                            self.prefetch_leaf(node.child[s], node.count[s]);
                        }
                    }
                    for &s in order {
                        if leaf_hits & (1 << s) == 0 {
                            continue;
                        }
                        if self.leaf_occluded::<AVX>(ray, node.child[s], node.count[s] as u32, ignore) {
                            return true;
                        }
                    }
                }
                // Step 2: push the hit inner slots, far first (branch-free).
                let inner_hits = mask & !(node.leaves as u32);
                if inner_hits != 0 {
                    for &s in order.iter().rev() {
                        let bit = (inner_hits >> s) & 1;
                        let c = node.child[s];
                        self.prefetch_node(if bit != 0 { c } else { ni });
                        stack.offer(c, bit != 0);
                    }
                }
            }
            // Step 3: pop.
            match stack.pop() {
                Some(c) => ni = c,
                None => return false,
            }
        }
    }
    /// Any-hit queries for `rays`, traced [`LANES`] at a time in round-robin on this thread.
    ///
    /// A single ray's traversal is a chain of dependent cache misses on a large scene. Here each
    /// lane does one step (one node or one leaf) per turn and prefetches what it pushes, so the
    /// misses of different rays overlap; leaves are pushed as stack items too, so that their
    /// triangles are prefetched a turn before they are tested. Results are those of
    /// [`Bvh::occluded`], ray by ray.
    #[inline(always)]
    fn occluded_stream<const AVX: bool>(&self, rays: &[Ray], out: &mut [bool]) {
        if self.nodes.is_empty() {
            out.fill(false);
            return;
        }
        if !self.flat.groups.is_empty() {
            // Small scenes live in L1: there are no cache misses to overlap.
            for (r, o) in rays.iter().zip(out.iter_mut()) {
                *o = match Prepared::new(r.origin, r.dir, r.t_min, r.t_max) {
                    Some(p) => self.occluded_flat(&p, r.ignored()),
                    None => false,
                };
            }
            return;
        }
        let Some(dummy) = Prepared::new(DVec3::ZERO, DVec3::X, 0.0, 1.0) else {
            unreachable!()
        };
        let mut lanes: [Lane; LANES] = std::array::from_fn(|_| Lane {
            ray: dummy,
            ignore: [NO_TAG; 2],
            n_ignore: 0,
            index: 0,
            item: 0,
            sp: 0,
            active: false,
            stack: [0; STACK_SIZE],
        });
        let mut next = 0;
        let mut active = 0;
        for lane in lanes.iter_mut() {
            active += Self::start_lane(lane, rays, out, &mut next) as usize;
        }
        while active > 0 {
            for lane in lanes.iter_mut() {
                if !lane.active {
                    continue;
                }
                // Step 1: one step of this lane: a leaf (test) or a node (push what it hits).
                let ignore_buf = lane.ignore;
                let ignore = &ignore_buf[..lane.n_ignore];
                let item = lane.item;
                let hit = if item & LEAF_ITEM != 0 {
                    let first = item & LEAF_FIRST;
                    let count = ((item >> LEAF_COUNT_SHIFT) & 3) + 1;
                    self.leaf_occluded::<AVX>(&lane.ray, first, count, ignore)
                } else {
                    let node = &self.nodes[item as usize];
                    let (mask, _) = lane.ray.slab8::<AVX>(node, &lane.ray.t_max32x8);
                    if mask != 0 {
                        let order = &lane.ray.order(node);
                        let leaves = node.leaves as u32;
                        // Far first, so that the nearest pops first; leaves above nodes. Only
                        // the hit slots are visited (highest visiting position first).
                        let (mut inner, mut leaf) = (ordered(order, mask & !leaves), ordered(order, mask & leaves));
                        while inner != 0 {
                            let pos = 31 - inner.leading_zeros();
                            inner ^= 1 << pos;
                            let c = node.child[order[pos as usize]];
                            self.prefetch_node(c);
                            lane.stack[lane.sp] = c;
                            lane.sp += 1;
                        }
                        while leaf != 0 {
                            let pos = 31 - leaf.leading_zeros();
                            leaf ^= 1 << pos;
                            let s = order[pos as usize];
                            let (c, k) = (node.child[s], node.count[s]);
                            self.prefetch_leaf(c, k);
                            lane.stack[lane.sp] =
                                LEAF_ITEM | ((k as u32).wrapping_sub(1) & 3) << LEAF_COUNT_SHIFT | (c & LEAF_FIRST);
                            lane.sp += 1;
                        }
                    }
                    false
                };
                // Step 2: finish the ray (and start the next one in this lane) or pop.
                if hit || lane.sp == 0 {
                    out[lane.index] = hit;
                    if !Self::start_lane(lane, rays, out, &mut next) {
                        lane.active = false;
                        active -= 1;
                    }
                } else {
                    lane.sp -= 1;
                    lane.item = lane.stack[lane.sp];
                }
            }
        }
    }

    /// Loads the next valid ray of `rays` from `*next` on into `lane` (writing `false` for the
    /// invalid ones skipped); `false` when there is none left.
    fn start_lane(lane: &mut Lane, rays: &[Ray], out: &mut [bool], next: &mut usize) -> bool {
        while *next < rays.len() {
            let i = *next;
            *next += 1;
            let r = &rays[i];
            if let Some(p) = Prepared::new(r.origin, r.dir, r.t_min, r.t_max) {
                let ig = r.ignored();
                lane.ray = p;
                lane.ignore = r.ignore;
                lane.n_ignore = ig.len();
                lane.index = i;
                lane.item = 0;
                lane.sp = 0;
                lane.active = true;
                return true;
            }
            out[i] = false;
        }
        false
    }
}

/// Whether the CPU has AVX2 (cached by the standard library after the first call).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn has_avx2() -> bool {
    std::is_x86_feature_detected!("avx2")
}

/// Rays traced together by one thread in [`Bvh::occluded_batch`].
const LANES: usize = 16;
/// Rays per rayon task in the batch queries.
const STREAM_CHUNK: usize = 1024;
/// Stack items of the interleaved traversal: a node index, or
/// `LEAF_ITEM | (count − 1) << LEAF_COUNT_SHIFT | first triangle` for a leaf.
const LEAF_ITEM: u32 = 1 << 31;
const LEAF_COUNT_SHIFT: u32 = 29;
const LEAF_FIRST: u32 = (1 << LEAF_COUNT_SHIFT) - 1;

/// Traversal state of one ray in [`Bvh::occluded_stream`].
struct Lane {
    ray: Prepared,
    ignore: [u32; 2],
    n_ignore: usize,
    /// Index of the ray in the batch.
    index: usize,
    /// The node or leaf to process next.
    item: u32,
    sp: usize,
    active: bool,
    stack: [u32; STACK_SIZE],
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::sampling::Rng;

    fn vec(rng: &mut Rng, lo: f64, hi: f64) -> DVec3 {
        DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * (hi - lo) + DVec3::splat(lo)
    }

    /// The closed unit cube (12 triangles, one tag per face) and a 3×3 grid of quads split
    /// along alternating diagonals at z = 0.5 inside it (18 triangles): shared edges and
    /// vertices everywhere.
    fn cube_and_grid() -> (Vec<[DVec3; 3]>, Vec<u32>) {
        let mut tris = Vec::new();
        let mut tags = Vec::new();
        let c = |i: usize| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64);
        let faces = [
            [0, 1, 3, 2],
            [4, 6, 7, 5],
            [0, 4, 5, 1],
            [2, 3, 7, 6],
            [0, 2, 6, 4],
            [1, 5, 7, 3],
        ];
        for (f, q) in faces.iter().enumerate() {
            tris.push([c(q[0]), c(q[1]), c(q[2])]);
            tris.push([c(q[0]), c(q[2]), c(q[3])]);
            tags.extend([f as u32; 2]);
        }
        let g = |i: usize, j: usize| DVec3::new(0.2 + 0.2 * i as f64, 0.2 + 0.2 * j as f64, 0.5);
        for i in 0..3 {
            for j in 0..3 {
                let (a, b, cc, d) = (g(i, j), g(i + 1, j), g(i + 1, j + 1), g(i, j + 1));
                if (i + j) % 2 == 0 {
                    tris.extend([[a, b, cc], [a, cc, d]]);
                } else {
                    tris.extend([[a, b, d], [b, cc, d]]);
                }
                tags.extend([6 + (i * 3 + j) as u32; 2]);
            }
        }
        (tris, tags)
    }

    /// Every vertex and every edge midpoint of `tris`.
    fn targets(tris: &[[DVec3; 3]]) -> Vec<DVec3> {
        let mut t = Vec::new();
        for tri in tris {
            for k in 0..3 {
                t.push(tri[k]);
                t.push((tri[k] + tri[(k + 1) % 3]) * 0.5);
            }
        }
        t
    }

    /// The flat path agrees ray by ray with the tree walk (and the batch with single rays) on
    /// random rays, rays through shared edges and vertices, axis-parallel rays and ignore tags.
    fn check_flat_matches_tree(tris: &[[DVec3; 3]], tags: &[u32], seed: u64) -> usize {
        let bvh = Bvh::build(tris, tags);
        assert!(!bvh.flat.groups.is_empty() || bvh.valid == 0);
        let mut rng = Rng::keyed(&[0xF1A7, seed]);
        let pts = targets(tris);
        let ntags = tags.iter().copied().max().unwrap_or(0) as usize + 1;
        let mut rays = Vec::new();
        for r in 0..20_000 {
            let o = vec(&mut rng, -0.5, 1.5);
            let (d, t_max) = match r % 4 {
                0 => (pts[rng.below(pts.len())] - o, f64::INFINITY),
                1 => (pts[rng.below(pts.len())] - o, 1.0 + (r % 3) as f64 * 1e-12 - 1e-12),
                2 => {
                    let a = [DVec3::X, DVec3::NEG_Y, DVec3::Z, DVec3::NEG_X][r % 8 / 2];
                    (a * (1 + r % 3) as f64, f64::INFINITY)
                }
                _ => (vec(&mut rng, -1.0, 1.0), 2.0),
            };
            let ignore = match r % 5 {
                0 => [rng.below(ntags) as u32, NO_TAG],
                1 => [rng.below(ntags) as u32, rng.below(ntags) as u32],
                _ => [NO_TAG; 2],
            };
            rays.push(Ray {
                ignore,
                ..Ray::new(o, d, 0.0, t_max)
            });
        }
        let mut batch = vec![false; rays.len()];
        bvh.occluded_batch(&rays, &mut batch);
        let mut hits = 0;
        for (i, r) in rays.iter().enumerate() {
            let want = Prepared::new(r.origin, r.dir, r.t_min, r.t_max)
                .is_some_and(|p| bvh.occluded_tree::<false>(&p, r.ignored()));
            let got = bvh.occluded(r.origin, r.dir, r.t_min, r.t_max, r.ignored());
            assert_eq!(got, want, "ray {i}: {r:?}");
            assert_eq!(batch[i], want, "batch ray {i}: {r:?}");
            assert_eq!(
                got,
                bvh.closest_hit(r.origin, r.dir, r.t_min, r.t_max, r.ignored())
                    .is_some()
            );
            hits += got as usize;
        }
        hits
    }

    /// The previous, branching directed roundings.
    fn f32_down_ref(x: f64) -> f32 {
        let f = x as f32;
        if (f as f64) > x && f.is_finite() {
            if f > 0.0 {
                f32::from_bits(f.to_bits() - 1)
            } else {
                f32::from_bits(f.to_bits() + 1)
            }
        } else {
            f
        }
    }

    fn f32_up_ref(x: f64) -> f32 {
        -f32_down_ref(-x)
    }

    #[test]
    fn directed_roundings_match_reference() {
        let mut rng = Rng::keyed(&[0x0F32]);
        let mut xs = vec![
            0.0,
            -0.0,
            1e-50,
            -1e-50,
            1e-40,
            -1e-40,
            f32::MAX as f64,
            -(f32::MAX as f64),
            f32::MAX as f64 * (1.0 + 1e-12),
            -(f32::MAX as f64) * (1.0 + 1e-12),
            1e39,
            -1e39,
            f64::MAX,
            -f64::MAX,
            f32::MIN_POSITIVE as f64,
            f32::from_bits(1) as f64,
            f32::from_bits(1) as f64 * 0.5,
            f32::from_bits(1) as f64 * 1.5,
            1.0,
            1.0 + 1e-12,
            1.0 - 1e-12,
        ];
        for _ in 0..100_000 {
            let e = (rng.next_f64() * 300.0 - 150.0).exp2();
            let s = if rng.below(2) == 0 { 1.0 } else { -1.0 };
            xs.push(s * e * (1.0 + rng.next_f64()));
            xs.push(s * (f32::from_bits(rng.next_u64() as u32 & 0x7f7f_ffff) as f64));
        }
        for c in xs.chunks(3) {
            let o = [c[0], c[c.len().min(2) - 1], c[c.len() - 1]];
            let (down, up) = round_out3(&o);
            for a in 0..3 {
                let x = o[a];
                assert_eq!(f32_down(x).to_bits(), f32_down_ref(x).to_bits(), "down {x:e}");
                assert_eq!(f32_up(x).to_bits(), f32_up_ref(x).to_bits(), "up {x:e}");
                assert_eq!(down[a].to_bits(), f32_down_ref(x).to_bits(), "round_out3 down {x:e}");
                assert_eq!(up[a].to_bits(), f32_up_ref(x).to_bits(), "round_out3 up {x:e}");
                if x.abs() <= f32::MAX as f64 {
                    assert!((down[a] as f64) <= x && (up[a] as f64) >= x, "{x:e}");
                }
            }
        }
    }

    #[test]
    fn flat_path_matches_tree_on_shared_edges() {
        let (tris, tags) = cube_and_grid();
        let hits = check_flat_matches_tree(&tris, &tags, 1);
        assert!(hits > 5000, "{hits} hits: test too weak");
    }

    #[test]
    fn flat_path_matches_tree_on_soups() {
        let mut rng = Rng::keyed(&[0xF1A7, 99]);
        for n in [1usize, 2, 3, 4, 5, 7, 17, 33, FLAT_MAX - 1, FLAT_MAX] {
            let mut tris: Vec<[DVec3; 3]> = (0..n)
                .map(|_| {
                    let c = vec(&mut rng, 0.0, 1.0);
                    [0; 3].map(|_| c + vec(&mut rng, -0.3, 0.3))
                })
                .collect();
            // A degenerate triangle and a shared edge, so that some lanes are invalid.
            if n > 3 {
                tris[0] = [tris[1][0], tris[1][1], tris[1][0] * 2.0 - tris[1][1]];
                tris[2][0] = tris[3][0];
                tris[2][1] = tris[3][1];
            }
            let tags: Vec<u32> = (0..n as u32).map(|i| i % 7).collect();
            let hits = check_flat_matches_tree(&tris, &tags, n as u64);
            assert!(hits > 100, "n = {n}: {hits} hits");
        }
    }

    /// A wavy 24×24 height field of quads (1152 triangles, shared edges and vertices
    /// everywhere, so the tree is walked) plus a cloud of random triangles crossing it.
    fn wavy_grid_and_soup(rng: &mut Rng) -> (Vec<[DVec3; 3]>, Vec<u32>) {
        let n = 24;
        let p = |i: usize, j: usize| {
            let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
            DVec3::new(x, y, 0.5 + 0.1 * (7.0 * x).sin() * (5.0 * y).cos())
        };
        let mut tris = Vec::new();
        let mut tags = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
                tris.extend([[a, b, c], [a, c, d]]);
                tags.extend([(i * n + j) as u32 % 50; 2]);
            }
        }
        for k in 0..300 {
            let c = vec(rng, 0.0, 1.0);
            tris.push([0; 3].map(|_| c + vec(rng, -0.05, 0.05)));
            tags.push(50 + k % 13);
        }
        (tris, tags)
    }

    /// SAH cost (sum of wide-node areas) of the greedy collapse that the dynamic program
    /// replaced: from a binary node's two children, open the inner slot of largest area until
    /// there are eight slots or only leaves. Also counts its wide nodes.
    fn greedy_cost(node: &BuildNode, area: f64, nodes: &mut usize) -> f64 {
        let BuildNode::Inner { boxes, kids, .. } = node else {
            return 0.0;
        };
        *nodes += 1;
        let mut slots: Vec<(&BuildNode, Aabb)> = vec![(&kids[0], boxes[0]), (&kids[1], boxes[1])];
        while slots.len() < 8 {
            let best = (0..slots.len())
                .filter(|&i| matches!(slots[i].0, BuildNode::Inner { .. }))
                .max_by(|&i, &j| {
                    slots[i]
                        .1
                        .half_area()
                        .total_cmp(&slots[j].1.half_area())
                        .then(j.cmp(&i))
                });
            let Some(i) = best else { break };
            let BuildNode::Inner { boxes, kids, .. } = slots[i].0 else {
                unreachable!()
            };
            slots[i] = (&kids[0], boxes[0]);
            slots.insert(i + 1, (&kids[1], boxes[1]));
        }
        area + slots
            .iter()
            .map(|(n, b)| greedy_cost(n, b.half_area(), nodes))
            .sum::<f64>()
    }

    /// The sum of the areas of the wide nodes that `flatten` makes from plan `p`, and their
    /// number.
    fn planned_cost(node: &BuildNode, p: &Plan, area: f64, nodes: &mut usize) -> f64 {
        let BuildNode::Inner { .. } = node else {
            return 0.0;
        };
        *nodes += 1;
        let (_, slots) = wide_slots(node, p);
        assert!(slots.len() <= 8);
        area + slots
            .iter()
            .map(|&(n, b, sp)| planned_cost(n, sp, b.half_area(), nodes))
            .sum::<f64>()
    }

    /// The cost-optimal collapse: the plan's cost is that of the wide nodes it makes, never
    /// more than the greedy collapse's, and on a closed surface (a sphere of 20,480 triangles,
    /// where the greedy collapse leaves the bottom nodes sparse) it makes far fewer nodes; the
    /// built tree has exactly the planned nodes.
    #[test]
    fn cost_optimal_collapse_beats_the_greedy_one() {
        let mut rng = Rng::keyed(&[0xC011, 2]);
        let sphere: Vec<[DVec3; 3]> = {
            let (v, f) = crate::modeling::primitives::icosphere(5);
            f.iter().map(|t| t.map(|i| v[i as usize])).collect()
        };
        let (soup, _) = wavy_grid_and_soup(&mut rng);
        for (name, tris) in [("sphere", sphere), ("grid and soup", soup)] {
            // The primitive references of `Bvh::build` (no degenerate triangle here).
            let max_abs = tris.iter().flatten().map(|v| v.abs().max_element()).fold(0.0, f64::max);
            let pad = DVec3::splat(max_abs * PAD_REL);
            assert!(tris.iter().all(is_valid));
            let mut prims: Vec<PrimRef> = tris.iter().enumerate().map(|(i, t)| PrimRef::of(t, i, pad)).collect();
            let (bounds, cb) = bounds_of(&prims);
            let root = build_rec(&mut prims, 0, &cb, 0);
            let area = bounds.half_area();
            let p = plan(&root, area);
            let (mut n_plan, mut n_greedy) = (0, 0);
            let planned = planned_cost(&root, &p, area, &mut n_plan);
            let greedy = greedy_cost(&root, area, &mut n_greedy);
            assert!(
                (planned - p.cost(1)).abs() <= 1e-9 * planned,
                "{name}: {planned} against {}",
                p.cost(1)
            );
            assert!(
                planned <= greedy * (1.0 + 1e-12),
                "{name}: {planned} against greedy {greedy}"
            );
            let tags = vec![0; tris.len()];
            assert_eq!(Bvh::build(&tris, &tags).node_count(), n_plan, "{name}");
            if name == "sphere" {
                assert!(2 * n_plan < n_greedy, "{name}: {n_plan} nodes against {n_greedy}");
                assert!(planned < 0.95 * greedy, "{name}: {planned} against greedy {greedy}");
            }
        }
    }

    /// On a scene too large for the flat path, the AVX2-compiled walks (single and batch)
    /// agree ray by ray with the SSE2 ones and with a brute-force test of every triangle, on
    /// random rays, rays aimed at shared vertices and edge midpoints, and ignore tags.
    #[test]
    fn tree_walks_match_brute_force() {
        let mut rng = Rng::keyed(&[0xB7F0, 1]);
        let (tris, tags) = wavy_grid_and_soup(&mut rng);
        let bvh = Bvh::build(&tris, &tags);
        assert!(bvh.flat.groups.is_empty());
        let pts = targets(&tris);
        let mut rays = Vec::new();
        for r in 0..20_000 {
            let o = vec(&mut rng, -0.5, 1.5);
            let (d, t_max) = match r % 3 {
                0 => (pts[rng.below(pts.len())] - o, f64::INFINITY),
                1 => (pts[rng.below(pts.len())] - o, 1.0),
                _ => (vec(&mut rng, -1.0, 1.0), 2.0),
            };
            let ignore = match r % 4 {
                0 => [rng.below(63) as u32, NO_TAG],
                1 => [rng.below(63) as u32, rng.below(63) as u32],
                _ => [NO_TAG; 2],
            };
            rays.push(Ray {
                ignore,
                ..Ray::new(o, d, 0.0, t_max)
            });
        }
        let mut batch = vec![false; rays.len()];
        bvh.occluded_batch(&rays, &mut batch);
        let mut stream = vec![false; rays.len()];
        bvh.occluded_stream::<false>(&rays, &mut stream);
        let mut stream_avx = stream.clone();
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the CPU has AVX2 (checked).
            unsafe { bvh.occluded_stream_avx2(&rays, &mut stream_avx) };
        }
        let mut hits = 0;
        for (i, r) in rays.iter().enumerate() {
            let p = Prepared::new(r.origin, r.dir, r.t_min, r.t_max);
            let brute = p.as_ref().is_some_and(|p| {
                (0..bvh.lane_prim.len() as u32).any(|l| {
                    bvh.lane_prim[l as usize] != EMPTY
                        && !r.ignored().contains(&bvh.lane_tag[l as usize])
                        && p.triangle(&bvh.lane_tri(l), p.t_max).is_some()
                })
            });
            let sse2 = p.as_ref().is_some_and(|p| bvh.occluded_tree::<false>(p, r.ignored()));
            assert_eq!(sse2, brute, "ray {i}: {r:?}");
            assert_eq!(
                bvh.occluded(r.origin, r.dir, r.t_min, r.t_max, r.ignored()),
                brute,
                "ray {i}"
            );
            assert_eq!(batch[i], brute, "batch ray {i}: {r:?}");
            assert_eq!(stream[i], brute, "stream ray {i}: {r:?}");
            assert_eq!(stream_avx[i], brute, "avx2 stream ray {i}: {r:?}");
            hits += brute as usize;
        }
        assert!(hits > 2000 && hits < 18_000, "{hits} hits");
    }

    /// Every wide node's visiting orders are permutations of its slots with the used slots
    /// first (octants 0..4), and the 8-wide slab test gives the same hit bits and entry
    /// distances in its SSE halves, in AVX2 and in the scalar reference, on every node.
    #[test]
    fn wide_nodes_orders_and_slab_kernels_agree() {
        let mut rng = Rng::keyed(&[0xB7F0, 4]);
        let (tris, tags) = wavy_grid_and_soup(&mut rng);
        let bvh = Bvh::build(&tris, &tags);
        assert!(bvh.flat.groups.is_empty());
        let mut full = 0;
        for n in &bvh.nodes {
            let used = n.used.count_ones() as usize;
            assert!(used >= 2 || bvh.nodes.len() == 1);
            assert_eq!(n.leaves & !n.used, 0);
            full += (used == 8) as usize;
            for o in 0..4 {
                let seq: Vec<u32> = (0..8).map(|p| (n.perm[o] >> (3 * p)) & 7).collect();
                let mut sorted = seq.clone();
                sorted.sort_unstable();
                assert_eq!(sorted, (0..8).collect::<Vec<_>>());
                assert!(seq[..used].iter().all(|&s| n.used & (1 << s) != 0));
            }
        }
        assert!(full > 0);
        for _ in 0..2000 {
            let o = vec(&mut rng, -0.5, 1.5);
            let d = vec(&mut rng, -1.0, 1.0);
            let Some(p) = Prepared::new(o, d, 0.0, 2.0) else {
                continue;
            };
            for n in &bvh.nodes {
                let sse = p.slab8::<false>(n, &p.t_max32x8);
                // The scalar reference of the same arithmetic.
                let mut tn = p.t_min32;
                let mut tf = p.t_max32x8;
                for a in 0..3 {
                    let (origin, scale) = (n.origin[a], quantum(n.exp[a]));
                    for s in 0..8 {
                        let near = dequant(origin, n.q[p.neg[a]][a][s], scale);
                        let far = dequant(origin, n.q[1 - p.neg[a]][a][s], scale);
                        let t0 = (near - p.o_near[a][s]) * p.inv[a][s];
                        let t1 = (far - p.o_far[a][s]) * p.inv[a][s];
                        tn[s] = if t0 > tn[s] { t0 } else { tn[s] };
                        tf[s] = if t1 < tf[s] { t1 } else { tf[s] };
                    }
                }
                let mask = (0..8).fold(0, |m, s| m | ((tn[s] <= tf[s] + tf[s].abs() * ROBUST) as u32) << s);
                assert_eq!(sse.0, mask & n.used as u32);
                assert_eq!(sse.1.map(f32::to_bits), tn.map(f32::to_bits));
                #[cfg(target_arch = "x86_64")]
                if has_avx2() {
                    // SAFETY: the CPU has AVX2 (checked).
                    let avx = unsafe { p.slab8_avx2(n, &p.t_max32x8) };
                    assert_eq!(avx.0, sse.0);
                    assert_eq!(avx.1.map(f32::to_bits), sse.1.map(f32::to_bits));
                }
            }
        }
    }

    /// The leaf kernels (SSE2 two lanes at a time, AVX2 four at once) make the scalar test's
    /// decision lane by lane, for every leaf of a tree scene (sizes 1 to 4, the last leaf
    /// loading into the padding), on random rays and rays aimed at shared vertices and edges.
    #[test]
    fn leaf_tests_match_scalar_test() {
        let mut rng = Rng::keyed(&[0xB7F0, 2]);
        let (tris, tags) = wavy_grid_and_soup(&mut rng);
        let bvh = Bvh::build(&tris, &tags);
        assert!(bvh.flat.groups.is_empty());
        // The leaves, from the nodes.
        let mut leaves = Vec::new();
        for n in &bvh.nodes {
            for s in 0..8 {
                if n.leaves & (1 << s) != 0 {
                    leaves.push((n.child[s], n.count[s] as u32));
                }
            }
        }
        leaves.sort_unstable();
        assert_eq!(leaves.iter().map(|l| l.1 as usize).sum::<usize>(), bvh.valid);
        let sizes: Vec<usize> = (1..=4).map(|k| leaves.iter().filter(|l| l.1 == k).count()).collect();
        assert!(sizes.iter().all(|&c| c > 0), "leaf sizes 1..=4: {sizes:?}");
        let pts = targets(&tris);
        let (mut checked, mut accepted) = (0usize, 0usize);
        for r in 0..3000 {
            let o = vec(&mut rng, -0.5, 1.5);
            let (d, t_max) = match r % 3 {
                0 => (pts[rng.below(pts.len())] - o, f64::INFINITY),
                1 => (pts[rng.below(pts.len())] - o, 1.0),
                _ => (vec(&mut rng, -1.0, 1.0), 2.0),
            };
            let p = Prepared::new(o, d, 0.0, t_max).unwrap();
            for &(first, k) in leaves.iter().skip(r % 7).step_by(7) {
                let mut want = 0;
                for l in 0..k {
                    want |= (p.triangle(&bvh.lane_tri(first + l), p.t_max).is_some() as u32) << l;
                }
                let v = &bvh.verts[9 * first as usize..];
                assert_eq!(p.triangles_leaf(v, k, p.t_max), want, "ray {r}, leaf {first}+{k}");
                #[cfg(target_arch = "x86_64")]
                if k > 2 && has_avx2() {
                    // SAFETY: the CPU has AVX2 (checked).
                    let got = unsafe { p.triangles_leaf4_avx2(v, k, p.t_max) };
                    assert_eq!(got, want, "avx2: ray {r}, leaf {first}+{k}");
                }
                checked += 1;
                accepted += want.count_ones() as usize;
            }
        }
        assert!(accepted > 500, "{accepted} of {checked}: test too weak");
        // Every triangle is found where `triangle()` says, in its leaf's lane.
        for (i, t) in tris.iter().enumerate() {
            if let Some(v) = bvh.triangle(i as u32) {
                assert_eq!(&v, t);
            }
        }
    }

    /// `closest_hit` on a tree scene: the distance of the brute-force closest hit, a triangle at
    /// that distance, and the same answer from the batch query.
    #[test]
    fn closest_hit_matches_brute_force() {
        let mut rng = Rng::keyed(&[0xB7F0, 3]);
        let (tris, tags) = wavy_grid_and_soup(&mut rng);
        let bvh = Bvh::build(&tris, &tags);
        let pts = targets(&tris);
        let mut rays = Vec::new();
        for r in 0..10_000 {
            let o = vec(&mut rng, -0.5, 1.5);
            let (d, t_max) = match r % 3 {
                0 => (pts[rng.below(pts.len())] - o, f64::INFINITY),
                1 => (pts[rng.below(pts.len())] - o, 1.0),
                _ => (vec(&mut rng, -1.0, 1.0), 2.0),
            };
            let ignore = match r % 4 {
                0 => [rng.below(63) as u32, NO_TAG],
                _ => [NO_TAG; 2],
            };
            rays.push(Ray {
                ignore,
                ..Ray::new(o, d, 0.0, t_max)
            });
        }
        let mut batch = vec![None; rays.len()];
        bvh.closest_hit_batch(&rays, &mut batch);
        let mut hits = 0;
        for (i, r) in rays.iter().enumerate() {
            let p = Prepared::new(r.origin, r.dir, r.t_min, r.t_max).unwrap();
            let brute = (0..bvh.valid as u32)
                .filter(|&l| !r.ignored().contains(&bvh.lane_tag[l as usize]))
                .filter_map(|l| p.triangle(&bvh.lane_tri(l), p.t_max).map(|h| (h.0, l)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let got = bvh.closest_hit(r.origin, r.dir, r.t_min, r.t_max, r.ignored());
            assert_eq!(got, batch[i], "ray {i}");
            match (got, brute) {
                (None, None) => {}
                (Some(h), Some((t, _))) => {
                    assert_eq!(h.t, t, "ray {i}: {r:?}");
                    let lane = bvh.slot_of[h.prim as usize];
                    assert_eq!(p.triangle(&bvh.lane_tri(lane), p.t_max).map(|x| x.0), Some(t));
                    hits += 1;
                }
                (g, w) => panic!("ray {i}: {g:?} vs brute {w:?}"),
            }
        }
        assert!(hits > 2000, "{hits} hits");
    }

    #[test]
    fn rays_from_inside_the_closed_cube_never_escape() {
        // Rays from inside aimed exactly at the cube's vertices and edge midpoints, the inner
        // grid ignored: the closed cube must stop every one of them, on the flat path as on
        // the tree.
        let (tris, tags) = cube_and_grid();
        let bvh = Bvh::build(&tris, &tags);
        assert!(!bvh.flat.groups.is_empty());
        let grid: Vec<u32> = (6..15).collect();
        let mut rng = Rng::keyed(&[0xC0BE]);
        let pts = targets(&tris[..12]);
        for i in 0..20_000 {
            let o = vec(&mut rng, 0.01, 0.99);
            let d = pts[i % pts.len()] - o;
            let ray = Prepared::new(o, d, 0.0, 1.0 + 1e-9).unwrap();
            assert!(bvh.occluded_flat(&ray, &grid), "flat: {o} {d}");
            assert!(bvh.occluded_tree::<false>(&ray, &grid), "tree: {o} {d}");
        }
    }
}
