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
//!   triangle (no spare lanes), plus one byte giving each triangle its place in its leaf.
//!   `closest_hit` runs the scalar test lane by lane.
//! * Traversal is stack based and prefetches every node it pushes (both lines) and every leaf;
//!   the interleaved batch loops over the hit slots only (far first onto the stack, by their
//!   place in the visiting order), the single-ray walks push over all eight slots branch-free.
//!   `closest_hit` visits the near slots first, skips popped nodes whose entry distance is
//!   beyond the best hit so far, and intersects leaves as soon as their box is hit; among equally
//!   distant triangles it reports the first found in that order (near-first slots, then the
//!   lanes of a leaf in order), which is deterministic but depends on the tree shape. `occluded`
//!   is any-hit and returns at the first accepted triangle. `occluded_batch` additionally
//!   interleaves 16 rays per thread, one traversal step each in turn, so that the cache misses of
//!   different rays overlap (a single incoherent ray on a large scene is a chain of dependent
//!   misses).
//! * Small scenes (at most `FLAT_MAX` = 64 valid triangles) answer any-hit queries, single and
//!   batch, without the tree: the triangles are also stored four to a group as structures of
//!   arrays, each with its own f32 box (the padded, outward-rounded box the build gives it, so
//!   the culling argument above holds unchanged and is tighter than the quantized slot boxes).
//!   All the boxes are slab-tested first, four per SSE test and with no branch per group, then
//!   the groups with a box hit run the watertight test on their four triangles at once (SSE2,
//!   two lanes at a time, the same IEEE operations in the same order as the scalar test, so the
//!   same decisions); the division for t comes only after one of the four passes the edge test.
//!   On a scene this small nothing misses the cache and the cost per ray is fixed work, which
//!   the tree walk spends on quantized-box decoding, a stack and unpredictable branches, and the
//!   interleaved batch on lane bookkeeping that hides no misses; so the batch query runs the same
//!   flat path ray after ray. `closest_hit` keeps the tree walk (its tie-breaking follows the
//!   tree order). The flat path is checked ray by ray against the tree walk, including rays
//!   aimed exactly at shared vertices and edges.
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
//!   (fewer register copies).
//! * The nodes and the leaf vertices are asked for transparent huge pages (`madvise`, Linux)
//!   before they are written, as Embree does for its BVHs: on a large scene nearly every random
//!   access with 4 KiB pages also misses the TLB.
//! * Triangles that are degenerate (a NaN or infinite coordinate, a coordinate beyond 2¹⁰⁰, or
//!   an edge cross product that is zero up to rounding) are left out of the tree and never hit.
//!
//! # Invariants
//!
//! * Culling is conservative: a stored box (padded, rounded outward, quantized outward) encloses
//!   every point where the triangle test may accept one of its triangles, so no box test drops a
//!   hit that the triangle test would find.
//! * Watertight: a ray through an edge or a vertex shared by two triangles hits at least one.
//! * Every variant of a query (scalar, SSE2 and AVX2 kernels, flat path and tree walk, single
//!   ray and batch) gives the same answer, ray by ray.
//! * The traversal stack of 512 entries covers any tree (object-median splits from binary depth
//!   40 on bound the depth).
//! * Everything is deterministic: the same input gives the same tree and the same answers
//!   whatever the size of the rayon pool, because every parallel step either splits disjoint
//!   work whose results are combined in a fixed order or reduces with exact, order-independent
//!   operations (min, max and integer sums).
//!
//! The measured effect of these choices, and the variants tried and dropped, are in
//! `docs/bench-bvh.md`.

mod aabb;
mod build;
mod collapse;
mod kernels;
mod node;
mod region;
mod sah;
mod stream;
#[cfg(test)]
mod tests;
mod traversal;
mod types;

pub use types::{Bvh, Hit, Ray, NO_TAG};
