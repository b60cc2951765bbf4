//! AVX2: 8 lanes. The blended matrix is rows 0–1 in one `__m256` and row 2 in a
//! `__m128` (12 floats, no padding); a block's eight matrices are transposed with
//! in-lane 4×4 unpacks and one cross-lane permute per output. From four slots on the
//! block is blended slot by slot, rows 2 of vertices `i` and `i + 4` sharing a register
//! (`Simd::blend`), and its joints are range-checked once for all slots.

use core::arch::x86_64::*;

use crate::lanes::{Gather, Simd};
use crate::palette::{DualQuat, JointMatrix};
use crate::streams::JointIndex;

/// Proof that the CPU has AVX2.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx2(());

super::x86_token!(Avx2, "avx2");

/// In-lane 4×4 transposes of `[a, b, c, d]`: each 128-bit half is transposed on its own.
#[inline(always)]
fn transpose4x2(_proof: Avx2, a: __m256, b: __m256, c: __m256, d: __m256) -> [__m256; 4] {
    // SAFETY: `_proof` is a token, which exists only when the CPU has AVX2.
    unsafe {
        let t0 = _mm256_unpacklo_ps(a, b);
        let t1 = _mm256_unpackhi_ps(a, b);
        let t2 = _mm256_unpacklo_ps(c, d);
        let t3 = _mm256_unpackhi_ps(c, d);
        let (t0, t1, t2, t3) = (
            _mm256_castps_pd(t0),
            _mm256_castps_pd(t1),
            _mm256_castps_pd(t2),
            _mm256_castps_pd(t3),
        );
        [
            _mm256_castpd_ps(_mm256_unpacklo_pd(t0, t2)),
            _mm256_castpd_ps(_mm256_unpackhi_pd(t0, t2)),
            _mm256_castpd_ps(_mm256_unpacklo_pd(t1, t3)),
            _mm256_castpd_ps(_mm256_unpackhi_pd(t1, t3)),
        ]
    }
}

/// Vertex `lo`'s and vertex `hi`'s matrices as their row-0–1 halves and one register
/// `[lo row 2 | hi row 2]`.
#[inline(always)]
fn pair(_proof: Avx2, lo: (__m256, __m128), hi: (__m256, __m128)) -> (__m256, __m256, __m256) {
    // SAFETY: `_proof` is a token, which exists only when the CPU has AVX2.
    (lo.0, hi.0, unsafe { _mm256_set_m128(hi.1, lo.1) })
}

/// `[entry i | entry i + 4]`'s real parts (`half` 0) or dual parts (`half` 4): two
/// aligned 128-bit loads in one register.
#[inline(always)]
fn dq_halves<J: JointIndex>(
    _proof: Avx2,
    g: &Gather<'_, Avx2, J, 1, DualQuat>,
    i: usize,
    half: usize,
) -> __m256 {
    // SAFETY: `Gather` puts each 32-byte, 16-aligned entry inside the palette, so both
    // aligned 128-bit loads (+0, +16 bytes) are in bounds; `_proof` proves AVX2.
    unsafe {
        let lo = _mm_load_ps(super::entry_ptr(g, 0, i).add(half));
        let hi = _mm_load_ps(super::entry_ptr(g, 0, i + 4).add(half));
        _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo), hi)
    }
}

/// Slot `k`'s entries for vertices `i` and `i + 4` as the block arrangement holds them:
/// vertex `i`'s rows 0–1, vertex `i + 4`'s rows 0–1, and `[row 2 of i | row 2 of i + 4]`.
#[inline(always)]
fn block_entries<J: JointIndex, const K: usize>(
    _proof: Avx2,
    g: &Gather<'_, Avx2, J, K>,
    k: usize,
    i: usize,
) -> [__m256; 3] {
    // SAFETY: `Gather` guarantees each offset addresses a whole 64-byte entry inside the
    // palette (64-byte aligned: row 2 loads aligned); the token proves AVX.
    unsafe {
        let (lo, hi) = (super::opaque_entry_ptr(g, k, i), super::opaque_entry_ptr(g, k, i + 4));
        let r2 = _mm256_insertf128_ps::<1>(
            _mm256_castps128_ps256(_mm_load_ps(lo.add(8))),
            _mm_load_ps(hi.add(8)),
        );
        [_mm256_loadu_ps(lo), _mm256_loadu_ps(hi), r2]
    }
}

/// The weights of vertices `i` and `i + 4` as the block arrangement multiplies them:
/// `w_i` in every lane, `w_{i+4}` in every lane, and `[w_i ×4 | w_{i+4} ×4]`.
#[inline(always)]
fn block_weights(_proof: Avx2, w: &[f32; 8], i: usize) -> [__m256; 3] {
    // SAFETY: the token proves AVX.
    unsafe {
        let (lo, hi) = (_mm256_set1_ps(w[i]), _mm256_set1_ps(w[i + 4]));
        [lo, hi, _mm256_blend_ps::<0xF0>(lo, hi)]
    }
}

/// Eight vertices' rows 0–1 (`r01[i]`) and their rows 2 paired (`r2[i]` = `[row 2 of i |
/// row 2 of i + 4]`) to twelve lane vectors, element `e` of vertex `i` in lane `i` of
/// result `e`.
#[inline(always)]
fn transpose_paired(proof: Avx2, r01: [__m256; 8], r2: [__m256; 4]) -> [__m256; 12] {
    // Rows 0–1: vertex i is [row0 | row1]; transposing vertices 0–3 and 4–7 in lane
    // gives [row0 col c | row1 col c] per group; a permute joins the groups.
    let a = transpose4x2(proof, r01[0], r01[1], r01[2], r01[3]);
    let b = transpose4x2(proof, r01[4], r01[5], r01[6], r01[7]);
    // Row 2: lane halves already hold vertex i and i + 4; one in-lane transpose.
    let r2 = transpose4x2(proof, r2[0], r2[1], r2[2], r2[3]);
    // SAFETY: the token proves AVX2.
    unsafe {
        [
            _mm256_permute2f128_ps::<0x20>(a[0], b[0]),
            _mm256_permute2f128_ps::<0x20>(a[1], b[1]),
            _mm256_permute2f128_ps::<0x20>(a[2], b[2]),
            _mm256_permute2f128_ps::<0x20>(a[3], b[3]),
            _mm256_permute2f128_ps::<0x31>(a[0], b[0]),
            _mm256_permute2f128_ps::<0x31>(a[1], b[1]),
            _mm256_permute2f128_ps::<0x31>(a[2], b[2]),
            _mm256_permute2f128_ps::<0x31>(a[3], b[3]),
            r2[0],
            r2[1],
            r2[2],
            r2[3],
        ]
    }
}

impl Simd for Avx2 {
    const LANES: usize = 8;
    type Wts = [f32; 8];
    type F = __m256;
    type M = (__m256, __m128);

    #[inline(always)]
    fn load(self, src: &[f32]) -> __m256 {
        let src = &src[..8];
        // SAFETY: `src` has 8 floats; loadu has no alignment requirement; the token
        // proves AVX.
        unsafe { _mm256_loadu_ps(src.as_ptr()) }
    }
    #[inline(always)]
    fn store(self, v: __m256, dst: &mut [f32]) {
        let dst = &mut dst[..8];
        // SAFETY: `dst` has room for 8 floats; storeu has no alignment requirement.
        unsafe { _mm256_storeu_ps(dst.as_mut_ptr(), v) }
    }
    #[inline(always)]
    fn add(self, a: __m256, b: __m256) -> __m256 {
        // SAFETY: the token proves AVX2.
        unsafe { _mm256_add_ps(a, b) }
    }
    #[inline(always)]
    fn sub(self, a: __m256, b: __m256) -> __m256 {
        // SAFETY: the token proves AVX2.
        unsafe { _mm256_sub_ps(a, b) }
    }
    #[inline(always)]
    fn mul(self, a: __m256, b: __m256) -> __m256 {
        // SAFETY: the token proves AVX2.
        unsafe { _mm256_mul_ps(a, b) }
    }
    #[inline(always)]
    fn div(self, a: __m256, b: __m256) -> __m256 {
        // SAFETY: the token proves AVX2.
        unsafe { _mm256_div_ps(a, b) }
    }
    #[inline(always)]
    fn sqrt(self, a: __m256) -> __m256 {
        // SAFETY: the token proves AVX2.
        unsafe { _mm256_sqrt_ps(a) }
    }
    #[inline(always)]
    fn select_positive(self, test: __m256, a: __m256, b: __m256) -> __m256 {
        // SAFETY: the token proves AVX2.
        unsafe {
            let m = _mm256_cmp_ps::<_CMP_GT_OQ>(test, _mm256_setzero_ps());
            _mm256_blendv_ps(b, a, m)
        }
    }
    #[inline(always)]
    fn min(self, x: __m256, acc: __m256) -> __m256 {
        // SAFETY: the token proves AVX2. `vminps` returns its second operand unless the
        // first is smaller (NaN and equal zeros keep `acc`).
        unsafe { _mm256_min_ps(x, acc) }
    }
    #[inline(always)]
    fn max(self, x: __m256, acc: __m256) -> __m256 {
        // SAFETY: the token proves AVX2; `vmaxps` keeps `acc` unless `x` is greater.
        unsafe { _mm256_max_ps(x, acc) }
    }
    #[inline(always)]
    fn mat_load(self, m: &JointMatrix) -> (__m256, __m128) {
        let r = &m.rows;
        // SAFETY: rows 0–1 are 8 contiguous floats (loadu: any alignment); row 2 is 4
        // floats at a 16-byte aligned offset; the token proves AVX.
        unsafe { (_mm256_loadu_ps(r[0].as_ptr()), _mm_load_ps(r[2].as_ptr())) }
    }
    const UNCHECKED_GATHER: bool = true;
    // One range check per block: 1.08–1.18× at K = 4 and 8 (ARCHITECTURE.md).
    const ONE_RANGE_CHECK: bool = true;
    #[inline(always)]
    fn gather<J: JointIndex, const K: usize>(
        self,
        g: &Gather<'_, Self, J, K>,
        k: usize,
        i: usize,
    ) -> (__m256, __m128) {
        // SAFETY: `Gather` guarantees the offset addresses a whole 64-byte entry inside
        // the palette (64-byte aligned); the token proves AVX.
        unsafe {
            let m = super::entry_ptr(g, k, i);
            (_mm256_loadu_ps(m), _mm_load_ps(m.add(8)))
        }
    }
    #[inline(always)]
    fn mat_scale(self, m: (__m256, __m128), w: f32) -> (__m256, __m128) {
        // SAFETY: the token proves AVX2.
        unsafe { (_mm256_mul_ps(m.0, _mm256_set1_ps(w)), _mm_mul_ps(m.1, _mm_set1_ps(w))) }
    }
    #[inline(always)]
    fn mat_add(self, a: (__m256, __m128), b: (__m256, __m128)) -> (__m256, __m128) {
        // SAFETY: the token proves AVX2.
        unsafe { (_mm256_add_ps(a.0, b.0), _mm_add_ps(a.1, b.1)) }
    }
    #[inline(always)]
    fn dq_transpose<J: JointIndex>(self, g: &Gather<'_, Self, J, 1, DualQuat>) -> [__m256; 8] {
        // Vertex i's and vertex i + 4's real parts (then dual parts) share a register,
        // one 128-bit half each; an in-lane 4×4 transpose then leaves component c of
        // vertices 0–3 in the low half and of 4–7 in the high half: lane order.
        let r = transpose4x2(
            self,
            dq_halves(self, g, 0, 0),
            dq_halves(self, g, 1, 0),
            dq_halves(self, g, 2, 0),
            dq_halves(self, g, 3, 0),
        );
        let d = transpose4x2(
            self,
            dq_halves(self, g, 0, 4),
            dq_halves(self, g, 1, 4),
            dq_halves(self, g, 2, 4),
            dq_halves(self, g, 3, 4),
        );
        [r[0], r[1], r[2], r[3], d[0], d[1], d[2], d[3]]
    }
    // From four slots on, the block is blended slot by slot: the twelve accumulators
    // are `[v0, …, v7, p0, …, p3]`, vertex `i`'s rows 0–1 in `v_i` and `[row 2 of i |
    // row 2 of i + 4]` in `p_i` (the arrangement `transpose` pairs its inputs into),
    // so only one slot's joint and weight planes are in use at a time. Vertex by
    // vertex, the `2·K` plane pointers and `K` offsets of a vertex were all live at
    // once and went through the stack (ARCHITECTURE.md, the bound table); with two or
    // three slots vertex by vertex measured faster. (Folding the loads, broadcasts and
    // multiplies of a pair into one helper returning the products cost 2–4 instructions
    // per vertex in callgrind, K=4 and 8: LLVM scheduled it worse.)
    #[inline(always)]
    fn blend<J: JointIndex, const K: usize>(
        self,
        g: &Gather<'_, Self, J, K>,
        w: &[[f32; 8]; K],
    ) -> [__m256; 12] {
        if K < 4 {
            return crate::lanes::blend_vertices(self, g, w);
        }
        let mut acc = [self.splat(0.0); 12];
        for i in 0..4 {
            let (e, wt) = (block_entries(self, g, 0, i), block_weights(self, &w[0], i));
            acc[i] = self.mul(e[0], wt[0]);
            acc[i + 4] = self.mul(e[1], wt[1]);
            acc[8 + i] = self.mul(e[2], wt[2]);
        }
        crate::lanes::unrolled_slots::<K>(
            #[inline(always)]
            |k| {
                for i in 0..4 {
                    let (e, wt) = (block_entries(self, g, k, i), block_weights(self, &w[k], i));
                    acc[i] = self.add(acc[i], self.mul(e[0], wt[0]));
                    acc[i + 4] = self.add(acc[i + 4], self.mul(e[1], wt[1]));
                    acc[8 + i] = self.add(acc[8 + i], self.mul(e[2], wt[2]));
                }
            },
        );
        let [v0, v1, v2, v3, v4, v5, v6, v7, p0, p1, p2, p3] = acc;
        transpose_paired(self, [v0, v1, v2, v3, v4, v5, v6, v7], [p0, p1, p2, p3])
    }
    #[inline(always)]
    fn put_records<const C: usize>(self, cols: &[__m256; C], dst: &mut [u8], stride: usize) {
        crate::backend::put_records::<__m256, __m128, C, 2>(
            cols,
            dst,
            stride,
            #[inline(always)]
            |a, b, c, d| transpose4x2(self, a, b, c, d),
            #[inline(always)]
            // SAFETY: `self` is a token, which exists only when the CPU has AVX2.
            |a, b| unsafe { (_mm256_unpacklo_ps(a, b), _mm256_unpackhi_ps(a, b)) },
            #[inline(always)]
            // SAFETY: as above.
            |v, q| unsafe {
                if q == 0 { _mm256_castps256_ps128(v) } else { _mm256_extractf128_ps::<1>(v) }
            },
        );
    }
    #[inline(always)]
    fn transpose(self, mut f: impl FnMut(usize) -> (__m256, __m128)) -> [__m256; 12] {
        // Vertices are blended in the order 0, 4, 1, 5, 2, 6, 3, 7 and each row 2 is
        // paired with its partner's as soon as both exist, so at most twelve registers
        // of matrix state are live (eight row-0–1 halves and four row-2 pairs) instead
        // of sixteen. That keeps the blend's matrix state in registers; what still spills
        // at larger K (pointers, offsets: ARCHITECTURE.md, the bound table) is not it.
        let (a0, a4, p0) = pair(self, f(0), f(4));
        let (a1, a5, p1) = pair(self, f(1), f(5));
        let (a2, a6, p2) = pair(self, f(2), f(6));
        let (a3, a7, p3) = pair(self, f(3), f(7));
        transpose_paired(self, [a0, a1, a2, a3, a4, a5, a6, a7], [p0, p1, p2, p3])
    }
}
