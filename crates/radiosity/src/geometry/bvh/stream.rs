//! The batch queries: `occluded_batch`, which interleaves [`LANES`] rays per thread one traversal
//! step each in turn so that their cache misses overlap, and `closest_hit_batch`.

use glam::DVec3;
use rayon::prelude::*;

#[cfg(target_arch = "x86_64")]
use super::kernels::has_avx2;
use super::kernels::Prepared;
use super::traversal::STACK_SIZE;
use super::types::{Bvh, Hit, Ray, NO_TAG};

impl Bvh {
    /// [`Bvh::occluded`] for each ray, in parallel on the current rayon pool
    /// (`out.len() == rays.len()`, else panics).
    pub fn occluded_batch(&self, rays: &[Ray], out: &mut [bool]) {
        assert_eq!(rays.len(), out.len(), "occluded_batch needs one output per ray");
        rays.par_chunks(STREAM_CHUNK)
            .zip(out.par_chunks_mut(STREAM_CHUNK))
            .for_each(|(r, o)| self.occluded_stream_dispatch(r, o));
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
    pub(super) unsafe fn occluded_stream_avx2(&self, rays: &[Ray], out: &mut [bool]) {
        self.occluded_stream::<true>(rays, out)
    }

    /// Any-hit queries for `rays`, traced [`LANES`] at a time in round-robin on this thread.
    ///
    /// A single ray's traversal is a chain of dependent cache misses on a large scene. Here each
    /// lane does one step (one node or one leaf) per turn and prefetches what it pushes, so the
    /// misses of different rays overlap; leaves are pushed as stack items too, so that their
    /// triangles are prefetched a turn before they are tested. Results are those of
    /// [`Bvh::occluded`], ray by ray.
    #[inline(always)]
    pub(super) fn occluded_stream<const AVX: bool>(&self, rays: &[Ray], out: &mut [bool]) {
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

/// Rays traced together by one thread in [`Bvh::occluded_batch`].
const LANES: usize = 16;
/// Rays per rayon task in the batch queries.
const STREAM_CHUNK: usize = 1024;
/// Stack items of the interleaved traversal: a node index, or
/// `LEAF_ITEM | (count − 1) << LEAF_COUNT_SHIFT | first triangle` for a leaf.
const LEAF_ITEM: u32 = 1 << 31;
const LEAF_COUNT_SHIFT: u32 = 29;
pub(super) const LEAF_FIRST: u32 = (1 << LEAF_COUNT_SHIFT) - 1;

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
