//! `core::simd` (nightly, `nightly` feature): 8 lanes, `Simd<f32, 8>`. The blended
//! matrix is three `Simd<f32, 4>` rows (one 16-byte load each, as the palette stores
//! them); a block's eight matrices are transposed as two groups of four with a 4×4
//! swizzle transpose per row, and each column's two halves are joined into 8 lanes.
//!
//! Safe code throughout: no `unsafe`, no `#[target_feature]`. The instruction set is
//! whatever the crate is compiled for (LLVM lowers the portable vectors to it), so this
//! backend is always available; it is opt-in only and never preferred by
//! [`crate::Backend::detect`].
//!
//! `+`, `*`, `/` on `Simd<f32, N>` are IEEE binary32 lane-wise, never fused. `core::simd`
//! has no square root without `std` (`StdFloat` lives in `std::simd`), so `sqrt` is
//! [`crate::fmath::sqrt`] per lane — the very function [`Scalar`] uses, correctly
//! rounded on every configuration (LLVM may still vectorise it). It only runs when
//! renormalising, twice per block.
//!
//! [`Scalar`]: crate::backend::scalar::Scalar

use core::simd::cmp::SimdPartialOrd;
use core::simd::{Select, Simd, simd_swizzle};

use crate::fmath;
use crate::lanes;
use crate::palette::{DualQuat, JointMatrix};

type F8 = Simd<f32, 8>;
type F4 = Simd<f32, 4>;

/// The portable token: always available where the `nightly` feature compiles.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Portable;

impl Portable {
    /// Always `Some`: portable vectors run on every target.
    #[inline]
    pub(crate) fn new() -> Option<Self> {
        Some(Self)
    }
}

// Portable vectors need no target feature: plain functions.
crate::backend::token_entry!(Portable, tail: crate::backend::scalar::tail::<J, W>);

/// 4×4 transpose of `[a, b, c, d]` (rows) into columns. Swizzles only move bits.
#[inline(always)]
fn transpose4(a: F4, b: F4, c: F4, d: F4) -> [F4; 4] {
    let t0 = simd_swizzle!(a, b, [0, 4, 1, 5]); // a0 b0 a1 b1
    let t1 = simd_swizzle!(a, b, [2, 6, 3, 7]); // a2 b2 a3 b3
    let t2 = simd_swizzle!(c, d, [0, 4, 1, 5]); // c0 d0 c1 d1
    let t3 = simd_swizzle!(c, d, [2, 6, 3, 7]); // c2 d2 c3 d3
    [
        simd_swizzle!(t0, t2, [0, 1, 4, 5]), // a0 b0 c0 d0
        simd_swizzle!(t0, t2, [2, 3, 6, 7]), // a1 b1 c1 d1
        simd_swizzle!(t1, t3, [0, 1, 4, 5]), // a2 b2 c2 d2
        simd_swizzle!(t1, t3, [2, 3, 6, 7]), // a3 b3 c3 d3
    ]
}

/// Lanes 0–3 (`q` 0) or 4–7 of `v`.
#[inline(always)]
fn half(v: F8, q: usize) -> F4 {
    if q == 0 { simd_swizzle!(v, [0, 1, 2, 3]) } else { simd_swizzle!(v, [4, 5, 6, 7]) }
}

/// `[lo | hi]`: lanes 0–3 from `lo`, 4–7 from `hi`.
#[inline(always)]
fn join(lo: F4, hi: F4) -> F8 {
    simd_swizzle!(lo, hi, [0, 1, 2, 3, 4, 5, 6, 7])
}

impl lanes::Simd for Portable {
    const LANES: usize = 8;
    type Wts = [f32; 8];
    type F = F8;
    type M = [F4; 3];

    #[inline(always)]
    fn load(self, src: &[f32]) -> F8 {
        F8::from_slice(&src[..8])
    }
    #[inline(always)]
    fn store(self, v: F8, dst: &mut [f32]) {
        v.copy_to_slice(&mut dst[..8]);
    }
    #[inline(always)]
    fn add(self, a: F8, b: F8) -> F8 {
        a + b
    }
    #[inline(always)]
    fn sub(self, a: F8, b: F8) -> F8 {
        a - b
    }
    #[inline(always)]
    fn mul(self, a: F8, b: F8) -> F8 {
        a * b
    }
    #[inline(always)]
    fn div(self, a: F8, b: F8) -> F8 {
        a / b
    }
    #[inline(always)]
    fn sqrt(self, a: F8) -> F8 {
        F8::from_array(a.to_array().map(fmath::sqrt))
    }
    #[inline(always)]
    fn select_positive(self, test: F8, a: F8, b: F8) -> F8 {
        // `simd_gt` is false for NaN lanes, which therefore take `b`.
        test.simd_gt(F8::splat(0.0)).select(a, b)
    }
    #[inline(always)]
    fn min(self, x: F8, acc: F8) -> F8 {
        // `simd_lt` is false for NaN lanes, which keep `acc`.
        x.simd_lt(acc).select(x, acc)
    }
    #[inline(always)]
    fn max(self, x: F8, acc: F8) -> F8 {
        x.simd_gt(acc).select(x, acc)
    }
    #[inline(always)]
    fn mat_load(self, m: &JointMatrix) -> [F4; 3] {
        let r = &m.rows;
        [F4::from_array(r[0]), F4::from_array(r[1]), F4::from_array(r[2])]
    }
    #[inline(always)]
    fn mat_scale(self, m: [F4; 3], w: f32) -> [F4; 3] {
        let w = F4::splat(w);
        [m[0] * w, m[1] * w, m[2] * w]
    }
    #[inline(always)]
    fn mat_add(self, a: [F4; 3], b: [F4; 3]) -> [F4; 3] {
        [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
    }
    #[inline(always)]
    fn dq_transpose<J: crate::streams::JointIndex>(
        self,
        g: &lanes::Gather<'_, Self, J, 1, DualQuat>,
    ) -> [F8; 8] {
        let half = |dual: bool| -> [F8; 4] {
            let q = |i: usize| {
                let e = g.matrix(0, i);
                F4::from_array(if dual { e.dual } else { e.real })
            };
            let lo = transpose4(q(0), q(1), q(2), q(3));
            let hi = transpose4(q(4), q(5), q(6), q(7));
            core::array::from_fn(|c| join(lo[c], hi[c]))
        };
        let (r, d) = (half(false), half(true));
        [r[0], r[1], r[2], r[3], d[0], d[1], d[2], d[3]]
    }
    #[inline(always)]
    fn put_records<const C: usize>(self, cols: &[F8; C], dst: &mut [u8], stride: usize) {
        crate::backend::put_records::<F8, F4, C, 2>(
            cols,
            dst,
            stride,
            #[inline(always)]
            |a, b, c, d| {
                let lo = transpose4(half(a, 0), half(b, 0), half(c, 0), half(d, 0));
                let hi = transpose4(half(a, 1), half(b, 1), half(c, 1), half(d, 1));
                [join(lo[0], hi[0]), join(lo[1], hi[1]), join(lo[2], hi[2]), join(lo[3], hi[3])]
            },
            #[inline(always)]
            |a, b| {
                (
                    simd_swizzle!(a, b, [0, 8, 1, 9, 4, 12, 5, 13]),
                    simd_swizzle!(a, b, [2, 10, 3, 11, 6, 14, 7, 15]),
                )
            },
            half,
        );
    }
    #[inline(always)]
    fn transpose(self, mut f: impl FnMut(usize) -> [F4; 3]) -> [F8; 12] {
        let m = [f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7)];
        let mut out = [F8::splat(0.0); 12];
        for r in 0..3 {
            let lo = transpose4(m[0][r], m[1][r], m[2][r], m[3][r]);
            let hi = transpose4(m[4][r], m[5][r], m[6][r], m[7][r]);
            for c in 0..4 {
                out[4 * r + c] = join(lo[c], hi[c]);
            }
        }
        out
    }
}

/// A `core::simd` quad as [`crate::backend::put_records`] stores it.
impl crate::backend::Quad for F4 {
    #[inline(always)]
    unsafe fn put4(self, p: *mut u8) {
        // SAFETY: the caller makes `p` valid for 16 bytes; unaligned write.
        unsafe { p.cast::<[f32; 4]>().write_unaligned(self.to_array()) }
    }
    #[inline(always)]
    unsafe fn put2<const HI: bool>(self, p: *mut u8) {
        let [a, b, c, d] = self.to_array();
        // SAFETY: the caller makes `p` valid for 8 bytes; unaligned write.
        unsafe { p.cast::<[f32; 2]>().write_unaligned(if HI { [c, d] } else { [a, b] }) }
    }
    #[inline(always)]
    unsafe fn put1<const LANE: usize>(self, p: *mut u8) {
        // SAFETY: the caller makes `p` valid for 4 bytes; unaligned write.
        unsafe { p.cast::<f32>().write_unaligned(self.to_array()[LANE]) }
    }
}
