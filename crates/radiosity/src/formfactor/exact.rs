//! Exact unoccluded form factor between two planar polygons by the double contour integral.
//!
//! Sources:
//! - The contour-integral form factor (Goldstein; Sparrow 1963, "A new and simpler formulation for
//!   radiative angle factors"; programmed by Mitalas & Stephenson 1966, "FORTRAN IV programs to
//!   calculate radiant interchange factors"): by Stokes' theorem applied twice, the area integral
//!   A_i F_ij = ∫_{A_i} ∫_{A_j} cos θ_i cos θ_j / (π r²) dA_j dA_i becomes
//!   A_i F_ij = (1/2π) ∮_{∂A_i} ∮_{∂A_j} ln r dx_i · dx_j,
//!   for polygons a sum over edge pairs (p, q) of (e_p · e_q) ∫_p ∫_q ln r ds dt.
//! - Schröder & Hanrahan 1993, "On the form factor between two polygons" (SIGGRAPH '93): the same
//!   edge-pair sum evaluated in closed form for general polygons (with dilogarithms), including the
//!   degenerate configurations (parallel and collinear edges, touching polygons).
//!
//! Sign convention: both polygons counter-clockwise about their own front normal and the fronts
//! facing each other, A_i F_ij = +(1/2π) Σ (e_p·e_q) I_pq with I_pq = ∫_p ∫_q ln r ds dt (checked
//! against the closed forms of Howell's catalogue: C-11 parallel and C-14 perpendicular plates).
//!
//! Departures from the sources:
//! - No dilogarithms: each edge pair is integrated by the cheapest exact-enough route:
//!   * perpendicular edges (e_p·e_q = 0) contribute exactly nothing and are skipped;
//!   * parallel edges (collinear included: shared or overlapping edges, h = 0) in closed form, with
//!     the second antiderivative F2(u; h) of ln sqrt(u² + h²) (for h = 0 it is u²/2 (ln|u| − 3/2)),
//!     I = F2(s1 − t0) − F2(s0 − t0) − F2(s1 − t1) + F2(s0 − t1) — no epsilon shift of the shared edge;
//!   * every other pair: the inner integral along q in closed form,
//!     ∫ ln sqrt(u² + h²) du = u ln sqrt(u² + h²) − u + h atan(u/h) (h → 0: the last term is 0),
//!     and the outer integral along p by adaptive Gauss–Kronrod (7/15) quadrature, the outer edge
//!     split beforehand where the integrand is not smooth: the point of p nearest the line of q
//!     (the crossing point of intersecting lines) and the points of p nearest the two endpoints
//!     of q (shared or touching vertices). Where p touches q at the end of a piece, the
//!     integrand behaves like s ln s; the piece is then graded towards that end (s = a + w x³, or
//!     the quintic smoothstep when both ends touch), making it x⁵ ln x, and the bisection
//!     finishes the job. Parallel and perpendicular pairs take no quadrature at all.
//! - The contour formula integrates the signed kernel cos θ_i cos θ_j / (π r²); it is the visible
//!   (unoccluded) factor only where both cosines are positive. So each polygon is first clipped
//!   (Sutherland–Hodgman against one plane) to the closed front half-space of the other polygon's
//!   plane, and the clipped polygons are integrated: polygons facing away give 0, and polygons
//!   crossing each other's planes give the factor between their mutually visible parts. Coplanar
//!   polygons (every vertex on the other's plane) give 0. Clipping a concave polygon may leave
//!   edges doubled back along the cutting line; their contributions cancel exactly as they should.
//! - Scale: coordinates are translated to the centre of the common bounding box and divided by its
//!   diagonal L before integration, and the result is multiplied by L². This computes ln(r/L)
//!   instead of ln r: the difference, ln L Σ (∮dx_i)·(∮dx_j), vanishes over closed contours, so the
//!   change is exact, and it keeps the edge-pair terms O(1) whatever the units (scale invariance).
//! - Far apart, the contour sum loses digits (inherent in it: the edge-pair terms are O(s² ln D)
//!   for polygons of size s at distance D and cancel to A F = O(s⁴/D²); measured: 1e-13 relative
//!   at D = 10 s, 2e-10 at 1000 s, wrong at 1e4 s). So polygons whose centres are more than
//!   FAR_FIELD = 8 times the sum of their radii apart take another route, where the kernel is
//!   smooth: a 5 × 5 collapsed Gauss–Legendre rule on each triangle of the (signed) fan of one
//!   polygon, and at each point Lambert's exact point-to-polygon contour formula for the other
//!   (as in [`super::analytic`]). Measured against brute-force quadrature: ≤ 1e-12 relative from
//!   the switch-over out to D = 1e6 s.

use glam::DVec3;
use std::f64::consts::PI;

/// Vertices closer than this to the other polygon's plane (in units of the bounding diagonal) are
/// taken to be on it.
const PLANE_TOL: f64 = 1e-12;
/// Edges shorter than this (bounding-diagonal units) are dropped: they contribute nothing.
const MIN_EDGE: f64 = 1e-15;
/// |e_p × e_q| below this: parallel edges, integrated in closed form.
const PARALLEL_SIN: f64 = 1e-12;
/// |e_p · e_q| below this: perpendicular edges, skipped (their term is at most this times |I_pq|).
const PERPENDICULAR_COS: f64 = 1e-15;
/// Absolute tolerance of the outer quadrature of an edge pair, relative to L_p L_q, on the
/// estimate |Kronrod 15 − Gauss 7|, which overstates the error of the Kronrod value by orders of
/// magnitude here: at 1e-12 the measured error of F is at the 1e-14 level.
const QUAD_TOL: f64 = 1e-12;
/// Polygons whose centres are more than FAR_FIELD × (sum of their radii) apart are integrated by
/// area quadrature over one of them (see [`far_field`]).
const FAR_FIELD: f64 = 8.0;
/// A piece of the outer edge is graded towards an end where p comes within TOUCH × the piece's
/// length of q.
const TOUCH: f64 = 1e-3;
/// Deepest bisection of the outer quadrature.
const MAX_DEPTH: u32 = 48;
/// Most Kronrod evaluations (bisections) of one edge pair's outer quadrature.
const MAX_PIECES: u32 = 2000;

/// The form factor F_ab from polygon `a` to polygon `b`: the fraction of the light leaving `a`
/// (Lambertian, uniform) that arrives at `b`, with no occluder but the two polygons' own planes.
///
/// Each polygon is a simple planar polygon (convex or concave) of at least 3 vertices,
/// counter-clockwise about its front normal. Returns 0 for polygons that face away from each
/// other, coplanar polygons, and degenerate input (fewer than 3 vertices, zero area, non-finite
/// coordinates). Polygons that cross each other's planes are clipped to each other's front
/// half-space first (see the module notes).
///
/// ```
/// use glam::DVec3;
/// use radiosity::formfactor::exact::polygon_to_polygon;
/// let a = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
/// let b = [DVec3::new(0.0, 1.0, 1.0), DVec3::new(1.0, 1.0, 1.0), DVec3::new(1.0, 0.0, 1.0), DVec3::new(0.0, 0.0, 1.0)];
/// assert!((polygon_to_polygon(&a, &b) - 0.199_824_895_698_387_4).abs() < 1e-12);
/// ```
pub fn polygon_to_polygon(a: &[DVec3], b: &[DVec3]) -> f64 {
    let area = polygon_area(a);
    if !(area > 0.0 && area.is_finite()) {
        return 0.0;
    }
    let f = coupling(a, b) / area;
    if f.is_finite() {
        f
    } else {
        0.0
    }
}

/// The coupling A_a F_ab = A_b F_ba between polygons `a` and `b` (same conventions as
/// [`polygon_to_polygon`]); symmetric in its arguments up to rounding. Never negative.
pub fn coupling(a: &[DVec3], b: &[DVec3]) -> f64 {
    // Step: reject degenerate input
    if a.len() < 3 || b.len() < 3 || a.iter().chain(b).any(|v| !v.is_finite()) {
        return 0.0;
    }

    // Step: normalise to the common bounding box (centre at the origin, diagonal 1)
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for v in a.iter().chain(b) {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    let scale = (hi - lo).length();
    if !(scale > 0.0 && scale.is_finite()) {
        return 0.0;
    }
    let centre = (lo + hi) * 0.5;
    let inv = 1.0 / scale;
    let na: Vec<DVec3> = a.iter().map(|v| (*v - centre) * inv).collect();
    let nb: Vec<DVec3> = b.iter().map(|v| (*v - centre) * inv).collect();

    // Step: planes of the two polygons
    let (Some(pa), Some(pb)) = (plane(&na), plane(&nb)) else {
        return 0.0;
    };

    // Step: clip each polygon to the front half-space of the other's plane
    let (Some(ca), Some(cb)) = (clip_front(&na, pb), clip_front(&nb, pa)) else {
        return 0.0;
    };
    if polygon_area(&ca) <= 1e-3 * PLANE_TOL || polygon_area(&cb) <= 1e-3 * PLANE_TOL {
        return 0.0;
    }

    // Step: far apart: area quadrature of the kernel (the contour sum would cancel too much)
    let (ma, ra) = centre_radius(&ca);
    let (mb, rb) = centre_radius(&cb);
    let g = if (ma - mb).length() >= FAR_FIELD * (ra + rb) {
        far_field(&ca, pa.0, &cb, pb.0)
    } else {
        // Step: sum the edge-pair integrals
        let ea = edges(&ca);
        let eb = edges(&cb);
        let mut sum = 0.0;
        for p in &ea {
            for q in &eb {
                sum += edge_pair(p, q);
            }
        }
        sum / (2.0 * PI)
    };
    let g = g * scale * scale;
    if g.is_finite() {
        g.max(0.0)
    } else {
        0.0
    }
}

/// Vertex mean and the largest distance of a vertex from it.
fn centre_radius(poly: &[DVec3]) -> (DVec3, f64) {
    let m = poly.iter().copied().sum::<DVec3>() / poly.len() as f64;
    (m, poly.iter().map(|v| (*v - m).length()).fold(0.0, f64::max))
}

/// Gauss–Legendre 5 points on [0, 1].
const GL5: [(f64, f64); 5] = [
    (0.046_910_077_030_668_02, 0.118_463_442_528_094_64),
    (0.230_765_344_947_158_45, 0.239_314_335_249_683_15),
    (0.5, 0.284_444_444_444_444_4),
    (0.769_234_655_052_841_5, 0.239_314_335_249_683_15),
    (0.953_089_922_969_331_9, 0.118_463_442_528_094_64),
];

/// Quadrature points (position, signed weight) of a polygon: the fan of triangles from its first
/// vertex, each with a collapsed 5 × 5 Gauss–Legendre rule, weights signed by the orientation of
/// the triangle about `n`. The signed fan covers a concave polygon exactly (winding number), so
/// Σ w f(x) integrates any function smooth over the polygon's convex hull. (Each weight carries
/// twice the triangle's area times the reference weights, which sum to 1/2.)
fn fan_points(poly: &[DVec3], n: DVec3) -> Vec<(DVec3, f64)> {
    let o = poly[0];
    let mut pts = Vec::with_capacity(25 * (poly.len() - 2));
    for k in 1..poly.len() - 1 {
        let (e1, e2) = (poly[k] - o, poly[k + 1] - o);
        let twice_area = n.dot(e1.cross(e2));
        if twice_area == 0.0 {
            continue;
        }
        for &(u, wu) in &GL5 {
            for &(v, wv) in &GL5 {
                pts.push((o + e1 * u + e2 * (v * (1.0 - u)), twice_area * wu * wv * (1.0 - u)));
            }
        }
    }
    pts
}

/// A F for polygons at least FAR_FIELD times their radii apart: the polygon with fewer vertices
/// (the outer one) is integrated by its signed fan rule, the factor from each of its points to the
/// other polygon by Lambert's contour formula (exact),
/// F(x → P) = −(1/2π) Σ_k γ_k n_x · (R_k × R_{k+1}) / |R_k × R_{k+1}|, R_k = v_k − x,
/// γ_k the angle between R_k and R_{k+1} (P counter-clockwise about its normal, x in front).
fn far_field(a: &[DVec3], na: DVec3, b: &[DVec3], nb: DVec3) -> f64 {
    let (outer, n, other) = if b.len() < a.len() { (b, nb, a) } else { (a, na, b) };
    let mut sum = 0.0;
    for (x, w) in fan_points(outer, n) {
        let mut lambert = 0.0;
        let mut r0 = other[other.len() - 1] - x;
        for v in other {
            let r1 = *v - x;
            let c = r0.cross(r1);
            let cl = c.length();
            if cl > 0.0 {
                lambert += cl.atan2(r0.dot(r1)) * n.dot(c) / cl;
            }
            r0 = r1;
        }
        sum += w * lambert;
    }
    -sum / (2.0 * PI)
}

/// One oriented edge: start point, unit direction, length.
struct Edge {
    p: DVec3,
    e: DVec3,
    len: f64,
}

fn edges(poly: &[DVec3]) -> Vec<Edge> {
    let m = poly.len();
    (0..m)
        .filter_map(|k| {
            let (p, q) = (poly[k], poly[(k + 1) % m]);
            let d = q - p;
            let len = d.length();
            (len > MIN_EDGE).then(|| Edge { p, e: d / len, len })
        })
        .collect()
}

/// Area of a planar polygon (Newell's method about the first vertex).
fn polygon_area(poly: &[DVec3]) -> f64 {
    if poly.len() < 3 {
        return 0.0;
    }
    0.5 * newell(poly).length()
}

fn newell(poly: &[DVec3]) -> DVec3 {
    let o = poly[0];
    let mut n = DVec3::ZERO;
    for k in 1..poly.len() - 1 {
        n += (poly[k] - o).cross(poly[k + 1] - o);
    }
    n
}

/// Unit normal and offset (n · x = offset on the plane) of a polygon, `None` if it has no area.
fn plane(poly: &[DVec3]) -> Option<(DVec3, f64)> {
    let n = newell(poly);
    let len = n.length();
    if !(len > 1e-3 * PLANE_TOL && len.is_finite()) {
        return None;
    }
    let n = n / len;
    let offset = poly.iter().map(|v| n.dot(*v)).sum::<f64>() / poly.len() as f64;
    Some((n, offset))
}

/// Sutherland–Hodgman: the part of `poly` with n · x ≥ offset (distances within PLANE_TOL count
/// as 0). `None` when no vertex is strictly in front (behind, or in the plane).
fn clip_front(poly: &[DVec3], (n, offset): (DVec3, f64)) -> Option<Vec<DVec3>> {
    let d: Vec<f64> = poly
        .iter()
        .map(|v| {
            let d = n.dot(*v) - offset;
            if d.abs() <= PLANE_TOL {
                0.0
            } else {
                d
            }
        })
        .collect();
    if !d.iter().any(|&x| x > 0.0) {
        return None;
    }
    if d.iter().all(|&x| x >= 0.0) {
        return Some(poly.to_vec());
    }
    let m = poly.len();
    let mut out = Vec::with_capacity(m + 2);
    for i in 0..m {
        let j = (i + 1) % m;
        if d[i] >= 0.0 {
            out.push(poly[i]);
        }
        if (d[i] > 0.0 && d[j] < 0.0) || (d[i] < 0.0 && d[j] > 0.0) {
            out.push(poly[i] + (poly[j] - poly[i]) * (d[i] / (d[i] - d[j])));
        }
    }
    (out.len() >= 3).then_some(out)
}

/// (e_p · e_q) ∫_p ∫_q ln r ds dt for one pair of edges.
fn edge_pair(p: &Edge, q: &Edge) -> f64 {
    let c = p.e.dot(q.e);
    // Step: perpendicular edges contribute nothing
    if c.abs() <= PERPENDICULAR_COS {
        return 0.0;
    }
    // the longer edge is the outer one (a rule independent of the argument order)
    let (p, q) = if q.len > p.len { (q, p) } else { (p, q) };
    let cross = p.e.cross(q.e).length();
    if cross <= PARALLEL_SIN {
        c * parallel_pair(p, q)
    } else {
        c * general_pair(p, q, cross)
    }
}

/// ∫_0^u ln sqrt(x² + h²) dx = u ln sqrt(u² + h²) − u + h atan(u/h), with its limits at h = 0
/// (−u + u ln|u|) and u = 0 (0).
#[inline]
fn f1(u: f64, h: f64) -> f64 {
    let r2 = u * u + h * h;
    let log_term = if u != 0.0 { 0.5 * u * r2.ln() } else { 0.0 };
    log_term - u + h * u.atan2(h)
}

/// A second antiderivative of ln sqrt(u² + h²) in u (F2' = f1):
/// (u² − h²)/2 ln sqrt(u² + h²) − 3u²/4 + h u atan(u/h) (a constant −h²/4 dropped; it cancels in
/// the four-term combination). At h = 0 it is G(u) = u²/2 (ln|u| − 3/2).
#[inline]
fn f2(u: f64, h: f64) -> f64 {
    let r2 = u * u + h * h;
    let log_term = if r2 > 0.0 {
        0.25 * (u * u - h * h) * r2.ln()
    } else {
        0.0
    };
    log_term - 0.75 * u * u + h * u * u.atan2(h)
}

/// ∫_0^{L_p} ∫_q ln r ds dt for parallel edges (collinear included), in closed form: with s the
/// abscissa along p and [t0, t1] the span of q on the same axis, h the distance between the lines,
/// ∫_{s0}^{s1} ∫_{t0}^{t1} g(s − t) dt ds = F2(s1 − t0) − F2(s0 − t0) − F2(s1 − t1) + F2(s0 − t1).
fn parallel_pair(p: &Edge, q: &Edge) -> f64 {
    let w0 = q.p - p.p;
    let w1 = q.p + q.e * q.len - p.p;
    let (ta, tb) = (w0.dot(p.e), w1.dot(p.e));
    let (t0, t1) = if ta <= tb { (ta, tb) } else { (tb, ta) };
    // distance between the lines, from the midpoint of q
    let wm = (w0 + w1) * 0.5;
    let h = (wm - p.e * wm.dot(p.e)).length();
    let s1 = p.len;
    f2(s1 - t0, h) - f2(-t0, h) - f2(s1 - t1, h) + f2(-t1, h)
}

/// ∫_0^{L_p} ∫_0^{L_q} ln |P(s) − Q(t)| dt ds for non-parallel edges: inner integral in closed
/// form, outer by adaptive Gauss–Kronrod split at the non-smooth points.
fn general_pair(p: &Edge, q: &Edge, cross: f64) -> f64 {
    let w = p.p - q.p;
    let inner = |s: f64| -> f64 {
        let d = w + p.e * s;
        let u0 = d.dot(q.e);
        let h = (d - q.e * u0).length();
        f1(q.len - u0, h) - f1(-u0, h)
    };
    let tol = QUAD_TOL * p.len * q.len;

    // Step: split points of the outer edge (only where the edges come close)
    let mut cuts = [0.0f64; 5];
    let mut n = 0;
    let mid_gap = ((p.p + p.e * (0.5 * p.len)) - (q.p + q.e * (0.5 * q.len))).length();
    let close = mid_gap < 2.0 * (p.len + q.len);
    if close {
        let c = p.e.dot(q.e);
        let (wp, wq) = (w.dot(p.e), w.dot(q.e));
        let candidates = [(c * wq - wp) / (cross * cross), -wp, -wp + q.len * c];
        let eps = 1e-12 * p.len;
        for s in candidates {
            if s.is_finite() && s > eps && s < p.len - eps {
                cuts[n] = s;
                n += 1;
            }
        }
    }
    let cuts = &mut cuts[..n];
    cuts.sort_by(|x, y| x.total_cmp(y));

    // Step: integrate each piece, graded towards ends where p touches q (there the integrand
    // behaves like s ln s; the grading makes it x⁵ ln x)
    let touches = |s: f64, width: f64| -> bool {
        let d = w + p.e * s;
        let t = d.dot(q.e).clamp(0.0, q.len);
        (d - q.e * t).length() <= TOUCH * width
    };
    let mut total = 0.0;
    let mut a = 0.0;
    let mut budget = MAX_PIECES;
    for &b in cuts.iter().chain(std::iter::once(&p.len)) {
        if b <= a {
            continue;
        }
        let width = b - a;
        let piece_tol = tol * width / p.len;
        let (ga, gb) = if close {
            (touches(a, width), touches(b, width))
        } else {
            (false, false)
        };
        let start_graded = |x: f64| inner(a + width * x * x * x) * 3.0 * width * x * x;
        let end_graded = |x: f64| inner(b - width * x * x * x) * 3.0 * width * x * x;
        // quintic smoothstep φ, φ' = 30 x² (1 − x)²
        let both_graded = |x: f64| {
            let phi = x * x * x * (10.0 + x * (6.0 * x - 15.0));
            let y = x * (1.0 - x);
            inner(a + width * phi) * 30.0 * width * y * y
        };
        total += match (ga, gb) {
            (false, false) => adaptive(&inner, a, b, piece_tol, 0, &mut budget),
            (true, false) => adaptive(&start_graded, 0.0, 1.0, piece_tol, 0, &mut budget),
            (false, true) => adaptive(&end_graded, 0.0, 1.0, piece_tol, 0, &mut budget),
            (true, true) => adaptive(&both_graded, 0.0, 1.0, piece_tol, 0, &mut budget),
        };
        a = b;
    }
    total
}

/// Gauss–Kronrod 7/15 abscissae on [−1, 1] (non-negative half, descending) and weights.
const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
/// Gauss 7-point weights at XGK[1], XGK[3], XGK[5], XGK[7].
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// Kronrod 15-point estimate and |Kronrod − Gauss 7| on [a, b].
#[inline]
fn gk15<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64) -> (f64, f64) {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let fc = f(c);
    let mut k = WGK[7] * fc;
    let mut g = WG[3] * fc;
    for i in 0..7 {
        let x = h * XGK[i];
        let s = f(c - x) + f(c + x);
        k += WGK[i] * s;
        if i % 2 == 1 {
            g += WG[i / 2] * s;
        }
    }
    (k * h, ((k - g) * h).abs())
}

/// Adaptive bisection of [a, b] until |K15 − G7| ≤ tol on every piece, the tolerance halved with
/// each split; at most `budget` more Kronrod evaluations (rounding noise can keep the estimate
/// above a tolerance that is too strict: the work stays bounded).
fn adaptive<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64, tol: f64, depth: u32, budget: &mut u32) -> f64 {
    let (k, err) = gk15(f, a, b);
    if err <= tol || depth >= MAX_DEPTH || *budget < 2 || !err.is_finite() {
        return k;
    }
    *budget -= 2;
    let m = 0.5 * (a + b);
    adaptive(f, a, m, 0.5 * tol, depth + 1, budget) + adaptive(f, m, b, 0.5 * tol, depth + 1, budget)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kronrod_integrates_polynomials_and_log_singularity() {
        // degree 22 is exact for Kronrod 15
        let (k, _) = gk15(&|x: f64| x.powi(22), 0.0, 1.0);
        assert!((k - 1.0 / 23.0).abs() < 1e-15);
        let v = adaptive(
            &|x: f64| if x > 0.0 { x * x.ln() } else { 0.0 },
            0.0,
            1.0,
            1e-14,
            0,
            &mut 10_000,
        );
        assert!((v + 0.25).abs() < 1e-13, "{v}");
    }

    #[test]
    fn antiderivatives_differentiate_back() {
        for &h in &[0.0, 1e-9, 0.3, 2.0] {
            for &u in &[-1.7, -0.2, 0.4, 1.3] {
                let e = 1e-5;
                let d2 = (f2(u + e, h) - f2(u - e, h)) / (2.0 * e);
                assert!((d2 - f1(u, h)).abs() < 1e-8, "f2' at u={u} h={h}");
                let d1 = (f1(u + e, h) - f1(u - e, h)) / (2.0 * e);
                let g = 0.5 * (u * u + h * h).ln();
                assert!((d1 - g).abs() < 1e-8, "f1' at u={u} h={h}");
            }
        }
    }
}
