//! Shafts between two boxes, for culling the occluders of a pair of patches.
//!
//! Haines & Wallace, "Shaft culling for efficient ray-cast radiosity", *Photorealistic Rendering
//! in Computer Graphics* (Eurographics Workshop on Rendering 1991): the convex hull of two
//! axis-aligned boxes is bounded by the faces of their union box and by planes through the
//! edges of the two boxes, one for every pair of adjacent union faces that belong to different
//! boxes. Every segment between a point of one box and a point of the other lies in the shaft, so
//! a pair of patches whose shaft holds no occluder sees itself wholly, and so does every pair of
//! their parts (their boxes, hence their shafts, are inside).
//!
//! The tests are conservative: a box or triangle is ruled out only when one bounding plane has it
//! wholly on its outer side or on the plane itself (within `eps`). Something lying in a bounding
//! plane (a wall that a floor patch touches) can block only segments in that plane, which have no
//! area, so it does not count.

use glam::DVec3;

/// The shaft between two boxes (see the module documentation).
#[derive(Debug, Clone)]
pub struct Shaft {
    lo: DVec3,
    hi: DVec3,
    /// Bounding planes (n, d) besides the union box: a point x is outside when n·x − d > 0.
    planes: [(DVec3, f64); 12],
    count: usize,
    eps: f64,
}

impl Shaft {
    /// The shaft between the boxes `a` and `b` (each `(min, max)`); things within `eps` of its
    /// boundary count as outside.
    pub fn between(a: (DVec3, DVec3), b: (DVec3, DVec3), eps: f64) -> Shaft {
        let lo = a.0.min(b.0);
        let hi = a.1.max(b.1);
        // owner of each union face: Some(0) box a, Some(1) box b, None both reach it
        let side = |bx: (DVec3, DVec3), axis: usize, s: usize| if s == 0 { bx.0[axis] } else { bx.1[axis] };
        let owner = |axis: usize, s: usize| {
            let (ea, eb) = (side(a, axis, s), side(b, axis, s));
            let beyond = if s == 0 { ea < eb } else { ea > eb };
            if ea == eb {
                None
            } else if beyond {
                Some(0)
            } else {
                Some(1)
            }
        };
        let mut planes = [(DVec3::ZERO, 0.0); 12];
        let mut count = 0;
        for a1 in 0..3 {
            for a2 in a1 + 1..3 {
                for s1 in 0..2 {
                    for s2 in 0..2 {
                        match (owner(a1, s1), owner(a2, s2)) {
                            (Some(o1), Some(o2)) if o1 != o2 => {}
                            _ => continue,
                        }
                        // the edges of a and b at (a1 side s1, a2 side s2), along the third axis
                        let pa = (side(a, a1, s1), side(a, a2, s2));
                        let pb = (side(b, a1, s1), side(b, a2, s2));
                        let corner = (
                            if s1 == 0 { lo[a1] } else { hi[a1] },
                            if s2 == 0 { lo[a2] } else { hi[a2] },
                        );
                        // the 2-D line through pa and pb, normal toward the union corner
                        let (dx, dy) = (pb.0 - pa.0, pb.1 - pa.1);
                        let (mut nx, mut ny) = (dy, -dx);
                        let toward = nx * (corner.0 - pa.0) + ny * (corner.1 - pa.1);
                        if toward == 0.0 || !toward.is_finite() {
                            continue;
                        }
                        if toward < 0.0 {
                            nx = -nx;
                            ny = -ny;
                        }
                        let len = (nx * nx + ny * ny).sqrt();
                        let mut n = DVec3::ZERO;
                        n[a1] = nx / len;
                        n[a2] = ny / len;
                        let d = n[a1] * pa.0 + n[a2] * pa.1;
                        planes[count] = (n, d);
                        count += 1;
                    }
                }
            }
        }
        Shaft {
            lo,
            hi,
            planes,
            count,
            eps,
        }
    }

    /// Whether the box (min, max) may hold a point strictly inside the shaft.
    pub fn may_meet_box(&self, lo: DVec3, hi: DVec3) -> bool {
        for a in 0..3 {
            if hi[a] <= self.lo[a] + self.eps || lo[a] >= self.hi[a] - self.eps {
                return false;
            }
        }
        for &(n, d) in &self.planes[..self.count] {
            // the box corner deepest inside the plane
            let x = DVec3::new(
                if n.x > 0.0 { lo.x } else { hi.x },
                if n.y > 0.0 { lo.y } else { hi.y },
                if n.z > 0.0 { lo.z } else { hi.z },
            );
            if n.dot(x) - d >= -self.eps {
                return false;
            }
        }
        true
    }

    /// Whether the triangle may hold a point strictly inside the shaft.
    pub fn may_meet_triangle(&self, v: &[DVec3; 3]) -> bool {
        for a in 0..3 {
            if v.iter().all(|p| p[a] <= self.lo[a] + self.eps) || v.iter().all(|p| p[a] >= self.hi[a] - self.eps) {
                return false;
            }
        }
        for &(n, d) in &self.planes[..self.count] {
            if v.iter().all(|&p| n.dot(p) - d >= -self.eps) {
                return false;
            }
        }
        true
    }

    /// Whether the point is strictly inside (by more than `eps`).
    pub fn contains(&self, x: DVec3) -> bool {
        (0..3).all(|a| x[a] > self.lo[a] + self.eps && x[a] < self.hi[a] - self.eps)
            && self.planes[..self.count].iter().all(|&(n, d)| n.dot(x) - d < -self.eps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::sampling::Rng;

    fn random_box(rng: &mut Rng, flat: Option<usize>) -> (DVec3, DVec3) {
        let c = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 10.0 - 5.0;
        let mut h = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 2.0;
        if let Some(a) = flat {
            h[a] = 0.0;
        }
        (c - h, c + h)
    }

    fn point_in(rng: &mut Rng, b: (DVec3, DVec3)) -> DVec3 {
        b.0 + (b.1 - b.0) * DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64())
    }

    /// Every segment between the boxes stays in the shaft (no bounding plane has a point of it
    /// outside), and a small box around such a point is never ruled out.
    #[test]
    fn segments_between_the_boxes_stay_inside() {
        let mut rng = Rng::keyed(&[7, 1]);
        for case in 0..2000 {
            let flat = [None, Some(0), Some(1), Some(2)][case % 4];
            let (a, b) = (
                random_box(&mut rng, flat),
                random_box(&mut rng, flat.map(|f| (f + case / 4) % 3)),
            );
            let shaft = Shaft::between(a, b, 0.0);
            for _ in 0..20 {
                let (x, y) = (point_in(&mut rng, a), point_in(&mut rng, b));
                let t = rng.next_f64();
                let p = x + (y - x) * t;
                for &(n, d) in &shaft.planes[..shaft.count] {
                    assert!(n.dot(p) - d <= 1e-9, "case {case}: segment point outside a plane");
                }
                let e = DVec3::splat(1e-6);
                assert!(
                    shaft.may_meet_box(p - e, p + e),
                    "case {case}: box around a segment point culled"
                );
                let tri = [p - e, p + DVec3::new(1e-6, -1e-6, 0.0), p + DVec3::new(0.0, 1e-6, 1e-6)];
                assert!(
                    shaft.may_meet_triangle(&tri),
                    "case {case}: triangle at a segment point culled"
                );
            }
        }
    }

    /// [`crate::geometry::bvh::Bvh::any_in_region`] finds what brute force finds: with boxes as
    /// the region, some valid, not ignored triangle whose box meets it.
    #[test]
    fn bvh_region_query_matches_brute_force() {
        use crate::geometry::bvh::Bvh;
        let mut rng = Rng::keyed(&[7, 2]);
        let tris: Vec<[DVec3; 3]> = (0..3000)
            .map(|_| {
                let c = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 20.0;
                let mut corner = || c + DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 0.5;
                [corner(), corner(), corner()]
            })
            .collect();
        let tags: Vec<u32> = (0..tris.len() as u32).map(|i| i % 7).collect();
        let bvh = Bvh::build(&tris, &tags);
        let overlaps = |lo: DVec3, hi: DVec3, a: DVec3, b: DVec3| (0..3).all(|k| lo[k] <= b[k] && hi[k] >= a[k]);
        let mut found = 0;
        for case in 0..400 {
            let c = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 20.0;
            let h = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 0.6;
            let (a, b) = (c - h, c + h);
            let ignore = [case % 7, (case + 3) % 7];
            let tri_meets = |v: &[DVec3; 3]| overlaps(v[0].min(v[1]).min(v[2]), v[0].max(v[1]).max(v[2]), a, b);
            let brute = tris
                .iter()
                .zip(&tags)
                .any(|(t, tag)| !ignore.contains(tag) && tri_meets(t));
            let tree = bvh.any_in_region(&ignore, |lo, hi| overlaps(lo, hi, a, b), tri_meets);
            assert_eq!(tree, brute, "case {case}");
            found += brute as usize;
        }
        assert!(found > 50 && found < 350, "cases with a hit: {found}");
    }

    /// 4,000 random triangles of size about 1.5 in a cube of side 20, tagged 0–4.
    fn soup(rng: &mut Rng) -> crate::geometry::bvh::Bvh {
        let tris: Vec<[DVec3; 3]> = (0..4000)
            .map(|_| {
                let c = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 20.0 - 10.0;
                let mut corner = || c + (DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) - 0.5) * 1.5;
                [corner(), corner(), corner()]
            })
            .collect();
        let tags: Vec<u32> = (0..tris.len() as u32).map(|i| i % 5).collect();
        crate::geometry::bvh::Bvh::build(&tris, &tags)
    }

    /// Rays between two boxes, tested against only the triangles that may meet the boxes'
    /// shaft, are blocked exactly when the whole BVH says so.
    #[test]
    fn rays_against_the_shaft_list_match_the_bvh() {
        let mut rng = Rng::keyed(&[7, 3]);
        let bvh = soup(&mut rng);
        let (mut listed, mut blocked, mut rays) = (0, 0, 0);
        let mut list = Vec::new();
        for case in 0..600 {
            let flat = [None, Some(0), Some(1), Some(2)][case % 4];
            let (a, b) = (random_box(&mut rng, flat), random_box(&mut rng, flat));
            let shaft = Shaft::between(a, b, 1e-9);
            let ignore = [case as u32 % 5];
            if !bvh.region_triangles(
                &ignore,
                |lo, hi| shaft.may_meet_box(lo, hi),
                |v| shaft.may_meet_triangle(v),
                40,
                &mut list,
            ) {
                continue;
            }
            listed += 1;
            for _ in 0..50 {
                let (x, y) = (point_in(&mut rng, a), point_in(&mut rng, b));
                let full = bvh.occluded(x, y - x, 1e-9, 1.0 - 1e-9, &ignore);
                assert_eq!(
                    bvh.occluded_among(&list, x, y - x, 1e-9, 1.0 - 1e-9),
                    full,
                    "case {case}"
                );
                blocked += full as usize;
                rays += 1;
            }
        }
        assert!(
            listed > 100 && blocked > rays / 20 && blocked < rays,
            "{listed} shafts listed, {blocked} of {rays} rays blocked"
        );
    }

    /// Every segment from a part of a box lies in the box's shaft, so the box's list of
    /// triangles, filtered by the part's shaft, still holds every triangle such a segment can
    /// hit: rays against the filtered list answer as the whole BVH does. (The part's own region
    /// query may list a few more: the two shafts are conservative in different ways, and what
    /// only the part's shaft admits lies outside the hull that the segments fill.) This is what
    /// a pair hands down to the pairs of its parts in hierarchical refinement.
    #[test]
    fn a_parts_occluders_are_the_filtered_list_of_the_whole() {
        let mut rng = Rng::keyed(&[7, 4]);
        let bvh = soup(&mut rng);
        let (mut whole, mut part, mut filtered) = (Vec::new(), Vec::new(), Vec::new());
        let (mut compared, mut fewer, mut blocked, mut rays) = (0, 0, 0, 0);
        for case in 0..600 {
            let flat = [None, Some(0), Some(1), Some(2)][case % 4];
            let (a, b) = (random_box(&mut rng, flat), random_box(&mut rng, flat));
            let ignore = [case as u32 % 5];
            let query = |a: (DVec3, DVec3), out: &mut Vec<u32>| {
                let shaft = Shaft::between(a, b, 1e-9);
                bvh.region_triangles(
                    &ignore,
                    |lo, hi| shaft.may_meet_box(lo, hi),
                    |v| shaft.may_meet_triangle(v),
                    60,
                    out,
                )
            };
            if !query(a, &mut whole) {
                continue;
            }
            // a quarter of the box (a quadtree child), in a random corner
            let (mid, k) = ((a.0 + a.1) * 0.5, rng.below(4));
            let (mut lo, mut hi) = (a.0, mid);
            for axis in 0..2 {
                if k >> axis & 1 == 1 {
                    lo[axis] = mid[axis];
                    hi[axis] = a.1[axis];
                }
            }
            hi.z = a.1.z;
            assert!(query((lo, hi), &mut part));
            let shaft = Shaft::between((lo, hi), b, 1e-9);
            bvh.region_triangles_among(&whole, |v| shaft.may_meet_triangle(v), &mut filtered);
            // the filtered list is the part's own, less some that only the part's shaft admits
            let mut own = part.iter().peekable();
            for t in &filtered {
                while own.next_if(|&u| u != t).is_some() {}
                assert_eq!(own.next(), Some(t), "case {case}: {filtered:?} is not within {part:?}");
            }
            for _ in 0..50 {
                let (x, y) = (point_in(&mut rng, (lo, hi)), point_in(&mut rng, b));
                let full = bvh.occluded(x, y - x, 1e-9, 1.0 - 1e-9, &ignore);
                assert_eq!(
                    bvh.occluded_among(&filtered, x, y - x, 1e-9, 1.0 - 1e-9),
                    full,
                    "case {case}"
                );
                blocked += full as usize;
                rays += 1;
            }
            compared += 1;
            fewer += (filtered.len() < whole.len()) as usize;
        }
        assert!(
            compared > 100 && fewer > 20 && blocked > rays / 20 && blocked < rays,
            "{compared} compared, {fewer} with fewer occluders, {blocked} of {rays} rays blocked"
        );
    }

    /// Two unit squares facing each other across a gap: the walls around them lie on the shaft's
    /// boundary and do not count, a blocker between them does, and one beside them does not.
    #[test]
    fn facing_squares() {
        let a = (DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 1.0, 0.0));
        let b = (DVec3::new(0.0, 0.0, 2.0), DVec3::new(1.0, 1.0, 2.0));
        let s = Shaft::between(a, b, 1e-9);
        assert_eq!(s.count, 0, "a box shaft needs no extra planes");
        let wall = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.5, 2.0),
        ];
        assert!(!s.may_meet_triangle(&wall));
        let blocker = [
            DVec3::new(0.2, 0.2, 1.0),
            DVec3::new(0.8, 0.2, 1.0),
            DVec3::new(0.5, 0.8, 1.0),
        ];
        assert!(s.may_meet_triangle(&blocker));
        let beside = [
            DVec3::new(1.5, 0.2, 1.0),
            DVec3::new(2.8, 0.2, 1.0),
            DVec3::new(2.5, 0.8, 1.0),
        ];
        assert!(!s.may_meet_triangle(&beside));
        // offset squares: the slanted planes cut off the corners of the union box
        let c = (DVec3::new(3.0, 0.0, 2.0), DVec3::new(4.0, 1.0, 2.0));
        let s = Shaft::between(a, c, 1e-9);
        assert_eq!(s.count, 2);
        assert!(s.contains(DVec3::new(2.0, 0.5, 1.0)));
        assert!(
            !s.contains(DVec3::new(0.5, 0.5, 1.5)),
            "near the far corner of the union box"
        );
        assert!(!s.may_meet_box(DVec3::new(0.1, 0.1, 1.6), DVec3::new(0.4, 0.9, 1.9)));
        assert!(s.may_meet_box(DVec3::new(1.9, 0.1, 0.9), DVec3::new(2.1, 0.9, 1.1)));
    }
}
