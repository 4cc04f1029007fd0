//! Point-to-polygon form factor by Lambert's contour integral.
//!
//! Baum, Rushmeier & Winget 1989, "Improving radiosity solutions through the use of analytically
//! determined form-factors": the factor from a differential area at x with normal n to a polygon
//! is F = (1/2π) Σ_k γ_k (n · (R_k × R_{k+1}) / |R_k × R_{k+1}|), with R_k = v_k − x and γ_k the
//! angle between R_k and R_{k+1}. Departures: the polygon is first clipped to the half-space in
//! front of x (the formula needs the whole polygon above the tangent plane), angles come from
//! atan2 of the cross and dot products (accurate near 0 and π), and a source seen from behind
//! contributes nothing (one-sided emitters).

use glam::DVec3;
use std::f64::consts::PI;

/// Form factor from the differential area at `x` with unit normal `n` to the polygon `poly`
/// (counter-clockwise about its unit normal `poly_normal`). Zero if x is behind the polygon.
pub fn point_to_polygon(x: DVec3, n: DVec3, poly: &[DVec3], poly_normal: DVec3) -> f64 {
    if (x - poly[0]).dot(poly_normal) <= 0.0 {
        return 0.0;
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
    let Some(m) = clip_to_halfspace(poly, x, n, &mut clipped) else {
        return contour_sum(x, n, poly);
    };
    if m < 3 {
        return 0.0;
    }
    contour_sum(x, n, &clipped[..m])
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
    let m = poly.len();
    let mut sum = 0.0;
    let mut a = poly[m - 1] - x;
    for v in poly {
        let b = *v - x;
        let c = a.cross(b);
        let cl = c.length();
        if cl > 0.0 {
            let gamma = cl.atan2(a.dot(b));
            sum += gamma * c.dot(n) / cl;
        }
        a = b;
    }
    // counter-clockwise seen from the front, viewed from x in front: the sum is negative
    (-sum / (2.0 * PI)).clamp(0.0, 1.0)
}

/// Clips `poly` (at most 14 vertices) to {p : (p − x)·n ≥ 0}. Returns `None` when every vertex
/// is in front, else the clipped vertex count written to `out`.
fn clip_to_halfspace(poly: &[DVec3], x: DVec3, n: DVec3, out: &mut [DVec3; 16]) -> Option<usize> {
    let mut all_front = true;
    for v in poly {
        if (*v - x).dot(n) < 0.0 {
            all_front = false;
            break;
        }
    }
    if all_front {
        return None;
    }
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
    Some(k)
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
