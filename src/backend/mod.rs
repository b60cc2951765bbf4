//! The backends: one [`crate::lanes::Simd`] implementation per instruction set, each
//! exposing the same shape — a zero-sized token type with `new() -> Option<Self>`
//! (`None` when the CPU or target lacks the instruction set) and
//! `skin(self, job)` — so [`crate::dispatch`] treats them alike.
//!
//! This is the only place in the crate where `unsafe` appears; every block says why it
//! holds. Each backend's `#[target_feature]` entry point is the one function the kernel
//! is inlined into for that instruction set.

pub(crate) mod scalar;

#[cfg(target_arch = "x86_64")]
pub(crate) mod x86_64;

#[cfg(target_arch = "aarch64")]
pub(crate) mod neon;

#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
pub(crate) mod simd128;

#[cfg(feature = "nightly")]
pub(crate) mod portable;
