//! The per-ray kernels: ray set-up, the slab tests of a wide node's slots and of the flat path's
//! boxes (Ize 2013), and the watertight triangle tests (Woop, Benthin & Wald 2013), scalar,
//! SSE2 and AVX2 (the same IEEE operations in each, so the same decisions).

use glam::DVec3;

use super::aabb::{f32_down, f32_up};
#[cfg(not(target_arch = "x86_64"))]
use super::node::dequant;
use super::node::{quantum, Boxes4, Node, Tri4};

/// Ize 2013: the far distance t is enlarged to t + |t|·ROBUST, with ROBUST ≥ 2γ₃ for f32
/// (γₙ = nu/(1−nu), u = 2⁻²⁴); we take 16 ulps of 1, which also covers the rounding of 1/d.
/// Enlarging by |t| rather than scaling by 1 + 2γ₃ keeps the test conservative for boxes at
/// negative t too (rays with a negative `t_min`).
pub(super) const ROBUST: f32 = 16.0 * f32::EPSILON;

/// Whether the CPU has AVX2 (cached by the standard library after the first call).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) fn has_avx2() -> bool {
    std::is_x86_feature_detected!("avx2")
}

/// `(o.map(f32_down), o.map(f32_up))`, the three coordinates at once (SSE2 on x86_64; same
/// results): part of every ray's set-up.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) fn round_out3(o: &[f64; 3]) -> ([f32; 3], [f32; 3]) {
    use std::arch::x86_64::*;
    // SAFETY: SSE2 is part of the x86_64 baseline; the loads read two and one f64 of `o` and
    // the stores write `[f32; 4]` arrays, all through valid references.
    #[allow(unused_unsafe)]
    unsafe {
        let (lo, hi) = (_mm_loadu_pd(o.as_ptr()), _mm_load_sd(o.as_ptr().add(2)));
        // Round to nearest, back to f64, and compare: which lanes went up, which down.
        let f = _mm_movelh_ps(_mm_cvtpd_ps(lo), _mm_cvtpd_ps(hi));
        let (back_lo, back_hi) = (_mm_cvtps_pd(f), _mm_cvtps_pd(_mm_movehl_ps(f, f)));
        let pack = |a: __m128d, b: __m128d| {
            _mm_castps_si128(_mm_shuffle_ps(_mm_castpd_ps(a), _mm_castpd_ps(b), 0b10_00_10_00))
        };
        let went_up = pack(_mm_cmpgt_pd(back_lo, lo), _mm_cmpgt_pd(back_hi, hi));
        let went_down = pack(_mm_cmplt_pd(back_lo, lo), _mm_cmplt_pd(back_hi, hi));
        // As in f32_down / f32_up: ±1 on the bits, never on an infinite f.
        let bits = _mm_castps_si128(f);
        let one = _mm_set1_epi32(1);
        let finite = _mm_cmplt_epi32(
            _mm_and_si128(bits, _mm_set1_epi32(0x7fff_ffff)),
            _mm_set1_epi32(0x7f80_0000),
        );
        let neg2 = _mm_slli_epi32(_mm_srli_epi32(bits, 31), 1);
        let (d_down, d_up) = (_mm_sub_epi32(neg2, one), _mm_sub_epi32(one, neg2));
        let down = _mm_add_epi32(bits, _mm_and_si128(d_down, _mm_and_si128(went_up, finite)));
        let up = _mm_add_epi32(bits, _mm_and_si128(d_up, _mm_and_si128(went_down, finite)));
        let (mut a, mut b) = ([0.0f32; 4], [0.0f32; 4]);
        _mm_storeu_ps(a.as_mut_ptr(), _mm_castsi128_ps(down));
        _mm_storeu_ps(b.as_mut_ptr(), _mm_castsi128_ps(up));
        ([a[0], a[1], a[2]], [b[0], b[1], b[2]])
    }
}

/// Portable version of the x86_64 rounding above.
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
pub(super) fn round_out3(o: &[f64; 3]) -> ([f32; 3], [f32; 3]) {
    (o.map(f32_down), o.map(f32_up))
}

/// Per-ray constants for the slab test (f32) and the watertight triangle test (f64).
#[derive(Clone, Copy)]
pub(super) struct Prepared {
    pub(super) o: [f64; 3],
    pub(super) d: [f64; 3],
    /// Per axis (each repeated 8 times, for the 8 slots): the origin rounded to f32 toward the
    /// side that makes the near distance smaller and the far distance larger, so that the
    /// rounding is conservative.
    pub(super) o_near: [[f32; 8]; 3],
    pub(super) o_far: [[f32; 8]; 3],
    /// 1/d in f32 (±∞ for a zero component), repeated 8 times.
    pub(super) inv: [[f32; 8]; 3],
    /// Per axis: 1 when the direction is negative (the near plane is the box maximum).
    pub(super) neg: [usize; 3],
    /// Bit `a` set when the direction is negative along axis `a`.
    pub(super) neg_bits: u8,
    /// Woop et al.: kz is the dominant axis; (kx, ky) keep the winding.
    pub(super) k: [usize; 3],
    pub(super) sx: f64,
    pub(super) sy: f64,
    pub(super) t_min: f64,
    /// `t_max`, clamped to `f64::MAX` so that boxes at infinite distance are missed.
    pub(super) t_max: f64,
    /// `t_min` rounded down and `t_max` rounded up to f32, for the slab test.
    /// (Repeated 8 times, and stored whole: loading a 16- or 32-byte splat from separately
    /// stored 4-byte fields would stall store-to-load forwarding.)
    pub(super) t_min32: [f32; 8],
    pub(super) t_max32: f32,
    pub(super) t_max32x8: [f32; 8],
}

impl Prepared {
    /// `None` for rays that cannot hit anything (non-finite or zero input, empty interval).
    #[inline(always)]
    pub(super) fn new(origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> Option<Prepared> {
        if !(origin.is_finite() && dir.is_finite()) || dir == DVec3::ZERO || t_min.is_nan() || t_max.is_nan() {
            return None;
        }
        let t_max = t_max.min(f64::MAX);
        if t_min >= t_max {
            return None;
        }
        let o = origin.to_array();
        let d = dir.to_array();
        let ad = dir.abs();
        let kz = if ad.x >= ad.y && ad.x >= ad.z {
            0
        } else if ad.y >= ad.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let inv: [f32; 3] = std::array::from_fn(|a| (1.0 / d[a]) as f32);
        let neg: [usize; 3] = std::array::from_fn(|a| d[a].is_sign_negative() as usize);
        // Positive direction: near = (lo − o)/d wants o rounded up, far = (hi − o)/d down;
        // negative direction: the other way round.
        let (down, up) = round_out3(&o);
        Some(Prepared {
            o,
            d,
            o_near: std::array::from_fn(|a| [if neg[a] == 0 { up[a] } else { down[a] }; 8]),
            o_far: std::array::from_fn(|a| [if neg[a] == 0 { down[a] } else { up[a] }; 8]),
            inv: inv.map(|i| [i; 8]),
            neg,
            neg_bits: (neg[0] | neg[1] << 1 | neg[2] << 2) as u8,
            k: [kx, ky, kz],
            sx: d[kx] / d[kz],
            sy: d[ky] / d[kz],
            t_min,
            t_max,
            t_min32: [f32_down(t_min); 8],
            t_max32: f32_up(t_max),
            t_max32x8: [f32_up(t_max); 8],
        })
    }

    /// Slab test of the eight slots of `n` against [t_min, t_max] (f32): hit bits and entry
    /// distances. With `AVX` (only in the AVX2 builds) the eight slots go through one AVX
    /// register, else through two SSE halves; the operations are the same lane by lane.
    ///
    /// `(plane − o)·(1/d)` is NaN only when the origin lies exactly on a box plane parallel to
    /// the ray; since every box is padded, no triangle of the box touches such a plane, so
    /// whatever NaN makes of the test is harmless. (All versions below treat NaN alike: a NaN
    /// distance leaves the interval as it was.)
    #[inline(always)]
    pub(super) fn slab8<const AVX: bool>(&self, n: &Node, t_max: &[f32; 8]) -> (u32, [f32; 8]) {
        #[cfg(target_arch = "x86_64")]
        {
            if AVX {
                // SAFETY: `AVX` is true only in the AVX2 builds, which run only on CPUs with
                // AVX2.
                return unsafe { self.slab8_avx2(n, t_max) };
            }
            let mut out = [0.0f32; 8];
            let mask = self.slab_half(n, t_max, 0, &mut out) | self.slab_half(n, t_max, 1, &mut out) << 4;
            (mask & n.used as u32, out)
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let mut tn = self.t_min32;
            let mut tf = *t_max;
            for a in 0..3 {
                let (origin, scale) = (n.origin[a], quantum(n.exp[a]));
                let near = &n.q[self.neg[a]][a];
                let far = &n.q[1 - self.neg[a]][a];
                for s in 0..8 {
                    let t0 = (dequant(origin, near[s], scale) - self.o_near[a][s]) * self.inv[a][s];
                    let t1 = (dequant(origin, far[s], scale) - self.o_far[a][s]) * self.inv[a][s];
                    tn[s] = if t0 > tn[s] { t0 } else { tn[s] };
                    tf[s] = if t1 < tf[s] { t1 } else { tf[s] };
                }
            }
            let mut mask = 0;
            for s in 0..8 {
                let tf = tf[s] + tf[s].abs() * ROBUST;
                mask |= ((tn[s] <= tf) as u32) << s;
            }
            (mask & n.used as u32, tn)
        }
    }

    /// Slots `4h..4h + 4` of [`Prepared::slab8`] in SSE: hit bits (not masked by `used`), entry
    /// distances into `out[4h..4h + 4]`.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn slab_half(&self, n: &Node, t_max: &[f32; 8], h: usize, out: &mut [f32; 8]) -> u32 {
        use std::arch::x86_64::*;
        // SAFETY: SSE and SSE2 are part of the x86_64 baseline; the loads read the first four
        // f32 of `[f32; 8]` arrays and the store writes four f32 at offset 4h ≤ 4 of one, all
        // through valid references.
        #[allow(unused_unsafe)]
        unsafe {
            let zero = _mm_setzero_si128();
            let widen = |q: &[u8; 8]| {
                let v = _mm_cvtsi32_si128(i32::from_le_bytes([q[4 * h], q[4 * h + 1], q[4 * h + 2], q[4 * h + 3]]));
                _mm_cvtepi32_ps(_mm_unpacklo_epi16(_mm_unpacklo_epi8(v, zero), zero))
            };
            let mut tn = _mm_loadu_ps(self.t_min32.as_ptr());
            let mut tf = _mm_loadu_ps(t_max.as_ptr());
            for a in 0..3 {
                let origin = _mm_set1_ps(n.origin[a]);
                let scale = _mm_set1_ps(quantum(n.exp[a]));
                let near = _mm_add_ps(origin, _mm_mul_ps(widen(&n.q[self.neg[a]][a]), scale));
                let far = _mm_add_ps(origin, _mm_mul_ps(widen(&n.q[1 - self.neg[a]][a]), scale));
                let inv = _mm_loadu_ps(self.inv[a].as_ptr());
                let t0 = _mm_mul_ps(_mm_sub_ps(near, _mm_loadu_ps(self.o_near[a].as_ptr())), inv);
                let t1 = _mm_mul_ps(_mm_sub_ps(far, _mm_loadu_ps(self.o_far[a].as_ptr())), inv);
                // maxps/minps return the second operand when either is NaN.
                tn = _mm_max_ps(t0, tn);
                tf = _mm_min_ps(t1, tf);
            }
            // Ize 2013: tf + |tf|·ROBUST.
            let abs = _mm_andnot_ps(_mm_set1_ps(-0.0), tf);
            let tf = _mm_add_ps(tf, _mm_mul_ps(abs, _mm_set1_ps(ROBUST)));
            _mm_storeu_ps(out.as_mut_ptr().add(4 * h), tn);
            _mm_movemask_ps(_mm_cmple_ps(tn, tf)) as u32
        }
    }

    /// [`Prepared::slab8`] in one AVX register (the same IEEE operations lane by lane).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) fn slab8_avx2(&self, n: &Node, t_max: &[f32; 8]) -> (u32, [f32; 8]) {
        use std::arch::x86_64::*;
        // SAFETY: the loads read `[f32; 8]` arrays and 8 bytes of `[u8; 8]` arrays, the store
        // writes one `[f32; 8]`, all through valid references.
        unsafe {
            let (q_near, q_far) = (&n.q[0], &n.q[1]);
            let mut tn = _mm256_loadu_ps(self.t_min32.as_ptr());
            let mut tf = _mm256_loadu_ps(t_max.as_ptr());
            for a in 0..3 {
                let (qn, qf) = if self.neg[a] == 0 {
                    (&q_near[a], &q_far[a])
                } else {
                    (&q_far[a], &q_near[a])
                };
                let qn = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(qn.as_ptr() as *const __m128i)));
                let qf = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(qf.as_ptr() as *const __m128i)));
                let origin = _mm256_set1_ps(n.origin[a]);
                let scale = _mm256_set1_ps(quantum(n.exp[a]));
                let near = _mm256_add_ps(origin, _mm256_mul_ps(qn, scale));
                let far = _mm256_add_ps(origin, _mm256_mul_ps(qf, scale));
                let inv = _mm256_loadu_ps(self.inv[a].as_ptr());
                let t0 = _mm256_mul_ps(_mm256_sub_ps(near, _mm256_loadu_ps(self.o_near[a].as_ptr())), inv);
                let t1 = _mm256_mul_ps(_mm256_sub_ps(far, _mm256_loadu_ps(self.o_far[a].as_ptr())), inv);
                // vmaxps/vminps return the second operand when either is NaN.
                tn = _mm256_max_ps(t0, tn);
                tf = _mm256_min_ps(t1, tf);
            }
            let abs = _mm256_andnot_ps(_mm256_set1_ps(-0.0), tf);
            let tf = _mm256_add_ps(tf, _mm256_mul_ps(abs, _mm256_set1_ps(ROBUST)));
            let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(tn, tf)) as u32;
            let mut out = [0.0f32; 8];
            _mm256_storeu_ps(out.as_mut_ptr(), tn);
            (mask & n.used as u32, out)
        }
    }

    /// The near-to-far visiting order of the slots of `n` for this ray's direction signs.
    #[inline(always)]
    pub(super) fn order(&self, n: &Node) -> [usize; 8] {
        let o = self.neg_bits as usize;
        let (perm, flip) = if o < 4 { (n.perm[o], 0) } else { (n.perm[7 - o], 7) };
        std::array::from_fn(|p| ((perm >> (3 * (p ^ flip))) & 7) as usize)
    }

    /// Watertight ray/triangle test (Woop, Benthin & Wald 2013) on (t_min, t_max):
    /// `(t, u, v)` with point = (1−u−v)·v0 + u·v1 + v·v2.
    #[inline(always)]
    pub(super) fn triangle(&self, tri: &[[f64; 3]; 3], t_max: f64) -> Option<(f64, f64, f64)> {
        let [kx, ky, kz] = self.k;
        let o = &self.o;
        // Step 1: translate to the origin and shear so that the ray is the +z axis.
        let p = |v: &[f64; 3]| {
            let z = v[kz] - o[kz];
            ((v[kx] - o[kx]) - self.sx * z, (v[ky] - o[ky]) - self.sy * z, z)
        };
        let (ax, ay, az) = p(&tri[0]);
        let (bx, by, bz) = p(&tri[1]);
        let (cx, cy, cz) = p(&tri[2]);
        // Step 2: edge functions; each depends on its own edge only (watertight).
        let e0 = cx * by - cy * bx;
        let e1 = ax * cy - ay * cx;
        let e2 = bx * ay - by * ax;
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return None;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 {
            return None;
        }
        // Step 3: distance, undoing the shear's 1/d[kz] scale of z.
        let t = (e0 * az + e1 * bz + e2 * cz) / (det * self.d[kz]);
        if !(t > self.t_min && t < t_max) {
            return None;
        }
        let inv = 1.0 / det;
        Some((t, e1 * inv, e2 * inv))
    }

    /// Slab test of four f32 boxes against [t_min, t_max] (the arithmetic of
    /// [`Prepared::slab4`] on unquantized boxes): one bit per hit box (empty boxes are missed).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(super) fn slab_boxes(&self, b: &Boxes4, t_max: &[f32; 8]) -> u32 {
        use std::arch::x86_64::*;
        // SAFETY: SSE is part of the x86_64 baseline; the loads read `[f32; 4]` arrays through
        // valid references.
        #[allow(unused_unsafe)]
        unsafe {
            let mut tn = _mm_loadu_ps(self.t_min32.as_ptr());
            let mut tf = _mm_loadu_ps(t_max.as_ptr());
            for a in 0..3 {
                let near = _mm_loadu_ps(b[self.neg[a]][a].as_ptr());
                let far = _mm_loadu_ps(b[1 - self.neg[a]][a].as_ptr());
                let inv = _mm_loadu_ps(self.inv[a].as_ptr());
                let t0 = _mm_mul_ps(_mm_sub_ps(near, _mm_loadu_ps(self.o_near[a].as_ptr())), inv);
                let t1 = _mm_mul_ps(_mm_sub_ps(far, _mm_loadu_ps(self.o_far[a].as_ptr())), inv);
                tn = _mm_max_ps(t0, tn);
                tf = _mm_min_ps(t1, tf);
            }
            let abs = _mm_andnot_ps(_mm_set1_ps(-0.0), tf);
            let tf = _mm_add_ps(tf, _mm_mul_ps(abs, _mm_set1_ps(ROBUST)));
            _mm_movemask_ps(_mm_cmple_ps(tn, tf)) as u32
        }
    }

    /// Portable version of the x86_64 box test above (same arithmetic, same results).
    #[cfg(not(target_arch = "x86_64"))]
    #[inline(always)]
    pub(super) fn slab_boxes(&self, b: &Boxes4, t_max: &[f32; 8]) -> u32 {
        let mut tn = [self.t_min32[0]; 4];
        let mut tf = [t_max[0]; 4];
        for a in 0..3 {
            let (near, far) = (&b[self.neg[a]][a], &b[1 - self.neg[a]][a]);
            for l in 0..4 {
                let t0 = (near[l] - self.o_near[a][l]) * self.inv[a][l];
                let t1 = (far[l] - self.o_far[a][l]) * self.inv[a][l];
                tn[l] = if t0 > tn[l] { t0 } else { tn[l] };
                tf[l] = if t1 < tf[l] { t1 } else { tf[l] };
            }
        }
        let mut mask = 0;
        for l in 0..4 {
            let tf = tf[l] + tf[l].abs() * ROBUST;
            mask |= ((tn[l] <= tf) as u32) << l;
        }
        mask
    }

    /// [`Prepared::triangle`]'s accept/reject decision for the four triangles of `g` at once:
    /// their vertices are laid out as those of a leaf of four, so this is
    /// [`Prepared::triangles_leaf`] (one bit per accepted lane; unused lanes are degenerate and
    /// never accepted).
    #[inline(always)]
    pub(super) fn triangles4(&self, g: &Tri4, t_max: f64) -> u32 {
        self.triangles_leaf(g.v.as_flattened().as_flattened(), 4, t_max)
    }

    /// [`Prepared::triangle`]'s accept/reject decision for the `count` triangles (1..=4) of a
    /// leaf, `v` its vertices (the leaf's part of `Bvh::verts` and at least one more value),
    /// two SSE2 lanes at a time (the scalar test's IEEE operations in the same order, so the
    /// same answers): one bit per accepted triangle. Lanes past `count` load neighbouring
    /// values and are masked off.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(super) fn triangles_leaf(&self, v: &[f64], count: u32, t_max: f64) -> u32 {
        use std::arch::x86_64::*;
        let [kx, ky, kz] = self.k;
        let k = count as usize;
        assert!(v.len() >= 8 * k + if k >= 3 { 4 } else { 2 });
        // SAFETY: SSE2 is part of the x86_64 baseline; the loads read two f64 at offsets up
        // to 8k + 2·h + 1 (h = 1 only for k ≥ 3), within `v` (checked above).
        #[allow(unused_unsafe)]
        unsafe {
            let (ox, oy, oz) = (
                _mm_set1_pd(self.o[kx]),
                _mm_set1_pd(self.o[ky]),
                _mm_set1_pd(self.o[kz]),
            );
            let (sx, sy) = (_mm_set1_pd(self.sx), _mm_set1_pd(self.sy));
            let zero = _mm_setzero_pd();
            // Step 1: per block, the sheared vertices and the edge functions.
            let base = v.as_ptr();
            let block = |h: usize| {
                let p = |vi: usize| {
                    let ld = |a: usize| _mm_loadu_pd(base.add((3 * vi + a) * k + 2 * h));
                    let z = _mm_sub_pd(ld(kz), oz);
                    let x = _mm_sub_pd(_mm_sub_pd(ld(kx), ox), _mm_mul_pd(sx, z));
                    let y = _mm_sub_pd(_mm_sub_pd(ld(ky), oy), _mm_mul_pd(sy, z));
                    (x, y, z)
                };
                let (ax, ay, az) = p(0);
                let (bx, by, bz) = p(1);
                let (cx, cy, cz) = p(2);
                let e0 = _mm_sub_pd(_mm_mul_pd(cx, by), _mm_mul_pd(cy, bx));
                let e1 = _mm_sub_pd(_mm_mul_pd(ax, cy), _mm_mul_pd(ay, cx));
                let e2 = _mm_sub_pd(_mm_mul_pd(bx, ay), _mm_mul_pd(by, ax));
                let neg = _mm_or_pd(
                    _mm_or_pd(_mm_cmplt_pd(e0, zero), _mm_cmplt_pd(e1, zero)),
                    _mm_cmplt_pd(e2, zero),
                );
                let pos = _mm_or_pd(
                    _mm_or_pd(_mm_cmpgt_pd(e0, zero), _mm_cmpgt_pd(e1, zero)),
                    _mm_cmpgt_pd(e2, zero),
                );
                ([e0, e1, e2], [az, bz, cz], _mm_and_pd(neg, pos))
            };
            // Step 2: the determinant and the distance, only when a lane passed the edges.
            let finish = |[e0, e1, e2]: [__m128d; 3], [az, bz, cz]: [__m128d; 3], out: __m128d| {
                let dz = _mm_set1_pd(self.d[kz]);
                let (tmin, tmax) = (_mm_set1_pd(self.t_min), _mm_set1_pd(t_max));
                let det = _mm_add_pd(_mm_add_pd(e0, e1), e2);
                let num = _mm_add_pd(_mm_add_pd(_mm_mul_pd(e0, az), _mm_mul_pd(e1, bz)), _mm_mul_pd(e2, cz));
                let t = _mm_div_pd(num, _mm_mul_pd(det, dz));
                let inside = _mm_and_pd(_mm_cmpgt_pd(t, tmin), _mm_cmplt_pd(t, tmax));
                let reject = _mm_or_pd(out, _mm_cmpeq_pd(det, zero));
                _mm_movemask_pd(_mm_andnot_pd(reject, inside)) as u32
            };
            let valid = (1u32 << count) - 1;
            let (e_lo, z_lo, out_lo) = block(0);
            if k <= 2 {
                if (_mm_movemask_pd(out_lo) as u32 | !valid) & 3 == 3 {
                    return 0;
                }
                return finish(e_lo, z_lo, out_lo) & valid;
            }
            let (e_hi, z_hi, out_hi) = block(1);
            let out = _mm_movemask_pd(out_lo) as u32 | (_mm_movemask_pd(out_hi) as u32) << 2;
            if (out | !valid) & 0xF == 0xF {
                return 0;
            }
            (finish(e_lo, z_lo, out_lo) | finish(e_hi, z_hi, out_hi) << 2) & valid
        }
    }

    /// [`Prepared::triangles_leaf`] for a leaf of 3 or 4 triangles, four lanes at once in AVX
    /// registers: the same IEEE operations lane by lane, so the same answers.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) fn triangles_leaf4_avx2(&self, v: &[f64], count: u32, t_max: f64) -> u32 {
        use std::arch::x86_64::*;
        let [kx, ky, kz] = self.k;
        let k = count as usize;
        assert!((3..=4).contains(&k) && v.len() >= 8 * k + 4);
        // SAFETY: the loads read four f64 at offsets up to 8k + 3, within `v` (checked above).
        unsafe {
            let (ox, oy, oz) = (
                _mm256_set1_pd(self.o[kx]),
                _mm256_set1_pd(self.o[ky]),
                _mm256_set1_pd(self.o[kz]),
            );
            let (sx, sy) = (_mm256_set1_pd(self.sx), _mm256_set1_pd(self.sy));
            let zero = _mm256_setzero_pd();
            let base = v.as_ptr();
            let ld = |vi: usize, a: usize| _mm256_loadu_pd(base.add((3 * vi + a) * k));
            let p = |vi: usize| {
                let z = _mm256_sub_pd(ld(vi, kz), oz);
                let x = _mm256_sub_pd(_mm256_sub_pd(ld(vi, kx), ox), _mm256_mul_pd(sx, z));
                let y = _mm256_sub_pd(_mm256_sub_pd(ld(vi, ky), oy), _mm256_mul_pd(sy, z));
                (x, y, z)
            };
            let (ax, ay, az) = p(0);
            let (bx, by, bz) = p(1);
            let (cx, cy, cz) = p(2);
            let e0 = _mm256_sub_pd(_mm256_mul_pd(cx, by), _mm256_mul_pd(cy, bx));
            let e1 = _mm256_sub_pd(_mm256_mul_pd(ax, cy), _mm256_mul_pd(ay, cx));
            let e2 = _mm256_sub_pd(_mm256_mul_pd(bx, ay), _mm256_mul_pd(by, ax));
            let lt = |e| _mm256_cmp_pd::<_CMP_LT_OQ>(e, zero);
            let gt = |e| _mm256_cmp_pd::<_CMP_GT_OQ>(e, zero);
            let neg = _mm256_or_pd(_mm256_or_pd(lt(e0), lt(e1)), lt(e2));
            let pos = _mm256_or_pd(_mm256_or_pd(gt(e0), gt(e1)), gt(e2));
            let out = _mm256_and_pd(neg, pos);
            let valid = (1u32 << count) - 1;
            if (_mm256_movemask_pd(out) as u32 | !valid) & 0xF == 0xF {
                return 0;
            }
            let det = _mm256_add_pd(_mm256_add_pd(e0, e1), e2);
            let num = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(e0, az), _mm256_mul_pd(e1, bz)),
                _mm256_mul_pd(e2, cz),
            );
            let t = _mm256_div_pd(num, _mm256_mul_pd(det, _mm256_set1_pd(self.d[kz])));
            let inside = _mm256_and_pd(
                _mm256_cmp_pd::<_CMP_GT_OQ>(t, _mm256_set1_pd(self.t_min)),
                _mm256_cmp_pd::<_CMP_LT_OQ>(t, _mm256_set1_pd(t_max)),
            );
            let reject = _mm256_or_pd(out, _mm256_cmp_pd::<_CMP_EQ_OQ>(det, zero));
            _mm256_movemask_pd(_mm256_andnot_pd(reject, inside)) as u32 & valid
        }
    }

    /// Portable version of the x86_64 test above: [`Prepared::triangle`] lane by lane.
    #[cfg(not(target_arch = "x86_64"))]
    #[inline(always)]
    pub(super) fn triangles_leaf(&self, v: &[f64], count: u32, t_max: f64) -> u32 {
        let k = count as usize;
        let mut mask = 0;
        for l in 0..k {
            let tri = std::array::from_fn(|vi| std::array::from_fn(|a| v[(3 * vi + a) * k + l]));
            mask |= (self.triangle(&tri, t_max).is_some() as u32) << l;
        }
        mask
    }
}
