//! [`Bvh::build`]: validity and padding, the binary SAH tree, its collapse into wide nodes, and
//! the stored layout of the triangles (leaves as structures of arrays, the flat path's groups).

use glam::DVec3;
use rayon::prelude::*;

use super::aabb::Aabb;
use super::collapse::{flatten, plan};
use super::node::{Flat, Tri4, EMPTY, FLAT_MAX, VERTS_PAD};
use super::sah::{bounds_of, build_rec, is_valid, BuildNode, PrimRef, PAD_REL};
use super::stream::LEAF_FIRST;
use super::traversal::STACK_SIZE;
use super::types::{Bvh, NO_TAG};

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
