//! SSE2: 4 lanes. The blended matrix is three `__m128` rows; a block's four matrices
//! are transposed row by row with the classic 4×4 unpack transpose. From four slots on
//! the block is blended slot by slot (`Simd::blend`).

use core::arch::x86_64::*;

use crate::lanes::{Gather, Simd};
use crate::palette::{DualQuat, JointMatrix};
use crate::streams::JointIndex;

/// Proof that SSE2 is available (it is on every x86_64 CPU).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sse2(());

super::x86_token!(Sse2, "sse2");

/// 4×4 transpose of `[a, b, c, d]` (rows) into columns.
#[inline(always)]
pub(super) fn transpose4(a: __m128, b: __m128, c: __m128, d: __m128) -> [__m128; 4] {
    // SAFETY: SSE and SSE2 are part of the x86_64 baseline: every x86_64 CPU has them.
    unsafe {
        let t0 = _mm_unpacklo_ps(a, b); // a0 b0 a1 b1
        let t1 = _mm_unpackhi_ps(a, b); // a2 b2 a3 b3
        let t2 = _mm_unpacklo_ps(c, d); // c0 d0 c1 d1
        let t3 = _mm_unpackhi_ps(c, d); // c2 d2 c3 d3
        [_mm_movelh_ps(t0, t2), _mm_movehl_ps(t2, t0), _mm_movelh_ps(t1, t3), _mm_movehl_ps(t3, t1)]
    }
}

/// Entry `i`'s real part (`half` 0) or dual part (`half` 4).
#[inline(always)]
fn dq_half<J: JointIndex>(g: &Gather<'_, Sse2, J, 1, DualQuat>, i: usize, half: usize) -> __m128 {
    // SAFETY: `Gather` puts the 32-byte, 16-aligned entry inside the palette, so the
    // aligned 128-bit load (+0 or +16 bytes) is in bounds; SSE2 is x86_64's baseline.
    unsafe { _mm_load_ps(super::entry_ptr(g, 0, i).add(half)) }
}

/// Slot `k`'s palette entry for lane `i`, its offset behind the barrier of
/// [`super::opaque_entry_ptr`] when `opaque` (the slot-by-slot blend) or as
/// [`super::entry_ptr`] gives it.
#[inline(always)]
fn palette_entry<J: JointIndex, const K: usize>(
    g: &Gather<'_, Sse2, J, K>,
    k: usize,
    i: usize,
    opaque: bool,
) -> [__m128; 3] {
    let m = if opaque { super::opaque_entry_ptr(g, k, i) } else { super::entry_ptr(g, k, i) };
    // SAFETY: `Gather` guarantees the offset addresses a whole entry inside the palette;
    // entries are 16-byte aligned, so each row load is aligned. SSE2 is the baseline.
    unsafe { [_mm_load_ps(m), _mm_load_ps(m.add(4)), _mm_load_ps(m.add(8))] }
}

impl Simd for Sse2 {
    const LANES: usize = 4;
    type Wts = [f32; 4];
    type F = __m128;
    type M = [__m128; 3];

    #[inline(always)]
    fn load(self, src: &[f32]) -> __m128 {
        let src = &src[..4];
        // SAFETY: `src` has 4 floats; loadu has no alignment requirement.
        unsafe { _mm_loadu_ps(src.as_ptr()) }
    }
    #[inline(always)]
    fn store(self, v: __m128, dst: &mut [f32]) {
        let dst = &mut dst[..4];
        // SAFETY: `dst` has room for 4 floats; storeu has no alignment requirement.
        unsafe { _mm_storeu_ps(dst.as_mut_ptr(), v) }
    }
    #[inline(always)]
    fn add(self, a: __m128, b: __m128) -> __m128 {
        // SAFETY: SSE2 is part of the x86_64 baseline.
        unsafe { _mm_add_ps(a, b) }
    }
    #[inline(always)]
    fn sub(self, a: __m128, b: __m128) -> __m128 {
        // SAFETY: SSE2 is part of the x86_64 baseline.
        unsafe { _mm_sub_ps(a, b) }
    }
    #[inline(always)]
    fn mul(self, a: __m128, b: __m128) -> __m128 {
        // SAFETY: SSE2 is part of the x86_64 baseline.
        unsafe { _mm_mul_ps(a, b) }
    }
    #[inline(always)]
    fn div(self, a: __m128, b: __m128) -> __m128 {
        // SAFETY: SSE2 is part of the x86_64 baseline.
        unsafe { _mm_div_ps(a, b) }
    }
    #[inline(always)]
    fn sqrt(self, a: __m128) -> __m128 {
        // SAFETY: SSE2 is part of the x86_64 baseline.
        unsafe { _mm_sqrt_ps(a) }
    }
    #[inline(always)]
    fn select_positive(self, test: __m128, a: __m128, b: __m128) -> __m128 {
        // SAFETY: SSE2 is part of the x86_64 baseline.
        unsafe {
            let m = _mm_cmpgt_ps(test, _mm_setzero_ps());
            _mm_or_ps(_mm_and_ps(m, a), _mm_andnot_ps(m, b))
        }
    }
    #[inline(always)]
    fn min(self, x: __m128, acc: __m128) -> __m128 {
        // SAFETY: SSE2 is part of the x86_64 baseline. `minps` returns its second
        // operand unless the first is smaller (NaN and equal zeros keep `acc`).
        unsafe { _mm_min_ps(x, acc) }
    }
    #[inline(always)]
    fn max(self, x: __m128, acc: __m128) -> __m128 {
        // SAFETY: as `min`; `maxps` keeps `acc` unless `x` is greater.
        unsafe { _mm_max_ps(x, acc) }
    }
    #[inline(always)]
    fn mat_load(self, m: &JointMatrix) -> [__m128; 3] {
        // SAFETY: each row is 4 floats at a 16-byte aligned address (JointMatrix is
        // `align(16)` and rows sit at offsets 0, 16, 32).
        unsafe {
            [
                _mm_load_ps(m.rows[0].as_ptr()),
                _mm_load_ps(m.rows[1].as_ptr()),
                _mm_load_ps(m.rows[2].as_ptr()),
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
    ) -> [__m128; 3] {
        palette_entry(g, k, i, false)
    }
    #[inline(always)]
    fn mat_scale(self, m: [__m128; 3], w: f32) -> [__m128; 3] {
        // SAFETY: SSE2 is part of the x86_64 baseline.
        unsafe {
            let w = _mm_set1_ps(w);
            [_mm_mul_ps(m[0], w), _mm_mul_ps(m[1], w), _mm_mul_ps(m[2], w)]
        }
    }
    #[inline(always)]
    fn mat_add(self, a: [__m128; 3], b: [__m128; 3]) -> [__m128; 3] {
        // SAFETY: SSE2 is part of the x86_64 baseline.
        unsafe { [_mm_add_ps(a[0], b[0]), _mm_add_ps(a[1], b[1]), _mm_add_ps(a[2], b[2])] }
    }
    #[inline(always)]
    fn dq_transpose<J: JointIndex>(self, g: &Gather<'_, Self, J, 1, DualQuat>) -> [__m128; 8] {
        let r = transpose4(dq_half(g, 0, 0), dq_half(g, 1, 0), dq_half(g, 2, 0), dq_half(g, 3, 0));
        let d = transpose4(dq_half(g, 0, 4), dq_half(g, 1, 4), dq_half(g, 2, 4), dq_half(g, 3, 4));
        [r[0], r[1], r[2], r[3], d[0], d[1], d[2], d[3]]
    }
    // From four slots on, slot by slot across the block (twelve accumulators, three rows
    // per vertex as `transpose` takes them): one slot's planes in use at a time.
    #[inline(always)]
    fn blend<J: JointIndex, const K: usize>(
        self,
        g: &Gather<'_, Self, J, K>,
        w: &[[f32; 4]; K],
    ) -> [__m128; 12] {
        crate::lanes::blend_slots_from::<Self, J, K, 4>(
            self,
            g,
            w,
            4,
            #[inline(always)]
            |k, i| palette_entry(g, k, i, true),
        )
    }
    #[inline(always)]
    fn put_records<const C: usize>(self, cols: &[__m128; C], dst: &mut [u8], stride: usize) {
        crate::backend::put_records::<__m128, __m128, C, 1>(
            cols,
            dst,
            stride,
            transpose4,
            #[inline(always)]
            // SAFETY: SSE is part of the x86_64 baseline.
            |a, b| unsafe { (_mm_unpacklo_ps(a, b), _mm_unpackhi_ps(a, b)) },
            #[inline(always)]
            |v, _| v,
        );
    }
    #[inline(always)]
    fn transpose(self, mut f: impl FnMut(usize) -> [__m128; 3]) -> [__m128; 12] {
        let m = [f(0), f(1), f(2), f(3)];
        let [c0, c1, c2, c3] = transpose4(m[0][0], m[1][0], m[2][0], m[3][0]);
        let [c4, c5, c6, c7] = transpose4(m[0][1], m[1][1], m[2][1], m[3][1]);
        let [c8, c9, c10, c11] = transpose4(m[0][2], m[1][2], m[2][2], m[3][2]);
        [c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11]
    }
}
