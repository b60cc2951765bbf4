//! The arithmetic contract: what every backend computes, bit for bit.
//!
//! This page is the one statement of it; the kernel ([`crate::skin`] and everything built
//! on it: compacted, split, parallel calls and boxes) implements it once over lanes, and
//! README.md and ARCHITECTURE.md link here. The property suites check it against an
//! independent model written from this text (`tests/support/model.rs`).
//!
//! Every backend computes exactly this, in binary32 with round-to-nearest-even, one
//! rounding per operation, no fused multiply-add, IEEE `sqrt` and division:
//!
//! 1. **Weights.** `f32` weights as given; quantised ones `q as f32 / 255.0` or
//!    `q as f32 / 65535.0` (one correctly rounded division).
//! 2. **Blend**, for each of the 12 matrix elements `e` (row-major `[K | t]`):
//!    `m_e = w_0·K[j_0]_e`, then for `k = 1 … K−1` in slot order
//!    `m_e = m_e + w_k·K[j_k]_e`. Every slot takes part, zero weights included (so a
//!    non-finite palette entry reached with weight 0 still yields NaN, on every
//!    backend alike). With one slot, a block whose weights are all exactly 1 (every
//!    normalised one-slot vertex) skips the multiply: `1·x` is `x` for every float, so
//!    the bits are these (only a NaN's payload could differ, which the contract leaves
//!    open, below).
//! 3. **Positions**: `p'_r = ((m_r0·x + m_r1·y) + m_r2·z) + m_r3` for rows `r = 0, 1, 2`.
//! 4. **Normals and tangent xyz**: `n'_r = (m_r0·nx + m_r1·ny) + m_r2·nz`.
//! 5. **Renormalisation** (if asked): `s = (n'_0·n'_0 + n'_1·n'_1) + n'_2·n'_2`; if
//!    `s > 0`, `n'' = n' / sqrt(s)` per component, else `n'` unchanged (zero stays zero,
//!    NaN stays NaN).
//! 6. **Tangent w** is copied bit for bit.
//!
//! NaN results are NaN on every backend, but which NaN (sign and payload) is not part of
//! the contract, and it differs between backends on one CPU (scalar `0xffc00000`, AVX2
//! `0x7fc00000` for the same vertex on x86): invalid operations give the target's default
//! NaN, and which operand's payload propagates depends on operand order, which vectorised
//! code does not preserve. With validated influences a NaN can only come from a
//! non-finite palette entry: those are not an error, they propagate by these rules, and
//! every backend gives NaN in the same places. A lockstep user who hashes output bits
//! maps NaN to one value first (or keeps palettes finite).
//!
//! Denormals are kept: the crate never sets FTZ/DAZ. 32-bit ARM NEON flushes denormals
//! and is therefore not a backend; aarch64 NEON is IEEE and covered.
//!
//! Tails (the last `n mod LANES` vertices) run through the one-lane instance of the same
//! kernel, so their bits are the blocks' bits; compacted influences
//! ([`crate::compact`]) blend each group of 16 vertices with its largest count, which
//! every backend sees alike.
