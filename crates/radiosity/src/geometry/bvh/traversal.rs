//! The single-ray walks: `closest_hit` (near first, with early culling by the best hit so far)
//! and the any-hit `occluded` (the flat path for small scenes, the tree walk for the others,
//! each also compiled for AVX2), and the traversal stack they share.

use glam::DVec3;

use super::aabb::f32_up;
#[cfg(target_arch = "x86_64")]
use super::kernels::has_avx2;
use super::kernels::Prepared;
use super::types::{Bvh, Hit};

/// Traversal stack size (see `MEDIAN_DEPTH` in `sah.rs`).
pub(super) const STACK_SIZE: usize = 512;
/// A traversal stack of at most `N` items that is not zeroed when made: zeroing the 2 KiB of
/// a single-ray query's stack cost 2% of the hierarchical solver, which casts hundreds of
/// millions of short rays. Safe: only items below the length, all written, are ever read.
pub(super) struct Stack<T: Copy, const N: usize> {
    items: [std::mem::MaybeUninit<T>; N],
    len: usize,
}

impl<T: Copy, const N: usize> Stack<T, N> {
    #[inline(always)]
    pub(super) fn new() -> Self {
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
    pub(super) fn push(&mut self, v: T) {
        self.offer(v, true);
    }

    #[inline(always)]
    pub(super) fn pop(&mut self) -> Option<T> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: every item below the old length was written by `offer` (lengths grow only there).
        Some(unsafe { self.items[self.len].assume_init() })
    }
}

impl Bvh {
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

    /// Prefetches node `i` (both its cache lines).
    #[inline(always)]
    pub(super) fn prefetch_node(&self, i: u32) {
        let p = self.nodes.as_ptr().wrapping_add(i as usize) as *const u8;
        prefetch(p);
        prefetch(p.wrapping_add(64));
    }

    /// Prefetches the vertices of a leaf (every line of them, up to 5 for 288 bytes).
    #[inline(always)]
    pub(super) fn prefetch_leaf(&self, first: u32, count: u8) {
        let p = self.verts.as_ptr().wrapping_add(9 * first as usize) as *const u8;
        let last = 72 * count as usize - 1;
        prefetch(p);
        prefetch(p.wrapping_add(64.min(last)));
        prefetch(p.wrapping_add(128.min(last)));
        prefetch(p.wrapping_add(192.min(last)));
        prefetch(p.wrapping_add(last));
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
    pub(super) fn occluded_flat(&self, ray: &Prepared, ignore: &[u32]) -> bool {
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

    /// Whether the leaf of `count` triangles from block `first` on holds an accepted triangle
    /// not ignored.
    #[inline(always)]
    pub(super) fn leaf_occluded<const AVX: bool>(
        &self,
        ray: &Prepared,
        first: u32,
        count: u32,
        ignore: &[u32],
    ) -> bool {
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
    pub(super) fn occluded_tree<const AVX: bool>(&self, ray: &Prepared, ignore: &[u32]) -> bool {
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
