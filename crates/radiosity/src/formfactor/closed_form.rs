//! Closed-form view factors from Howell's catalogue ("A catalog of radiation heat transfer
//! configuration factors"), for checks and for engineers' hand calculations.

use std::f64::consts::PI;

/// Howell C-11: F between directly opposed parallel rectangles a × b at distance c.
///
/// ```
/// let f = radiosity::formfactor::closed_form::parallel_rectangles(1.0, 1.0, 1.0);
/// assert!((f - 0.19982489569838738).abs() < 1e-15);
/// ```
pub fn parallel_rectangles(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    2.0 / (PI * x * y)
        * (0.5 * ((1.0 + x * x) * (1.0 + y * y) / (1.0 + x * x + y * y)).ln()
            + x * sy * (x / sy).atan()
            + y * sx * (y / sx).atan()
            - x * x.atan()
            - y * y.atan())
}

/// Howell C-14: F between perpendicular rectangles with a common edge of length l, from the
/// first (width w across the edge) to the second (height h across the edge).
///
/// ```
/// let f = radiosity::formfactor::closed_form::perpendicular_rectangles(1.0, 1.0, 1.0);
/// assert!((f - 0.20004377607540316).abs() < 1e-15);
/// ```
pub fn perpendicular_rectangles(l: f64, w: f64, h: f64) -> f64 {
    let (h, w) = (h / l, w / l);
    let (h2, w2) = (h * h, w * w);
    let s = (h2 + w2).sqrt();
    let log = ((1.0 + w2) * (1.0 + h2) / (1.0 + w2 + h2)).ln()
        + w2 * (w2 * (1.0 + w2 + h2) / ((1.0 + w2) * (w2 + h2))).ln()
        + h2 * (h2 * (1.0 + h2 + w2) / ((1.0 + h2) * (h2 + w2))).ln();
    (w * (1.0 / w).atan() + h * (1.0 / h).atan() - s * (1.0 / s).atan() + 0.25 * log) / (PI * w)
}
