//! Tests of the triangle BVH against brute force and on the robustness cases that matter for
//! visibility: shared edges and vertices, axis-parallel rays, degenerate input, ignore tags,
//! interval ends and thread-count independence.

use glam::DVec3;
use radiosity::geometry::bvh::{Bvh, Hit, Ray, NO_TAG};

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

/// splitmix64 (Steele, Lea & Flood 2014): a tiny, fixed-seed generator.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn f(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f()
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    fn vec(&mut self, lo: f64, hi: f64) -> DVec3 {
        DVec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }

    /// Uniform on the unit sphere.
    fn unit(&mut self) -> DVec3 {
        loop {
            let v = self.vec(-1.0, 1.0);
            let l = v.length_squared();
            if l > 1e-6 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }

    /// Uniform in the ball of radius `r` around the origin.
    fn in_ball(&mut self, r: f64) -> DVec3 {
        loop {
            let v = self.vec(-1.0, 1.0);
            if v.length_squared() <= 1.0 {
                return v * r;
            }
        }
    }
}

/// Reference Möller–Trumbore test in f64: (t, u, v, front) on the open interval.
fn mt(tri: &[DVec3; 3], o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> Option<(f64, f64, f64, bool)> {
    let e1 = tri[1] - tri[0];
    let e2 = tri[2] - tri[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - tri[0];
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    if t > t_min && t < t_max {
        Some((t, u, v, d.dot(e1.cross(e2)) < 0.0))
    } else {
        None
    }
}

/// Brute-force closest hit: (t, prim, u, v, front).
fn brute(
    tris: &[[DVec3; 3]],
    tags: &[u32],
    o: DVec3,
    d: DVec3,
    t_min: f64,
    t_max: f64,
    ignore: &[u32],
) -> Option<(f64, u32, f64, f64, bool)> {
    let mut best: Option<(f64, u32, f64, f64, bool)> = None;
    let mut tm = t_max;
    for (i, tri) in tris.iter().enumerate() {
        if ignore.contains(&tags[i]) {
            continue;
        }
        if let Some((t, u, v, f)) = mt(tri, o, d, t_min, tm) {
            tm = t;
            best = Some((t, i as u32, u, v, f));
        }
    }
    best
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

fn random_soup(rng: &mut Rng, n: usize, ntags: u32) -> (Vec<[DVec3; 3]>, Vec<u32>) {
    let mut tris = Vec::with_capacity(n);
    let mut tags = Vec::with_capacity(n);
    for i in 0..n {
        let c = rng.vec(-10.0, 10.0);
        let s = rng.range(0.1, 3.0);
        tris.push([c + rng.vec(-s, s), c + rng.vec(-s, s), c + rng.vec(-s, s)]);
        tags.push(i as u32 % ntags);
    }
    (tris, tags)
}

/// Icosahedron subdivided `levels` times onto the unit sphere: 20·4^levels triangles.
fn icosphere(levels: u32) -> Vec<[DVec3; 3]> {
    let (v, t) = radiosity::modeling::primitives::icosphere(levels);
    t.iter()
        .map(|t| [v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]])
        .collect()
}

/// Checks one ray against brute force; returns a description of any disagreement.
#[allow(clippy::too_many_arguments)]
fn check_ray(
    bvh: &Bvh,
    tris: &[[DVec3; 3]],
    tags: &[u32],
    o: DVec3,
    d: DVec3,
    t_min: f64,
    t_max: f64,
    ignore: &[u32],
) -> Result<(), String> {
    let got = bvh.closest_hit(o, d, t_min, t_max, ignore);
    let want = brute(tris, tags, o, d, t_min, t_max, ignore);
    match (got, want) {
        (None, None) => {}
        (Some(h), Some((t, prim, u, v, front))) => {
            if !close(h.t, t, 1e-9) {
                return Err(format!("t {} vs {} (prims {} vs {prim})", h.t, t, h.prim));
            }
            // Equal distances (coincident triangles) may legitimately pick another prim.
            if h.prim != prim && !close(h.t, t, 1e-12) {
                return Err(format!("prim {} vs {prim} at t {} vs {t}", h.prim, h.t));
            }
            if h.prim == prim && (!close(h.u, u, 1e-7) || !close(h.v, v, 1e-7) || h.front != front) {
                return Err(format!("u/v/front {:?} vs {:?}", (h.u, h.v, h.front), (u, v, front)));
            }
            if ignore.contains(&bvh.tag(h.prim)) {
                return Err("ignored tag returned".into());
            }
        }
        (g, w) => return Err(format!("closest {g:?} vs brute {w:?}")),
    }
    let occ = bvh.occluded(o, d, t_min, t_max, ignore);
    if occ != want.is_some() {
        return Err(format!("occluded {occ} vs brute {}", want.is_some()));
    }
    Ok(())
}

/// A grid of `n`×`n` quads, each split into two triangles along a random diagonal, at
/// `p0 + i·ax + j·ay`. Returns the triangles and the vertex grid.
fn grid(rng: &mut Rng, n: usize, p0: DVec3, ax: DVec3, ay: DVec3) -> (Vec<[DVec3; 3]>, Vec<Vec<DVec3>>) {
    let verts: Vec<Vec<DVec3>> = (0..=n)
        .map(|i| (0..=n).map(|j| p0 + ax * i as f64 + ay * j as f64).collect())
        .collect();
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (a, b, c, d) = (verts[i][j], verts[i + 1][j], verts[i + 1][j + 1], verts[i][j + 1]);
            if rng.below(2) == 0 {
                tris.push([a, b, c]);
                tris.push([a, c, d]);
            } else {
                tris.push([a, b, d]);
                tris.push([b, c, d]);
            }
        }
    }
    (tris, verts)
}

// ---------------------------------------------------------------------------------------------
// Brute-force agreement
// ---------------------------------------------------------------------------------------------

#[test]
fn random_soups_match_brute_force() {
    let mut rng = Rng(0x5EED_0001);
    for &(n, rays) in &[
        (1, 2000),
        (2, 2000),
        (5, 2000),
        (10, 3000),
        (100, 3000),
        (1000, 3000),
        (20000, 2000),
    ] {
        let (tris, tags) = random_soup(&mut rng, n, 7);
        let bvh = Bvh::build(&tris, &tags);
        assert_eq!(bvh.len(), n);
        assert_eq!(bvh.triangle_count(), n);
        let mut hits = 0;
        for r in 0..rays {
            let o = rng.vec(-15.0, 15.0);
            // Aim at a random triangle half of the time so that hits are common.
            let d = if r % 2 == 0 {
                let t = &tris[rng.below(n)];
                let (a, b) = (rng.f(), rng.f());
                let (a, b) = if a + b > 1.0 { (1.0 - a, 1.0 - b) } else { (a, b) };
                (t[0] + (t[1] - t[0]) * a + (t[2] - t[0]) * b - o) * rng.range(0.2, 5.0)
            } else {
                rng.unit() * rng.range(0.1, 10.0)
            };
            let t_min = if r % 3 == 0 { 0.0 } else { rng.range(-1.0, 1.0) };
            let t_max = if r % 5 == 0 {
                f64::INFINITY
            } else {
                t_min + rng.range(0.0, 20.0)
            };
            let ignore: Vec<u32> = (0..r % 3).map(|_| rng.below(7) as u32).collect();
            if let Err(e) = check_ray(&bvh, &tris, &tags, o, d, t_min, t_max, &ignore) {
                panic!("n={n} ray {r}: {e} (o={o:?} d={d:?} t=({t_min},{t_max}) ignore={ignore:?})");
            }
            hits += bvh.closest_hit(o, d, t_min, t_max, &ignore).is_some() as usize;
        }
        assert!(hits > rays / 10, "n={n}: only {hits} hits, test too weak");
    }
}

#[test]
fn extreme_scales_and_offsets_match_brute_force() {
    // Tiny and huge scenes, and small triangles far from the origin (box sizes far below the f32
    // spacing of their coordinates): boxes stay conservative whatever the quantization.
    let mut rng = Rng(0x5CA1E);
    for &(scale, offset) in &[(1e-25, 0.0), (1e-6, 3.0e-2), (1.0, 1e5), (1e6, 0.0), (1e25, 1e27)] {
        let (unit, tags) = random_soup(&mut rng, 400, 5);
        let shift = DVec3::new(offset, -0.5 * offset, 0.25 * offset);
        let tris: Vec<[DVec3; 3]> = unit.iter().map(|t| t.map(|v| v * scale + shift)).collect();
        let bvh = Bvh::build(&tris, &tags);
        assert_eq!(bvh.triangle_count(), tris.len());
        for r in 0..1500 {
            let o = rng.vec(-15.0, 15.0) * scale + shift;
            let t = &tris[rng.below(tris.len())];
            let d = if r % 2 == 0 {
                (t[0] + t[1] + t[2]) / 3.0 - o
            } else {
                rng.unit() * scale
            };
            check_ray(&bvh, &tris, &tags, o, d, 0.0, f64::INFINITY, &[])
                .unwrap_or_else(|e| panic!("scale {scale} offset {offset} ray {r}: {e}"));
        }
    }
}

#[test]
fn barycentrics_reconstruct_hit_point() {
    let mut rng = Rng(7);
    let (tris, tags) = random_soup(&mut rng, 500, 1);
    let bvh = Bvh::build(&tris, &tags);
    let mut hits = 0;
    for _ in 0..5000 {
        let o = rng.vec(-15.0, 15.0);
        let d = (rng.vec(-8.0, 8.0) - o) * rng.range(0.5, 2.0);
        if let Some(h) = bvh.closest_hit(o, d, 0.0, f64::INFINITY, &[]) {
            let t = bvh.triangle(h.prim).unwrap();
            let p = t[0] * (1.0 - h.u - h.v) + t[1] * h.u + t[2] * h.v;
            assert!(
                (p - (o + d * h.t)).length() < 1e-9 * (1.0 + o.length()),
                "{p:?} vs {:?}",
                o + d * h.t
            );
            assert!(h.u >= 0.0 && h.v >= 0.0 && h.u + h.v <= 1.0 + 1e-12);
            hits += 1;
        }
    }
    assert!(hits > 500);
}

#[test]
fn coincident_and_deep_inputs_build_and_match() {
    let mut rng = Rng(99);
    // Many copies of one triangle (all centroids equal) plus exponentially spaced triangles
    // (which make binned SAH peel one triangle at a time and exercise the depth limit).
    let mut tris = vec![[DVec3::ZERO, DVec3::X, DVec3::Y]; 300];
    for i in 0..400 {
        let x = 1.1f64.powi(i);
        tris.push([
            DVec3::new(x, 0.0, 0.0),
            DVec3::new(x, 1.0, 0.0),
            DVec3::new(x, 0.0, 1.0),
        ]);
    }
    let tags: Vec<u32> = (0..tris.len() as u32).collect();
    let bvh = Bvh::build(&tris, &tags);
    assert_eq!(bvh.triangle_count(), tris.len());
    for r in 0..3000 {
        let (o, d) = if r % 2 == 0 {
            (
                DVec3::new(rng.range(-1.0, 2.0), rng.range(-1.0, 2.0), 3.0),
                DVec3::new(0.01, 0.02, -1.0),
            )
        } else {
            let x = 1.1f64.powf(rng.range(0.0, 400.0));
            (
                DVec3::new(-5.0, rng.range(0.0, 1.0) * 0.5, rng.range(0.0, 1.0) * 0.5),
                DVec3::new(x + 5.0, 0.0, 0.0),
            )
        };
        check_ray(&bvh, &tris, &tags, o, d, 0.0, f64::INFINITY, &[]).unwrap_or_else(|e| panic!("ray {r}: {e}"));
    }
}

// ---------------------------------------------------------------------------------------------
// Watertightness
// ---------------------------------------------------------------------------------------------

#[test]
fn rays_through_shared_edges_and_vertices_never_miss() {
    let mut rng = Rng(0xED6E);
    let s2 = std::f64::consts::FRAC_1_SQRT_2;
    let planes = [
        // Axis-aligned with f32-exact coordinates: leaf boxes end exactly on the edges.
        (DVec3::ZERO, DVec3::X, DVec3::Y),
        (DVec3::new(3.0, -2.0, 1.0), DVec3::Z * 0.5, DVec3::Y * 0.25),
        // Tilted, with coordinates that no float represents exactly.
        (
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(s2, s2, 0.0) * 0.1,
            DVec3::new(-0.3, 0.3, 0.9).normalize() * 0.1,
        ),
        (
            DVec3::new(-7.3, 1e3 / 3.0, 2.2),
            DVec3::new(1.0, 2.0, 3.0) / 7.0,
            DVec3::new(3.0, 0.0, -1.0) / 11.0,
        ),
    ];
    for (pi, &(p0, ax, ay)) in planes.iter().enumerate() {
        let n = 40;
        let (tris, verts) = grid(&mut rng, n, p0, ax, ay);
        let tags: Vec<u32> = (0..tris.len() as u32).map(|i| i / 2).collect();
        let bvh = Bvh::build(&tris, &tags);
        let normal = ax.cross(ay).normalize();
        let scale = ax.length() * n as f64;
        for r in 0..40_000 {
            // Step 1: a target on an interior edge (row, column or diagonal) or an interior vertex.
            let i = 1 + rng.below(n - 1);
            let j = 1 + rng.below(n - 1);
            let s = if r % 4 == 0 {
                0.0
            } else if r % 4 == 1 {
                0.5
            } else {
                rng.f()
            };
            let target = match r % 3 {
                0 => verts[i][j] + (verts[i + 1][j] - verts[i][j]) * s,
                1 => verts[i][j] + (verts[i][j + 1] - verts[i][j]) * s,
                _ => verts[i][j] + (verts[i + 1][j + 1] - verts[i][j]) * s,
            };
            // Step 2: from either side, sometimes axis-parallel, sometimes grazing.
            let dir = match r % 5 {
                0 => -normal,
                1 => normal,
                2 => (rng.unit() * 0.02 + if rng.below(2) == 0 { normal } else { -normal }).normalize(),
                _ => {
                    let u = rng.unit();
                    if u.dot(normal).abs() < 0.05 {
                        u + normal * 0.05
                    } else {
                        u
                    }
                }
            };
            let o = target - dir * scale * rng.range(0.1, 2.0);
            let d = dir * rng.range(0.5, 3.0);
            let h = bvh.closest_hit(o, d, 0.0, f64::INFINITY, &[]);
            assert!(h.is_some(), "plane {pi} ray {r}: miss through {target:?} from {o:?}");
            let expect = (target - o).dot(normal) / d.dot(normal);
            assert!(
                close(h.unwrap().t, expect, 1e-9),
                "plane {pi} ray {r}: t {} vs {expect}",
                h.unwrap().t
            );
            assert!(
                bvh.occluded(o, d, 0.0, expect * 1.001, &[]),
                "plane {pi} ray {r}: occluded missed"
            );
        }
    }
}

#[test]
fn axis_parallel_rays_hit_grid_edges_and_vertices() {
    // Unit-spaced grid in z = 0: rays along −z exactly through grid lines and vertices, with
    // origins on the very planes where leaf boxes end (the NaN case of the slab test).
    let mut rng = Rng(4);
    let n = 32;
    let (tris, _) = grid(&mut rng, n, DVec3::ZERO, DVec3::X, DVec3::Y);
    let tags = vec![0; tris.len()];
    let bvh = Bvh::build(&tris, &tags);
    for i in 1..n {
        for j in 0..4 * n {
            let y = j as f64 / 4.0 + 0.001;
            for (o, d) in [
                (DVec3::new(i as f64, y, 1.0), DVec3::new(0.0, 0.0, -1.0)),
                (DVec3::new(i as f64, y, -1.0), DVec3::new(-0.0, 0.0, 2.0)),
                (DVec3::new(y, i as f64, 1.0), DVec3::new(0.0, -0.0, -0.5)),
            ] {
                let h = bvh.closest_hit(o, d, 0.0, f64::INFINITY, &[]);
                assert!(h.is_some(), "miss at {o:?} {d:?}");
                assert!(bvh.occluded(o, d, 0.0, 10.0, &[]));
            }
        }
        for j in 1..n {
            let o = DVec3::new(i as f64, j as f64, 5.0);
            assert!(
                bvh.closest_hit(o, DVec3::NEG_Z, 0.0, f64::INFINITY, &[]).is_some(),
                "vertex {i},{j}"
            );
            assert!(bvh.occluded(o, DVec3::NEG_Z, 0.0, 6.0, &[]));
        }
    }
}

#[test]
fn closed_sphere_is_watertight() {
    let mut rng = Rng(0x5F);
    let tris = icosphere(4);
    let tags: Vec<u32> = (0..tris.len() as u32).collect();
    let bvh = Bvh::build(&tris, &tags);
    for r in 0..100_000 {
        let o = rng.in_ball(0.9);
        // Aim at vertices and edge points half of the time, else anywhere.
        let t = &tris[rng.below(tris.len())];
        let d = match r % 4 {
            0 => t[rng.below(3)] - o,
            1 => (t[0] + t[1]) * 0.5 - o,
            2 => t[1] + (t[2] - t[1]) * rng.f() - o,
            _ => rng.unit(),
        };
        let h = bvh.closest_hit(o, d, 0.0, f64::INFINITY, &[]);
        assert!(h.is_some(), "ray {r} from inside escaped: o={o:?} d={d:?}");
        assert!(!h.unwrap().front, "from inside the back side is seen");
        assert!(bvh.occluded(o, d * 3.0, 0.0, 1.0, &[]), "ray {r}: occluded escaped");
    }
}

// ---------------------------------------------------------------------------------------------
// Semantics
// ---------------------------------------------------------------------------------------------

fn quad(z: f64) -> [[DVec3; 3]; 2] {
    let p = |x: f64, y: f64| DVec3::new(x, y, z);
    [
        [p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0)],
        [p(0.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)],
    ]
}

#[test]
fn ignore_tags_skip_surfaces() {
    let tris: Vec<[DVec3; 3]> = [quad(0.0), quad(1.0), quad(2.0)].concat();
    let tags = [10, 10, 20, 20, 30, 30];
    let bvh = Bvh::build(&tris, &tags);
    let o = DVec3::new(0.3, 0.6, -1.0);
    let d = DVec3::Z;
    let tag_of = |h: Option<Hit>| h.map(|h| bvh.tag(h.prim));
    assert_eq!(tag_of(bvh.closest_hit(o, d, 0.0, f64::INFINITY, &[])), Some(10));
    assert_eq!(tag_of(bvh.closest_hit(o, d, 0.0, f64::INFINITY, &[99])), Some(10));
    assert_eq!(tag_of(bvh.closest_hit(o, d, 0.0, f64::INFINITY, &[10])), Some(20));
    assert_eq!(tag_of(bvh.closest_hit(o, d, 0.0, f64::INFINITY, &[20, 10])), Some(30));
    assert_eq!(tag_of(bvh.closest_hit(o, d, 0.0, f64::INFINITY, &[10, 20, 30])), None);
    // A segment from the first surface to the third is blocked only by the second.
    assert!(bvh.occluded(o, d, 1.0, 3.0, &[10, 30]));
    assert!(!bvh.occluded(o, d, 0.0, 3.0 + 1e-9, &[10, 20, 30]));
    assert!(!bvh.occluded(o, d, 0.0, 10.0, &[10, 20, 30]));
    // The same through the batch interface.
    let rays = [
        Ray::new(o, d, 0.0, 10.0),
        Ray::new(o, d, 0.0, 10.0).ignoring(&[10, 20]),
        Ray::segment(DVec3::new(0.3, 0.6, 0.0), DVec3::new(0.3, 0.6, 2.0), 10, 30),
        Ray::segment(DVec3::new(0.3, 0.6, 0.0), DVec3::new(0.3, 0.6, 1.0), 10, 20),
        Ray::new(o, d, 0.0, 1.5).ignoring(&[10]),
        Ray::new(o, d, 0.0, 2.5).ignoring(&[10]),
        Ray::new(o, d, 0.0, 2.5).ignoring(&[10, NO_TAG]),
    ];
    let mut occ = vec![false; rays.len()];
    bvh.occluded_batch(&rays, &mut occ);
    assert_eq!(occ, [true, true, true, false, false, true, true]);
    let mut hits = vec![None; rays.len()];
    bvh.closest_hit_batch(&rays, &mut hits);
    let tags: Vec<Option<u32>> = hits.iter().map(|h| tag_of(*h)).collect();
    assert_eq!(tags, [Some(10), Some(30), Some(20), None, None, Some(20), Some(20)]);
}

#[test]
fn front_flag_follows_winding() {
    // Counter-clockwise seen from +z: normal +z.
    let tris = [[DVec3::ZERO, DVec3::new(2.0, 0.0, 0.0), DVec3::new(0.0, 2.0, 0.0)]];
    let bvh = Bvh::build(&tris, &[0]);
    let down = bvh.closest_hit(
        DVec3::new(0.5, 0.5, 3.0),
        DVec3::new(0.1, 0.0, -7.0),
        0.0,
        f64::INFINITY,
        &[],
    );
    let h = down.expect("hit from above");
    assert!(h.front);
    assert!(close(h.t, 3.0 / 7.0, 1e-12));
    let up = bvh.closest_hit(
        DVec3::new(0.5, 0.5, -3.0),
        DVec3::new(0.0, 0.1, 0.5),
        0.0,
        f64::INFINITY,
        &[],
    );
    assert!(!up.expect("hit from below").front);
    // Barycentrics of an exact point: (0.5, 0.5) = 0.25·v1 + 0.25·v2 → u = v = 0.25.
    let h = bvh
        .closest_hit(DVec3::new(0.5, 0.5, 1.0), DVec3::NEG_Z, 0.0, f64::INFINITY, &[])
        .unwrap();
    assert_eq!((h.t, h.prim, h.u, h.v, h.front), (1.0, 0, 0.25, 0.25, true));
}

#[test]
fn t_interval_is_open() {
    let tris = quad(0.0);
    let bvh = Bvh::build(&tris, &[1, 1]);
    let o = DVec3::new(0.25, 0.75, 1.0);
    let d = DVec3::NEG_Z;
    let inf = f64::INFINITY;
    let h = bvh.closest_hit(o, d, 0.0, inf, &[]).unwrap();
    assert_eq!(h.t, 1.0);
    let above = 1.0 + f64::EPSILON;
    let below = 1.0 - f64::EPSILON / 2.0;
    assert!(bvh.closest_hit(o, d, 0.0, 1.0, &[]).is_none());
    assert!(!bvh.occluded(o, d, 0.0, 1.0, &[]));
    assert!(bvh.closest_hit(o, d, 0.0, above, &[]).is_some());
    assert!(bvh.occluded(o, d, 0.0, above, &[]));
    assert!(bvh.closest_hit(o, d, 1.0, inf, &[]).is_none());
    assert!(!bvh.occluded(o, d, 1.0, inf, &[]));
    assert!(bvh.closest_hit(o, d, below, inf, &[]).is_some());
    assert!(bvh.occluded(o, d, below, 2.0, &[]));
    // Behind the origin only with a negative t_min; empty or reversed intervals hit nothing.
    assert!(bvh.closest_hit(o, -d, 0.0, inf, &[]).is_none());
    assert_eq!(bvh.closest_hit(o, -d, -2.0, inf, &[]).map(|h| h.t), Some(-1.0));
    assert!(bvh.closest_hit(o, d, 2.0, 0.5, &[]).is_none());
    assert!(!bvh.occluded(o, d, 0.5, 0.5, &[]));
    // Non-finite rays are rejected, not propagated.
    assert!(bvh
        .closest_hit(DVec3::new(f64::NAN, 0.0, 1.0), d, 0.0, inf, &[])
        .is_none());
    assert!(!bvh.occluded(o, DVec3::ZERO, 0.0, inf, &[]));
    assert!(!bvh.occluded(o, d, f64::NAN, inf, &[]));
}

#[test]
fn degenerate_triangles_are_never_hit() {
    let p = DVec3::new;
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    let tris = vec![
        [p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.0, 1.0, 0.0)], // valid
        [p(0.0, 0.0, 1.0), p(1.0, 1.0, 1.0), p(2.0, 2.0, 1.0)], // collinear
        [p(0.5, 0.5, 2.0), p(0.5, 0.5, 2.0), p(0.0, 1.0, 2.0)], // repeated vertex
        [p(0.2, 0.2, 3.0), p(0.2, 0.2, 3.0), p(0.2, 0.2, 3.0)], // a point
        [p(0.0, 0.0, 4.0), p(nan, 0.0, 4.0), p(0.0, 1.0, 4.0)], // NaN
        [p(0.0, 0.0, 5.0), p(inf, 0.0, 5.0), p(0.0, 1.0, 5.0)], // infinite
        [p(-inf, 0.0, 6.0), p(1.0, -inf, 6.0), p(0.0, 1.0, inf)],
        [p(0.0, 0.0, 7.0), p(1.0, 1e-20, 7.0), p(0.5, 0.0, 7.0)], // sliver below rounding
        [p(0.0, 0.0, 8.0), p(1.0, 0.0, 8.0), p(0.0, 1.0, 8.0)],   // valid
    ];
    let tags: Vec<u32> = (0..tris.len() as u32).collect();
    let bvh = Bvh::build(&tris, &tags);
    assert_eq!(bvh.len(), 9);
    assert_eq!(bvh.triangle_count(), 2);
    for prim in 1..8 {
        assert!(bvh.triangle(prim).is_none(), "prim {prim} kept");
        assert_eq!(bvh.tag(prim), prim);
    }
    assert_eq!(bvh.triangle(8), Some(tris[8]));
    let (lo, hi) = bvh.bounds().unwrap();
    assert!(lo.cmple(DVec3::ZERO).all() && hi.cmpge(p(1.0, 1.0, 8.0)).all() && hi.z < 8.1);
    let mut rng = Rng(3);
    for _ in 0..5000 {
        let o = p(rng.range(-0.5, 2.5), rng.range(-0.5, 2.5), rng.range(-1.0, 10.0));
        let d = rng.unit();
        for h in [
            bvh.closest_hit(o, d, 0.0, inf, &[]),
            bvh.closest_hit(o, d, 0.0, inf, &[0, 8]),
        ]
        .into_iter()
        .flatten()
        {
            assert!(h.prim == 0 || h.prim == 8, "degenerate prim {} hit", h.prim);
        }
        assert!(!bvh.occluded(o, d, 0.0, inf, &[0, 8]));
    }
    // Straight through the collinear and repeated-vertex triangles.
    assert!(bvh.closest_hit(p(0.5, 0.5, 2.5), DVec3::NEG_Z, 0.0, 1.0, &[]).is_none());
    assert_eq!(
        bvh.closest_hit(p(0.2, 0.2, 7.5), DVec3::NEG_Z, 0.0, inf, &[])
            .map(|h| h.prim),
        Some(0)
    );
    // Only degenerate input: an empty tree.
    let bad = Bvh::build(&tris[1..8], &tags[1..8]);
    assert_eq!((bad.len(), bad.triangle_count(), bad.node_count()), (7, 0, 0));
    assert!(bad.bounds().is_none());
    assert!(bad.closest_hit(p(0.5, 0.5, 9.0), DVec3::NEG_Z, 0.0, inf, &[]).is_none());
}

#[test]
fn empty_bvh_hits_nothing() {
    let bvh = Bvh::build(&[], &[]);
    assert!(bvh.is_empty());
    assert_eq!((bvh.len(), bvh.triangle_count(), bvh.node_count()), (0, 0, 0));
    assert!(bvh.bounds().is_none());
    assert!(bvh
        .closest_hit(DVec3::ZERO, DVec3::X, 0.0, f64::INFINITY, &[])
        .is_none());
    assert!(!bvh.occluded(DVec3::ZERO, DVec3::X, 0.0, f64::INFINITY, &[]));
    let rays = vec![Ray::new(DVec3::ZERO, DVec3::Y, 0.0, 1.0); 3];
    let mut occ = vec![true; 3];
    bvh.occluded_batch(&rays, &mut occ);
    assert_eq!(occ, [false; 3]);
    bvh.occluded_batch(&[], &mut []);
}

#[test]
fn tiny_scenes() {
    // One triangle (a root leaf) and ten triangles.
    let mut rng = Rng(10);
    for n in [1usize, 3, 4, 5, 10] {
        let (tris, tags) = random_soup(&mut rng, n, 3);
        let bvh = Bvh::build(&tris, &tags);
        assert!(bvh.node_count() >= 1);
        for r in 0..2000 {
            let o = rng.vec(-15.0, 15.0);
            let t = &tris[rng.below(n)];
            let d = if r % 2 == 0 {
                (t[0] + t[1] + t[2]) / 3.0 - o
            } else {
                rng.unit()
            };
            check_ray(&bvh, &tris, &tags, o, d, 0.0, f64::INFINITY, &[]).unwrap_or_else(|e| panic!("n={n}: {e}"));
        }
    }
}

#[test]
fn axis_parallel_rays_match_brute_force() {
    // Axis-aligned quads on a half-integer lattice, so that box faces, triangle edges and ray
    // origins coincide; rays have exact ±0 components.
    let mut rng = Rng(0xA11);
    let mut tris = Vec::new();
    for _ in 0..300 {
        let c = DVec3::new(rng.below(16) as f64, rng.below(16) as f64, rng.below(16) as f64) * 0.5;
        let (a, b) = match rng.below(3) {
            0 => (DVec3::X, DVec3::Y),
            1 => (DVec3::Y, DVec3::Z),
            _ => (DVec3::Z, DVec3::X),
        };
        let s = (1 + rng.below(3)) as f64 * 0.5;
        let (p0, p1, p2, p3) = (c, c + a * s, c + (a + b) * s, c + b * s);
        tris.push([p0, p1, p2]);
        tris.push([p0, p2, p3]);
    }
    let tags: Vec<u32> = (0..tris.len() as u32).map(|i| i / 2).collect();
    let bvh = Bvh::build(&tris, &tags);
    let axes = [
        DVec3::X,
        DVec3::NEG_X,
        DVec3::Y,
        DVec3::NEG_Y,
        DVec3::Z,
        DVec3::NEG_Z,
        DVec3::new(-0.0, 0.0, 1.0),
    ];
    let mut hits = 0;
    for r in 0..20_000 {
        let q = |rng: &mut Rng| {
            if r % 2 == 0 {
                rng.below(20) as f64 * 0.25 - 0.5
            } else {
                rng.range(-0.5, 8.5)
            }
        };
        let o = DVec3::new(q(&mut rng), q(&mut rng), q(&mut rng));
        let d = axes[r % axes.len()] * (1 + r % 3) as f64;
        let ignore: Vec<u32> = if r % 4 == 0 {
            vec![rng.below(300) as u32]
        } else {
            vec![]
        };
        check_ray(&bvh, &tris, &tags, o, d, 0.0, f64::INFINITY, &ignore).unwrap_or_else(|e| panic!("ray {r}: {e}"));
        hits += bvh.occluded(o, d, 0.0, f64::INFINITY, &ignore) as usize;
    }
    assert!(hits > 2000, "only {hits} hits");
}

// ---------------------------------------------------------------------------------------------
// Determinism and batches
// ---------------------------------------------------------------------------------------------

#[test]
fn same_results_with_one_or_two_threads() {
    let mut rng = Rng(0xD37);
    // Large enough for parallel subtrees and parallel binning.
    let (tris, tags) = random_soup(&mut rng, 300_000, 1000);
    let pool = |n| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
    let one = pool(1).install(|| Bvh::build(&tris, &tags));
    let two = pool(2).install(|| Bvh::build(&tris, &tags));
    assert_eq!(one.node_count(), two.node_count());
    assert_eq!(one.bounds(), two.bounds());
    let rays: Vec<Ray> = (0..20_000)
        .map(|i| {
            let o = rng.vec(-12.0, 12.0);
            Ray::new(o, rng.unit() * 3.0, 0.0, if i % 2 == 0 { f64::INFINITY } else { 2.0 })
                .ignoring(&[rng.below(1000) as u32])
        })
        .collect();
    let mut h1 = vec![None; rays.len()];
    let mut h2 = vec![None; rays.len()];
    pool(1).install(|| one.closest_hit_batch(&rays, &mut h1));
    pool(2).install(|| two.closest_hit_batch(&rays, &mut h2));
    assert_eq!(h1, h2);
    assert!(h1.iter().filter(|h| h.is_some()).count() > 1000);
    let mut o1 = vec![false; rays.len()];
    let mut o2 = vec![false; rays.len()];
    pool(1).install(|| one.occluded_batch(&rays, &mut o1));
    pool(2).install(|| two.occluded_batch(&rays, &mut o2));
    assert_eq!(o1, o2);
    // Batches agree with single queries, and occlusion with closest hits.
    for (i, r) in rays.iter().enumerate().step_by(7) {
        assert_eq!(two.closest_hit(r.origin, r.dir, r.t_min, r.t_max, r.ignored()), h2[i]);
        assert_eq!(two.occluded(r.origin, r.dir, r.t_min, r.t_max, r.ignored()), o2[i]);
        assert_eq!(o2[i], h2[i].is_some());
    }
}

#[test]
fn batch_queries_match_single_queries() {
    // More rays than one rayon task holds, some invalid (NaN, zero direction, empty interval),
    // with ignore tags: the interleaved batch must agree with the single queries ray by ray.
    let mut rng = Rng(0xBA7C);
    let (tris, tags) = random_soup(&mut rng, 3000, 50);
    let bvh = Bvh::build(&tris, &tags);
    let rays: Vec<Ray> = (0..5000)
        .map(|i| {
            let o = rng.vec(-12.0, 12.0);
            let t = &tris[rng.below(tris.len())];
            let d = if i % 2 == 0 {
                (t[0] + t[1] + t[2]) / 3.0 - o
            } else {
                rng.unit() * 5.0
            };
            let ignore = [
                rng.below(50) as u32,
                if i % 3 == 0 { NO_TAG } else { rng.below(50) as u32 },
            ];
            match i % 37 {
                0 => Ray::new(DVec3::new(f64::NAN, 0.0, 0.0), d, 0.0, 1.0),
                1 => Ray::new(o, DVec3::ZERO, 0.0, 1.0),
                2 => Ray::new(o, d, 1.0, 0.5),
                _ => Ray {
                    ignore,
                    ..Ray::new(o, d, 0.0, rng.range(0.2, 1.5))
                },
            }
        })
        .collect();
    let mut occ = vec![true; rays.len()];
    bvh.occluded_batch(&rays, &mut occ);
    let mut hits = vec![None; rays.len()];
    bvh.closest_hit_batch(&rays, &mut hits);
    let mut blocked = 0;
    for (i, r) in rays.iter().enumerate() {
        assert_eq!(
            occ[i],
            bvh.occluded(r.origin, r.dir, r.t_min, r.t_max, r.ignored()),
            "ray {i}"
        );
        assert_eq!(
            hits[i],
            bvh.closest_hit(r.origin, r.dir, r.t_min, r.t_max, r.ignored()),
            "ray {i}"
        );
        assert_eq!(occ[i], hits[i].is_some(), "ray {i}");
        blocked += occ[i] as usize;
    }
    assert!(blocked > 500 && blocked < 4500, "{blocked} blocked: test too weak");
}

#[test]
fn bvh_is_send_and_sync() {
    fn check<T: Send + Sync + Clone>() {}
    check::<Bvh>();
}
