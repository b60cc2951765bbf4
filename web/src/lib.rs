//! # skinning-web: the `skinning` crate in a browser
//!
//! One library, built three ways from the same source:
//!
//! - `wasm32-unknown-unknown` with `-C target-feature=+simd128`: the crate's `Simd128`
//!   backend (4 lanes) is compiled in and chosen;
//! - `wasm32-unknown-unknown` without it: the `Scalar` backend is all there is;
//! - the host (the `native` binary): the detected backend (AVX2 on this project's Zen 3),
//!   and every other backend the CPU runs, for the reference checksums and the native
//!   benchmark figure.
//!
//! The page (`web/index.html`) loads both `.wasm` files, talks to them through the raw
//! `extern "C"` functions of `exports.rs` (wasm32 only) and reads the skinned planes
//! straight out of wasm memory into WebGL buffers. Everything that computes a number the
//! page shows lives here, in safe Rust, so the native binary computes it with the very
//! same code:
//!
//! - [`Figure`]: an animated skinned mesh, either the demo's procedural character
//!   (`examples/demo/character.rs` and `walk.rs`, included as they are) or a glTF file
//!   (`examples/gltf/pipeline.rs` loads it and samples its animation), skinned each frame
//!   with [`skinning::skin_compact`] into planes the page draws;
//! - [`BenchScene`]: the benchmarks' random mesh (`benches/common/mod.rs`: 64 joints,
//!   u16 joints, f32 weights, positions and normals) with a seed, skinned with
//!   [`skinning::skin`];
//! - [`checksum`]: the number the page, the native binary and the demo agree on.
//!
//! Frame `f` is `f / 60` seconds, the demo's clock: the character's frame `f` is the
//! last frame of `cargo run --example demo -- --frames f+1`. The demo prints the same
//! checksum for it where its float math is Rust's `libm` (wasm32, and the `native`
//! example, which routes the C math functions there); built against glibc it makes
//! slightly different skin weights (`f32::exp` rounds differently) and so another
//! checksum (`web/INTEGRATION.md`, notes).
#![deny(unsafe_code)]

#[path = "../../examples/demo/character.rs"]
mod character;
#[path = "../../examples/gltf/pipeline.rs"]
mod pipeline;
#[path = "../../examples/demo/walk.rs"]
mod walk;

#[cfg(target_arch = "wasm32")]
mod exports;
mod figure;
mod scene;

pub use figure::{Figure, joint_color};
pub use scene::{BENCH_SEED, BenchScene};

use skinning::Vec3Planes;

/// Frames per second of the animation clock (the demo's).
pub const FPS: f32 = 60.0;

/// The frame checksum: 64-bit FNV-1a over the little-endian bytes of every `f32` of the
/// skinned positions and then the normals, plane by plane (all `x`, all `y`, all `z`),
/// each plane in vertex order. The same definition as the demo's `fnv1a(positions,
/// normals)`: equal frames give equal numbers in the demo, the native example and both
/// wasm modules.
pub fn checksum(positions: Vec3Planes<'_>, normals: Vec3Planes<'_>) -> u64 {
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    for plane in positions.planes().into_iter().chain(normals.planes()) {
        for &v in plane {
            for byte in v.to_bits().to_le_bytes() {
                hash = (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    hash
}

/// A checksum as the page and the native binary print it: 16 lower-case hex digits.
pub fn hex(checksum: u64) -> String {
    format!("{checksum:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checksum_is_fnv1a_over_the_planes_in_order() {
        // FNV-1a 64 of no bytes is its offset basis; of 1.0f32 (00 00 80 3f) a fixed value.
        let e: [f32; 0] = [];
        let empty = Vec3Planes::new(&e, &e, &e).unwrap();
        assert_eq!(checksum(empty, empty), 0xcbf2_9ce4_8422_2325);
        let (one, zero) = ([1.0f32], [0.0f32]);
        let a = Vec3Planes::new(&one, &zero, &zero).unwrap();
        let b = Vec3Planes::new(&zero, &one, &zero).unwrap();
        assert_ne!(checksum(a, b), checksum(b, a), "plane order matters");
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        for v in [1.0f32, 0.0, 0.0, 0.0, 1.0, 0.0] {
            for byte in v.to_le_bytes() {
                h = (h ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
            }
        }
        assert_eq!(checksum(a, b), h);
    }
}
