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

use crate::lanes::{Gather, Simd};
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
/// palette), for the SSE2 and AVX2 gathers.
///
/// With one slot, LLVM's SLP vectoriser computes a block's `LANES` offsets with vector
/// multiplies (`vpmovzxwd`, `vpmulld`) and extracts each one (`vpextrd`), which puts
/// about a dozen operations on the vector units the transpose needs and lengthens every
/// palette load's dependency chain. An empty `asm!` block the optimiser cannot see into
/// keeps each offset on the integer units (`movzx`, `shl`, `lea`), as LLVM already does
/// with two or more slots, where the barrier measured slower (ARCHITECTURE.md, measured
/// alternatives). The offset is unchanged; miri, which cannot run `asm!`, skips it.
#[inline(always)]
pub(crate) fn entry_ptr<S: Simd, J: JointIndex, const K: usize>(
    g: &Gather<'_, S, J, K>,
    k: usize,
    i: usize,
) -> *const f32 {
    #[allow(unused_mut)]
    let mut offset = g.offset(k, i);
    #[cfg(not(miri))]
    if K == 1 {
        // SAFETY: an empty instruction sequence that reads and writes only `offset`'s
        // register.
        unsafe {
            core::arch::asm!("/* {0} */", inout(reg) offset, options(pure, nomem, nostack, preserves_flags));
        }
    }
    // SAFETY: `Gather` guarantees the offset addresses a whole entry inside the palette.
    unsafe { g.palette().as_ptr().cast::<u8>().add(offset).cast::<f32>() }
}

/// Implements [`crate::kernel::Entry`] and the `new`/`skin` shape for a token whose
/// kernel entry point is `$entry` (a `#[target_feature]` function).
macro_rules! token_entry {
    ($token:ident, $f:tt) => {
        impl $token {
            /// The token, if the CPU has the instruction set.
            #[inline]
            pub(crate) fn new() -> Option<Self> {
                if super::has_feature!($f) { Some(Self(())) } else { None }
            }

            /// Runs the kernel.
            #[inline]
            pub(crate) fn skin<J: JointIndex, W: Weight>(self, job: &mut Job<'_, J, W>) {
                crate::kernel::select(self, job);
            }
        }

        impl Entry for $token {
            #[inline]
            fn call<J: JointIndex, W: Weight, const K: usize, const N: bool, const T: bool>(
                self,
                job: &mut Job<'_, J, W>,
            ) {
                // SAFETY: a token exists only when `new` saw the instruction set (its
                // field is private), so the CPU can run `entry`'s target features.
                unsafe { entry::<J, W, K, N, T>(self, job) }
            }

            #[inline]
            fn call_compact<J: JointIndex, W: Weight, const N: bool, const T: bool>(
                self,
                job: &mut Job<'_, J, W>,
            ) {
                // SAFETY: as for `call`.
                unsafe { entry_compact::<J, W, N, T>(self, job) }
            }
        }

        #[target_feature(enable = $f)]
        fn entry<J: JointIndex, W: Weight, const K: usize, const N: bool, const T: bool>(
            s: $token,
            job: &mut Job<'_, J, W>,
        ) {
            crate::kernel::run::<$token, J, W, K, N, T>(
                s,
                job,
                crate::backend::scalar::tail::<J, W>,
            );
        }

        /// The compacted-job instance ([`crate::kernel::run_compact`]).
        #[target_feature(enable = $f)]
        fn entry_compact<J: JointIndex, W: Weight, const N: bool, const T: bool>(
            s: $token,
            job: &mut Job<'_, J, W>,
        ) {
            crate::kernel::run_compact::<$token, J, W, N, T>(
                s,
                job,
                crate::backend::scalar::tail::<J, W>,
            );
        }
    };
}
pub(crate) use token_entry;
