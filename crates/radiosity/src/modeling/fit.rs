//! Least-squares B-spline fitting of measured points (say a laser range scan): Piegl & Tiller,
//! *The NURBS Book*, §9.4.1 (chord-length parameters, uniform knots, the normal equations
//! solved here by QR of the design matrix, which is better conditioned), followed by nine rounds
//! of parameter correction (each point's parameter moved to its closest point on the fitted
//! curve, Hoschek 1988). With a smoothing factor instead of a control-point count, the count is
//! the smallest for which the sum of squared distances is at most the factor, as in FITPACK's
//! `s` (Dierckx 1993), found by bisection over the count (up to half the number of points).

use super::curves::BSpline;
use crate::budget::{show_bytes, Budget};
use crate::io::csv::{self, CsvError};
use faer::linalg::solvers::SolveLstsq;
use glam::DVec3;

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
            // at most half the points, and no more than the system's budget takes
            let fitting = (system_budget() / (SYSTEM_BYTES * 2.0 * m as f64)) as usize;
            let max_ctrl = (m / 2).min(fitting).max(min_ctrl);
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

/// Bytes per entry of the dense least-squares system: the design matrix and its QR factors.
const SYSTEM_BYTES: f64 = 16.0;

/// The most bytes the dense least-squares system may take (the machine's share where less):
/// its QR takes time in proportion to points × control points², so a larger system would run for
/// hours before it ran out of memory.
pub const MAX_SYSTEM_BYTES: f64 = 4.0 * (1u64 << 30) as f64;

/// The bytes the system may take here: [`MAX_SYSTEM_BYTES`], or the machine's share where less.
fn system_budget() -> f64 {
    Budget::machine().bytes().min(MAX_SYSTEM_BYTES)
}

/// Refuses, before it is allocated, a least-squares system of `m` points and `n` control
/// points over [`system_budget`], with the figure it would need.
fn check_system(m: usize, n: usize) -> Result<(), String> {
    let bytes = (m as f64 + n as f64) * n as f64 * SYSTEM_BYTES;
    let limit = system_budget();
    if bytes <= limit {
        return Ok(());
    }
    Err(format!(
        "the least-squares fit of {m} points to {n} control points would need about {}, over the {} a fit \
         may take; fit fewer points (every k-th) or fewer control points (at most about {} for {m} points)",
        show_bytes(bytes),
        show_bytes(limit),
        ((limit / (SYSTEM_BYTES * m as f64)) as usize).max(1)
    ))
}

fn fit_n(points: &[DVec3], p: usize, n: usize, closed: bool) -> Result<Fit, String> {
    let m = points.len();
    check_system(m, n)?;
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
        // (below the data rows, a faint second-difference penalty, 1e-6, so that knot spans
        // without points are bridged smoothly instead of leaving the system singular)
        let penalty = if closed { n } else { n.saturating_sub(2) };
        let mut design = faer::Mat::<f64>::zeros(m + penalty, n);
        for (row, &u) in params.iter().enumerate() {
            let s = spline.span(u);
            let basis = spline.basis(s, u);
            for (r, w) in basis.iter().enumerate() {
                let col = (s - p + r) % n;
                design[(row, col)] += *w;
            }
        }
        const LAMBDA: f64 = 1e-6;
        for k in 0..penalty {
            for (d, w) in [1.0, -2.0, 1.0].iter().enumerate() {
                design[(m + k, (k + d) % n)] += LAMBDA * w;
            }
        }
        let rhs = faer::Mat::<f64>::from_fn(m + penalty, 3, |i, k| if i < m { points[i][k] } else { 0.0 });
        let x = design.qr().solve_lstsq(&rhs);
        let ctrl: Vec<DVec3> = (0..n).map(|i| DVec3::new(x[(i, 0)], x[(i, 1)], x[(i, 2)])).collect();
        if !ctrl.iter().all(|c| c.is_finite()) {
            return Err("the fit is singular (too few points between some knots)".into());
        }
        spline = if closed {
            BSpline::periodic(ctrl, p)
        } else {
            BSpline::clamped(ctrl, p)
        };
        // Step: move each parameter to its closest point (Newton on |C(u) − P|²)
        if round + 1 < ROUNDS {
            for (u, pt) in params.iter_mut().zip(points) {
                *u = closest_param(&spline, *u, *pt, closed);
            }
        }
    }
    // Step: distances to the curve
    let mut sum = 0.0;
    let mut max: f64 = 0.0;
    for (u, pt) in params.iter().zip(points) {
        let u = closest_param(&spline, *u, *pt, closed);
        let d = (spline.point(u) - *pt).length();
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
