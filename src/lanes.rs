//! The crate-private lane abstraction the kernel is written against.
//!
//! A backend is a zero-sized token type implementing [`Simd`]. A token value is proof
//! that the instruction set it names can run on this CPU: it is obtained only from
//! run-time detection, from compile-time target features, or from an `unsafe`
//! constructor whose caller asserts it. The kernel itself ([`crate::kernel`]) is safe
//! code generic over `S: Simd`; all `unsafe` lives in the backend modules.
//!
//! # Safety contract for implementors
//! - Every method is `#[inline(always)]` and carries no `#[target_feature]`, so it
//!   inlines into the backend's `#[target_feature]` entry point and is compiled with
//!   that entry point's instruction set. Calling a method of a token whose instruction
//!   set the CPU lacks is impossible without `unsafe` (no token can exist).
//! - `load` reads exactly `LANES` floats from the front of its slice and `store`
//!   writes exactly `LANES`; both check the slice is long enough (a bounds check the
//!   optimiser removes where the kernel sliced exactly `LANES`), so a short slice
//!   panics instead of reading out of bounds. The kernel never passes one.
//! - Arithmetic is IEEE-754 binary32, round to nearest even, one rounding per
//!   operation: `add`, `mul`, `div`, `sqrt` exactly as the scalar operators and
//!   `f32::sqrt`, never fused, never approximated (no `rcpps`/`rsqrtps`).
//! - `transpose` calls `f(i)` once for every `i` in `0..LANES` and returns the
//!   twelve matrix elements as lanes: element `e = 4·row + col` of vertex `i` in lane
//!   `i` of result `e`. Shuffles move bits and change none.
//!
//! These rules are what make every backend produce the same bits as [`Scalar`]
//! (`crate::backend::scalar`), which is this same trait at one lane.
//!
//! [`Scalar`]: crate::backend::scalar::Scalar

use crate::palette::JointMatrix;

/// The widest backend's lane count (AVX-512: 16 `f32`).
pub(crate) const MAX_LANES: usize = 16;

/// The few operations linear blend skinning needs, over `LANES` vertices at once.
pub(crate) trait Simd: Copy {
    /// Vertices processed together (1 for scalar, up to [`MAX_LANES`]).
    const LANES: usize;
    /// `LANES` floats, one per vertex.
    type F: Copy;
    /// One vertex's 3×4 matrix (12 floats) held in registers, in whatever arrangement
    /// the backend's blend is fastest in.
    type M: Copy;

    /// `LANES` floats from the front of `src` (any alignment).
    fn load(self, src: &[f32]) -> Self::F;
    /// `LANES` floats to the front of `dst` (any alignment).
    fn store(self, v: Self::F, dst: &mut [f32]);
    /// Lane-wise `a + b`.
    fn add(self, a: Self::F, b: Self::F) -> Self::F;
    /// Lane-wise `a · b`.
    fn mul(self, a: Self::F, b: Self::F) -> Self::F;
    /// Lane-wise `a / b` (IEEE division, not a reciprocal estimate).
    fn div(self, a: Self::F, b: Self::F) -> Self::F;
    /// Lane-wise IEEE square root.
    fn sqrt(self, a: Self::F) -> Self::F;
    /// Lane-wise `if test > 0 { a } else { b }` (NaN tests pick `b`).
    fn select_positive(self, test: Self::F, a: Self::F, b: Self::F) -> Self::F;

    /// One palette matrix into registers.
    fn mat_load(self, m: &JointMatrix) -> Self::M;
    /// Every element times `w`.
    fn mat_scale(self, m: Self::M, w: f32) -> Self::M;
    /// Element-wise sum.
    fn mat_add(self, a: Self::M, b: Self::M) -> Self::M;
    /// Builds `LANES` matrices with `f(0)`, …, `f(LANES − 1)` and transposes them into
    /// twelve lane vectors (see the module docs for the exact contract).
    fn transpose(self, f: impl FnMut(usize) -> Self::M) -> [Self::F; 12];
}
