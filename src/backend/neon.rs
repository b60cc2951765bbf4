//! aarch64 NEON (Advanced SIMD): 4 lanes. The blended matrix is three `float32x4_t`
//! rows; a block's four matrices are transposed row by row with `trn1`/`trn2` on 32-bit
//! lanes followed by `zip1`/`zip2` on 64-bit lanes.
//!
//! NEON is part of the aarch64 baseline, so the token exists whenever the target has the
//! `neon` feature (every standard aarch64 target does); there is nothing to detect.
//!
//! # Why this backend is bit-exact
//! On aarch64, Advanced SIMD floating point is full IEEE-754 binary32: `fadd`, `fmul`,
//! `fdiv` and `fsqrt` round once to nearest even and keep denormals, because `FPCR.FZ`
//! (flush-to-zero) is off by default and nothing in this crate turns it on. So it falls
//! under the crate's bit-exact contract like SSE2. Multiplies and adds are separate
//! instructions (`vmulq_f32` then `vaddq_f32`); `vfmaq_f32` and `vmlaq_f32` are never
//! used, since either may become a fused `fmla`.
//!
//! 32-bit ARM NEON (ARMv7 `vadd.f32` and friends) is different: it always flushes
//! denormals to zero and has no vector division or square root, so it could not meet the
//! contract and this backend is compiled for aarch64 only.

use core::arch::aarch64::*;

use crate::lanes::{Gather, Simd};
use crate::palette::{DualQuat, JointMatrix};
use crate::streams::JointIndex;

/// Proof that NEON is available (it is on every aarch64 target with the `neon`
/// feature, which is the default).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Neon(());

impl Neon {
    /// The token, if the target has NEON (a compile-time fact on aarch64).
    #[inline]
    pub(crate) fn new() -> Option<Self> {
        if cfg!(target_feature = "neon") { Some(Self(())) } else { None }
    }
}

crate::backend::token_entry!(Neon, tail: crate::backend::scalar::tail::<J, W>, target_feature: "neon");

/// 4×4 transpose of `[a, b, c, d]` (rows) into columns. Takes the token as proof of
/// NEON.
#[inline(always)]
fn transpose4(
    _: Neon,
    a: float32x4_t,
    b: float32x4_t,
    c: float32x4_t,
    d: float32x4_t,
) -> [float32x4_t; 4] {
    // SAFETY: the `Neon` argument proves NEON is available.
    unsafe {
        let t0 = vtrn1q_f32(a, b); // a0 b0 a2 b2
        let t1 = vtrn2q_f32(a, b); // a1 b1 a3 b3
        let t2 = vtrn1q_f32(c, d); // c0 d0 c2 d2
        let t3 = vtrn2q_f32(c, d); // c1 d1 c3 d3
        let (t0, t1) = (vreinterpretq_f64_f32(t0), vreinterpretq_f64_f32(t1));
        let (t2, t3) = (vreinterpretq_f64_f32(t2), vreinterpretq_f64_f32(t3));
        [
            vreinterpretq_f32_f64(vzip1q_f64(t0, t2)), // a0 b0 c0 d0
            vreinterpretq_f32_f64(vzip1q_f64(t1, t3)), // a1 b1 c1 d1
            vreinterpretq_f32_f64(vzip2q_f64(t0, t2)), // a2 b2 c2 d2
            vreinterpretq_f32_f64(vzip2q_f64(t1, t3)), // a3 b3 c3 d3
        ]
    }
}

/// Entry `i`'s real part (`half` 0) or dual part (`half` 4).
#[inline(always)]
fn dq_half<J: JointIndex>(
    _proof: Neon,
    g: &Gather<'_, Neon, J, 1, DualQuat>,
    i: usize,
    half: usize,
) -> float32x4_t {
    // SAFETY: `Gather` puts the whole 32-byte entry inside the palette, so the 4-float
    // `ld1` (+0 or +16 bytes, `f32` alignment) is in bounds; `_proof` proves NEON.
    unsafe {
        let p = g.palette().as_ptr().cast::<u8>().add(g.offset(0, i)).cast::<f32>();
        vld1q_f32(p.add(half))
    }
}

impl Simd for Neon {
    const LANES: usize = 4;
    type Wts = [f32; 4];
    type F = float32x4_t;
    type M = [float32x4_t; 3];

    #[inline(always)]
    fn load(self, src: &[f32]) -> float32x4_t {
        let src = &src[..4];
        // SAFETY: `src` has 4 floats; `ld1` has no alignment requirement beyond `f32`'s.
        unsafe { vld1q_f32(src.as_ptr()) }
    }
    #[inline(always)]
    fn store(self, v: float32x4_t, dst: &mut [f32]) {
        let dst = &mut dst[..4];
        // SAFETY: `dst` has room for 4 floats; `st1` has no alignment requirement beyond
        // `f32`'s.
        unsafe { vst1q_f32(dst.as_mut_ptr(), v) }
    }
    #[inline(always)]
    fn add(self, a: float32x4_t, b: float32x4_t) -> float32x4_t {
        // SAFETY: the token proves NEON is available.
        unsafe { vaddq_f32(a, b) }
    }
    #[inline(always)]
    fn sub(self, a: float32x4_t, b: float32x4_t) -> float32x4_t {
        // SAFETY: the token proves NEON is available.
        unsafe { vsubq_f32(a, b) }
    }
    #[inline(always)]
    fn mul(self, a: float32x4_t, b: float32x4_t) -> float32x4_t {
        // SAFETY: the token proves NEON is available.
        unsafe { vmulq_f32(a, b) }
    }
    #[inline(always)]
    fn div(self, a: float32x4_t, b: float32x4_t) -> float32x4_t {
        // SAFETY: the token proves NEON is available (`fdiv` is IEEE division).
        unsafe { vdivq_f32(a, b) }
    }
    #[inline(always)]
    fn sqrt(self, a: float32x4_t) -> float32x4_t {
        // SAFETY: the token proves NEON is available (`fsqrt` is the IEEE square root).
        unsafe { vsqrtq_f32(a) }
    }
    #[inline(always)]
    fn select_positive(self, test: float32x4_t, a: float32x4_t, b: float32x4_t) -> float32x4_t {
        // SAFETY: the token proves NEON is available.
        unsafe {
            // `fcmgt` is false for NaN, so NaN tests pick `b`.
            let m = vcgtq_f32(test, vdupq_n_f32(0.0));
            vbslq_f32(m, a, b)
        }
    }
    #[inline(always)]
    fn min(self, x: float32x4_t, acc: float32x4_t) -> float32x4_t {
        // SAFETY: the token proves NEON is available. `fmin` propagates NaN, so the
        // kernel's rule is spelled out: `x` where `x < acc` (false for NaN), else `acc`.
        unsafe { vbslq_f32(vcltq_f32(x, acc), x, acc) }
    }
    #[inline(always)]
    fn max(self, x: float32x4_t, acc: float32x4_t) -> float32x4_t {
        // SAFETY: as `min`, with `x > acc`.
        unsafe { vbslq_f32(vcgtq_f32(x, acc), x, acc) }
    }
    #[inline(always)]
    fn mat_load(self, m: &JointMatrix) -> [float32x4_t; 3] {
        // SAFETY: each row is 4 contiguous floats inside `m`; `ld1` needs no more than
        // `f32` alignment (rows are in fact 16-byte aligned).
        unsafe {
            [
                vld1q_f32(m.rows[0].as_ptr()),
                vld1q_f32(m.rows[1].as_ptr()),
                vld1q_f32(m.rows[2].as_ptr()),
            ]
        }
    }
    const UNCHECKED_GATHER: bool = true;
    #[inline(always)]
    fn gather<J: JointIndex, const K: usize>(
        self,
        g: &Gather<'_, Self, J, K>,
        k: usize,
        i: usize,
    ) -> [float32x4_t; 3] {
        // `ld1` needs no more than `f32` alignment (entries are 16-byte aligned).
        // SAFETY: `Gather` guarantees the offset addresses a whole 64-byte palette entry,
        // so the three 4-float rows at +0, +16 and +32 bytes are in bounds.
        unsafe {
            let m = g.palette().as_ptr().cast::<u8>().add(g.offset(k, i)).cast::<f32>();
            [vld1q_f32(m), vld1q_f32(m.add(4)), vld1q_f32(m.add(8))]
        }
    }
    #[inline(always)]
    fn mat_scale(self, m: [float32x4_t; 3], w: f32) -> [float32x4_t; 3] {
        // SAFETY: the token proves NEON is available.
        unsafe {
            let w = vdupq_n_f32(w);
            [vmulq_f32(m[0], w), vmulq_f32(m[1], w), vmulq_f32(m[2], w)]
        }
    }
    #[inline(always)]
    fn mat_add(self, a: [float32x4_t; 3], b: [float32x4_t; 3]) -> [float32x4_t; 3] {
        // SAFETY: the token proves NEON is available.
        unsafe { [vaddq_f32(a[0], b[0]), vaddq_f32(a[1], b[1]), vaddq_f32(a[2], b[2])] }
    }
    #[inline(always)]
    fn dq_transpose<J: JointIndex>(self, g: &Gather<'_, Self, J, 1, DualQuat>) -> [float32x4_t; 8] {
        let r = transpose4(
            self,
            dq_half(self, g, 0, 0),
            dq_half(self, g, 1, 0),
            dq_half(self, g, 2, 0),
            dq_half(self, g, 3, 0),
        );
        let d = transpose4(
            self,
            dq_half(self, g, 0, 4),
            dq_half(self, g, 1, 4),
            dq_half(self, g, 2, 4),
            dq_half(self, g, 3, 4),
        );
        [r[0], r[1], r[2], r[3], d[0], d[1], d[2], d[3]]
    }
    #[inline(always)]
    fn put_records<const C: usize>(self, cols: &[float32x4_t; C], dst: &mut [u8], stride: usize) {
        crate::backend::put_records::<float32x4_t, float32x4_t, C, 1>(
            cols,
            dst,
            stride,
            #[inline(always)]
            |a, b, c, d| transpose4(self, a, b, c, d),
            #[inline(always)]
            // SAFETY: `self` proves NEON is available.
            |a, b| unsafe { (vzip1q_f32(a, b), vzip2q_f32(a, b)) },
            #[inline(always)]
            |v, _| v,
        );
    }
    #[inline(always)]
    fn transpose(self, mut f: impl FnMut(usize) -> [float32x4_t; 3]) -> [float32x4_t; 12] {
        let m = [f(0), f(1), f(2), f(3)];
        let [c0, c1, c2, c3] = transpose4(self, m[0][0], m[1][0], m[2][0], m[3][0]);
        let [c4, c5, c6, c7] = transpose4(self, m[0][1], m[1][1], m[2][1], m[3][1]);
        let [c8, c9, c10, c11] = transpose4(self, m[0][2], m[1][2], m[2][2], m[3][2]);
        [c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11]
    }
}

/// NEON's register as [`crate::backend::put_records`] stores it: unaligned writes of the
/// lanes' bits (records may start at any byte; `vst1q_lane_f32` is a typed store that
/// would need 4-byte alignment). Only the `Neon` backend's entry points, compiled with
/// NEON, reach these stores.
impl crate::backend::Quad for float32x4_t {
    #[inline(always)]
    unsafe fn put4(self, p: *mut u8) {
        // SAFETY: the caller makes `p` valid for 16 bytes; an unaligned write.
        unsafe { p.cast::<float32x4_t>().write_unaligned(self) }
    }
    #[inline(always)]
    unsafe fn put2<const HI: bool>(self, p: *mut u8) {
        // SAFETY: NEON is enabled wherever a `Neon` token exists; the caller makes `p`
        // valid for 8 bytes, and the write is unaligned.
        unsafe {
            let v = vreinterpretq_u64_f32(self);
            let half = if HI { vgetq_lane_u64::<1>(v) } else { vgetq_lane_u64::<0>(v) };
            p.cast::<u64>().write_unaligned(half)
        }
    }
    #[inline(always)]
    unsafe fn put1<const LANE: usize>(self, p: *mut u8) {
        // SAFETY: as `put2`, for 4 bytes.
        unsafe {
            let v = vreinterpretq_u32_f32(self);
            let lane = match LANE {
                0 => vgetq_lane_u32::<0>(v),
                1 => vgetq_lane_u32::<1>(v),
                2 => vgetq_lane_u32::<2>(v),
                _ => vgetq_lane_u32::<3>(v),
            };
            p.cast::<u32>().write_unaligned(lane)
        }
    }
}
