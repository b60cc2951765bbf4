//! The C ABI of [`skinning`]: one static library and one header
//! (`capi/include/skinning.h`, generated from this crate by cbindgen) for C and C++
//! engines.
//!
//! Every function is a thin, checked door into the Rust API: the arithmetic, the
//! validation and the bit-exactness across backends are the crate's, so a C caller gets
//! the same bits as a Rust caller on the same inputs (the C test compares them bit for
//! bit). What this layer adds is what a C boundary needs:
//!
//! - **Every pointer + length pair is checked** before a slice is made of it: NULL (a
//!   NULL pointer is accepted only with a length of 0), alignment for its element type,
//!   and `len × size` overflowing `isize` or the address space. Enum and flag arguments
//!   are plain integers in Rust and checked against the values the header defines.
//! - **Outputs may not overlap** inputs or each other (`SKINNING_ERROR_OVERLAP`): Rust
//!   forbids a `&mut` slice aliasing any other, and in-place skinning is not supported.
//! - **No panic crosses the boundary.** The safe Rust API does not panic and this layer
//!   uses only checked arithmetic and checked slicing; with `std` (the default) every
//!   function that returns a status also runs inside `catch_unwind` and reports
//!   `SKINNING_ERROR_PANIC`. The few that return a value (`skinning_error_message`, the
//!   backend queries, the influences' counts, the box helpers) cannot fail and do
//!   nothing that can panic; were one to, Rust aborts rather than unwind out of an
//!   `extern "C"` function. Without `std` a panic calls C's `abort()`.
//! - **No allocation, anywhere.** Every buffer is the caller's, including the
//!   influences' validated state (below) and the palette computation's working storage
//!   (the world transforms the caller receives anyway).
//! - **Errors are codes with details**: every function returns a `skinning_status`;
//!   `skinning_error_message(status)` gives a static string, and an optional
//!   `skinning_error_info*` receives which vertex, slot, joint, stream or argument it
//!   was and the crate's formatted message. On error no output has been written.
//!
//! # Why influences live in a caller-allocated struct
//! [`skinning::Influences`] is validated once, in O(vertices × K), and afterwards a call
//! checks only that the palette covers its largest joint; its fields are private, so
//! only the crate can make one. Two designs keep that for C: an opaque handle the
//! library allocates, or caller-owned storage the library writes the validated value
//! into. This crate does the second: `skinning_influences` is an opaque, fixed-size
//! struct (declared in the header; its size is checked against the Rust value at
//! compile time) that `skinning_influences_init` fills with the validated view and a
//! token saying so. Hence no allocator, no `free`, no use-after-free of a handle (there
//! is none), a `no_std` build with nothing to configure, and the struct can sit in the
//! engine's own mesh record, on the stack, or be copied with `memcpy`. What it costs:
//! the struct holds pointers to the caller's planes, which must stay alive and
//! unmodified while it is used (exactly the lifetime the Rust view borrows them for),
//! and a garbage struct is caught only by its token (`SKINNING_ERROR_UNINITIALIZED`).
//!
//! # Layouts
//! - The palette is the kernel's own element type: `skinning_joint_matrix` (3×4
//!   row-major, `[m0, m1, m2, t]` per row, then the affine bottom row `0 0 0 1` that is
//!   never used: 64 bytes, 64-byte aligned, one cache line) for LBS,
//!   `skinning_dual_quat` (`real[x, y, z, w]` then `dual[x, y, z, w]`, 32 bytes,
//!   16-byte aligned) for DQS (the header declares the alignments; a misaligned
//!   pointer is refused).
//! - Matrices going into and out of the palette computation (inverse binds, locals, the
//!   root, the world transforms) come in either layout, chosen per argument:
//!   `SKINNING_LAYOUT_ROWS_3X4` (12 floats, the three rows of a `skinning_joint_matrix`) or
//!   `SKINNING_LAYOUT_COLUMNS_4X4` (16 floats, column-major: glTF, OpenGL, glam's
//!   `Mat4`; the bottom row is ignored on input and written as `0 0 0 1`).
//! - Parents are `uint16_t` with `SKINNING_NO_PARENT` (`0xFFFF`) for a root: an ozz or
//!   glTF-tool `int16_t` array with `-1` for roots has the same bits and can be passed
//!   by a pointer cast. No valid skeleton loses anything: joint 65535 can never be a
//!   parent, since parents come before their children.
//!
//! # Threads
//! Every function is reentrant; the only shared state is the crate's cached CPU
//! detection (an atomic). Sub-range calls (`skinning_skin_lbs_range`, …) on disjoint
//! ranges of the same output buffers may run on different threads at once: each makes
//! slices of its own range only.
#![no_std]
#![allow(non_camel_case_types)]

#[cfg(feature = "std")]
extern crate std;

// In the header's order (cbindgen reads them in this order).
mod influences;
mod palette;
mod raw;
mod skin;
mod status;

pub use influences::*;
pub use palette::*;
pub use skin::*;
pub use status::*;

/// Without `std`, a panic (which the code is written never to raise) ends the program
/// the C way. `std` builds report it as `SKINNING_ERROR_PANIC` instead.
#[cfg(all(not(feature = "std"), not(test)))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    unsafe extern "C" {
        fn abort() -> !;
    }
    // SAFETY: `abort` is the C library's, takes nothing and does not return.
    unsafe { abort() }
}
