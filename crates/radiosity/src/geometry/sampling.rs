//! Deterministic random numbers and sampling patterns.
//!
//! Every random choice in the library draws from a counter-based stream keyed by what it is for
//! (a seed and, say, an element pair), never from a thread-local generator, so results do not
//! depend on the number of threads or the order in which work is scheduled.

use glam::DVec3;

/// SplitMix64 finaliser (Steele, Lea & Flood 2014): a good 64-bit mix of a counter.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A small counter-based generator: the stream is fixed by its key.
#[derive(Debug, Clone)]
pub struct Rng {
    state: u64,
}

impl Rng {
    /// A stream keyed by any number of words.
    pub fn keyed(words: &[u64]) -> Rng {
        let mut h = 0x243F_6A88_85A3_08D3u64;
        for w in words {
            h = mix64(h ^ w);
        }
        Rng { state: h }
    }

    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix64(self.state)
    }

    /// Uniform in [0, 1).
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform integer in [0, n).
    #[inline]
    pub fn below(&mut self, n: usize) -> usize {
        (((self.next_u64() >> 32) * n as u64) >> 32) as usize
    }

    /// Fisher–Yates shuffle.
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i + 1);
            v.swap(i, j);
        }
    }
}

/// Cosine-weighted direction about +z from two uniform numbers (Malley's method), local frame.
#[inline]
pub fn sample_cosine_hemisphere(u1: f64, u2: f64) -> DVec3 {
    let r = u1.sqrt();
    let phi = 2.0 * std::f64::consts::PI * u2;
    DVec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u1).max(0.0).sqrt())
}

/// Density of [`sample_cosine_hemisphere`] per steradian.
#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f64) -> f64 {
    cos_theta.max(0.0) / std::f64::consts::PI
}

/// Side of the most square stratification grid with at least `n` cells.
pub fn grid_side(n: u32) -> u32 {
    ((n as f64).sqrt().ceil() as u32).max(1)
}

/// Samples of the square grid for `n` requested: `grid_side(n)²`, saturating at `u32::MAX`
/// (the grid of `u32::MAX` is 65536², one more).
pub fn grid_count(n: u32) -> u32 {
    let s = grid_side(n) as u64;
    (s * s).min(u32::MAX as u64) as u32
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn keyed_streams_repeat_and_differ() {
        let a: Vec<u64> = (0..4)
            .map({
                let mut r = Rng::keyed(&[1, 2]);
                move |_| r.next_u64()
            })
            .collect();
        let b: Vec<u64> = (0..4)
            .map({
                let mut r = Rng::keyed(&[1, 2]);
                move |_| r.next_u64()
            })
            .collect();
        let c: Vec<u64> = (0..4)
            .map({
                let mut r = Rng::keyed(&[2, 1]);
                move |_| r.next_u64()
            })
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
    #[test]
    fn uniform_mean() {
        let mut r = Rng::keyed(&[7]);
        let m: f64 = (0..100_000).map(|_| r.next_f64()).sum::<f64>() / 1e5;
        assert!((m - 0.5).abs() < 0.01);
    }
}

/// Gauss–Legendre nodes and weights on [0, 1] for `m` points (1 ≤ m ≤ 32), computed once by
/// Newton's iteration on the Legendre polynomial (Golub–Welsch would do as well).
pub fn gauss_legendre_unit(m: usize) -> &'static [(f64, f64)] {
    use std::sync::OnceLock;
    static TABLES: OnceLock<Vec<Vec<(f64, f64)>>> = OnceLock::new();
    let tables = TABLES.get_or_init(|| (0..=32).map(gauss_legendre_table).collect());
    &tables[m.clamp(1, 32)]
}

fn gauss_legendre_table(m: usize) -> Vec<(f64, f64)> {
    if m == 0 {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(m);
    for i in 0..m {
        // initial guess (Tricomi), then Newton on P_m
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (m as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=m {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let p = if m == 1 { x } else { p1 };
            let pm1 = if m == 1 { 1.0 } else { p0 };
            dp = m as f64 * (x * p - pm1) / (x * x - 1.0);
            let dx = p / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push(((1.0 - x) / 2.0, w / 2.0));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

#[cfg(test)]
mod gl_tests {
    use super::*;
    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        for m in 1..=16usize {
            let t = gauss_legendre_unit(m);
            assert_eq!(t.len(), m);
            let wsum: f64 = t.iter().map(|p| p.1).sum();
            assert!((wsum - 1.0).abs() < 1e-13, "m={m}");
            let deg = 2 * m - 1;
            let integral: f64 = t.iter().map(|p| p.1 * p.0.powi(deg as i32)).sum();
            assert!((integral - 1.0 / (deg as f64 + 1.0)).abs() < 1e-12, "m={m}");
        }
    }
}
