//! Linear blend skinning on the CPU, bit-identical on every backend.
//!
//! For every vertex, `x = Σ_k w_k · K[j_k] · X`: the bind-pose vertex `X` is moved by the
//! skinning matrices `K_i = C_i · B_i⁻¹` of the joints that influence it, blended by their
//! weights. This crate computes the palette `K` once per frame ([`skeleton`]) and applies
//! it to structure-of-arrays vertex streams ([`skin`]) with one kernel written over a lane
//! abstraction and compiled for scalar, SSE2, AVX2, AVX-512, NEON, wasm simd128 and
//! `core::simd` ([`Backend`]). Every backend follows the same arithmetic order, so every
//! backend returns the same bits.
//!
//! Dual quaternion skinning runs on the same kernel family and streams: convert the
//! palette with [`dual_quats_from_matrices`] and pass the [`DualQuat`] palette to the
//! same entry points ([`dual_quat`] has the scale policy, [`contract`] its arithmetic).
//!
//! # Pipeline
//! - [`math`]: axis-angle rotations R(ω), rotation about a point A(ω, P), rotation about a
//!   rotated axis, intrinsic and extrinsic chains.
//! - [`skeleton`]: hierarchies, inverse bind matrices, local → model → palette
//!   (C_i = C_parent·L_i, K_i = C_i·B_i⁻¹) and articulated bodies (A_i = A_parent·A(ω_i, P_i)).
//! - [`palette`]: the [`JointMatrix`] layout the kernels read; [`dual_quat`]: the
//!   [`DualQuat`] one and the conversion.
//! - [`streams`]: vertex planes, influence planes, validation and conversions.
//! - [`skin`] / [`Backend::skin`]: the kernel.
//!
//! # Example
//! ```
//! use glam::{Affine3A, Vec3};
//! use skinning::*;
//! // Joint 1 is lifted by one unit; the middle vertex is half on each joint.
//! let palette = [JointMatrix::IDENTITY, JointMatrix::from(Affine3A::from_translation(Vec3::Y))];
//! let (x, y, z) = ([0.0f32, 1.0, 2.0], [0.0f32; 3], [0.0f32; 3]);
//! let (j0, w0) = ([0u16, 0, 1], [1.0f32, 0.5, 1.0]);
//! let (j1, w1) = ([0u16, 1, 1], [0.0f32, 0.5, 0.0]);
//! let infl = Influences::new(&[&j0, &j1], &[&w0, &w1], 2, WeightSumPolicy::DEFAULT)?;
//! let (mut ox, mut oy, mut oz) = ([0.0f32; 3], [0.0f32; 3], [0.0f32; 3]);
//! skin(
//!     &palette,
//!     &infl,
//!     &SkinInput::new(Vec3Planes::new(&x, &y, &z)?),
//!     &mut SkinOutput::new(Vec3PlanesMut::new(&mut ox, &mut oy, &mut oz)?),
//!     SkinOptions::default(),
//! )?;
//! assert_eq!(oy, [0.0, 0.5, 1.0]);
//! # Ok::<(), skinning::Error>(())
//! ```
//!
//! # The arithmetic contract
//! Every backend computes the same sequence of IEEE binary32 operations, so every backend
//! returns the same bits; [`contract`] states it.
//!
//! # Features
//! - `std` (default): run-time CPU detection on x86_64; implies `alloc`.
//! - `alloc`: owned buffers ([`Vec3Buffer`], [`InfluenceBuffer`], `skeleton::OwnedSkeleton`).
//! - `libm`: float math through libm even with `std`.
//! - `nightly`: the `core::simd` backend.
//!
//! MSRV: 1.89.
#![no_std]
#![cfg_attr(feature = "nightly", feature(portable_simd))]

#[cfg(feature = "alloc")]
extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

mod fmath;

pub mod bounds;
pub mod compact;
pub mod contract;
pub mod dual_quat;
pub mod error;
pub mod gltf;
pub mod math;
#[cfg(feature = "alloc")]
pub mod mesh;
pub mod palette;
pub mod skeleton;
pub mod streams;

mod backend;
mod dispatch;
mod job;
mod kernel;
mod lanes;
#[cfg(feature = "rayon")]
mod parallel;
pub mod vertices;

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

/// The glam this crate's API takes and returns (`Vec3`, `Affine3A`, …): use
/// `skinning::glam` so your types are this crate's even when you depend on another glam
/// version yourself.
pub use glam;

pub use bounds::Aabb;
#[cfg(feature = "alloc")]
pub use compact::{CompactBuffer, VertexOrder};
pub use compact::{CompactInfluences, compact_into};
pub use dispatch::{
    Backend, ParseBackendError, SkinInput, SkinOptions, SkinOutput, skin, skin_any, skin_compact,
};
pub use dual_quat::{DualQuat, RIGID_TOLERANCE, dual_quats_from_matrices};
pub use error::{Error, Stream};
#[cfg(feature = "alloc")]
pub use mesh::{Mesh, SkinnedVertices};
pub use palette::{JointMatrix, PaletteEntry};
#[cfg(feature = "rayon")]
pub use parallel::{BatchError, DEFAULT_CHUNK, SkinCall, par_skin};
#[cfg(feature = "alloc")]
pub use streams::{AnyInfluenceBuffer, InfluenceBuffer, PlaneLayout, Vec3Buffer, Vec4Buffer};
pub use streams::{
    AnyInfluences, Influences, InfluencesVisitor, JointIndex, JointSet, MAX_INFLUENCES,
    SUM_TOLERANCE, Unorm8, Unorm16, Vec3Planes, Vec3PlanesMut, Vec4Planes, Vec4PlanesMut, Weight,
    WeightSet, WeightSumPolicy, deinterleave_slots, normalize_weights,
};
pub use vertices::{
    AosInput, AosOutput, SkinInfluences, Vec3Like, Vec4Like, VertexBufferOutput, VertexLayout,
    skin_aos, skin_vertex_buffer,
};
