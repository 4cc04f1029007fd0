//! The stored layout: the quantized 8-wide nodes and the flat path's groups of four triangles.

/// Child index of an unused slot.
pub(super) const EMPTY: u32 = u32::MAX;

/// Wide node: the boxes of up to eight children, quantized to 8 bits per side and axis so that
/// the node fills exactly two cache lines.
///
/// The slots are descendants of one node of the binary SAH tree (see
/// [`flatten`](super::collapse::flatten)), in binary left-to-right order, the used ones first. A
/// slot's box side along axis `a` is `origin[a] + q·2^exp[a]`, evaluated in f32 exactly as in
/// [`dequant`]; the build checks that this encloses the slot's f32 box, so quantization only ever
/// enlarges boxes.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(super) struct Node {
    /// Minimum corner of the union of the slot boxes.
    pub(super) origin: [f32; 3],
    /// Per axis: the quantum is 2^(exp − 127), a normal f32 (`exp` is its biased exponent).
    pub(super) exp: [u8; 3],
    /// Bit `s` set when slot `s` is used.
    pub(super) used: u8,
    /// `q[side][axis][slot]`, side 0 = min, 1 = max.
    pub(super) q: [[[u8; 8]; 3]; 2],
    /// Inner slot: node index; leaf slot: first position in leaf order; unused: `EMPTY`.
    pub(super) child: [u32; 8],
    /// Near-first visiting order of the slots for the direction octants `o` = 0..4 (bit `a`
    /// set when the direction is negative along axis `a`): 3 bits per slot, the slot visited
    /// `p`-th at bits `3p..3p + 3`. Octant `o` ≥ 4 visits in the reverse order of `7 − o`.
    pub(super) perm: [u32; 4],
    /// Triangles in a leaf slot; 0 for inner and unused slots.
    pub(super) count: [u8; 8],
    /// Bit `s` set when slot `s` is a leaf.
    pub(super) leaves: u8,
}

const _: () = assert!(std::mem::size_of::<Node>() == 128);

/// The f32 with biased exponent `b` (1..=254) and zero mantissa: 2^(b − 127).
#[inline(always)]
pub(super) fn quantum(b: u8) -> f32 {
    f32::from_bits((b as u32) << 23)
}

/// A quantized box side: `origin + q·scale` in f32 (the product is exact, the sum rounds once).
#[inline(always)]
pub(super) fn dequant(origin: f32, q: u8, scale: f32) -> f32 {
    origin + q as f32 * scale
}

/// Zeros after the last leaf of `Bvh::verts` (the SIMD leaf tests load at most 1 past a leaf).
pub(super) const VERTS_PAD: usize = 4;

/// Scenes of at most this many valid triangles answer `occluded` with the flat path: every
/// triangle box is slab-tested, four at a time, and the triangles of each group whose boxes
/// the ray hits are tested together, instead of walking the tree.
pub(super) const FLAT_MAX: usize = 4 * 16;

/// Four f32 boxes, `[side][axis][box]`, side 0 = min, 1 = max.
pub(super) type Boxes4 = [[[f32; 4]; 3]; 2];

/// The flat any-hit path's data: the triangles four at a time.
#[derive(Clone, Debug, Default)]
pub(super) struct Flat {
    pub(super) groups: Vec<Tri4>,
}

/// Four triangles of a small scene, as structures of arrays, for the flat any-hit path.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(super) struct Tri4 {
    /// `b[side][axis][lane]`: each triangle's padded, outward-rounded f32 box (the box it has
    /// in the tree), side 0 = min, 1 = max.
    pub(super) b: Boxes4,
    /// `v[vertex][axis][lane]`: the f64 vertices.
    pub(super) v: [[[f64; 4]; 3]; 3],
    /// Tags of the four triangles.
    pub(super) tag: [u32; 4],
    /// Bit `l` set when lane `l` holds a triangle (the last group may be partly empty).
    pub(super) used: u32,
}
