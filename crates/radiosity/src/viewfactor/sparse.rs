//! The view-factor matrix, sparse: the coupling G_ab = A_a F_ab as CSR in f32 (non-zeros
//! only, so a large matrix takes memory in proportion to its non-zeros, never n²), with its
//! summary, aggregation into groups and the reciprocity and closure corrections.

use rayon::prelude::*;

/// The most symmetric scaling steps of [`ViewFactors::enforce_both`].
pub const MAX_SCALING_STEPS: usize = 200;
/// How far from one the rows of [`ViewFactors::enforce_both`] may sum (before the entries are
/// rounded to f32, which adds at most about 1e-7).
pub const CLOSURE_TOLERANCE: f64 = 1e-7;

/// A square sparse matrix in CSR: row a's entries are `indptr[a]..indptr[a + 1]` of `indices`
/// (increasing) and `data`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Csr {
    /// Rows (and columns).
    pub n: usize,
    pub indptr: Vec<u64>,
    pub indices: Vec<u32>,
    pub data: Vec<f32>,
}

impl Csr {
    /// An n × n matrix from rows of (column, value) entries sorted by column.
    pub fn from_rows(n: usize, rows: impl IntoIterator<Item = Vec<(u32, f32)>>) -> Csr {
        let mut m = Csr {
            n,
            indptr: vec![0],
            ..Default::default()
        };
        for row in rows {
            for (j, g) in row {
                m.indices.push(j);
                m.data.push(g);
            }
            m.indptr.push(m.indices.len() as u64);
        }
        m
    }

    /// Row a's range in `indices` and `data`.
    #[inline]
    pub fn range(&self, a: usize) -> std::ops::Range<usize> {
        self.indptr[a] as usize..self.indptr[a + 1] as usize
    }

    /// Row a's entries (column, value).
    pub fn row(&self, a: usize) -> impl Iterator<Item = (usize, f32)> + '_ {
        let r = self.range(a);
        self.indices[r.clone()]
            .iter()
            .zip(&self.data[r])
            .map(|(&j, &g)| (j as usize, g))
    }

    /// The entry (a, b), 0 when absent.
    pub fn get(&self, a: usize, b: usize) -> f32 {
        let r = self.range(a);
        match self.indices[r.clone()].binary_search(&(b as u32)) {
            Ok(k) => self.data[r.start + k],
            Err(_) => 0.0,
        }
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.data.len()
    }

    /// The transpose (rows sorted by column, as CSR is).
    pub fn transpose(&self) -> Csr {
        let mut count = vec![0u64; self.n + 1];
        for &j in &self.indices {
            count[j as usize + 1] += 1;
        }
        for k in 0..self.n {
            count[k + 1] += count[k];
        }
        let mut next = count.clone();
        let mut indices = vec![0u32; self.nnz()];
        let mut data = vec![0f32; self.nnz()];
        for a in 0..self.n {
            for (j, g) in self.row(a) {
                let k = next[j] as usize;
                indices[k] = a as u32;
                data[k] = g;
                next[j] += 1;
            }
        }
        Csr {
            n: self.n,
            indptr: count,
            indices,
            data,
        }
    }
}

/// The union of two sorted rows: (column, left value or 0, right value or 0).
fn union<'a>(
    left: impl Iterator<Item = (usize, f32)> + 'a,
    right: impl Iterator<Item = (usize, f32)> + 'a,
) -> impl Iterator<Item = (usize, f32, f32)> + 'a {
    let (mut l, mut r) = (left.peekable(), right.peekable());
    std::iter::from_fn(move || match (l.peek().copied(), r.peek().copied()) {
        (Some((a, x)), Some((b, y))) if a == b => {
            l.next();
            r.next();
            Some((a, x, y))
        }
        (Some((a, x)), Some((b, _))) if a < b => {
            l.next();
            Some((a, x, 0.0))
        }
        (Some(_), Some((b, y))) => {
            r.next();
            Some((b, 0.0, y))
        }
        (Some((a, x)), None) => {
            l.next();
            Some((a, x, 0.0))
        }
        (None, Some((b, y))) => {
            r.next();
            Some((b, 0.0, y))
        }
        (None, None) => None,
    })
}

/// Sums (column, value) entries with equal columns in f64, in their order (a stable sort by
/// column first), into a sorted f32 row without zeros.
pub(super) fn sum_by_column(mut entries: Vec<(u32, f64)>, scale_diagonal: Option<(u32, f64)>) -> Vec<(u32, f32)> {
    entries.sort_by_key(|e| e.0);
    let mut out: Vec<(u32, f32)> = Vec::new();
    let mut k = 0;
    while k < entries.len() {
        let j = entries[k].0;
        let mut sum = 0f64;
        while k < entries.len() && entries[k].0 == j {
            sum += entries[k].1;
            k += 1;
        }
        if let Some((d, factor)) = scale_diagonal {
            if d == j {
                sum *= factor;
            }
        }
        let g = sum as f32;
        if g != 0.0 {
            out.push((j, g));
        }
    }
    out
}

/// A view-factor matrix between facets (or groups).
#[derive(Debug, Clone)]
pub struct ViewFactors {
    pub names: Vec<String>,
    /// Area of each row.
    pub area: Vec<f64>,
    /// G_ab = A_a F_ab, sparse.
    pub coupling: Csr,
}

impl ViewFactors {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether the matrix is empty.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// F_ab.
    pub fn f(&self, a: usize, b: usize) -> f64 {
        if self.area[a] > 0.0 {
            self.coupling.get(a, b) as f64 / self.area[a]
        } else {
            0.0
        }
    }

    /// Row a of F, its non-zeros (column, F_ab) into `out`.
    pub fn sparse_row(&self, a: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        if self.area[a] > 0.0 {
            out.extend(self.coupling.row(a).map(|(b, g)| (b, g as f64 / self.area[a])));
        }
    }

    /// Row a of F, dense, into `out`.
    pub fn row(&self, a: usize, out: &mut Vec<f64>) {
        out.clear();
        out.resize(self.len(), 0.0);
        if self.area[a] > 0.0 {
            for (b, g) in self.coupling.row(a) {
                out[b] = g as f64 / self.area[a];
            }
        }
    }

    /// The dense coupling, row-major (n² values: for small matrices).
    pub fn dense_coupling(&self) -> Vec<f32> {
        let n = self.len();
        let mut out = vec![0f32; n * n];
        for a in 0..n {
            for (b, g) in self.coupling.row(a) {
                out[a * n + b] = g;
            }
        }
        out
    }

    /// Row sums, and the largest reciprocity error |A_a F_ab − A_b F_ba| / max(A_a F_ab, A_b F_ba)
    /// over pairs whose factor exceeds 1e-6.
    pub fn summary(&self) -> Summary {
        let n = self.len();
        let (row_sum_min, row_sum_max, row_sum_mean) = self.row_sums();
        // G_ba beside each stored G_ab: row a of the transpose, walked in step with row a (one
        // pass over the non-zeros, not a search per entry)
        let t = self.coupling.transpose();
        let mut recip: f64 = 0.0;
        for a in 0..n {
            let mut column = t.row(a).peekable();
            for (b, g) in self.coupling.row(a) {
                while column.peek().is_some_and(|&(c, _)| c < b) {
                    column.next();
                }
                let upper = match column.peek() {
                    Some(&(c, v)) if c == b => v,
                    _ => 0.0,
                };
                // each pair once: from its upper entry, or from the lower one when the upper is absent
                if b == a || (b < a && upper != 0.0) {
                    continue;
                }
                let (x, y) = (g as f64, upper as f64);
                let m = x.max(y);
                let f = |v: f64, row: usize| if self.area[row] > 0.0 { v / self.area[row] } else { 0.0 };
                if m > 0.0 && (f(x, a) > 1e-6 || f(y, b) > 1e-6) {
                    recip = recip.max((x - y).abs() / m);
                }
            }
        }
        Summary {
            rows: n,
            row_sum_min,
            row_sum_max,
            row_sum_mean,
            reciprocity_error: recip,
        }
    }

    /// The least, largest and mean row sum of F over the rows of positive area.
    fn row_sums(&self) -> (f64, f64, f64) {
        let rows: Vec<f64> = (0..self.len())
            .filter(|&a| self.area[a] > 0.0)
            .map(|a| self.coupling.row(a).map(|(_, g)| g as f64).sum::<f64>() / self.area[a])
            .collect();
        (
            rows.iter().copied().fold(f64::INFINITY, f64::min),
            rows.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            rows.iter().sum::<f64>() / rows.len().max(1) as f64,
        )
    }

    /// Aggregates rows and columns into groups: G_AB = Σ_{a∈A, b∈B} G_ab (summed in f64, rows
    /// and columns in order).
    pub fn grouped(&self, group: &[u32], groups: &[String]) -> ViewFactors {
        let m = groups.len();
        let mut members: Vec<Vec<usize>> = vec![Vec::new(); m];
        let mut area = vec![0f64; m];
        for a in 0..self.len() {
            members[group[a] as usize].push(a);
            area[group[a] as usize] += self.area[a];
        }
        let rows = members.iter().map(|rows| {
            let entries: Vec<(u32, f64)> = rows
                .iter()
                .flat_map(|&a| self.coupling.row(a).map(|(b, g)| (group[b], g as f64)))
                .collect();
            sum_by_column(entries, None)
        });
        ViewFactors {
            names: groups.to_vec(),
            coupling: Csr::from_rows(m, rows),
            area,
        }
    }

    /// Makes A_a F_ab = A_b F_ba by averaging; returns the largest change of a factor.
    pub fn enforce_reciprocity(&mut self) -> f64 {
        let n = self.len();
        let t = self.coupling.transpose();
        let (coupling, area) = (&self.coupling, &self.area);
        let rows: Vec<(Vec<(u32, f32)>, f64)> = (0..n)
            .into_par_iter()
            .map(|a| {
                let mut change: f64 = 0.0;
                let row = union(coupling.row(a), t.row(a))
                    .map(|(b, x, y)| {
                        if b == a {
                            return (b as u32, x);
                        }
                        let mean = 0.5 * (x + y);
                        if area[a] > 0.0 {
                            change = change.max(((mean - x) as f64 / area[a]).abs());
                        }
                        (b as u32, mean)
                    })
                    .filter(|e| e.1 != 0.0)
                    .collect();
                (row, change)
            })
            .collect();
        let change = rows.iter().map(|r| r.1).fold(0.0, f64::max);
        self.coupling = Csr::from_rows(n, rows.into_iter().map(|r| r.0));
        change
    }

    /// Scales every row with a positive sum to sum to 1 (for closed enclosures); returns the
    /// largest change of a factor.
    pub fn enforce_closure(&mut self) -> f64 {
        let mut change: f64 = 0.0;
        for a in 0..self.len() {
            let r = self.coupling.range(a);
            let row = &mut self.coupling.data[r];
            let sum: f64 = row.iter().map(|&g| g as f64).sum();
            if sum <= 0.0 || self.area[a] <= 0.0 {
                continue;
            }
            let k = self.area[a] / sum;
            for g in row.iter_mut() {
                let new = (*g as f64 * k) as f32;
                change = change.max(((new - *g) as f64 / self.area[a]).abs());
                *g = new;
            }
        }
        change
    }

    /// Both: the reciprocal mean of each pair's couplings, then symmetric scales, so that the
    /// coupling G_ab becomes s_a G_ab s_b and each row with a positive sum sums to its area
    /// within [`CLOSURE_TOLERANCE`] (Sinkhorn & Knopp 1967 made symmetric: s_a ← s_a ·
    /// √(A_a / Σ_b s_a G_ab s_b), at most [`MAX_SCALING_STEPS`] times); returns the largest total
    /// change of a factor. The matrix stays reciprocal bit for bit (each entry is scaled by the
    /// product s_a s_b, the same both ways), and only the scales are iterated, each step one
    /// parallel pass over the non-zeros (alternating closure and reciprocity instead would
    /// rebuild the whole matrix at every step).
    pub fn enforce_both(&mut self) -> f64 {
        let before = self.coupling.clone();
        self.enforce_reciprocity();
        let n = self.len();
        let (c, area) = (&self.coupling, &self.area);
        let scaled_sums = |s: &[f64]| -> Vec<f64> {
            (0..n)
                .into_par_iter()
                .map(|a| s[a] * c.row(a).map(|(b, g)| g as f64 * s[b]).sum::<f64>())
                .collect()
        };
        let ones = vec![1.0f64; n];
        let live: Vec<bool> = scaled_sums(&ones)
            .iter()
            .zip(area)
            .map(|(&sum, &a)| sum > 0.0 && a > 0.0)
            .collect();
        let mut s = ones;
        for _ in 0..MAX_SCALING_STEPS {
            let sums = scaled_sums(&s);
            let worst = (0..n)
                .filter(|&a| live[a])
                .map(|a| (sums[a] / area[a] - 1.0).abs())
                .fold(0.0, f64::max);
            if worst <= CLOSURE_TOLERANCE {
                break;
            }
            for a in (0..n).filter(|&a| live[a]) {
                s[a] *= (area[a] / sums[a]).sqrt();
            }
        }
        let Csr {
            indptr, indices, data, ..
        } = &mut self.coupling;
        let old = std::mem::take(data);
        let s = &s;
        *data = (0..n)
            .into_par_iter()
            .flat_map_iter(|a| {
                let r = indptr[a] as usize..indptr[a + 1] as usize;
                indices[r.clone()]
                    .iter()
                    .zip(&old[r])
                    .map(move |(&b, &g)| (g as f64 * (s[a] * s[b as usize])) as f32)
            })
            .collect();
        let (after, area) = (&self.coupling, &self.area);
        (0..n)
            .into_par_iter()
            .map(|a| {
                let area = area[a].max(1e-300);
                union(after.row(a), before.row(a))
                    .map(|(_, new, old)| ((new - old) as f64 / area).abs())
                    .filter(|x| x.is_finite())
                    .fold(0.0, f64::max)
            })
            .reduce(|| 0.0, f64::max)
    }
}

/// Row sums and reciprocity of a matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub rows: usize,
    pub row_sum_min: f64,
    pub row_sum_max: f64,
    pub row_sum_mean: f64,
    pub reciprocity_error: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense(n: usize, v: &[f32]) -> Csr {
        Csr::from_rows(
            n,
            (0..n).map(|a| {
                (0..n)
                    .filter(|&b| v[a * n + b] != 0.0)
                    .map(|b| (b as u32, v[a * n + b]))
                    .collect()
            }),
        )
    }

    #[test]
    fn reciprocity_fills_the_missing_side_and_closure_scales_rows() {
        let mut vf = ViewFactors {
            names: vec!["a".into(), "b".into(), "c".into()],
            area: vec![1.0, 2.0, 1.0],
            coupling: dense(3, &[0.0, 0.4, 0.0, 0.2, 0.0, 0.0, 0.1, 0.0, 0.0]),
        };
        assert!((vf.summary().reciprocity_error - 1.0).abs() < 1e-12);
        vf.enforce_reciprocity();
        let want = [0.0, 0.3, 0.05, 0.3, 0.0, 0.0, 0.05, 0.0, 0.0];
        for (k, w) in want.iter().enumerate() {
            assert!((vf.coupling.get(k / 3, k % 3) - w).abs() < 1e-7, "entry {k}");
        }
        assert_eq!(vf.coupling.nnz(), 4);
        assert_eq!(vf.coupling.transpose(), vf.coupling);
        vf.enforce_closure();
        assert!((vf.summary().row_sum_max - 1.0).abs() < 1e-6);
        let g = vf.grouped(&[0, 0, 1], &["ab".into(), "c".into()]);
        assert_eq!(g.area, vec![3.0, 1.0]);
        assert!((g.coupling.get(0, 1) - vf.coupling.get(0, 2)).abs() < 1e-7);
    }

    /// Both corrections together: every row with a positive sum sums to one, the matrix is
    /// reciprocal bit for bit, absent entries stay absent, and a row of zero area or no
    /// entries is left alone; on a sparse random matrix whose rows sum to about 2 to 12.
    #[test]
    fn both_corrections_close_every_row_and_keep_the_matrix_reciprocal() {
        let n = 60;
        let mut rng = crate::geometry::sampling::Rng::keyed(&[11]);
        let rows: Vec<Vec<(u32, f32)>> = (0..n)
            .map(|a| {
                let mut row = Vec::new();
                for b in 0..n as u32 {
                    let (keep, g) = (rng.next_f64() < 0.4, 0.01 + rng.next_f64());
                    if keep && b as usize != a && a != 5 && b != 5 {
                        row.push((b, g as f32));
                    }
                }
                row
            })
            .collect();
        let mut vf = ViewFactors {
            names: (0..n).map(|k| k.to_string()).collect(),
            area: (0..n).map(|k| 1.0 + (k % 7) as f64).collect(),
            coupling: Csr::from_rows(n, rows),
        };
        let before = vf.coupling.clone();
        let change = vf.enforce_both();
        assert!(change > 0.0 && change.is_finite());
        assert_eq!(vf.coupling.transpose(), vf.coupling);
        for a in 0..n {
            let sum: f64 = vf.coupling.row(a).map(|(_, g)| g as f64).sum::<f64>() / vf.area[a];
            if a == 5 {
                assert_eq!(sum, 0.0);
            } else {
                assert!((sum - 1.0).abs() < 1e-6, "row {a} sums to {sum}");
            }
            for (b, g) in vf.coupling.row(a) {
                assert!(g > 0.0);
                assert!(
                    before.get(a, b) > 0.0 || before.get(b, a) > 0.0,
                    "({a}, {b}) was absent both ways"
                );
            }
        }
    }

    /// The reciprocity error from one pass over the non-zeros equals the search of each entry's
    /// mirror, on a sparse random matrix with absent, one-sided and zero-valued entries.
    #[test]
    fn the_summary_matches_the_entry_by_entry_search() {
        let n = 40;
        let mut rng = crate::geometry::sampling::Rng::keyed(&[7]);
        let rows: Vec<Vec<(u32, f32)>> = (0..n)
            .map(|_| {
                let mut row = Vec::new();
                for b in 0..n as u32 {
                    if rng.next_f64() < 0.3 {
                        row.push((
                            b,
                            if rng.next_f64() < 0.1 {
                                0.0
                            } else {
                                rng.next_f64() as f32
                            },
                        ));
                    }
                }
                row
            })
            .collect();
        let vf = ViewFactors {
            names: (0..n).map(|k| k.to_string()).collect(),
            area: (0..n).map(|k| if k == 3 { 0.0 } else { 1.0 + k as f64 }).collect(),
            coupling: Csr::from_rows(n, rows),
        };
        let mut want: f64 = 0.0;
        for a in 0..n {
            for (b, g) in vf.coupling.row(a) {
                let upper = vf.coupling.get(b, a);
                if b == a || (b < a && upper != 0.0) {
                    continue;
                }
                let (x, y) = (g as f64, upper as f64);
                if x.max(y) > 0.0 && (vf.f(a, b) > 1e-6 || vf.f(b, a) > 1e-6) {
                    want = want.max((x - y).abs() / x.max(y));
                }
            }
        }
        assert!(want > 0.0);
        assert_eq!(vf.summary().reciprocity_error, want);
    }
}
