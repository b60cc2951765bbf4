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
//! - A backend whose `gather` loads from the palette without a bounds check sets
//!   `UNCHECKED_GATHER` and loads only at [`Gather::offset`], which [`Gather::new`] has
//!   range-checked for it (and which does not compile for a backend without the flag).
//! - `blend` computes, for every lane, exactly the per-vertex sum of
//!   [`blend_vertices`] (`mat_scale` of slot 0, then `mat_add` of each further slot's
//!   `mat_scale`, in slot order); it may interleave the lanes' operations in any order.
//! - `transpose` calls `f(i)` once for every `i` in `0..LANES` and returns the
//!   twelve matrix elements as lanes: element `e = 4·row + col` of vertex `i` in lane
//!   `i` of result `e`. Shuffles move bits and change none.
//! - `put_records` writes only inside its `dst` (checked once per call, before any
//!   store), each float's bits as they are in its lane.
//!
//! These rules are what make every backend produce the same bits as [`Scalar`]
//! (`crate::backend::scalar`), which is this same trait at one lane.
//!
//! [`Scalar`]: crate::backend::scalar::Scalar

use crate::palette::{DualQuat, JointMatrix, PaletteEntry};

/// The widest backend's lane count (AVX-512: 16 `f32`).
pub(crate) const MAX_LANES: usize = 16;

/// The few operations linear blend skinning needs, over `LANES` vertices at once.
pub(crate) trait Simd: Copy {
    /// Vertices processed together (1 for scalar, up to [`MAX_LANES`]).
    const LANES: usize;
    /// `LANES` floats, one per vertex.
    type F: Copy;
    /// A block's weights for one slot (`[f32; LANES]`).
    type Wts: Copy + Default + AsRef<[f32]> + AsMut<[f32]>;
    /// One vertex's 3×4 matrix (12 floats) held in registers, in whatever arrangement
    /// the backend's blend is fastest in.
    type M: Copy;

    /// `LANES` floats from the front of `src` (any alignment).
    fn load(self, src: &[f32]) -> Self::F;
    /// `LANES` floats to the front of `dst` (any alignment).
    fn store(self, v: Self::F, dst: &mut [f32]);
    /// The first `LANES` integers of `q` as floats (exact: every `q` is below 2^24).
    /// The default converts each and loads the result; backends may override it.
    #[inline(always)]
    fn convert_i32(self, q: &[i32]) -> Self::F {
        let mut f = [0.0f32; MAX_LANES];
        for (f, &q) in f.iter_mut().zip(&q[..Self::LANES]) {
            *f = q as f32;
        }
        self.load(&f)
    }
    /// Lane-wise `a + b`.
    fn add(self, a: Self::F, b: Self::F) -> Self::F;
    /// Lane-wise `a − b`.
    fn sub(self, a: Self::F, b: Self::F) -> Self::F;
    /// Lane-wise `a · b`.
    fn mul(self, a: Self::F, b: Self::F) -> Self::F;
    /// Lane-wise `a / b` (IEEE division, not a reciprocal estimate).
    fn div(self, a: Self::F, b: Self::F) -> Self::F;
    /// Lane-wise IEEE square root.
    fn sqrt(self, a: Self::F) -> Self::F;
    /// Lane-wise `if test > 0 { a } else { b }` (NaN tests pick `b`).
    fn select_positive(self, test: Self::F, a: Self::F, b: Self::F) -> Self::F;
    /// Lane-wise `if x < acc { x } else { acc }` ([`crate::bounds::lesser`]: a NaN `x`
    /// keeps `acc`; of two zeros, `acc`). x86's `minps x, acc` is exactly this.
    fn min(self, x: Self::F, acc: Self::F) -> Self::F;
    /// Lane-wise `if x > acc { x } else { acc }` ([`crate::bounds::greater`]).
    fn max(self, x: Self::F, acc: Self::F) -> Self::F;

    /// `v` in every lane.
    #[inline(always)]
    fn splat(self, v: f32) -> Self::F {
        self.load(&[v; MAX_LANES])
    }
    /// Lane-wise `−a`, as `(−0) − a`: exactly the sign flip for every non-NaN `a`
    /// (`(−0) − (+0) = −0`, `(−0) − (−0) = +0`).
    #[inline(always)]
    fn neg(self, a: Self::F) -> Self::F {
        self.sub(self.splat(-0.0), a)
    }

    /// Slot 0's dual quaternions for a block, transposed: component `c` (`real` x, y,
    /// z, w, then `dual` x, y, z, w) of lane `i`'s entry in lane `i` of result `c`.
    /// The default copies each entry's eight floats into a stack array, bounds-checked,
    /// and loads the eight rows; backends may override it with shuffles (moving bits
    /// only, so the result is the same).
    #[inline(always)]
    fn dq_transpose<J: crate::streams::JointIndex>(
        self,
        g: &Gather<'_, Self, J, 1, DualQuat>,
    ) -> [Self::F; 8] {
        let mut t = [[0.0f32; MAX_LANES]; 8];
        // Lane `i` of eight arrays.
        #[allow(clippy::needless_range_loop)]
        for i in 0..Self::LANES {
            let q = g.matrix(0, i);
            for c in 0..4 {
                t[c][i] = q.real[c];
                t[4 + c][i] = q.dual[c];
            }
        }
        let mut out = [self.splat(0.0); 8];
        for (o, t) in out.iter_mut().zip(&t) {
            *o = self.load(t);
        }
        out
    }

    /// One palette matrix into registers.
    fn mat_load(self, m: &JointMatrix) -> Self::M;
    /// Every element times `w`.
    fn mat_scale(self, m: Self::M, w: f32) -> Self::M;
    /// Element-wise sum.
    fn mat_add(self, a: Self::M, b: Self::M) -> Self::M;
    /// Whether this backend overrides [`Simd::gather`] with an unchecked load. Only
    /// then does [`Gather::new`] range-check each slot's block (once per slot and
    /// block, or once per block: [`Simd::ONE_RANGE_CHECK`]) and hand out
    /// [`Gather::offset`], which does not compile otherwise; the default `gather`
    /// indexes the palette with a bounds check and needs neither.
    const UNCHECKED_GATHER: bool = false;
    /// With `UNCHECKED_GATHER`: whether [`Gather::new`] range-checks a block's slots with
    /// one maximum over all of them (one compare and select for the block) instead of
    /// one per slot. Either is sound; which is faster depends on the backend
    /// (ARCHITECTURE.md, measured alternatives).
    const ONE_RANGE_CHECK: bool = false;
    /// Slot `k`'s palette matrix for lane `i` of a block, in registers. The default is
    /// a bounds-checked index; backends may override it with an unchecked load at
    /// [`Gather::offset`], which [`Gather`]'s invariant makes sound.
    #[inline(always)]
    fn gather<J: crate::streams::JointIndex, const K: usize>(
        self,
        g: &Gather<'_, Self, J, K>,
        k: usize,
        i: usize,
    ) -> Self::M {
        self.mat_load(g.matrix(k, i))
    }
    /// A block's blended matrices in lane order: for each lane `i`,
    /// `w[0][i]·K[j_0] + w[1][i]·K[j_1] + …` in slot order, element by element (the
    /// contract's step 2), then transposed as [`Simd::transpose`] does. The default,
    /// [`blend_vertices`], blends vertex by vertex; a backend may interleave the same
    /// operations differently (slot by slot across the block, say), never reorder a
    /// vertex's sum: the same operations on the same values give the same bits.
    #[inline(always)]
    fn blend<J: crate::streams::JointIndex, const K: usize>(
        self,
        g: &Gather<'_, Self, J, K>,
        w: &[Self::Wts; K],
    ) -> [Self::F; 12] {
        blend_vertices(self, g, w)
    }
    /// Builds `LANES` matrices with `f(0)`, …, `f(LANES − 1)` and transposes them into
    /// twelve lane vectors (see the module docs for the exact contract).
    fn transpose(self, f: impl FnMut(usize) -> Self::M) -> [Self::F; 12];

    /// Writes the block's vertices as records: for each lane `i`, the `C` floats
    /// `cols[0][i]`, …, `cols[C − 1][i]` as `4·C` native-endian bytes at
    /// `dst[i · stride..]`, and no other byte, with one exception: when records are
    /// packed (`stride == 4·C`) and `dst` holds more than the block's records, the bytes
    /// after the last one (inside `dst`) may be overwritten with anything, since they
    /// belong to the next vertex's record, which the kernel writes later (it writes every
    /// record of `dst`, in vertex order). Panics (before writing) unless
    /// `dst.len() ≥ (LANES − 1) · stride + 4·C` and `stride ≥ 4·C` ([`check_records`]):
    /// the kernel never passes a shorter slice. The SIMD backends share
    /// `backend::put_records` (shuffles and wide stores, moving bits only); there is no
    /// default, because a column-by-column copy through the stack measured slower than
    /// the staged path it replaced (ARCHITECTURE.md, measured alternatives).
    fn put_records<const C: usize>(self, cols: &[Self::F; C], dst: &mut [u8], stride: usize);
}

/// [`Simd::put_records`]' precondition: `LANES` records of `stride` bytes (the last
/// one `4·C` bytes at least) fit in `len` bytes, and a record's `C` floats fit in its
/// stride. The backends' unchecked stores rely on it.
#[inline(always)]
pub(crate) fn check_records(lanes: usize, c: usize, len: usize, stride: usize) {
    assert!(
        stride >= 4 * c && len >= (lanes - 1).saturating_mul(stride).saturating_add(4 * c),
        "record block out of bounds"
    );
}

/// [`Simd::blend`] vertex by vertex: each vertex's matrix is blended in registers, then
/// the block's matrices are transposed.
#[inline(always)]
pub(crate) fn blend_vertices<S: Simd, J: crate::streams::JointIndex, const K: usize>(
    s: S,
    g: &Gather<'_, S, J, K>,
    w: &[S::Wts; K],
) -> [S::F; 12] {
    s.transpose(
        #[inline(always)]
        |i| {
            let mut acc = s.mat_scale(s.gather(g, 0, i), w[0].as_ref()[i]);
            // Slot order is the contract's summation order; `k` indexes two arrays.
            #[allow(clippy::needless_range_loop)]
            for k in 1..K {
                acc = s.mat_add(acc, s.mat_scale(s.gather(g, k, i), w[k].as_ref()[i]));
            }
            acc
        },
    )
}

/// [`Simd::blend`] slot by slot across the block, each vertex's matrix in registers as
/// [`Simd::transpose`] takes it: slot 0's `LANES` scaled entries, then each further
/// slot's added, so only one slot's joint and weight planes are in use at a time.
/// `entry(k, i)` loads slot `k`'s entry for lane `i`; `L` is `S::LANES`. Per vertex the
/// operations are [`blend_vertices`]'s, in the same order.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
#[inline(always)]
pub(crate) fn blend_slots<S: Simd, const K: usize, const L: usize>(
    s: S,
    w: &[S::Wts; K],
    entry: impl Fn(usize, usize) -> S::M,
) -> [S::F; 12] {
    // `L` is `S::LANES`, as an array length (a `[S::M; MAX_LANES]` with the spare
    // lanes dead was not kept in registers in the largest instances).
    const { assert!(L == S::LANES) };
    let first = s.mat_scale(entry(0, 0), w[0].as_ref()[0]);
    let mut acc = [first; L];
    for (i, a) in acc.iter_mut().enumerate().skip(1) {
        *a = s.mat_scale(entry(0, i), w[0].as_ref()[i]);
    }
    unrolled_slots::<K>(
        #[inline(always)]
        |k| {
            for (i, a) in acc.iter_mut().enumerate() {
                *a = s.mat_add(*a, s.mat_scale(entry(k, i), w[k].as_ref()[i]));
            }
        },
    );
    s.transpose(
        #[inline(always)]
        |i| acc[i],
    )
}

/// [`Simd::blend`] slot by slot ([`blend_slots`]) from `from` slots on, vertex by vertex
/// ([`blend_vertices`]) below: where each backend's measurements put the crossover.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
#[inline(always)]
pub(crate) fn blend_slots_from<
    S: Simd,
    J: crate::streams::JointIndex,
    const K: usize,
    const L: usize,
>(
    s: S,
    g: &Gather<'_, S, J, K>,
    w: &[S::Wts; K],
    from: usize,
    entry: impl Fn(usize, usize) -> S::M,
) -> [S::F; 12] {
    if K < from { blend_vertices(s, g, w) } else { blend_slots::<S, K, L>(s, w, entry) }
}

/// `f(1)`, …, `f(K − 1)`, unrolled by hand: a slot of a whole block is more code than
/// LLVM's full-unroll threshold, and as a loop its accumulators went through the stack.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
#[inline(always)]
pub(crate) fn unrolled_slots<const K: usize>(mut f: impl FnMut(usize)) {
    const { assert!(K <= crate::streams::MAX_INFLUENCES) };
    macro_rules! slots {
        ($($k:literal)*) => {$(
            if $k < K {
                f($k);
            }
        )*};
    }
    slots!(1 2 3 4 5 6 7);
}

/// A block's joints, ready to address the palette: for each of `K` slots the block's
/// `LANES` joint indices. When `S::UNCHECKED_GATHER`, **every index is guaranteed to lie
/// inside `palette`**: the fields are private and [`Gather::new`] checks each slot's
/// block against the palette (one vectorised maximum per slot, or one over all slots),
/// so the guarantee holds for every value of this type and backends rely on it to load
/// without a bounds check.
///
/// Joints were validated against the palette before the kernel runs, so the check
/// always passes. Were it ever to fail (a validation bug), that slot (with one check
/// per block, every slot) reads joint 0 in every lane instead: the output is then
/// wrong but every load stays in bounds. The
/// scalar reference indexes with a bounds check and would panic on the same data, so
/// the fuzz target, which compares every backend with it, would report such a bug.
///
/// The check per block replaces a clamp per influence: the per-influence work is then
/// one load of the joint and one shift (×64) for the address on the integer units,
/// which are otherwise idle while the vector units blend (computing offsets
/// with vector instructions and extracting them to addresses cost vector-unit
/// shuffles instead; see ARCHITECTURE.md).
pub(crate) struct Gather<'p, S, J, const K: usize, E = JointMatrix> {
    palette: &'p [E],
    joints: [&'p [J]; K],
    _s: core::marker::PhantomData<S>,
}

/// Joint indices for a slot whose block failed the range check: joint 0 in every lane.
static ZEROS: [u16; MAX_LANES] = [0; MAX_LANES];

impl<'p, S: Simd, J: crate::streams::JointIndex, const K: usize, E: PaletteEntry>
    Gather<'p, S, J, K, E>
{
    /// The block's joints of each slot (each holds at least `S::LANES` entries), checked
    /// against the palette when `S::UNCHECKED_GATHER`; `None` for an empty palette.
    #[inline(always)]
    pub(crate) fn new(palette: &'p [E], joints: &[&'p [J]; K]) -> Option<Self> {
        let last = palette.len().checked_sub(1)?;
        let mut checked: [&'p [J]; K] = [&[]; K];
        // 32 zero bytes: at least `LANES` joints of either type.
        let zeros = &bytemuck::cast_slice::<u16, J>(&ZEROS)[..S::LANES];
        let block_max = |j: &[J]| j.iter().fold(0, |m, j| m.max(j.index()));
        if S::UNCHECKED_GATHER && S::ONE_RANGE_CHECK {
            // One maximum over every slot's block: one check, and all slots read joint 0
            // should it fail.
            let mut max = 0;
            for (c, j) in checked.iter_mut().zip(joints) {
                *c = &j[..S::LANES];
                max = max.max(block_max(c));
            }
            if max > last {
                checked = [zeros; K];
            }
        } else {
            for (c, j) in checked.iter_mut().zip(joints) {
                let j = &j[..S::LANES];
                *c = if !S::UNCHECKED_GATHER || block_max(j) <= last { j } else { zeros };
            }
        }
        Some(Self { palette, joints: checked, _s: core::marker::PhantomData })
    }

    /// The palette the joints index.
    #[cfg_attr(
        not(any(target_arch = "x86_64", target_arch = "aarch64", target_feature = "simd128")),
        allow(dead_code)
    )]
    #[inline(always)]
    pub(crate) fn palette(&self) -> &'p [E] {
        self.palette
    }

    /// Joint index of slot `k`, lane `i`.
    #[inline(always)]
    fn joint(&self, k: usize, i: usize) -> usize {
        self.joints[k][i].index()
    }

    /// Byte offset of slot `k`, lane `i` into the palette: always
    /// `≤ size_of::<E>() · (palette.len() − 1)`. Only backends with `UNCHECKED_GATHER` may ask
    /// (a compile-time check): for the others the block was not range-checked.
    #[cfg_attr(
        not(any(target_arch = "x86_64", target_arch = "aarch64", target_feature = "simd128")),
        allow(dead_code)
    )]
    #[inline(always)]
    pub(crate) fn offset(&self, k: usize, i: usize) -> usize {
        const { assert!(S::UNCHECKED_GATHER) };
        self.joint(k, i) * core::mem::size_of::<E>()
    }

    /// The palette entry of slot `k`, lane `i` (bounds-checked).
    #[inline(always)]
    pub(crate) fn matrix(&self, k: usize, i: usize) -> &'p E {
        &self.palette[self.joint(k, i)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::scalar::Scalar;

    /// Four entries; entry `j` holds `j` in every element.
    fn palette() -> [JointMatrix; 4] {
        core::array::from_fn(|j| JointMatrix::from_rows([[j as f32; 4]; 3]))
    }

    #[test]
    fn empty_palette_gives_no_gather() {
        let joints: [&[u16]; 1] = [&[0]];
        assert!(Gather::<Scalar, u16, 1>::new(&[], &joints).is_none());
    }

    #[test]
    fn bounds_checked_gather_indexes_the_palette() {
        let pal = palette();
        let joints: [&[u8]; 2] = [&[3], &[1]];
        let g = Gather::<Scalar, u8, 2>::new(&pal, &joints).unwrap();
        assert_eq!(g.matrix(0, 0).rows[0][0], 3.0);
        assert_eq!(g.matrix(1, 0).rows[2][3], 1.0);
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn unchecked_gather_offsets_are_in_bounds_even_for_unvalidated_joints() {
        use crate::backend::x86_64::Sse2;
        let pal = palette();
        // Slot 0 is in range; slot 1 reaches past the palette (validation rules that
        // out before the kernel runs), so it reads joint 0 in every lane.
        for joints in
            [[&[0u16, 3, 2, 1][..], &[1, 4, 1, 1][..]], [&[0, 3, 2, 1], &[1, 1, 1, u16::MAX]]]
        {
            let g = Gather::<Sse2, u16, 2>::new(&pal, &joints).unwrap();
            let slot = |k| core::array::from_fn::<_, 4, _>(|i| g.offset(k, i));
            assert_eq!(slot(0), [0, 3 * 64, 2 * 64, 64]);
            assert_eq!(slot(1), [0; 4]);
        }
        let joints: [&[u8]; 1] = [&[3, 3, 0, 4]];
        let g = Gather::<Sse2, u8, 1>::new(&pal, &joints).unwrap();
        assert_eq!(core::array::from_fn::<_, 4, _>(|i| g.offset(0, i)), [0; 4]);
    }

    /// AVX2 checks a block's slots with one maximum (`ONE_RANGE_CHECK`): in range, every
    /// offset is its joint's; one joint past the palette in any slot sends every slot
    /// of the block to joint 0.
    #[cfg(all(target_arch = "x86_64", feature = "std"))]
    #[test]
    fn one_range_check_covers_every_slot_of_the_block() {
        use crate::backend::x86_64::Avx2;
        if Avx2::new().is_none() {
            return;
        }
        let pal = palette();
        let ok: [&[u16]; 2] = [&[0, 1, 2, 3, 3, 2, 1, 0], &[3, 3, 3, 3, 0, 0, 0, 1]];
        let g = Gather::<Avx2, u16, 2>::new(&pal, &ok).unwrap();
        let slot =
            |g: &Gather<'_, Avx2, u16, 2>, k| core::array::from_fn::<_, 8, _>(|i| g.offset(k, i));
        assert_eq!(slot(&g, 0), [0, 1, 2, 3, 3, 2, 1, 0].map(|j| j * 64));
        assert_eq!(slot(&g, 1), [3, 3, 3, 3, 0, 0, 0, 1].map(|j| j * 64));
        let bad: [&[u16]; 2] = [&[0, 1, 2, 3, 3, 2, 1, 0], &[3, 3, 3, 3, 0, 0, 4, 1]];
        let g = Gather::<Avx2, u16, 2>::new(&pal, &bad).unwrap();
        assert_eq!(slot(&g, 0), [0; 8]);
        assert_eq!(slot(&g, 1), [0; 8]);
    }
}
