//! Shared helpers of the fuzz targets: the byte reader every target decodes its input
//! with, exactly sized buffers, bit comparisons, and reference models of what the
//! crate documents (the arithmetic contract of the kernel, the validation order of
//! the influence planes).
//!
//! The input encodings are described at the top of each target; `fuzz/seeds.py`
//! writes the same encodings, so a change to a reader here or there must be mirrored
//! in that script.

use skinning::{Error, JointIndex, JointMatrix, MAX_INFLUENCES, Stream, Weight, WeightSumPolicy};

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
pub trait FuzzJoint: JointIndex + PartialEq {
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
pub trait FuzzWeight: Weight {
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

/// What `Influences::new` must return, from its documentation: in the order checked,
/// `InfluenceCount` (not 1..=8 slots), `SlotCountMismatch`, `LengthMismatch` (per slot,
/// joints then weights, against `joints[0]`), then per vertex in slot order
/// `JointOutOfRange`, `WeightNotFinite`, `WeightNegative`, and with `NearOne` the
/// vertex's `ZeroWeights` and `WeightSum` (the sum accumulated in f32, slot order).
pub fn expected_influences<J: JointIndex, W: Weight>(
    joints: &[&[J]],
    weights: &[&[W]],
    joint_count: usize,
    policy: WeightSumPolicy,
) -> Option<Error> {
    let slots = joints.len();
    if slots == 0 || slots > MAX_INFLUENCES {
        return Some(Error::InfluenceCount { found: slots });
    }
    if weights.len() != slots {
        return Some(Error::SlotCountMismatch { joints: slots, weights: weights.len() });
    }
    let len = joints[0].len();
    for slot in 0..slots {
        if joints[slot].len() != len {
            let found = joints[slot].len();
            return Some(Error::LengthMismatch {
                stream: Stream::Joints { slot },
                expected: len,
                found,
            });
        }
        if weights[slot].len() != len {
            let found = weights[slot].len();
            return Some(Error::LengthMismatch {
                stream: Stream::Weights { slot },
                expected: len,
                found,
            });
        }
    }
    for vertex in 0..len {
        let mut sum = 0.0f32;
        let mut all_zero = true;
        for slot in 0..slots {
            let j = joints[slot][vertex].index();
            if j >= joint_count {
                return Some(Error::JointOutOfRange { vertex, slot, joint: j as u32, joint_count });
            }
            let w = weights[slot][vertex].to_f32();
            if !w.is_finite() {
                return Some(Error::WeightNotFinite { vertex, slot, value: w });
            }
            if w < 0.0 {
                return Some(Error::WeightNegative { vertex, slot, value: w });
            }
            all_zero &= w == 0.0;
            sum += w;
        }
        if let WeightSumPolicy::NearOne { tolerance } = policy {
            if all_zero {
                return Some(Error::ZeroWeights { vertex });
            }
            // A NaN tolerance rejects.
            let within = (sum - 1.0).abs() <= tolerance;
            if !within {
                return Some(Error::WeightSum { vertex, sum });
            }
        }
    }
    None
}

/// The largest joint index used, `None` without vertices (as `Influences::max_joint`).
pub fn max_joint<J: JointIndex>(joints: &[&[J]]) -> Option<u32> {
    joints.iter().flat_map(|p| p.iter()).map(|j| j.index() as u32).max()
}

/// The kernel's arithmetic contract, written out one vertex at a time (crate docs,
/// "The arithmetic contract"): weights dequantised by `to_f32`; the 12 elements of
/// `[K | t]` blended in slot order, `m = w₀·K[j₀]`, `m = m + w_k·K[j_k]`; positions
/// `((m0·x + m1·y) + m2·z) + t`; directions without `t`; optional renormalisation
/// `s = (a·a + b·b) + c·c`, `v / sqrt(s)` if `s > 0`; tangent w copied.
///
/// `inp` holds the ten input planes (positions xyz, normals xyz, tangents xyzw), each
/// `n` long where used; the returned planes are the expected outputs, `None` where the
/// stream is off.
pub fn reference_skin<J: JointIndex, W: Weight>(
    palette: &[JointMatrix],
    joints: &[&[J]],
    weights: &[&[W]],
    inp: [&[f32]; 10],
    normals: bool,
    tangents: bool,
    renormalize: bool,
) -> [Option<Vec<f32>>; 10] {
    let n = joints.first().map_or(0, |p| p.len());
    let on = |i: usize| i < 3 || (normals && (3..6).contains(&i)) || (tangents && i >= 6);
    let mut out: [Option<Vec<f32>>; 10] =
        core::array::from_fn(|i| on(i).then(|| Vec::with_capacity(n)));
    for v in 0..n {
        let mut m = [0.0f32; 12];
        for (k, (jp, wp)) in joints.iter().zip(weights).enumerate() {
            let w = wp[v].to_f32();
            let e = palette[jp[v].index()].to_array();
            for i in 0..12 {
                m[i] = if k == 0 { e[i] * w } else { m[i] + e[i] * w };
            }
        }
        let pos = |r: usize| {
            ((m[4 * r] * inp[0][v] + m[4 * r + 1] * inp[1][v]) + m[4 * r + 2] * inp[2][v])
                + m[4 * r + 3]
        };
        let dir = |x: f32, y: f32, z: f32| {
            let mut d = [0.0f32; 3];
            for (r, d) in d.iter_mut().enumerate() {
                *d = (m[4 * r] * x + m[4 * r + 1] * y) + m[4 * r + 2] * z;
            }
            if renormalize {
                let s = (d[0] * d[0] + d[1] * d[1]) + d[2] * d[2];
                if s > 0.0 {
                    let l = s.sqrt();
                    d = d.map(|c| c / l);
                }
            }
            d
        };
        let mut vals = [0.0f32; 10];
        vals[..3].copy_from_slice(&[pos(0), pos(1), pos(2)]);
        if normals {
            vals[3..6].copy_from_slice(&dir(inp[3][v], inp[4][v], inp[5][v]));
        }
        if tangents {
            vals[6..9].copy_from_slice(&dir(inp[6][v], inp[7][v], inp[8][v]));
            vals[9] = inp[9][v];
        }
        for (o, &val) in out.iter_mut().zip(&vals) {
            if let Some(o) = o {
                o.push(val);
            }
        }
    }
    out
}
