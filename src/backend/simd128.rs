//! wasm32 simd128: 4 lanes. The blended matrix is three `v128` rows (`f32x4`); a block's
//! four matrices are transposed row by row with a 4×4 shuffle transpose.
//!
//! simd128 is a compile-time feature only (WebAssembly has no run-time detection): this
//! module exists only when the crate is built with `-C target-feature=+simd128`, and
//! then the token is always available. Only the plain IEEE operations are used
//! (`f32x4.add/mul/div/sqrt`, compares, bit-select, shuffles, loads and stores); never
//! relaxed-simd and never fused multiply-add, so every finite or infinite result is
//! bit-identical to [`Scalar`](crate::backend::scalar::Scalar).
//!
//! **NaN bit patterns are not deterministic on WebAssembly.** The spec lets an
//! arithmetic instruction that produces a NaN return any canonical or arithmetic NaN
//! (sign and payload are up to the engine and may differ between scalar `f32` and
//! `f32x4` instructions, or between engines). Which lanes are NaN is fixed by the
//! arithmetic contract; the NaN's bits are not, so the bit-exactness tests treat any
//! NaN as equal to any NaN. Bit-moving operations (loads, stores, shuffles, bit-select,
//! the tangent-w copy) never alter a NaN.

use core::arch::wasm32::*;

use crate::lanes::{Gather, Simd};
use crate::palette::{DualQuat, JointMatrix};
use crate::streams::JointIndex;

/// Proof that simd128 is enabled (compile time: the module exists only then).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Simd128(());

impl Simd128 {
    /// The token: always `Some` where this module compiles (simd128 is a compile-time
    /// target feature on wasm32).
    #[inline]
    pub(crate) fn new() -> Option<Self> {
        if cfg!(target_feature = "simd128") { Some(Self(())) } else { None }
    }
}

// The whole crate is compiled with simd128 enabled: plain functions, no
// `#[target_feature]` (and no `unsafe` call).
crate::backend::token_entry!(Simd128, tail: crate::backend::scalar::tail::<J, W>);

/// 4×4 transpose of `[a, b, c, d]` (rows) into columns. Shuffles only move bits.
#[inline(always)]
fn transpose4(a: v128, b: v128, c: v128, d: v128) -> [v128; 4] {
    let t0 = u32x4_shuffle::<0, 4, 1, 5>(a, b); // a0 b0 a1 b1
    let t1 = u32x4_shuffle::<2, 6, 3, 7>(a, b); // a2 b2 a3 b3
    let t2 = u32x4_shuffle::<0, 4, 1, 5>(c, d); // c0 d0 c1 d1
    let t3 = u32x4_shuffle::<2, 6, 3, 7>(c, d); // c2 d2 c3 d3
    [
        u32x4_shuffle::<0, 1, 4, 5>(t0, t2), // a0 b0 c0 d0
        u32x4_shuffle::<2, 3, 6, 7>(t0, t2), // a1 b1 c1 d1
        u32x4_shuffle::<0, 1, 4, 5>(t1, t3), // a2 b2 c2 d2
        u32x4_shuffle::<2, 3, 6, 7>(t1, t3), // a3 b3 c3 d3
    ]
}

/// Entry `i`'s real part (`half` 0) or dual part (`half` 16, in bytes).
#[inline(always)]
fn dq_half<J: JointIndex>(g: &Gather<'_, Simd128, J, 1, DualQuat>, i: usize, half: usize) -> v128 {
    // `v128_load` has no alignment requirement.
    // SAFETY: `Gather` guarantees the offset addresses a whole 32-byte palette entry, so
    // the 16 bytes at +0 or +16 are in bounds.
    unsafe {
        v128_load(g.palette().as_ptr().cast::<u8>().add(g.offset(0, i) + half).cast::<v128>())
    }
}

impl Simd for Simd128 {
    const LANES: usize = 4;
    type Wts = [f32; 4];
    type F = v128;
    type M = [v128; 3];

    #[inline(always)]
    fn load(self, src: &[f32]) -> v128 {
        let src = &src[..4];
        // SAFETY: `src` holds 4 floats (16 bytes, checked above); `v128_load` is a
        // 1-aligned load, so any address is fine.
        unsafe { v128_load(src.as_ptr().cast::<v128>()) }
    }
    #[inline(always)]
    fn store(self, v: v128, dst: &mut [f32]) {
        let dst = &mut dst[..4];
        // SAFETY: `dst` has room for 4 floats (16 bytes, checked above) and is borrowed
        // mutably; `v128_store` is a 1-aligned store, so any address is fine.
        unsafe { v128_store(dst.as_mut_ptr().cast::<v128>(), v) }
    }
    #[inline(always)]
    fn add(self, a: v128, b: v128) -> v128 {
        f32x4_add(a, b)
    }
    #[inline(always)]
    fn sub(self, a: v128, b: v128) -> v128 {
        f32x4_sub(a, b)
    }
    #[inline(always)]
    fn mul(self, a: v128, b: v128) -> v128 {
        f32x4_mul(a, b)
    }
    #[inline(always)]
    fn div(self, a: v128, b: v128) -> v128 {
        f32x4_div(a, b)
    }
    #[inline(always)]
    fn sqrt(self, a: v128) -> v128 {
        f32x4_sqrt(a)
    }
    #[inline(always)]
    fn select_positive(self, test: v128, a: v128, b: v128) -> v128 {
        // All-ones lanes where `test > 0` (false for NaN), then bits of `a` there and of
        // `b` elsewhere.
        v128_bitselect(a, b, f32x4_gt(test, f32x4_splat(0.0)))
    }
    #[inline(always)]
    fn min(self, x: v128, acc: v128) -> v128 {
        // `pmin(a, b)` is `b < a ? b : a`: with `a = acc` exactly the kernel's rule.
        f32x4_pmin(acc, x)
    }
    #[inline(always)]
    fn max(self, x: v128, acc: v128) -> v128 {
        // `pmax(a, b)` is `a < b ? b : a`.
        f32x4_pmax(acc, x)
    }
    #[inline(always)]
    fn mat_load(self, m: &JointMatrix) -> [v128; 3] {
        let r = &m.rows;
        // SAFETY: each row is 4 contiguous floats (16 bytes) inside `*m`, which is
        // borrowed for the call; `v128_load` has no alignment requirement.
        unsafe {
            [
                v128_load(r[0].as_ptr().cast::<v128>()),
                v128_load(r[1].as_ptr().cast::<v128>()),
                v128_load(r[2].as_ptr().cast::<v128>()),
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
    ) -> [v128; 3] {
        // `v128_load` has no alignment requirement.
        // SAFETY: `Gather` guarantees the offset addresses a whole 64-byte palette entry,
        // so the three 16-byte rows at +0, +16 and +32 bytes are in bounds.
        unsafe {
            let m = g.palette().as_ptr().cast::<u8>().add(g.offset(k, i));
            [
                v128_load(m.cast::<v128>()),
                v128_load(m.add(16).cast::<v128>()),
                v128_load(m.add(32).cast::<v128>()),
            ]
        }
    }
    #[inline(always)]
    fn mat_scale(self, m: [v128; 3], w: f32) -> [v128; 3] {
        let w = f32x4_splat(w);
        [f32x4_mul(m[0], w), f32x4_mul(m[1], w), f32x4_mul(m[2], w)]
    }
    #[inline(always)]
    fn mat_add(self, a: [v128; 3], b: [v128; 3]) -> [v128; 3] {
        [f32x4_add(a[0], b[0]), f32x4_add(a[1], b[1]), f32x4_add(a[2], b[2])]
    }
    #[inline(always)]
    fn dq_transpose<J: JointIndex>(self, g: &Gather<'_, Self, J, 1, DualQuat>) -> [v128; 8] {
        let r = transpose4(dq_half(g, 0, 0), dq_half(g, 1, 0), dq_half(g, 2, 0), dq_half(g, 3, 0));
        let d =
            transpose4(dq_half(g, 0, 16), dq_half(g, 1, 16), dq_half(g, 2, 16), dq_half(g, 3, 16));
        [r[0], r[1], r[2], r[3], d[0], d[1], d[2], d[3]]
    }
    #[inline(always)]
    fn put_records<const C: usize>(self, cols: &[v128; C], dst: &mut [u8], stride: usize) {
        crate::backend::put_records::<v128, v128, C, 1>(
            cols,
            dst,
            stride,
            transpose4,
            #[inline(always)]
            |a, b| (u32x4_shuffle::<0, 4, 1, 5>(a, b), u32x4_shuffle::<2, 6, 3, 7>(a, b)),
            #[inline(always)]
            |v, _| v,
        );
    }
    #[inline(always)]
    fn transpose(self, mut f: impl FnMut(usize) -> [v128; 3]) -> [v128; 12] {
        let m = [f(0), f(1), f(2), f(3)];
        let [c0, c1, c2, c3] = transpose4(m[0][0], m[1][0], m[2][0], m[3][0]);
        let [c4, c5, c6, c7] = transpose4(m[0][1], m[1][1], m[2][1], m[3][1]);
        let [c8, c9, c10, c11] = transpose4(m[0][2], m[1][2], m[2][2], m[3][2]);
        [c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11]
    }
}

/// simd128's register as [`crate::backend::put_records`] stores it.
impl crate::backend::Quad for v128 {
    #[inline(always)]
    unsafe fn put4(self, p: *mut u8) {
        // SAFETY: the caller makes `p` valid for 16 bytes (wasm stores need no
        // alignment); simd128 is on for the whole build.
        unsafe { v128_store(p.cast(), self) }
    }
    #[inline(always)]
    unsafe fn put2<const HI: bool>(self, p: *mut u8) {
        // SAFETY: the caller makes `p` valid for 8 bytes; as `put4`.
        unsafe {
            if HI {
                v128_store64_lane::<1>(self, p.cast())
            } else {
                v128_store64_lane::<0>(self, p.cast())
            }
        }
    }
    #[inline(always)]
    unsafe fn put1<const LANE: usize>(self, p: *mut u8) {
        // SAFETY: the caller makes `p` valid for 4 bytes; as `put4`.
        unsafe {
            match LANE {
                0 => v128_store32_lane::<0>(self, p.cast()),
                1 => v128_store32_lane::<1>(self, p.cast()),
                2 => v128_store32_lane::<2>(self, p.cast()),
                _ => v128_store32_lane::<3>(self, p.cast()),
            }
        }
    }
}
