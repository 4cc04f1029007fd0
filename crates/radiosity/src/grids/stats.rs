//! The statistics of a grid's values that EN 12464-1 asks for: the mean Em, the least Emin and
//! largest Emax, the uniformity U0 = Emin / Em and Emin / Emax.

use serde::Serialize;

/// Statistics of one set of point values (lx).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Statistics {
    /// Em: the arithmetic mean over the points (each point stands for an equal cell).
    pub mean: f64,
    /// Emin.
    pub min: f64,
    /// Emax.
    pub max: f64,
    /// U0 = Emin / Em (0 when Em is 0).
    pub u0: f64,
    /// Emin / Emax (0 when Emax is 0).
    pub min_over_max: f64,
}

impl Statistics {
    /// The statistics of `values` (all zero for none).
    pub fn of(values: &[f64]) -> Statistics {
        if values.is_empty() {
            return Statistics {
                mean: 0.0,
                min: 0.0,
                max: 0.0,
                u0: 0.0,
                min_over_max: 0.0,
            };
        }
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
        Statistics {
            mean,
            min,
            max,
            u0: ratio(min, mean),
            min_over_max: ratio(min, max),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hand_computed_case() {
        let s = Statistics::of(&[100.0, 200.0, 300.0, 600.0]);
        assert_eq!(s.mean, 300.0);
        assert_eq!((s.min, s.max), (100.0, 600.0));
        assert!((s.u0 - 1.0 / 3.0).abs() < 1e-15);
        assert!((s.min_over_max - 1.0 / 6.0).abs() < 1e-15);
        assert_eq!(Statistics::of(&[0.0, 0.0]).u0, 0.0);
    }
}
