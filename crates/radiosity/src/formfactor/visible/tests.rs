//! The fast paths of the clip (a convex body's hull, the subtraction of disjoint shadows, the
//! subtraction of the shadows cut out of the polygon one by one by half-plane splits), and
//! those against the 2D boolean.

use super::*;
use crate::formfactor::bodies::tests::boxed;
use crate::formfactor::bodies::Bodies;
use crate::geometry::sampling::Rng;

/// The factor by the 2D boolean of every triangle's shadow (no fast path).
fn boolean_factor(src: &PlanarSource, x: DVec3, n: DVec3, tris: &[[DVec3; 3]]) -> f64 {
    let (sx, whole) = src.seen_from(x, n).unwrap();
    let tol = 1e-12 * (src.hi.max(x) - src.lo.min(x)).length();
    let top = sx * (1.0 - 1e-9);
    let margin = 1e-6 * ((src.hi2[0] - src.lo2[0]) + (src.hi2[1] - src.lo2[1]));
    let (blo, bhi) = (
        [src.lo2[0] - margin, src.lo2[1] - margin],
        [src.hi2[0] + margin, src.hi2[1] + margin],
    );
    let mut shadows = Vec::new();
    let (mut a, mut b, mut tmp) = (Vec::new(), Vec::new(), Vec::new());
    for t in tris {
        a.clear();
        a.extend_from_slice(t);
        src.clip_to_slab(x, n, top, tol, &mut a, &mut b);
        if a.len() < 3 {
            continue;
        }
        let mut flat: Vec<[f64; 2]> = a.iter().map(|&y| src.project(x, sx, y)).collect();
        clip_rect(&mut flat, &mut tmp, blo, bhi);
        if flat.len() >= 3 && signed_area(&flat).abs() > 1e-18 {
            if signed_area(&flat) < 0.0 {
                flat.reverse();
            }
            shadows.push(flat);
        }
    }
    let left = src
        .outline
        .overlay(&shadows, OverlayRule::Difference, FillRule::NonZero);
    let mut f = 0.0;
    for shape in &left {
        for (k, contour) in shape.iter().enumerate() {
            let mut c: Vec<DVec3> = contour.iter().map(|&p| src.lift(p)).collect();
            if k == 0 {
                f += point_to_polygon(x, n, &c, src.normal);
            } else {
                c.reverse();
                f -= point_to_polygon(x, n, &c, src.normal);
            }
        }
    }
    f.clamp(0.0, whole)
}

/// The factor by half-plane splits of the polygon by every triangle's shadow (no hull, no
/// subtraction): `None` beyond the splits' limit of pieces.
fn split_factor(src: &PlanarSource, x: DVec3, n: DVec3, tris: &[[DVec3; 3]]) -> Option<f64> {
    let (sx, whole) = src.seen_from(x, n).unwrap();
    let tol = 1e-12 * (src.hi.max(x) - src.lo.min(x)).length();
    let top = sx * (1.0 - 1e-9);
    let rect = (src.lo2, src.hi2);
    let mut scratch = ClipScratch::default();
    for t in tris {
        let ClipScratch { a, b, flat, .. } = &mut scratch;
        a.clear();
        a.extend_from_slice(t);
        src.clip_to_slab(x, n, top, tol, a, b);
        if a.len() < 3 {
            continue;
        }
        flat.clear();
        flat.extend(a.iter().map(|&y| src.project(x, sx, y)));
        src.keep_shadow(rect, &mut scratch);
    }
    src.convex_difference(x, n, &mut scratch).map(|f| f.clamp(0.0, whole))
}

/// A random quadrilateral in the plane z = 0, counter-clockwise about +z (convex or not).
fn random_source(rng: &mut Rng) -> PlanarSource {
    let mut p: Vec<DVec3> = (0..4)
        .map(|k| {
            let angle = (k as f64 + 0.8 * rng.next_f64()) * std::f64::consts::FRAC_PI_2;
            let r = 0.5 + rng.next_f64();
            DVec3::new(r * angle.cos(), r * angle.sin(), 0.0)
        })
        .collect();
    p.rotate_left(rng.below(4));
    PlanarSource::new(p, DVec3::Z).unwrap()
}

#[test]
fn convex_bodies_give_the_factor_of_their_triangles() {
    let mut rng = Rng::keyed(&[25, 3]);
    let mut worst = 0.0f64;
    let (mut shadowed, mut concave, mut strict) = (0, 0, 0);
    for case in 0..400 {
        let src = random_source(&mut rng);
        let mut r = |lo: f64, hi: f64| lo + (hi - lo) * rng.next_f64();
        let x = DVec3::new(r(-1.5, 1.5), r(-1.5, 1.5), r(1.5, 3.0));
        let n = DVec3::new(r(-0.5, 0.5), r(-0.5, 0.5), -1.0).normalize();
        // one to three boxes, some crossing the source's plane or x's height; every third case
        // a flat quad as well
        let mut tris = Vec::new();
        for _ in 0..1 + case % 3 {
            let c = DVec3::new(r(-1.2, 1.2), r(-1.2, 1.2), r(-0.2, 2.6));
            let h = DVec3::new(r(0.05, 0.6), r(0.05, 0.6), r(0.02, 0.5));
            tris.extend(boxed(c - h, c + h, 1 + case % 2));
        }
        if case % 3 == 0 {
            let (c, s) = (DVec3::new(r(-1.0, 1.0), r(-1.0, 1.0), r(0.3, 1.4)), r(0.1, 0.5));
            let q = [
                c + DVec3::new(-s, -s, 0.1),
                c + DVec3::new(s, -s, 0.0),
                c + DVec3::new(s, s, -0.1),
                c + DVec3::new(-s, s, 0.0),
            ];
            tris.extend([[q[0], q[1], q[2]], [q[0], q[2], q[3]]]);
        }
        let Some((sx, whole)) = src.seen_from(x, n) else {
            continue;
        };
        let tol = 1e-12 * (src.hi.max(x) - src.lo.min(x)).length();
        let bodies = Bodies::find(&tris);
        let (outside, inside): (Vec<_>, Vec<_>) = bodies.bodies.iter().partition(|b| b.outside(x));
        let loose: Vec<[DVec3; 3]> = inside
            .iter()
            .flat_map(|b| b.tris.iter().map(|&t| tris[t as usize]))
            .collect();
        let mut scratch = ClipScratch::default();
        let fast = src.clipped_factor_with(
            x,
            n,
            sx,
            whole,
            tol,
            &loose,
            outside.iter().map(|b| b.shape()),
            &mut scratch,
        );
        let by_triangles = src.clipped_factor(x, n, sx, whole, tol, &tris, &mut scratch);
        let boolean = boolean_factor(&src, x, n, &tris);
        // the boolean snaps to its integer grid: 1e-8 of the factor
        assert!(
            (boolean - fast).abs() <= 1e-8 * whole,
            "case {case}: boolean {boolean}, bodies {fast}"
        );
        if !src.convex {
            concave += 1;
            continue;
        }
        let Some(reference) = split_factor(&src, x, n, &tris) else {
            continue;
        };
        if reference < whole * (1.0 - 1e-9) {
            shadowed += 1;
        }
        // occluders that reach x's height project from near it to far off the plane (the slab
        // stops 1e-9 of the height below x), which costs digits in any order of the clip: the
        // level of the boolean's grid
        let near_x = tris.iter().flatten().any(|p| p.z > x.z - 0.1);
        let bound = if near_x { 1e-8 * whole } else { 1e-12 };
        assert!(
            (fast - reference).abs() <= bound && (by_triangles - reference).abs() <= bound,
            "case {case}: bodies {fast}, triangles {by_triangles}, splits {reference} (whole {whole}, near x: {near_x})"
        );
        if !near_x {
            worst = worst
                .max((fast - reference).abs())
                .max((by_triangles - reference).abs());
            strict += 1;
        }
    }
    assert!(concave >= 3, "only {concave} concave sources");
    assert!(shadowed > 100, "only {shadowed} convex cases shadowed");
    assert!(strict > 100, "only {strict} cases below x's height");
    eprintln!("worst difference from the splits below x's height: {worst:.2e}");
}

#[test]
fn a_box_over_a_square_casts_the_shadow_of_its_top() {
    // x straight above the centre of the unit square [-1/2, 1/2]² at height 2, a box of height
    // 0.5 whose top (at 1) projects onto the centred square of side 2 s: the factor left is that
    // of the ring between the squares, Σ over the difference of two centred-square factors
    let src = PlanarSource::new(
        vec![
            DVec3::new(-0.5, -0.5, 0.0),
            DVec3::new(0.5, -0.5, 0.0),
            DVec3::new(0.5, 0.5, 0.0),
            DVec3::new(-0.5, 0.5, 0.0),
        ],
        DVec3::Z,
    )
    .unwrap();
    let x = DVec3::new(0.0, 0.0, 2.0);
    let n = -DVec3::Z;
    let half = 0.1;
    let tris = boxed(DVec3::new(-half, -half, 0.5), DVec3::new(half, half, 1.0), 2);
    let bodies = Bodies::find(&tris);
    assert_eq!(bodies.bodies.len(), 1);
    let (sx, whole) = src.seen_from(x, n).unwrap();
    let mut scratch = ClipScratch::default();
    let f = src.clipped_factor_with(
        x,
        n,
        sx,
        whole,
        1e-12,
        &[],
        std::iter::once(bodies.bodies[0].shape()),
        &mut scratch,
    );
    // the shadow of the top's edge at height 1 (1 below x) lands at twice its offset
    let square = |s: f64| {
        // the factor from a point at height h = 2 over the centre of a square of half side s:
        // four times that of the corner rectangle s × s (Howell's A-3)
        let (a, b) = (s / 2.0, s / 2.0);
        let (aa, bb) = (a / (1.0 + a * a).sqrt(), b / (1.0 + b * b).sqrt());
        let rect = (aa * (b / (1.0 + a * a).sqrt()).atan() + bb * (a / (1.0 + b * b).sqrt()).atan())
            / (2.0 * std::f64::consts::PI);
        4.0 * rect
    };
    let expected = square(0.5) - square(2.0 * half);
    assert!((whole - square(0.5)).abs() < 1e-13, "{whole} against {}", square(0.5));
    assert!((f - expected).abs() < 1e-13, "{f} against {expected}");
}
