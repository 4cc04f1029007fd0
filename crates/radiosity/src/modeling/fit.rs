//! Least-squares B-spline fitting of measured points (say a laser range scan): Piegl & Tiller,
//! *The NURBS Book*, §9.4.1 (chord-length parameters, uniform knots, the least-squares system
//! solved here by a QR factorisation of the design matrix rather than by the normal equations,
//! which are worse conditioned: Givens rotations into a band, as FITPACK does, so that time and
//! memory grow with points × degree² and control points × degree, [`super::lstsq`]), followed by nine rounds
//! of parameter correction (each point's parameter moved to its closest point on the fitted
//! curve, Hoschek 1988). With a smoothing factor instead of a control-point count, the count is
//! the smallest for which the sum of squared distances is at most the factor, as in FITPACK's
//! `s` (Dierckx 1993), found by bisection over the count (up to half the number of points).

use super::curves::BSpline;
use crate::budget::{show_bytes, Budget};
use crate::io::csv::{self, CsvError};
use glam::DVec3;
use rayon::prelude::*;

/// How to fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    pub degree: usize,
    /// Number of control points (distinct ones, for a closed fit).
    pub control_points: Option<usize>,
    /// Upper bound on the sum of squared distances, used when `control_points` is `None`.
    pub smoothing: Option<f64>,
    /// Fit a closed (periodic) curve; the points then go once around.
    pub closed: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            degree: 3,
            control_points: None,
            smoothing: None,
            closed: false,
        }
    }
}

/// A fitted curve and how well it fits: the distances from the points to the curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    pub curve: BSpline,
    pub control_points: usize,
    /// Root mean square distance from the points to the curve.
    pub rms: f64,
    /// Largest distance from a point to the curve.
    pub max: f64,
}

/// Whether a smoothing factor can be met: a finite sum of squared distances, 0 or more. The
/// message says what is wrong with it.
pub fn check_smoothing(s: f64) -> Result<(), String> {
    if s >= 0.0 && s.is_finite() {
        Ok(())
    } else if s.is_nan() {
        Err("smoothing is not a number (NaN)".into())
    } else if s < 0.0 {
        Err(format!("smoothing {s} is negative"))
    } else {
        Err(format!("smoothing {s} is not finite"))
    }
}

/// Fits a B-spline to `points` (at least `degree + 1` of them, and more than the control
/// points).
pub fn fit_bspline(points: &[DVec3], options: &FitOptions) -> Result<Fit, String> {
    if let Some(s) = options.smoothing {
        check_smoothing(s)?;
    }
    let p = options.degree;
    if !(1..=5).contains(&p) {
        return Err(format!("degree {p} is not from 1 to 5"));
    }
    let m = points.len();
    let min_ctrl = p + 1;
    if m < min_ctrl + 1 {
        return Err(format!(
            "{m} points are too few to fit a curve of degree {p} (at least {})",
            min_ctrl + 1
        ));
    }
    let max_ctrl = m;
    match (options.control_points, options.smoothing) {
        (Some(n), _) => {
            if n < min_ctrl || n > max_ctrl {
                return Err(format!(
                    "{n} control points: need from {min_ctrl} (degree + 1) to {max_ctrl} (the number of points)"
                ));
            }
            fit_n(points, p, n, options.closed)
        }
        (None, Some(s)) => {
            // the smallest count whose squared error sum is within s (bisection; the error
            // decreases with the count in practice, not strictly)
            let ok = |n: usize| -> Result<(bool, Fit), String> {
                let f = fit_n(points, p, n, options.closed)?;
                Ok((f.rms * f.rms * m as f64 <= s, f))
            };
            // at most half the points
            let max_ctrl = (m / 2).max(min_ctrl);
            let (good_hi, fit_hi) = ok(max_ctrl)?;
            if !good_hi {
                return Ok(fit_hi);
            }
            let (mut lo, mut hi, mut best) = (min_ctrl, max_ctrl, fit_hi);
            let (good_lo, fit_lo) = ok(lo)?;
            if good_lo {
                return Ok(fit_lo);
            }
            while hi - lo > 1 {
                let mid = (lo + hi) / 2;
                let (good, f) = ok(mid)?;
                if good {
                    hi = mid;
                    best = f;
                } else {
                    lo = mid;
                }
            }
            Ok(best)
        }
        (None, None) => fit_n(
            points,
            p,
            (m / 4).clamp(min_ctrl, max_ctrl.min(min_ctrl.max(12))),
            options.closed,
        ),
    }
}

/// The most bytes the least-squares system may take (the machine's share where less). The
/// banded system takes about (4 (degree + 1) + 3) × 8 bytes per control point and 16 per point
/// (the rows' order), so this is reached only by fits far larger than any scan.
pub const MAX_SYSTEM_BYTES: f64 = 4.0 * (1u64 << 30) as f64;

/// The bytes the system may take here: [`MAX_SYSTEM_BYTES`], or the machine's share where less.
fn system_budget() -> f64 {
    Budget::machine().bytes().min(MAX_SYSTEM_BYTES)
}

/// Refuses, before it is allocated, a least-squares system of `m` points and `n` control
/// points of degree `p` over [`system_budget`], with the figure it would need.
fn check_system(m: usize, n: usize, p: usize, closed: bool) -> Result<(), String> {
    let bandwidth = system_bandwidth(p, closed);
    let bytes = super::lstsq::BandedLstsq::bytes(n, bandwidth) + 16.0 * (m as f64 + n as f64);
    let limit = system_budget();
    if bytes <= limit {
        return Ok(());
    }
    Err(format!(
        "the least-squares fit of {m} points to {n} control points would need about {}, over the {} a fit \
         may take; fit fewer points (every k-th) or fewer control points",
        show_bytes(bytes),
        show_bytes(limit),
    ))
}

fn fit_n(points: &[DVec3], p: usize, n: usize, closed: bool) -> Result<Fit, String> {
    let m = points.len();
    check_system(m, n, p, closed)?;
    // Step: chord-length parameters in [0, 1) (closed) or [0, 1] (open)
    let mut chord = vec![0.0; m];
    for k in 1..m {
        chord[k] = chord[k - 1] + (points[k] - points[k - 1]).length();
    }
    let total = if closed {
        chord[m - 1] + (points[0] - points[m - 1]).length()
    } else {
        chord[m - 1]
    };
    if total <= 0.0 {
        return Err("all points coincide".into());
    }
    let mut spline = if closed {
        BSpline::periodic(vec![DVec3::ZERO; n], p)
    } else {
        BSpline::clamped(vec![DVec3::ZERO; n], p)
    };
    let (a, b) = spline.domain();
    let mut params: Vec<f64> = chord.iter().map(|c| a + (b - a) * c / total).collect();
    const ROUNDS: usize = 10;
    for round in 0..ROUNDS {
        // Step: least squares for the control points (columns folded modulo n when periodic)
        let ctrl = solve_control_points(&spline, &params, points, n, closed);
        if !ctrl.iter().all(|c| c.is_finite()) {
            return Err("the fit is singular (too few points between some knots)".into());
        }
        spline = if closed {
            BSpline::periodic(ctrl, p)
        } else {
            BSpline::clamped(ctrl, p)
        };
        // Step: move each parameter to its closest point (Newton on |C(u) − P|²; each point on
        // its own, so the same whatever the threads)
        if round + 1 < ROUNDS {
            params.par_iter_mut().zip(points).for_each(|(u, pt)| {
                *u = closest_param(&spline, *u, *pt, closed);
            });
        }
    }
    // Step: distances to the curve
    let distances: Vec<f64> = params
        .par_iter()
        .zip(points)
        .map(|(u, pt)| (spline.point(closest_param(&spline, *u, *pt, closed)) - *pt).length())
        .collect();
    // summed in order: the same whatever the threads
    let mut sum = 0.0;
    let mut max: f64 = 0.0;
    for d in distances {
        sum += d * d;
        max = max.max(d);
    }
    Ok(Fit {
        curve: spline,
        control_points: n,
        rms: (sum / m as f64).sqrt(),
        max,
    })
}

/// Weight of the rows of the second-difference penalty below the data rows: faint, so that knot
/// spans without points are bridged smoothly instead of leaving the system singular.
const PENALTY: f64 = 1e-6;

/// The control points of the least-squares fit at parameters `params`: each point's row has the
/// degree + 1 basis values of its span (columns folded modulo `n` when periodic), then a row of
/// the second-difference penalty per control point (or inner one), solved by Givens rotations
/// into a band ([`lstsq`](super::lstsq); a periodic fit's columns reordered to make them banded).
fn solve_control_points(spline: &BSpline, params: &[f64], points: &[DVec3], n: usize, closed: bool) -> Vec<DVec3> {
    let p = spline.degree;
    let m = points.len();
    let penalty = if closed { n } else { n.saturating_sub(2) };
    let order: Vec<usize> = if closed {
        super::lstsq::periodic_order(n)
    } else {
        (0..n).collect()
    };
    let bandwidth = system_bandwidth(p, closed);
    // row i < m: point i (its span's p + 1 columns); row m + k: the penalty at control point k
    let columns = |i: usize, span: usize| -> (usize, [usize; 6]) {
        let mut cols = [0usize; 6];
        let (start, len) = if i < m { (span + n - p, p + 1) } else { (i - m, 3) };
        for (d, c) in cols[..len].iter_mut().enumerate() {
            *c = order[(start + d) % n];
        }
        (len, cols)
    };
    let span = |i: usize| if i < m { spline.span(params[i]) } else { 0 };
    let mut rows: Vec<(usize, u32)> = (0..m + penalty)
        .map(|i| {
            let (len, cols) = columns(i, span(i));
            (*cols[..len].iter().min().expect("a row has columns"), i as u32)
        })
        .collect();
    // in the order of the first column (ties by row): the fill stays in the band
    rows.sort_unstable();
    let mut ls = super::lstsq::BandedLstsq::new(n, bandwidth);
    let mut values = vec![0.0; bandwidth + 1];
    let mut weights = [0.0; 6];
    for &(first, i) in &rows {
        let i = i as usize;
        let s = span(i);
        let (len, cols) = columns(i, s);
        if i < m {
            spline.basis_into(s, params[i], &mut weights[..len]);
        } else {
            weights[..3].copy_from_slice(&[PENALTY, -2.0 * PENALTY, PENALTY]);
        }
        values.fill(0.0);
        let mut end = 0;
        for (c, w) in cols[..len].iter().zip(&weights) {
            values[c - first] += *w;
            end = end.max(c - first + 1);
        }
        let rhs = if i < m { points[i].to_array() } else { [0.0; 3] };
        ls.add(first, &values[..end], rhs);
    }
    let x = ls.solve();
    order.iter().map(|&k| DVec3::from_array(x[k])).collect()
}

/// The bandwidth of the fit's system: the basis functions of a point span degree + 1 columns,
/// the penalty's 3; a periodic fit's reordering doubles it.
fn system_bandwidth(p: usize, closed: bool) -> usize {
    let w = p.max(2);
    if closed {
        2 * w + 1
    } else {
        w
    }
}

/// Newton's method for the parameter of the point of `c` closest to `p`, from `u`.
fn closest_param(c: &BSpline, mut u: f64, p: DVec3, periodic: bool) -> f64 {
    let (a, b) = c.domain();
    let h = (b - a) * 1e-5;
    let wrap = |s: f64| {
        if periodic {
            a + (s - a).rem_euclid(b - a)
        } else {
            s.clamp(a, b)
        }
    };
    for _ in 0..8 {
        let c0 = c.point(u);
        let c1 = c.point(wrap(u + h));
        let cm = c.point(wrap(u - h));
        let d1 = (c1 - cm) / (2.0 * h);
        let d2 = (c1 - 2.0 * c0 + cm) / (h * h);
        let e = c0 - p;
        let num = e.dot(d1);
        let den = d1.dot(d1) + e.dot(d2);
        if den.abs() < 1e-300 {
            break;
        }
        let next = wrap(u - num / den);
        if (c.point(next) - p).length() > e.length() {
            break;
        }
        if (next - u).abs() < 1e-14 * (b - a) {
            u = next;
            break;
        }
        u = next;
    }
    u
}

/// Reads points from CSV text ([`crate::io::csv`]): one point per line, 2 or 3 numbers. On
/// error: the line and column, and what is wrong.
pub fn read_points_csv(text: &str) -> Result<Vec<DVec3>, CsvError> {
    let mut out = Vec::new();
    // the line and count of the first point: every point has as many coordinates
    let mut first: Option<(usize, usize)> = None;
    for row in csv::rows(text) {
        let row = row?;
        let v = &row.values;
        if v.len() != 2 && v.len() != 3 {
            return Err(row.error(0, format!("{} numbers; a point has 2 (x, y) or 3 (x, y, z)", v.len())));
        }
        match first {
            None => first = Some((row.line, v.len())),
            Some((line, n)) if n != v.len() => {
                return Err(row.error(
                    0,
                    format!(
                        "{} numbers, but the first point (line {line}) has {n}: every point has 2 (x, y) or every point 3 (x, y, z)",
                        v.len()
                    ),
                ))
            }
            Some(_) => {}
        }
        if let Some(e) = row.non_finite("a coordinate is not finite") {
            return Err(e);
        }
        out.push(DVec3::new(v[0], v[1], v.get(2).copied().unwrap_or(0.0)));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_points() {
        let p = read_points_csv("x,y\n0,1\n# note\n2 3\n\n").unwrap();
        assert_eq!(p, vec![DVec3::new(0.0, 1.0, 0.0), DVec3::new(2.0, 3.0, 0.0)]);
        let p = read_points_csv("0;1;2\n2 3 4\n").unwrap();
        assert_eq!(p, vec![DVec3::new(0.0, 1.0, 2.0), DVec3::new(2.0, 3.0, 4.0)]);
        assert_eq!(read_points_csv("0,1\n1,a\n").unwrap_err().line, 2);
        assert_eq!(read_points_csv("0,1,2,3\n").unwrap_err().line, 1);
        let e = read_points_csv("# points\n0,1\n1,2\n2,3,4\n").unwrap_err();
        assert_eq!(e.line, 4);
        assert!(e.message.contains("line 2"), "{}", e.message);
    }

    /// The control points by a dense QR of the whole design matrix (what the banded solve
    /// replaces).
    fn dense_control_points(spline: &BSpline, params: &[f64], points: &[DVec3], n: usize, closed: bool) -> Vec<DVec3> {
        use faer::linalg::solvers::SolveLstsq;
        let (p, m) = (spline.degree, points.len());
        let penalty = if closed { n } else { n - 2 };
        let mut design = faer::Mat::<f64>::zeros(m + penalty, n);
        for (row, &u) in params.iter().enumerate() {
            let s = spline.span(u);
            for (r, w) in spline.basis(s, u).iter().enumerate() {
                design[(row, (s - p + r) % n)] += *w;
            }
        }
        for k in 0..penalty {
            for (d, w) in [1.0, -2.0, 1.0].iter().enumerate() {
                design[(m + k, (k + d) % n)] += PENALTY * w;
            }
        }
        let rhs = faer::Mat::<f64>::from_fn(m + penalty, 3, |i, k| if i < m { points[i][k] } else { 0.0 });
        let x = design.qr().solve_lstsq(&rhs);
        (0..n).map(|i| DVec3::new(x[(i, 0)], x[(i, 1)], x[(i, 2)])).collect()
    }

    #[test]
    fn the_banded_solve_equals_the_dense_qr() {
        // a noisy closed and open curve, points unevenly spread (a gap with no point at all,
        // bridged by the penalty), every degree, and a periodic fit with few control points
        let points: Vec<DVec3> = (0..400)
            .map(|k| k as f64 / 400.0)
            .filter(|t| !(0.3..0.33).contains(t))
            .map(|t| {
                let a = std::f64::consts::TAU * t;
                DVec3::new(a.cos(), (2.0 * a).sin() * 0.5, 0.01 * (37.0 * a).sin())
            })
            .collect();
        for closed in [false, true] {
            for (p, n) in [(1, 30), (2, 17), (3, 40), (3, 5), (4, 25), (5, 12), (5, 6)] {
                if n <= p || (!closed && n < p + 1) {
                    continue;
                }
                let spline = if closed {
                    BSpline::periodic(vec![DVec3::ZERO; n], p)
                } else {
                    BSpline::clamped(vec![DVec3::ZERO; n], p)
                };
                let (a, b) = spline.domain();
                let m = points.len() as f64;
                let params: Vec<f64> = (0..points.len()).map(|k| a + (b - a) * (k as f64 + 0.5) / m).collect();
                let banded = solve_control_points(&spline, &params, &points, n, closed);
                let dense = dense_control_points(&spline, &params, &points, n, closed);
                for (x, y) in banded.iter().zip(&dense) {
                    assert!((*x - *y).length() < 1e-9, "closed {closed}, degree {p}, {n}: {x} {y}");
                }
            }
        }
    }

    #[test]
    fn exact_data_is_reproduced() {
        // points on a cubic Bézier of nearly uniform speed are fitted by 4 control points
        // (chord-length parameters are then nearly its own, and the corrections converge)
        let ctrl = vec![
            DVec3::ZERO,
            DVec3::new(1.0, 0.3, 0.0),
            DVec3::new(2.0, -0.3, 0.0),
            DVec3::new(3.0, 0.0, 0.0),
        ];
        let truth = BSpline::clamped(ctrl, 3);
        let pts: Vec<DVec3> = (0..50).map(|k| truth.point(k as f64 / 49.0)).collect();
        let f = fit_bspline(
            &pts,
            &FitOptions {
                control_points: Some(4),
                ..Default::default()
            },
        )
        .unwrap();
        // parameter correction converges linearly: 10 rounds leave about 1e-4 of the size
        assert!(f.max < 1e-3, "{}", f.max);
        assert!(f.rms <= f.max);
    }
}
