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
        ((self.next_u64() >> 32) * n as u64 >> 32) as usize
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

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn keyed_streams_repeat_and_differ() {
        let a: Vec<u64> = (0..4).map({ let mut r = Rng::keyed(&[1, 2]); move |_| r.next_u64() }).collect();
        let b: Vec<u64> = (0..4).map({ let mut r = Rng::keyed(&[1, 2]); move |_| r.next_u64() }).collect();
        let c: Vec<u64> = (0..4).map({ let mut r = Rng::keyed(&[2, 1]); move |_| r.next_u64() }).collect();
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
