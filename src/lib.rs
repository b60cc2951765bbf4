//! placeholder
#![no_std]
#![cfg_attr(feature = "nightly", feature(portable_simd))]

#[cfg(feature = "alloc")]
extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

mod fmath;

pub mod error;
pub mod math;
pub mod palette;
pub mod skeleton;
pub mod streams;

mod backend;
mod dispatch;
mod kernel;
mod lanes;

pub use dispatch::{Backend, SkinInput, SkinOptions, SkinOutput, skin};
pub use error::{Error, Stream};
pub use palette::JointMatrix;
#[cfg(feature = "alloc")]
pub use streams::{InfluenceBuffer, Vec3Buffer, Vec4Buffer};
pub use streams::{
    Influences, JointIndex, MAX_INFLUENCES, SUM_TOLERANCE, Unorm8, Unorm16, Vec3Planes,
    Vec3PlanesMut, Vec4Planes, Vec4PlanesMut, Weight, WeightSumPolicy, deinterleave_slots,
    normalize_weights,
};
