//! The f32 boxes of the build and the directed roundings from f64 to f32.

/// `a < b ? a : b` (one instruction; the inputs of the build are never NaN).
#[inline(always)]
fn fmin(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

#[inline(always)]
fn fmax(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// Axis-aligned box in f32; empty when `lo > hi`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Aabb {
    pub(super) lo: [f32; 3],
    pub(super) hi: [f32; 3],
}

impl Aabb {
    pub(super) const EMPTY: Aabb = Aabb {
        lo: [f32::INFINITY; 3],
        hi: [f32::NEG_INFINITY; 3],
    };

    #[inline(always)]
    pub(super) fn grow(&mut self, o: &Aabb) {
        for a in 0..3 {
            self.lo[a] = fmin(self.lo[a], o.lo[a]);
            self.hi[a] = fmax(self.hi[a], o.hi[a]);
        }
    }

    #[inline(always)]
    pub(super) fn grow_point(&mut self, p: &[f32; 3]) {
        for a in 0..3 {
            self.lo[a] = fmin(self.lo[a], p[a]);
            self.hi[a] = fmax(self.hi[a], p[a]);
        }
    }

    pub(super) fn union(mut self, o: &Aabb) -> Aabb {
        self.grow(o);
        self
    }

    /// Half the surface area (0 for an empty box), in f64 so that large boxes do not overflow.
    pub(super) fn half_area(&self) -> f64 {
        let d: [f64; 3] = std::array::from_fn(|a| (self.hi[a] as f64 - self.lo[a] as f64).max(0.0));
        d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
    }
}

/// Largest f32 not above `x` (x itself when `x as f32` is infinite). Branch-free: rounding a
/// ray's f64 origin goes either way at random, which a branch would mispredict.
#[inline(always)]
pub(super) fn f32_down(x: f64) -> f32 {
    let f = x as f32;
    // One step toward −∞ when the rounding went up: −1 on the bits of a positive f, +1 on those
    // of a negative one. (f = +0 never needs it: +0 > x would make x negative, and a negative x
    // rounds to −0.)
    let step = ((f as f64) > x && f.is_finite()) as u32;
    let b = f.to_bits();
    let delta = ((b >> 31) << 1).wrapping_sub(1);
    f32::from_bits(b.wrapping_add(delta & step.wrapping_neg()))
}

/// Smallest f32 not below `x` (x itself when `x as f32` is infinite); branch-free as
/// [`f32_down`].
#[inline(always)]
pub(super) fn f32_up(x: f64) -> f32 {
    let f = x as f32;
    // One step toward +∞ when the rounding went down: +1 on the bits of a non-negative f (+0
    // becomes the smallest subnormal), −1 on those of a negative one (f = −0 never needs it).
    let step = ((f as f64) < x && f.is_finite()) as u32;
    let b = f.to_bits();
    let delta = 1u32.wrapping_sub((b >> 31) << 1);
    f32::from_bits(b.wrapping_add(delta & step.wrapping_neg()))
}
