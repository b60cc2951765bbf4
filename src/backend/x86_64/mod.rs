//! x86_64 backends: SSE2 (4 lanes), AVX2 (8 lanes), AVX-512F (16 lanes).
//!
//! With `std`, availability is asked of the CPU (`is_x86_feature_detected!`); without
//! it, only the target features the crate was compiled with count.

mod avx2;
mod avx512;
mod sse2;

pub(crate) use avx2::Avx2;
pub(crate) use avx512::Avx512;
pub(crate) use sse2::Sse2;

use core::arch::x86_64::*;

use crate::lanes::{Gather, Simd};
use crate::palette::PaletteEntry;
use crate::streams::JointIndex;

/// Whether the CPU has a feature: run-time detection with `std`, compile time without.
macro_rules! has_feature {
    ($f:tt) => {{
        #[cfg(feature = "std")]
        {
            std::is_x86_feature_detected!($f)
        }
        #[cfg(not(feature = "std"))]
        {
            cfg!(target_feature = $f)
        }
    }};
}
pub(crate) use has_feature;

/// Where slot `k`'s palette entry for lane `i` starts (`Gather::offset` bytes into the
/// palette), for the SSE2, AVX2 and AVX-512 gathers.
///
/// With one slot, LLVM's SLP vectoriser computes a block's `LANES` offsets with vector
/// multiplies (`vpmovzxwd`, `vpmulld`) and extracts each one (`vpextrd`), which puts
/// about a dozen operations on the vector units the transpose needs and lengthens every
/// palette load's dependency chain. An empty `asm!` block the optimiser cannot see into
/// keeps each offset on the integer units (`movzx`, `shl`, `lea`), as LLVM already does
/// with two or more slots, where the barrier measured slower (ARCHITECTURE.md, measured
/// alternatives). The offset is unchanged; miri, which cannot run `asm!`, skips it.
#[inline(always)]
pub(crate) fn entry_ptr<S: Simd, J: JointIndex, const K: usize, E: PaletteEntry>(
    g: &Gather<'_, S, J, K, E>,
    k: usize,
    i: usize,
) -> *const f32 {
    if K == 1 { opaque_entry_ptr(g, k, i) } else { at(g, g.offset(k, i)) }
}

/// [`entry_ptr`] with the barrier whatever the slot count: for a blend that computes a
/// whole slot's offsets together (`Simd::blend` slot by slot), where LLVM's SLP
/// vectoriser would otherwise build them in vector registers at every slot count.
#[inline(always)]
pub(crate) fn opaque_entry_ptr<S: Simd, J: JointIndex, const K: usize, E: PaletteEntry>(
    g: &Gather<'_, S, J, K, E>,
    k: usize,
    i: usize,
) -> *const f32 {
    #[allow(unused_mut)]
    let mut offset = g.offset(k, i);
    #[cfg(not(miri))]
    // SAFETY: an empty instruction sequence that reads and writes only `offset`'s
    // register.
    unsafe {
        core::arch::asm!("/* {0} */", inout(reg) offset, options(pure, nomem, nostack, preserves_flags));
    }
    at(g, offset)
}

/// The palette entry `offset` bytes in (a [`Gather::offset`]).
#[inline(always)]
fn at<S: Simd, J: JointIndex, const K: usize, E: PaletteEntry>(
    g: &Gather<'_, S, J, K, E>,
    offset: usize,
) -> *const f32 {
    // SAFETY: `Gather` guarantees the offset addresses a whole entry inside the palette.
    unsafe { g.palette().as_ptr().cast::<u8>().add(offset).cast::<f32>() }
}

/// The `new` of a token whose instruction set `$f` is detected at run time, and its
/// kernel instances ([`crate::backend::token_entry!`]) as `#[target_feature]` functions.
macro_rules! x86_token {
    ($token:ident, $f:tt) => {
        impl $token {
            /// The token, if the CPU has the instruction set.
            #[inline]
            pub(crate) fn new() -> Option<Self> {
                if super::has_feature!($f) { Some(Self(())) } else { None }
            }
        }

        crate::backend::token_entry!(
            $token,
            tail: crate::backend::scalar::tail::<J, W>,
            target_feature: $f
        );
    };
}
pub(crate) use x86_token;

/// x86's 128-bit register as [`crate::backend::put_records`] stores it. Every store is
/// an unaligned write of the lanes' bits (records may start at any byte: the
/// intrinsics `_mm_storeh_pd` and `_mm_store_ss` are typed stores that would need 8- and
/// 4-byte alignment); LLVM emits `movups`, `movlps`/`movhps` and `movss` for them.
impl crate::backend::Quad for __m128 {
    #[inline(always)]
    unsafe fn put4(self, p: *mut u8) {
        // SAFETY: the caller makes `p` valid for 16 bytes; an unaligned write.
        unsafe { p.cast::<__m128>().write_unaligned(self) }
    }
    #[inline(always)]
    unsafe fn put2<const HI: bool>(self, p: *mut u8) {
        // SAFETY: SSE2 is x86_64's baseline; the caller makes `p` valid for 8 bytes, and
        // the write is unaligned.
        unsafe {
            let v = _mm_castps_pd(self);
            let half = _mm_cvtsd_f64(if HI { _mm_unpackhi_pd(v, v) } else { v });
            p.cast::<f64>().write_unaligned(half)
        }
    }
    #[inline(always)]
    unsafe fn put1<const LANE: usize>(self, p: *mut u8) {
        // SAFETY: SSE is x86_64's baseline; the caller makes `p` valid for 4 bytes, and
        // the write is unaligned.
        unsafe {
            let v = match LANE {
                0 => self,
                1 => _mm_shuffle_ps::<0x55>(self, self),
                2 => _mm_movehl_ps(self, self),
                _ => _mm_shuffle_ps::<0xFF>(self, self),
            };
            p.cast::<f32>().write_unaligned(_mm_cvtss_f32(v))
        }
    }
}
