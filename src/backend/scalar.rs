//! The one-lane backend: the portable fallback, and the reference every other backend
//! must match bit for bit (it is the same kernel, at `LANES = 1`).

use crate::fmath;
use crate::job::Job;
use crate::lanes::Simd;
use crate::palette::JointMatrix;
use crate::streams::{JointIndex, Weight};

/// The scalar token: always available.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Scalar;

// One lane: no partial block, so no tail.
crate::backend::token_entry!(Scalar, tail: |_| {});

crate::backend::simd_only! {
/// The partial last block of a SIMD backend's job, handed over as a plain job (for a
/// compacted job, with its group's slot count): this backend's instance for that slot
/// count and those streams, which computes the same bits (the contract).
pub(crate) fn tail<J: JointIndex, W: Weight>(job: &mut Job<'_, J, W>) {
    crate::backend::select(Scalar, job);
}
}

impl Simd for Scalar {
    const LANES: usize = 1;
    type Wts = [f32; 1];
    type F = f32;
    type M = [f32; 12];

    #[inline(always)]
    fn load(self, src: &[f32]) -> f32 {
        src[0]
    }
    #[inline(always)]
    fn store(self, v: f32, dst: &mut [f32]) {
        dst[0] = v;
    }
    #[inline(always)]
    fn add(self, a: f32, b: f32) -> f32 {
        a + b
    }
    #[inline(always)]
    fn sub(self, a: f32, b: f32) -> f32 {
        a - b
    }
    #[inline(always)]
    fn mul(self, a: f32, b: f32) -> f32 {
        a * b
    }
    #[inline(always)]
    fn div(self, a: f32, b: f32) -> f32 {
        a / b
    }
    #[inline(always)]
    fn sqrt(self, a: f32) -> f32 {
        fmath::sqrt(a)
    }
    #[inline(always)]
    fn select_positive(self, test: f32, a: f32, b: f32) -> f32 {
        if test > 0.0 { a } else { b }
    }
    #[inline(always)]
    fn min(self, x: f32, acc: f32) -> f32 {
        crate::bounds::lesser(x, acc)
    }
    #[inline(always)]
    fn max(self, x: f32, acc: f32) -> f32 {
        crate::bounds::greater(x, acc)
    }
    #[inline(always)]
    fn mat_load(self, m: &JointMatrix) -> [f32; 12] {
        m.to_array()
    }
    #[inline(always)]
    fn mat_scale(self, m: [f32; 12], w: f32) -> [f32; 12] {
        m.map(|e| e * w)
    }
    #[inline(always)]
    fn mat_add(self, a: [f32; 12], b: [f32; 12]) -> [f32; 12] {
        core::array::from_fn(|e| a[e] + b[e])
    }
    #[inline(always)]
    fn put_records<const C: usize>(self, cols: &[f32; C], dst: &mut [u8], stride: usize) {
        crate::lanes::check_records(1, C, dst.len(), stride);
        // One record: the floats straight from their registers.
        for (d, c) in dst[..4 * C].chunks_exact_mut(4).zip(cols) {
            d.copy_from_slice(&c.to_ne_bytes());
        }
    }
    #[inline(always)]
    fn transpose(self, mut f: impl FnMut(usize) -> [f32; 12]) -> [f32; 12] {
        f(0)
    }
}
