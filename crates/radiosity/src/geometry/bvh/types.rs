//! The public types: [`Bvh`] (its storage and accessors), [`Ray`] and [`Hit`].

use glam::DVec3;

use super::node::{dequant, quantum, Flat, Node, EMPTY};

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
    pub(super) nodes: Vec<Node>,
    /// The f64 vertices of the valid triangles in leaf order, each leaf as a structure of
    /// arrays: the leaf of the `k` triangles from position `f` on holds `verts[9f..9(f + k)]`,
    /// vertex `i`, axis `a` of its triangle `l` at `9f + (3i + a)·k + l`. Followed by
    /// `VERTS_PAD` zeros, so that the SIMD tests may load a few lanes past a leaf's end.
    pub(super) verts: Vec<f64>,
    /// Tag and input index of every triangle in leaf order.
    pub(super) lane_tag: Vec<u32>,
    pub(super) lane_prim: Vec<u32>,
    /// Number of valid triangles.
    pub(super) valid: usize,
    /// Tag of every input triangle, by input index.
    pub(super) tags: Vec<u32>,
    /// Position of every input triangle in leaf order, or `EMPTY` for a degenerate one.
    pub(super) slot_of: Vec<u32>,
    /// Per triangle in leaf order, `l << 4 | k`: its lane `l` in its leaf of `k` (to find its
    /// vertices in `verts`).
    pub(super) leaf_of: Vec<u8>,
    /// Small scenes (at most `FLAT_MAX` valid triangles): the triangles of `tris` for the flat
    /// any-hit path; empty for larger scenes.
    pub(super) flat: Flat,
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

impl Bvh {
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

    /// The vertices of the triangle at position `lane` in leaf order.
    #[inline(always)]
    pub(super) fn lane_tri(&self, lane: u32) -> [[f64; 3]; 3] {
        let code = self.leaf_of[lane as usize] as usize;
        let (l, k) = (code >> 4, code & 0xF);
        let first = lane as usize - l;
        let v = &self.verts[9 * first..9 * (first + k)];
        std::array::from_fn(|vi| std::array::from_fn(|a| v[(3 * vi + a) * k + l]))
    }
}
