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
    /// A block's joint indices for one slot (`[u32; LANES]`).
    type Idx: Copy + Default + AsRef<[u32]> + AsMut<[u32]>;
    /// A block's weights for one slot (`[f32; LANES]`).
    type Wts: Copy + Default + AsRef<[f32]> + AsMut<[f32]>;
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
    /// Slot `k`'s palette matrix for lane `i` of a block, in registers. The default is
    /// a bounds-checked index; backends may override it with an unchecked load, which
    /// [`Gather`]'s invariant makes sound.
    #[inline(always)]
    fn gather<const K: usize>(self, g: &Gather<'_, Self::Idx, K>, k: usize, i: usize) -> Self::M {
        self.mat_load(g.matrix(k, i))
    }
    /// Palette byte offsets of one slot's block: `out[i] = min(joints[i], last) · 48`
    /// for `i` in `0..LANES` (`joints` holds at least `LANES` entries). The clamp is what
    /// [`Gather`]'s guarantee rests on, so an override must compute exactly this. The
    /// default is a plain loop; backends write it with their integer vector instructions
    /// (the compiler's own vectorisation of the loop needs a run-time overlap check).
    #[inline(always)]
    fn offsets<J: crate::streams::JointIndex>(self, joints: &[J], last: u32, out: &mut Self::Idx) {
        for (d, j) in out.as_mut().iter_mut().zip(joints) {
            *d = (j.index() as u32).min(last) * STRIDE;
        }
    }
    /// Builds `LANES` matrices with `f(0)`, …, `f(LANES − 1)` and transposes them into
    /// twelve lane vectors (see the module docs for the exact contract).
    fn transpose(self, f: impl FnMut(usize) -> Self::M) -> [Self::F; 12];
}

/// Size of one palette entry in bytes.
pub(crate) const STRIDE: u32 = core::mem::size_of::<JointMatrix>() as u32;

/// A block's palette addresses: for each of `K` slots and each lane, the byte offset of
/// a palette entry, **each guaranteed to lie inside `palette`** (`offset + 48 ≤
/// 48 · palette.len()`). The fields are private and [`Gather::new`] clamps every index
/// into range, so the guarantee holds for every value of this type; backends rely on it
/// to load without a bounds check.
///
/// Joints were validated against the palette before the kernel runs, so the clamp never
/// changes an index: it costs one vector `min` per slot per block and turns a
/// per-influence branch into nothing.
#[derive(Clone, Copy)]
pub(crate) struct Gather<'p, I, const K: usize> {
    palette: &'p [JointMatrix],
    offsets: [I; K],
}

impl<'p, I: Copy + Default + AsRef<[u32]> + AsMut<[u32]>, const K: usize> Gather<'p, I, K> {
    /// Offsets for `joints[k][i]`, clamped to the palette; `None` for an empty palette.
    /// Each of `joints` holds at least `S::LANES` entries.
    #[inline(always)]
    pub(crate) fn new<S: Simd<Idx = I>, J: crate::streams::JointIndex>(
        s: S,
        palette: &'p [JointMatrix],
        joints: &[&[J]; K],
    ) -> Option<Self> {
        // Joint indices are at most u16::MAX, so the clamped offset fits in u32.
        let last = palette.len().checked_sub(1)?.min(usize::from(u16::MAX)) as u32;
        let mut offsets = [I::default(); K];
        for (o, js) in offsets.iter_mut().zip(joints) {
            s.offsets(js, last, o);
        }
        Some(Self { palette, offsets })
    }

    /// The palette the offsets point into.
    #[inline(always)]
    pub(crate) fn palette(&self) -> &'p [JointMatrix] {
        self.palette
    }

    /// Byte offset of slot `k`, lane `i`: always `≤ 48 · (palette.len() − 1)`.
    #[inline(always)]
    pub(crate) fn offset(&self, k: usize, i: usize) -> usize {
        self.offsets[k].as_ref()[i] as usize
    }

    /// The matrix of slot `k`, lane `i` (bounds-checked; never fails).
    #[inline(always)]
    pub(crate) fn matrix(&self, k: usize, i: usize) -> &'p JointMatrix {
        &self.palette()[self.offset(k, i) / STRIDE as usize]
    }
}
