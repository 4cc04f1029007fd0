//! Banded linear least squares by Givens rotations (Dierckx 1993, *Curve and Surface Fitting
//! with Splines*, §4.1.2, as FITPACK's `fpgivs` and `fpback`): the rows of the design matrix are
//! rotated one at a time into an upper triangular band R, so that neither the design matrix nor
//! its normal matrix is ever formed. A B-spline fit's rows have their few non-zeros next to each
//! other (a point touches degree + 1 consecutive control points), so R has as many columns as
//! control points and bandwidth + 1 entries per row: memory in proportion to bandwidth × n and
//! time to rows × bandwidth², where the dense QR took rows × n entries and rows × n² time. It is
//! a QR factorisation, as conditioned as the dense one.
//!
//! Every row's non-zeros must lie within `bandwidth + 1` consecutive columns; rows are taken in
//! the order of their first column (ties in the order given), which keeps the fill inside the
//! band. A periodic fit, whose rows near the end wrap to the first columns, is made banded by
//! [`periodic_order`] (at twice the bandwidth).

/// A banded least-squares problem being reduced: R (n rows of bandwidth + 1 entries, R[k][d]
/// at column k + d) and Qᵀb (three right-hand sides: x, y, z).
pub(crate) struct BandedLstsq {
    n: usize,
    width: usize,
    r: Vec<f64>,
    qtb: Vec<[f64; 3]>,
}

impl BandedLstsq {
    /// An empty problem of `n` unknowns whose rows span at most `bandwidth + 1` columns.
    pub(crate) fn new(n: usize, bandwidth: usize) -> Self {
        let width = bandwidth.min(n.saturating_sub(1)) + 1;
        BandedLstsq {
            n,
            width,
            r: vec![0.0; n * width],
            qtb: vec![[0.0; 3]; n],
        }
    }

    /// Bytes a problem of `n` unknowns and this bandwidth takes.
    pub(crate) fn bytes(n: usize, bandwidth: usize) -> f64 {
        n as f64 * ((bandwidth + 1) as f64 * 8.0 + 24.0)
    }

    /// Rotates a row into R: its `values` from column `first` on (at most bandwidth + 1 of
    /// them) and its right-hand side. Rows must come in the order of their first column.
    pub(crate) fn add(&mut self, first: usize, values: &[f64], rhs: [f64; 3]) {
        let w = self.width;
        assert!(
            values.len() <= w && first + values.len() <= self.n,
            "a row outside the band"
        );
        let mut stack = [0.0f64; 64];
        let mut heap = Vec::new();
        let h = if w <= stack.len() {
            &mut stack[..w]
        } else {
            heap.resize(w, 0.0);
            &mut heap[..]
        };
        h[..values.len()].copy_from_slice(values);
        self.rotate_in(first, h, rhs);
    }

    /// Givens rotations of the row `h` (at columns `first`..) against R's rows `first`, …, until
    /// it is all zero.
    fn rotate_in(&mut self, first: usize, h: &mut [f64], mut rhs: [f64; 3]) {
        let w = self.width;
        for k in first..self.n {
            let pivot = h[0];
            if pivot != 0.0 {
                let rk = &mut self.r[k * w..(k + 1) * w];
                let (c, s) = givens(rk[0], pivot);
                for (a, b) in rk.iter_mut().zip(h.iter_mut()) {
                    let (x, y) = (*a, *b);
                    *a = c * x + s * y;
                    *b = c * y - s * x;
                }
                let z = &mut self.qtb[k];
                for (a, b) in z.iter_mut().zip(rhs.iter_mut()) {
                    let (x, y) = (*a, *b);
                    *a = c * x + s * y;
                    *b = c * y - s * x;
                }
            }
            // column k is eliminated: shift to column k + 1
            h.copy_within(1.., 0);
            h[w - 1] = 0.0;
            if h.iter().all(|&v| v == 0.0) {
                break;
            }
        }
    }

    /// The least-squares solution (back substitution through R); an unknown no row touches, or
    /// a singular system, gives a value that is not finite.
    pub(crate) fn solve(&self) -> Vec<[f64; 3]> {
        let (n, w) = (self.n, self.width);
        let mut x = vec![[0.0; 3]; n];
        for k in (0..n).rev() {
            let rk = &self.r[k * w..(k + 1) * w];
            let mut sum = self.qtb[k];
            for d in 1..w.min(n - k) {
                for (s, v) in sum.iter_mut().zip(x[k + d]) {
                    *s -= rk[d] * v;
                }
            }
            x[k] = sum.map(|s| s / rk[0]);
        }
        x
    }
}

/// The rotation (c, s) that zeroes `b` against `a` (FITPACK's `fpgivs`; no overflow to guard
/// against: basis values are at most 1 and R's entries grow as the square root of the rows).
fn givens(a: f64, b: f64) -> (f64, f64) {
    let r = (a * a + b * b).sqrt();
    (a / r, b / r)
}

/// The position of each of `n` columns in an order that makes a cyclic band banded: 0, n − 1,
/// 1, n − 2, 2, … Columns that are at most `d` apart cyclically are at most 2d + 1 apart in it.
pub(crate) fn periodic_order(n: usize) -> Vec<usize> {
    (0..n)
        .map(|j| if 2 * j < n { 2 * j } else { 2 * (n - 1 - j) + 1 })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_banded_system_is_solved_as_by_a_dense_qr() {
        use faer::linalg::solvers::SolveLstsq;
        // 40 rows of 3 consecutive non-zeros over 12 unknowns
        let (m, n) = (40, 12);
        let mut rows = Vec::new();
        let mut dense = faer::Mat::<f64>::zeros(m, n);
        let mut rhs = faer::Mat::<f64>::zeros(m, 3);
        for i in 0..m {
            let first = (i * (n - 2)) / m;
            let values: Vec<f64> = (0..3).map(|d| 1.0 + ((i * 7 + d * 3) % 5) as f64 * 0.3).collect();
            for (d, v) in values.iter().enumerate() {
                dense[(i, first + d)] = *v;
            }
            let b = [i as f64 * 0.1, (i as f64).sin(), 1.0];
            for (c, v) in b.iter().enumerate() {
                rhs[(i, c)] = *v;
            }
            rows.push((first, values, b));
        }
        let mut ls = BandedLstsq::new(n, 2);
        for (first, values, b) in &rows {
            ls.add(*first, values, *b);
        }
        let x = ls.solve();
        let want = dense.qr().solve_lstsq(&rhs);
        for k in 0..n {
            for c in 0..3 {
                assert!((x[k][c] - want[(k, c)]).abs() < 1e-12, "{k} {c}");
            }
        }
    }

    #[test]
    fn the_periodic_order_bands_a_cyclic_band() {
        for n in [5, 6, 11, 12] {
            let pos = periodic_order(n);
            let mut seen = pos.clone();
            seen.sort_unstable();
            assert_eq!(seen, (0..n).collect::<Vec<_>>());
            for j in 0..n {
                for d in 0..=2 {
                    let k = (j + d) % n;
                    assert!(pos[j].abs_diff(pos[k]) <= 2 * d + 1, "{n} {j} {k}");
                }
            }
        }
    }
}
