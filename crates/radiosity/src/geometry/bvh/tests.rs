//! Unit tests of the internals: the directed roundings, the flat path against the tree walk, the
//! collapse against the greedy one, and the SIMD kernels and walks against scalar and brute-force
//! references.

use glam::DVec3;

use super::aabb::{f32_down, f32_up, Aabb};
use super::collapse::{plan, wide_slots, Plan};
#[cfg(target_arch = "x86_64")]
use super::kernels::has_avx2;
use super::kernels::{round_out3, Prepared, ROBUST};
use super::node::{dequant, quantum, EMPTY, FLAT_MAX};
use super::sah::{bounds_of, build_rec, is_valid, BuildNode, PrimRef, PAD_REL};
use super::types::{Bvh, Ray, NO_TAG};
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
