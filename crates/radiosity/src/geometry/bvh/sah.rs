//! The binary SAH tree: binned, sorted (exact) and object-median splits, built recursively and
//! in parallel (MacDonald & Booth 1990, Wald 2007).

use glam::DVec3;
use rayon::prelude::*;

use super::aabb::{f32_down, f32_up, Aabb};

/// Most triangles in a leaf.
const MAX_LEAF: usize = 4;
/// Most bins per axis.
const MAX_BINS: usize = 32;
/// Binary depth from which splits are object medians (bounds the depth for any input: at most
/// 40 + 31 binary levels, hence at most 71 wide levels and 7·71 + 8 stack entries).
const MEDIAN_DEPTH: u32 = 40;

/// Subtrees at least this large are built with `rayon::join`.
const PAR_SPLIT: usize = 4096;
/// Nodes at least this large are binned in parallel, in chunks of `BIN_CHUNK`.
const PAR_BIN: usize = 1 << 16;
const BIN_CHUNK: usize = 1 << 14;

/// Box padding relative to the largest coordinate magnitude in the scene.
pub(super) const PAD_REL: f64 = 1.0 / (1u64 << 36) as f64;

/// Largest coordinate magnitude accepted: beyond it f32 boxes and their quantization could
/// overflow, so such triangles are left out like degenerate ones.
const MAX_COORD: f64 = (1u128 << 100) as f64;

/// Primitive reference used during the build.
#[derive(Clone, Copy, Debug)]
pub(super) struct PrimRef {
    pub(super) b: Aabb,
    pub(super) idx: u32,
}

impl PrimRef {
    /// Triangle `idx`, `t`, with its box padded by `pad` and rounded outward to f32.
    pub(super) fn of(t: &[DVec3; 3], idx: usize, pad: DVec3) -> PrimRef {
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

/// Whether a triangle can be hit at all: coordinates below `MAX_COORD` in magnitude (so not NaN
/// or infinite) and an edge cross product that is not zero up to its own rounding error
/// (|e1×e2| > 8ε·|e1|·|e2|: not a sliver with an angle below ~2·10⁻¹⁵ rad, which only rounding
/// can make non-degenerate).
pub(super) fn is_valid(t: &[DVec3; 3]) -> bool {
    if !t.iter().all(|v| v.abs().max_element() < MAX_COORD) {
        return false;
    }
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let n = e1.cross(e2).length();
    n.is_finite() && n > 8.0 * f64::EPSILON * e1.length() * e2.length()
}

/// Temporary binary tree produced by the recursive build and flattened afterwards.
pub(super) enum BuildNode {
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
pub(super) fn bounds_of(prims: &[PrimRef]) -> (Aabb, Aabb) {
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
pub(super) fn build_rec(prims: &mut [PrimRef], offset: u32, cb: &Aabb, depth: u32) -> BuildNode {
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
