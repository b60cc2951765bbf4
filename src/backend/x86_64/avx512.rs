//! AVX-512F: 16 lanes. The blended matrix is one `__m512` (its 12 floats and, blended
//! along and never used, the entry's bottom row: one aligned load of the 64-byte entry
//! per influence); a block's sixteen matrices are transposed
//! in two stages: in-lane 4×4 unpacks within groups of four vertices, then 128-bit
//! block shuffles across the groups. From six slots on the block is blended slot by
//! slot (`Simd::blend`).

use core::arch::x86_64::*;

use crate::lanes::{Gather, Simd};
use crate::palette::{DualQuat, JointMatrix};
use crate::streams::JointIndex;

/// Proof that the CPU has AVX-512F.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx512(());

super::x86_token!(Avx512, "avx512f");

/// In-lane 4×4 transposes: every 128-bit block of the four inputs is transposed on its
/// own, so block q of output c holds column c of row q for the four vertices.
#[inline(always)]
fn transpose4x4(_proof: Avx512, a: __m512, b: __m512, c: __m512, d: __m512) -> [__m512; 4] {
    // SAFETY: `_proof` is a token, which exists only when the CPU has AVX-512F.
    unsafe {
        let t0 = _mm512_castps_pd(_mm512_unpacklo_ps(a, b));
        let t1 = _mm512_castps_pd(_mm512_unpackhi_ps(a, b));
        let t2 = _mm512_castps_pd(_mm512_unpacklo_ps(c, d));
        let t3 = _mm512_castps_pd(_mm512_unpackhi_ps(c, d));
        [
            _mm512_castpd_ps(_mm512_unpacklo_pd(t0, t2)),
            _mm512_castpd_ps(_mm512_unpackhi_pd(t0, t2)),
            _mm512_castpd_ps(_mm512_unpacklo_pd(t1, t3)),
            _mm512_castpd_ps(_mm512_unpackhi_pd(t1, t3)),
        ]
    }
}

/// `[entry j | j + 4 | j + 8 | j + 12]`'s real parts (`half` 0) or dual parts
/// (`half` 4): four aligned 128-bit loads in one register.
#[inline(always)]
fn dq_blocks<J: JointIndex>(
    _proof: Avx512,
    g: &Gather<'_, Avx512, J, 1, DualQuat>,
    j: usize,
    half: usize,
) -> __m512 {
    let base = g.palette().as_ptr().cast::<u8>();
    let [a, b, c, d] = [j, j + 4, j + 8, j + 12].map(|i| g.offset(0, i));
    // SAFETY: `Gather` puts each 32-byte, 16-aligned entry inside the palette, so every
    // aligned 128-bit load (+0, +16 bytes) is in bounds; `_proof` proves AVX-512F.
    unsafe {
        let load = |o: usize| _mm_load_ps(base.add(o).cast::<f32>().add(half));
        let v = _mm512_castps128_ps512(load(a));
        let v = _mm512_insertf32x4::<1>(v, load(b));
        let v = _mm512_insertf32x4::<2>(v, load(c));
        _mm512_insertf32x4::<3>(v, load(d))
    }
}

/// Slot `k`'s palette entry for lane `i`, its offset behind the barrier of
/// [`super::opaque_entry_ptr`] when `opaque` (the slot-by-slot blend) or as
/// [`super::entry_ptr`] gives it.
#[inline(always)]
fn palette_entry<J: JointIndex, const K: usize>(
    _proof: Avx512,
    g: &Gather<'_, Avx512, J, K>,
    k: usize,
    i: usize,
    opaque: bool,
) -> __m512 {
    let m = if opaque { super::opaque_entry_ptr(g, k, i) } else { super::entry_ptr(g, k, i) };
    // SAFETY: `Gather` guarantees the offset addresses a whole 64-byte entry inside the
    // palette, 64-byte aligned. The token proves AVX-512F.
    unsafe { _mm512_load_ps(m) }
}

impl Simd for Avx512 {
    const LANES: usize = 16;
    type Wts = [f32; 16];
    type F = __m512;
    type M = __m512;

    #[inline(always)]
    fn load(self, src: &[f32]) -> __m512 {
        let src = &src[..16];
        // SAFETY: `src` has 16 floats; loadu has no alignment requirement; the token
        // proves AVX-512F.
        unsafe { _mm512_loadu_ps(src.as_ptr()) }
    }
    #[inline(always)]
    fn store(self, v: __m512, dst: &mut [f32]) {
        let dst = &mut dst[..16];
        // SAFETY: `dst` has room for 16 floats; storeu has no alignment requirement.
        unsafe { _mm512_storeu_ps(dst.as_mut_ptr(), v) }
    }
    #[inline(always)]
    fn add(self, a: __m512, b: __m512) -> __m512 {
        // SAFETY: the token proves AVX-512F.
        unsafe { _mm512_add_ps(a, b) }
    }
    #[inline(always)]
    fn sub(self, a: __m512, b: __m512) -> __m512 {
        // SAFETY: the token proves AVX-512F.
        unsafe { _mm512_sub_ps(a, b) }
    }
    #[inline(always)]
    fn mul(self, a: __m512, b: __m512) -> __m512 {
        // SAFETY: the token proves AVX-512F.
        unsafe { _mm512_mul_ps(a, b) }
    }
    #[inline(always)]
    fn div(self, a: __m512, b: __m512) -> __m512 {
        // SAFETY: the token proves AVX-512F.
        unsafe { _mm512_div_ps(a, b) }
    }
    #[inline(always)]
    fn sqrt(self, a: __m512) -> __m512 {
        // SAFETY: the token proves AVX-512F.
        unsafe { _mm512_sqrt_ps(a) }
    }
    #[inline(always)]
    fn select_positive(self, test: __m512, a: __m512, b: __m512) -> __m512 {
        // SAFETY: the token proves AVX-512F.
        unsafe {
            let m = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(test, _mm512_setzero_ps());
            _mm512_mask_blend_ps(m, b, a)
        }
    }
    #[inline(always)]
    fn min(self, x: __m512, acc: __m512) -> __m512 {
        // SAFETY: the token proves AVX-512F. `vminps` returns its second operand unless
        // the first is smaller (NaN and equal zeros keep `acc`).
        unsafe { _mm512_min_ps(x, acc) }
    }
    #[inline(always)]
    fn max(self, x: __m512, acc: __m512) -> __m512 {
        // SAFETY: the token proves AVX-512F; `vmaxps` keeps `acc` unless `x` is greater.
        unsafe { _mm512_max_ps(x, acc) }
    }
    #[inline(always)]
    fn mat_load(self, m: &JointMatrix) -> __m512 {
        // SAFETY: `m` is a whole 64-byte entry, 64-byte aligned (its type's alignment),
        // read through a pointer to all of it. The token proves AVX-512F.
        unsafe { _mm512_load_ps(core::ptr::from_ref(m).cast::<f32>()) }
    }
    const UNCHECKED_GATHER: bool = true;
    #[inline(always)]
    fn gather<J: JointIndex, const K: usize>(
        self,
        g: &Gather<'_, Self, J, K>,
        k: usize,
        i: usize,
    ) -> __m512 {
        palette_entry(self, g, k, i, false)
    }
    #[inline(always)]
    fn mat_scale(self, m: __m512, w: f32) -> __m512 {
        // SAFETY: the token proves AVX-512F.
        unsafe { _mm512_mul_ps(m, _mm512_set1_ps(w)) }
    }
    #[inline(always)]
    fn mat_add(self, a: __m512, b: __m512) -> __m512 {
        // SAFETY: the token proves AVX-512F.
        unsafe { _mm512_add_ps(a, b) }
    }
    #[inline(always)]
    fn dq_transpose<J: JointIndex>(self, g: &Gather<'_, Self, J, 1, DualQuat>) -> [__m512; 8] {
        // Vertices j, j + 4, j + 8 and j + 12 share a register, one 128-bit block each
        // (real parts, then dual parts); the in-lane 4×4 transposes then leave component
        // c of vertices 4q…4q + 3 in block q: lane order. The AVX2 scheme, one block
        // wider.
        let r = transpose4x4(
            self,
            dq_blocks(self, g, 0, 0),
            dq_blocks(self, g, 1, 0),
            dq_blocks(self, g, 2, 0),
            dq_blocks(self, g, 3, 0),
        );
        let d = transpose4x4(
            self,
            dq_blocks(self, g, 0, 4),
            dq_blocks(self, g, 1, 4),
            dq_blocks(self, g, 2, 4),
            dq_blocks(self, g, 3, 4),
        );
        [r[0], r[1], r[2], r[3], d[0], d[1], d[2], d[3]]
    }
    // From six slots on, slot by slot across the block (sixteen accumulators, one
    // `__m512` per vertex as `transpose` takes them): one slot's planes in use at a time.
    // With four, vertex by vertex measured faster (ARCHITECTURE.md, measured
    // alternatives); thirty-two registers spill less than AVX2's sixteen.
    #[inline(always)]
    fn blend<J: JointIndex, const K: usize>(
        self,
        g: &Gather<'_, Self, J, K>,
        w: &[[f32; 16]; K],
    ) -> [__m512; 12] {
        crate::lanes::blend_slots_from::<Self, J, K, 16>(
            self,
            g,
            w,
            6,
            #[inline(always)]
            |k, i| palette_entry(self, g, k, i, true),
        )
    }
    #[inline(always)]
    fn put_records<const C: usize>(self, cols: &[__m512; C], dst: &mut [u8], stride: usize) {
        crate::backend::put_records::<__m512, __m128, C, 4>(
            cols,
            dst,
            stride,
            #[inline(always)]
            |a, b, c, d| transpose4x4(self, a, b, c, d),
            #[inline(always)]
            // SAFETY: `self` is a token, which exists only when the CPU has AVX-512F.
            |a, b| unsafe { (_mm512_unpacklo_ps(a, b), _mm512_unpackhi_ps(a, b)) },
            #[inline(always)]
            // SAFETY: as above.
            |v, q| unsafe {
                match q {
                    0 => _mm512_castps512_ps128(v),
                    1 => _mm512_extractf32x4_ps::<1>(v),
                    2 => _mm512_extractf32x4_ps::<2>(v),
                    _ => _mm512_extractf32x4_ps::<3>(v),
                }
            },
        );
    }
    #[inline(always)]
    fn transpose(self, mut f: impl FnMut(usize) -> __m512) -> [__m512; 12] {
        let m = [
            f(0),
            f(1),
            f(2),
            f(3),
            f(4),
            f(5),
            f(6),
            f(7),
            f(8),
            f(9),
            f(10),
            f(11),
            f(12),
            f(13),
            f(14),
            f(15),
        ];
        // Stage 1: g[grp][c] has, in 128-bit block q, column c of row q for the four
        // vertices of group grp (block 3 is padding).
        let g = [
            transpose4x4(self, m[0], m[1], m[2], m[3]),
            transpose4x4(self, m[4], m[5], m[6], m[7]),
            transpose4x4(self, m[8], m[9], m[10], m[11]),
            transpose4x4(self, m[12], m[13], m[14], m[15]),
        ];
        let mut out = [m[0]; 12];
        // SAFETY: the token proves AVX-512F.
        unsafe {
            for c in 0..4 {
                // Blocks (0, 1) of groups 0|1 and 2|3, then pick block 0 or 1 of each.
                let lo01 = _mm512_shuffle_f32x4::<0b01_00_01_00>(g[0][c], g[1][c]);
                let lo23 = _mm512_shuffle_f32x4::<0b01_00_01_00>(g[2][c], g[3][c]);
                let hi01 = _mm512_shuffle_f32x4::<0b11_10_11_10>(g[0][c], g[1][c]);
                let hi23 = _mm512_shuffle_f32x4::<0b11_10_11_10>(g[2][c], g[3][c]);
                out[c] = _mm512_shuffle_f32x4::<0b10_00_10_00>(lo01, lo23);
                out[4 + c] = _mm512_shuffle_f32x4::<0b11_01_11_01>(lo01, lo23);
                out[8 + c] = _mm512_shuffle_f32x4::<0b10_00_10_00>(hi01, hi23);
            }
        }
        out
    }
}
