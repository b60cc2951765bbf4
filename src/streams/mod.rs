//! Structure-of-arrays vertex streams and influence planes, their conversions from
//! interleaved (glTF-style) data, and the one-time validation the kernel relies on.
//!
//! Everything here is plain data and checks: no matrices, no kernel. What is validated
//! here (plane lengths, joint ranges, finite non-negative weights) is what lets the
//! kernel run with one O(1) check per call.
//!
//! # Layout
//! A vector stream is three (or four) planes `x[]`, `y[]`, `z[]` (`w[]`), one `f32` per
//! vertex each. Influences are `K` slots per vertex (1 ≤ K ≤ 8); slot `k` is one joint
//! plane and one weight plane: `joints[k][v]`, `weights[k][v]` are vertex `v`'s k-th
//! joint and weight. glTF's JOINTS_0/WEIGHTS_0 give slots 0–3, JOINTS_1/WEIGHTS_1 slots
//! 4–7.

mod any;
#[cfg(feature = "alloc")]
mod buffers;
mod influences;
mod interleaved;
mod views;
mod weights;

#[cfg(feature = "alloc")]
pub use any::AnyInfluenceBuffer;
pub use any::{AnyInfluences, InfluencesVisitor, JointSet, WeightSet};
#[cfg(feature = "alloc")]
pub use buffers::{InfluenceBuffer, PlaneLayout, Vec3Buffer, Vec4Buffer};
pub use influences::Influences;
pub use interleaved::{GltfSet, deinterleave_slots};
pub use views::{Vec3Planes, Vec3PlanesMut, Vec4Planes, Vec4PlanesMut};
pub use weights::{
    JointIndex, SUM_TOLERANCE, Unorm8, Unorm16, Weight, WeightSumPolicy, normalize_weights,
};

/// The largest number of influence slots per vertex.
pub const MAX_INFLUENCES: usize = 8;
