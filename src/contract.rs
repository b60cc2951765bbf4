//! The arithmetic contract: what every backend computes, bit for bit, for linear blend
//! skinning (LBS, a [`JointMatrix`](crate::JointMatrix) palette) and dual quaternion
//! skinning (DQS, a [`DualQuat`](crate::DualQuat) palette).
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
//! # Dual quaternion skinning
//!
//! With a [`DualQuat`](crate::DualQuat) palette `Q` (entries `[x, y, z, w]` real, then
//! `[x, y, z, w]` dual: components `c = 0 … 7`), under the same rules of arithmetic:
//!
//! 1. **Weights** as step 1 above.
//! 2. **Blend with antipodality.** `b_c = w_0·Q[j_0]_c` for the eight components; then
//!    for `k = 1 … K−1` in slot order: the real parts' dot product
//!    `d = ((r_x·q_x + r_y·q_y) + r_z·q_z) + r_w·q_w` (`r` slot 0's real part, `q` slot
//!    `k`'s); the weight `w' = −w_k` if `d < 0`, else `w_k` (a NaN `d` keeps `w_k`);
//!    `b_c = b_c + w'·Q[j_k]_c`. Every slot takes part, zero weights included.
//! 3. **Rigid matrix.** With `(x, y, z, w)` = `b_0…b_3` and `(dx, dy, dz, dw)` =
//!    `b_4…b_7`: `xx = x·x`, `yy = y·y`, `zz = z·z`, `ww = w·w`;
//!    `f = 2 / (((xx + yy) + zz) + ww)` (one IEEE division; no square root: dividing by
//!    the squared norm once is the normalisation by the norm applied to both factors
//!    of the rotation, with one rounding fewer); `xy = x·y`, `xz = x·z`, `yz = y·z`,
//!    `wx = w·x`, `wy = w·y`, `wz = w·z`; then the rows `[m_r0, m_r1, m_r2, m_r3]`
//!    ```text
//!    [1 − f·(yy + zz),  f·(xy − wz),      f·(xz + wy),      f·((w·dx − dw·x) + (y·dz − z·dy))]
//!    [f·(xy + wz),      1 − f·(xx + zz),  f·(yz − wx),      f·((w·dy − dw·y) + (z·dx − x·dz))]
//!    [f·(xz − wy),      f·(yz + wx),      1 − f·(xx + yy),  f·((w·dz − dw·z) + (x·dy − y·dx))]
//!    ```
//!    evaluated as written (each product rounded, then each sum or difference, inner
//!    parentheses first). A zero real part gives `f = +∞` and NaN outputs, like a
//!    non-finite LBS palette entry.
//! 4. **Positions, normals, tangents**: steps 3 to 6 above with this matrix `m`.
//!
//! A DQS palette entry is read as given: the kernel does not normalise it, since the
//! blend divides by the blended norm anyway ([`DualQuat::to_matrix`](crate::DualQuat::to_matrix)
//! is this step 3 for one entry). Compacted influences blend each group's largest
//! count, as for LBS.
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
