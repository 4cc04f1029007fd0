//! Point-to-polygon form factor by Lambert's contour integral.
//!
//! Baum, Rushmeier & Winget 1989, "Improving radiosity solutions through the use of analytically
//! determined form-factors": the factor from a differential area at x with normal n to a polygon
//! is F = (1/2π) Σ_k γ_k (n · (R_k × R_{k+1}) / |R_k × R_{k+1}|), with R_k = v_k − x and γ_k the
//! angle between R_k and R_{k+1}. Departures: the polygon is first clipped to the half-space in
//! front of x (the formula needs the whole polygon above the tangent plane), angles come from
//! atan2 of the cross and dot products (accurate near 0 and π) by [`atan2_upper`], an inlined
//! polynomial atan2 within 1e-14 relative of the standard library's (the libm call was 45% of
//! a view-factor table), and a source seen from behind contributes nothing (one-sided emitters).

use glam::DVec3;
use std::f64::consts::PI;

/// Form factor from the differential area at `x` with unit normal `n` to the polygon `poly`
/// (counter-clockwise about its unit normal `poly_normal`). Zero if x is behind the polygon.
pub fn point_to_polygon(x: DVec3, n: DVec3, poly: &[DVec3], poly_normal: DVec3) -> f64 {
    if (x - poly[0]).dot(poly_normal) <= 0.0 {
        return 0.0;
    }
    if sees_whole(x, n, poly) {
        return contour_sum(x, n, poly);
    }
    if poly.len() >= 15 {
        let clipped = clip_vec(poly, x, n);
        return if clipped.len() < 3 {
            0.0
        } else {
            contour_sum(x, n, &clipped)
        };
    }
    let mut clipped = [DVec3::ZERO; 16];
    let m = clip_to_halfspace(poly, x, n, &mut clipped);
    if m < 3 {
        return 0.0;
    }
    contour_sum(x, n, &clipped[..m])
}

/// Squared angle (radians) under which a vertex behind the tangent plane at x still counts as in
/// front: a neighbour's shared vertices lie on that plane and round to either side of it, and
/// clipping them off changes the factor by no more than this angle does.
const GRAZING2: f64 = 1e-24;

/// Whether every vertex of `poly` is in front of the tangent plane at `x` (within [`GRAZING2`]).
#[inline(always)]
fn sees_whole(x: DVec3, n: DVec3, poly: &[DVec3]) -> bool {
    poly.iter().all(|v| {
        let r = *v - x;
        let d = r.dot(n);
        d >= 0.0 || d * d <= GRAZING2 * r.length_squared()
    })
}

fn clip_vec(poly: &[DVec3], x: DVec3, n: DVec3) -> Vec<DVec3> {
    let m = poly.len();
    let mut out = Vec::with_capacity(m + 1);
    for i in 0..m {
        let a = poly[i];
        let b = poly[(i + 1) % m];
        let da = (a - x).dot(n);
        let db = (b - x).dot(n);
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            out.push(a + (b - a) * (da / (da - db)));
        }
    }
    out
}

#[inline]
fn contour_sum(x: DVec3, n: DVec3, poly: &[DVec3]) -> f64 {
    contour_lanes::<1>([x.x], [x.y], [x.z], n, poly)[0]
}

/// Lambert's contour sum for L points at once (structure of arrays), the polygon wholly in
/// front of every point. The lanes are independent and branch-free, so the compiler keeps them
/// in vector registers and the polynomial atan2's latency overlaps; one lane (`L` = 1) is the
/// scalar kernel, so batched and single-point factors are the same bits.
#[inline(always)]
fn contour_lanes<const L: usize>(px: [f64; L], py: [f64; L], pz: [f64; L], n: DVec3, poly: &[DVec3]) -> [f64; L] {
    let m = poly.len();
    let mut sum = [0.0; L];
    let last = poly[m - 1];
    let (mut ax, mut ay, mut az) = ([0.0; L], [0.0; L], [0.0; L]);
    for l in 0..L {
        ax[l] = last.x - px[l];
        ay[l] = last.y - py[l];
        az[l] = last.z - pz[l];
    }
    for v in poly {
        for l in 0..L {
            let (bx, by, bz) = (v.x - px[l], v.y - py[l], v.z - pz[l]);
            // c = a × b (glam's order of operations)
            let cx = ay[l] * bz - by * az[l];
            let cy = az[l] * bx - bz * ax[l];
            let cz = ax[l] * by - bx * ay[l];
            let cl2 = (cx * cx) + (cy * cy) + (cz * cz);
            let dot = (ax[l] * bx) + (ay[l] * by) + (az[l] * bz);
            let cn = (cx * n.x) + (cy * n.y) + (cz * n.z);
            let cl = cl2.sqrt();
            let term = atan2_positive(cl, dot) * cn / cl;
            sum[l] += if cl2 > 0.0 { term } else { 0.0 };
            ax[l] = bx;
            ay[l] = by;
            az[l] = bz;
        }
    }
    // counter-clockwise seen from the front, viewed from x in front: the sum is negative
    let mut out = [0.0; L];
    for l in 0..L {
        out[l] = (-sum[l] / (2.0 * PI)).clamp(0.0, 1.0);
    }
    out
}

/// Lanes of [`point_to_polygon_4`].
pub const LANES: usize = 4;

/// [`point_to_polygon`] at four points with one normal, bit for bit the same values: the
/// points that see the polygon wholly in front of them (all of them, for most pairs) go through
/// the contour sum together; any other point is done alone.
///
/// On CPUs with AVX2 the four lanes run in one 256-bit register (a build of the same source
/// with the feature enabled, chosen at run time; no fused multiply-adds, so the same bits).
pub fn point_to_polygon_4(xs: &[DVec3; LANES], n: DVec3, poly: &[DVec3], poly_normal: DVec3) -> [f64; LANES] {
    point_to_polygon_dispatch(xs, n, poly, poly_normal)
}

/// [`point_to_polygon_4`] at five points (a node's four corners and its centre, as the
/// hierarchical oracle samples them): the fifth lane runs with the others instead of alone.
pub fn point_to_polygon_5(xs: &[DVec3; 5], n: DVec3, poly: &[DVec3], poly_normal: DVec3) -> [f64; 5] {
    point_to_polygon_dispatch(xs, n, poly, poly_normal)
}

/// [`point_to_polygon_lanes`], the AVX2 build where the CPU has it.
#[inline]
fn point_to_polygon_dispatch<const L: usize>(
    xs: &[DVec3; L],
    n: DVec3,
    poly: &[DVec3],
    poly_normal: DVec3,
) -> [f64; L] {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { point_to_polygon_lanes_avx2(xs, n, poly, poly_normal) };
    }
    point_to_polygon_lanes(xs, n, poly, poly_normal)
}

/// [`point_to_polygon_lanes`] built with AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn point_to_polygon_lanes_avx2<const L: usize>(
    xs: &[DVec3; L],
    n: DVec3,
    poly: &[DVec3],
    poly_normal: DVec3,
) -> [f64; L] {
    point_to_polygon_lanes(xs, n, poly, poly_normal)
}

#[inline(always)]
fn point_to_polygon_lanes<const L: usize>(xs: &[DVec3; L], n: DVec3, poly: &[DVec3], poly_normal: DVec3) -> [f64; L] {
    let mut simple = [true; L];
    for l in 0..L {
        let x = xs[l];
        simple[l] = (x - poly[0]).dot(poly_normal) > 0.0 && sees_whole(x, n, poly);
    }
    let mut out = contour_lanes::<L>(xs.map(|x| x.x), xs.map(|x| x.y), xs.map(|x| x.z), n, poly);
    for l in 0..L {
        if !simple[l] {
            out[l] = point_to_polygon(xs[l], n, poly, poly_normal);
        }
    }
    out
}

/// Coefficients of atan(t) = t Σ_k A_k t^(2k) for |t| ≤ tan(π/8): a least-squares fit in the
/// Chebyshev basis on t² ∈ [0, tan²(π/8)], converted to powers (degree 9 in t²); measured against
/// the standard library, at most 5e-15 relative on the interval.
const ATAN_COEFFS: [f64; 10] = [
    0.999_999_999_999_999_2,
    -0.333_333_333_332_315_7,
    0.199_999_999_802_881_97,
    -0.142_857_127_855_603_53,
    0.111_110_526_671_458_02,
    -0.090_895_956_317_315_59,
    0.076_742_066_156_848_12,
    -0.065_100_259_177_434_4,
    0.050_380_146_271_908_934,
    -0.025_498_658_145_005_484,
];

/// atan2(y, x) for y ≥ 0 and finite x, y: the angle in [0, π] of the vector (x, y), within
/// 1e-14 relative of `f64::atan2` (tested over random and edge inputs), signed zeros included.
///
/// Range reduction: t = min(|x|, y) / max(|x|, y) ∈ [0, 1]; above tan(π/8) the angle is
/// π/4 + atan((t − 1)/(t + 1)), formed from the unreduced numerator and denominator so that one
/// division serves both steps; then the polynomial on |t| ≤ tan(π/8), and the octant fixed up
/// by π/2 − a (y > |x|) and π − a (x < 0). No calls and no table: it inlines into the contour
/// loop.
#[inline(always)]
pub fn atan2_upper(y: f64, x: f64) -> f64 {
    if y == 0.0 && x == 0.0 {
        // (±0, ±0), as the standard library: 0, or π for x = −0
        return if x.is_sign_negative() { PI } else { 0.0 };
    }
    atan2_positive(y, x)
}

/// [`atan2_upper`] without the (0, 0) case, branch-free (selects only).
#[inline(always)]
fn atan2_positive(y: f64, x: f64) -> f64 {
    const TAN_PI_8: f64 = 0.414_213_562_373_095_03;
    let ax = x.abs();
    let steep = y > ax;
    let num = if steep { ax } else { y };
    let den = if steep { y } else { ax };
    let reduce = num > TAN_PI_8 * den;
    let n2 = if reduce { num - den } else { num };
    let d2 = if reduce { num + den } else { den };
    let base = if reduce { std::f64::consts::FRAC_PI_4 } else { 0.0 };
    let t = n2 / d2;
    let u = t * t;
    let mut p = ATAN_COEFFS[9];
    for k in (0..9).rev() {
        p = p * u + ATAN_COEFFS[k];
    }
    let a = t * p + base;
    let a = if steep { std::f64::consts::FRAC_PI_2 - a } else { a };
    if x.is_sign_negative() {
        PI - a
    } else {
        a
    }
}

/// Clips `poly` (at most 14 vertices) to {p : (p − x)·n ≥ 0}; returns the clipped vertex count
/// written to `out`.
fn clip_to_halfspace(poly: &[DVec3], x: DVec3, n: DVec3, out: &mut [DVec3; 16]) -> usize {
    let m = poly.len();
    let mut k = 0;
    let mut push = |p: DVec3, k: &mut usize| {
        if *k < out.len() {
            out[*k] = p;
            *k += 1;
        }
    };
    for i in 0..m {
        let a = poly[i];
        let b = poly[(i + 1) % m];
        let da = (a - x).dot(n);
        let db = (b - x).dot(n);
        if da >= 0.0 {
            push(a, &mut k);
        }
        if (da >= 0.0) != (db >= 0.0) {
            let t = da / (da - db);
            push(a + (b - a) * t, &mut k);
        }
    }
    k
}

/// The seed's differential formula: cos θi cos θj / (π r²), per unit source area.
#[inline]
pub fn differential(xi: DVec3, ni: DVec3, xj: DVec3, nj: DVec3) -> f64 {
    let d = xj - xi;
    let r2 = d.length_squared();
    if r2 <= 0.0 {
        return 0.0;
    }
    let ci = ni.dot(d);
    let cj = -nj.dot(d);
    if ci <= 0.0 || cj <= 0.0 {
        return 0.0;
    }
    ci * cj / (PI * r2 * r2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corner_of_unit_square_at_height_one() {
        // Howell B-3: 0.138531605994893
        let sq = [
            DVec3::new(0.0, 1.0, 1.0),
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(0.0, 0.0, 1.0),
        ];
        let f = point_to_polygon(DVec3::ZERO, DVec3::Z, &sq, -DVec3::Z);
        assert!((f - 0.138531605994893).abs() < 1e-12, "{f}");
    }

    /// The four- and five-lane kernels give the scalar kernel's bits, for points in front of, behind and straddling the
    /// polygon's plane.
    #[test]
    fn four_lanes_match_one_lane_bit_for_bit() {
        use crate::geometry::sampling::Rng;
        let mut rng = Rng::keyed(&[11, 4]);
        let mut v = || DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 2.0 - 1.0;
        for case in 0..5000 {
            let (c, e1, e2) = (v(), v(), v());
            let quad = [c, c + e1, c + e1 + e2, c + e2];
            let poly: &[DVec3] = if case % 3 == 0 { &quad[..3] } else { &quad };
            let pn = e1.cross(e2).normalize();
            let n = v().normalize();
            let xs = [c + pn + v(), c + pn * 0.1 + v() * 0.2, c - pn + v(), c + v()];
            let one = xs.map(|x| point_to_polygon(x, n, poly, pn));
            assert_eq!(
                point_to_polygon_4(&xs, n, poly, pn).map(f64::to_bits),
                one.map(f64::to_bits),
                "case {case}"
            );
            // five lanes, and the portable build (the one without AVX2)
            let xs5 = [xs[0], xs[1], xs[2], xs[3], c + pn * 0.5 + v() * 0.5];
            let one5 = xs5.map(|x| point_to_polygon(x, n, poly, pn).to_bits());
            assert_eq!(
                point_to_polygon_5(&xs5, n, poly, pn).map(f64::to_bits),
                one5,
                "case {case}"
            );
            assert_eq!(
                point_to_polygon_lanes(&xs5, n, poly, pn).map(f64::to_bits),
                one5,
                "case {case}"
            );
        }
    }

    /// The polynomial atan2 against the standard library: within 1e-14 relative (and 1e-300
    /// absolute, for the exact zeros) over a million random vectors of random scales, and on
    /// the edge cases: zero vector, the axes, parallel and antiparallel vectors (y = 0), tiny
    /// angles on both sides, the octant boundaries (|x| = y, tan(π/8)), subnormal inputs.
    #[test]
    fn atan2_upper_matches_std() {
        use crate::geometry::sampling::Rng;
        let check = |y: f64, x: f64| {
            let (f, e) = (atan2_upper(y, x), y.atan2(x));
            assert!(
                (f - e).abs() <= 1e-14 * e.abs() + 1e-300,
                "atan2({y:e}, {x:e}): {f:e} vs {e:e}"
            );
        };
        let mut rng = Rng::keyed(&[0xa7a2]);
        let mut worst: f64 = 0.0;
        for _ in 0..1_000_000 {
            let scale = 10f64.powf(rng.next_f64() * 40.0 - 20.0);
            let (y, x) = (rng.next_f64() * scale, (2.0 * rng.next_f64() - 1.0) * scale);
            check(y, x);
            let e = y.atan2(x);
            if e > 0.0 {
                worst = worst.max((atan2_upper(y, x) - e).abs() / e);
            }
            // very unequal magnitudes: tiny angles near 0 and near π, and near π/2
            let r = 10f64.powf(-rng.next_f64() * 18.0);
            check(y * r, x.abs());
            check(y * r, -x.abs());
            check(y, x * r);
        }
        assert!(worst < 1e-14, "{worst:e}");
        let t8 = (PI / 8.0).tan();
        for &(y, x) in &[
            (0.0, 0.0),
            (0.0, -0.0),
            (0.0, 1.0),
            (0.0, -1.0),
            (1.0, 0.0),
            (1.0, -0.0),
            (1.0, 1.0),
            (1.0, -1.0),
            (t8, 1.0),
            (t8, -1.0),
            (1.0, t8),
            (1.0, -t8),
            (1e-300, 1.0),
            (1e-300, -1.0),
            (1.0, 1e-300),
            (5e-324, 1.0),
            (5e-324, -5e-324),
            (1e300, 1e-300),
            (1e-160, 1e160),
            (1e-8, -1.0),
        ] {
            check(y, x);
        }
        // parallel and antiparallel vectors through the contour sum's inputs: |a × b| and a · b
        let a = DVec3::new(0.3, -1.2, 0.7);
        for b in [
            a * 2.0,
            a * -3.0,
            a + DVec3::new(1e-12, 0.0, 0.0),
            -a + DVec3::new(0.0, 1e-12, 0.0),
        ] {
            check(a.cross(b).length(), a.dot(b));
        }
    }

    #[test]
    fn half_space_is_clipped() {
        // a huge square centred above a point whose normal is tilted 90°: sees half the square
        let s = 1e4;
        let sq = [
            DVec3::new(-s, s, 1.0),
            DVec3::new(s, s, 1.0),
            DVec3::new(s, -s, 1.0),
            DVec3::new(-s, -s, 1.0),
        ];
        let f = point_to_polygon(DVec3::ZERO, DVec3::X, &sq, -DVec3::Z);
        assert!((f - 0.5).abs() < 1e-3, "{f}");
        let behind = point_to_polygon(DVec3::new(0.0, 0.0, 2.0), DVec3::Z, &sq, -DVec3::Z);
        assert_eq!(behind, 0.0);
    }
}
