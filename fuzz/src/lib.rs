//! Shared helpers of the fuzz targets: the byte reader every target decodes its input
//! with, exactly sized buffers, bit comparisons, and (in [`model`], shared with the
//! crate's tests) the independent model of what the crate documents: the arithmetic
//! contract of the kernel and the errors of the validating API.
//!
//! The input encodings are described at the top of each target; `fuzz/seeds.py`
//! writes the same encodings, so a change to a reader here or there must be mirrored
//! in that script.

use skinning::{Error, JointIndex, Weight};

/// The model of the documented contracts, written from the docs alone; the same file
/// the crate's bit-exact suites (`tests/backends.rs`) check the scalar backend against.
#[path = "../../tests/support/model.rs"]
pub mod model;

/// Reads little-endian values off the input, then zeros once it runs out (so every
/// input decodes, and a truncated input is a valid, smaller one).
pub struct Bytes<'a>(&'a [u8]);

impl<'a> Bytes<'a> {
    /// Wraps the fuzzer's input.
    pub fn new(data: &'a [u8]) -> Self {
        Self(data)
    }

    /// The next byte, or 0 past the end.
    pub fn u8(&mut self) -> u8 {
        let (&b, rest) = self.0.split_first().unwrap_or((&0, &[]));
        self.0 = rest;
        b
    }

    /// Two bytes, little-endian.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }

    /// Three bytes, little-endian.
    pub fn u24(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), 0])
    }

    /// Four bytes, little-endian.
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }

    /// Four bytes as the bits of an `f32` (any value: NaN, ±inf, subnormal, -0).
    pub fn f32(&mut self) -> f32 {
        f32::from_bits(self.u32())
    }

    /// Two bytes as a small, exactly representable value: `i16 / 256` (±128, step
    /// 1/256). What seeds use for "ordinary" geometry.
    pub fn small(&mut self) -> f32 {
        f32::from(self.u16() as i16) / 256.0
    }

    /// A raw `f32` when `raw`, else [`Bytes::small`].
    pub fn float(&mut self, raw: bool) -> f32 {
        if raw { self.f32() } else { self.small() }
    }

    /// Whether the input is used up (everything after reads as zeros).
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// Builds a boxed slice whose allocation is exactly its length: the last element sits
/// at the very end of the heap block, so AddressSanitizer catches a read or write of
/// one element past it. (`Vec::into_boxed_slice` shrinks the capacity to the length.)
pub fn exact<T>(items: impl IntoIterator<Item = T>) -> Box<[T]> {
    let b: Box<[T]> = items.into_iter().collect::<Vec<T>>().into_boxed_slice();
    debug_assert!(
        b.is_empty() || core::mem::size_of_val(&*b) == b.len() * core::mem::size_of::<T>()
    );
    b
}

/// `len` copies of `value`, exactly allocated (see [`exact`]).
pub fn exact_filled<T: Clone>(value: T, len: usize) -> Box<[T]> {
    exact(core::iter::repeat_n(value, len))
}

/// Same bits, or both NaN (the crate's "any NaN equals any NaN").
pub fn same(a: f32, b: f32) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// [`same`] over two slices of equal length.
pub fn same_slice(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(&x, &y)| same(x, y))
}

/// Every element has exactly the bits of `sentinel`.
pub fn untouched(plane: &[f32], sentinel: f32) -> bool {
    plane.iter().all(|v| v.to_bits() == sentinel.to_bits())
}

/// Two errors are the same: compared through `Debug`, which prints every NaN alike
/// and distinguishes every other float (including the sign of zero).
pub fn same_error(a: &Error, b: &Error) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

/// Asserts that `actual` is `expected` (errors through [`same_error`]).
#[track_caller]
pub fn assert_result<T>(what: &str, actual: &Result<T, Error>, expected: &Option<Error>) {
    match (actual, expected) {
        (Ok(_), None) => {}
        (Err(a), Some(e)) if same_error(a, e) => {}
        (Ok(_), Some(e)) => panic!("{what}: Ok, expected {e:?}"),
        (Err(a), None) => panic!("{what}: {a:?}, expected Ok"),
        (Err(a), Some(e)) => panic!("{what}: {a:?}, expected {e:?}"),
    }
}

/// A joint index type the fuzzer can produce.
pub trait FuzzJoint: JointIndex + model::ModelJoint + PartialEq {
    /// Size in bytes of one encoded index.
    const BYTES: usize;
    /// The next index off the input.
    fn read(b: &mut Bytes<'_>) -> Self;
    /// `i` wrapped into the type's range.
    fn wrap(i: usize) -> Self;
}

impl FuzzJoint for u8 {
    const BYTES: usize = 1;
    fn read(b: &mut Bytes<'_>) -> Self {
        b.u8()
    }
    fn wrap(i: usize) -> Self {
        i as u8
    }
}

impl FuzzJoint for u16 {
    const BYTES: usize = 2;
    fn read(b: &mut Bytes<'_>) -> Self {
        b.u16()
    }
    fn wrap(i: usize) -> Self {
        i as u16
    }
}

/// The integer scale of a weight type: `Some(255)` / `Some(65535)` for the quantised
/// ones, `None` for `f32`.
pub trait FuzzWeight: Weight + model::ModelWeight {
    /// The quantisation maximum, if quantised.
    const MAX: Option<u64>;
    /// The next weight off the input: raw bits for `f32` when `raw`, else a byte
    /// scaled to `[0, 1]`; the integer for the quantised types.
    fn read(b: &mut Bytes<'_>, raw: bool) -> Self;
    /// The stored integer of a quantised weight (the bits of an `f32`).
    fn bits(self) -> u64;
    /// A weight with an unusual bit pattern, to prefill outputs with.
    fn sentinel() -> Self;
}

impl FuzzWeight for f32 {
    const MAX: Option<u64> = None;
    fn read(b: &mut Bytes<'_>, raw: bool) -> Self {
        if raw { b.f32() } else { f32::from(b.u8()) / 255.0 }
    }
    fn bits(self) -> u64 {
        u64::from(self.to_bits())
    }
    fn sentinel() -> Self {
        f32::from_bits(0x7f12_3456)
    }
}

impl FuzzWeight for skinning::Unorm8 {
    const MAX: Option<u64> = Some(255);
    fn read(b: &mut Bytes<'_>, _raw: bool) -> Self {
        Self(b.u8())
    }
    fn bits(self) -> u64 {
        u64::from(self.0)
    }
    fn sentinel() -> Self {
        Self(0xa5)
    }
}

impl FuzzWeight for skinning::Unorm16 {
    const MAX: Option<u64> = Some(65535);
    fn read(b: &mut Bytes<'_>, _raw: bool) -> Self {
        Self(b.u16())
    }
    fn bits(self) -> u64 {
        u64::from(self.0)
    }
    fn sentinel() -> Self {
        Self(0xa5a5)
    }
}
