//! Joint index and weight types (sealed: `u8`/`u16` joints; `f32`, [`Unorm8`],
//! [`Unorm16`] weights), the weight-sum policy and weight normalisation.

use super::MAX_INFLUENCES;
use crate::error::{Error, Stream, check_len};

/// Tolerance of [`WeightSumPolicy::NearOne`]'s default, [`WeightSumPolicy::DEFAULT`]:
/// `|Σw − 1| ≤ 2·10⁻³`.
///
/// Why this number: float32 rounding of eight weights and their sum stays below 10⁻⁶,
/// and exporters that write weights with three decimals stay below 10⁻³; yet one step of
/// a `u8` weight (1/255 ≈ 3.9·10⁻³) is larger, so a quantised vertex whose integers do
/// not add up to 255 is reported — run [`normalize_weights`] on such data first.
pub const SUM_TOLERANCE: f32 = 2e-3;

mod sealed {
    /// Seals [`JointIndex`](super::JointIndex): only `u8` and `u16`.
    pub trait Sealed {}
    impl Sealed for u8 {}
    impl Sealed for u16 {}

    /// Seals [`Weight`](super::Weight) and carries what the crate needs of a weight's
    /// representation but a user never calls: the quantisation and normalisation.
    /// The trait is public inside a private module, so no one outside the crate can
    /// name it, implement it or call its items.
    pub trait WeightRepr: Copy {
        /// For quantised types the divisor of `q / MAX` (255 or 65535); 0 for `f32`.
        const QUANTUM_MAX: u32;

        /// For quantised types the stored integer `q`; 0 for `f32`.
        fn quantum(self) -> i32;

        /// Every weight of `w` as `f32` into `out` (as long as `w`): exactly
        /// [`Weight::to_f32`](super::Weight::to_f32) of each, written so that it
        /// vectorises without a division (see the quantised types' implementation).
        fn dequantize(w: &[Self], out: &mut [f32]);

        /// Rescales one vertex's weights so they sum to one: exactly `MAX` for quantised
        /// types, within rounding for `f32`. An all-zero vertex becomes `[1, 0, …]`.
        /// Weights must already be finite and non-negative.
        fn normalize_vertex(ws: &mut [Self]);
    }
}

/// A joint index type: `u8` or `u16` (glTF JOINTS_n component types).
pub trait JointIndex:
    bytemuck::Pod + Default + core::fmt::Debug + Send + Sync + sealed::Sealed
{
    /// How many joints this type can address.
    const COUNT: usize;
    /// The type's name as this crate prints it: `"u8"` or `"u16"`.
    const NAME: &'static str;
    /// The index as `usize`.
    fn index(self) -> usize;
    /// The index from a `usize`, or `None` if it does not fit.
    fn from_index(i: usize) -> Option<Self>;
}

impl JointIndex for u8 {
    const COUNT: usize = 256;
    const NAME: &'static str = "u8";
    #[inline(always)]
    fn index(self) -> usize {
        self as usize
    }
    #[inline]
    fn from_index(i: usize) -> Option<Self> {
        u8::try_from(i).ok()
    }
}

impl JointIndex for u16 {
    const COUNT: usize = 65536;
    const NAME: &'static str = "u16";
    #[inline(always)]
    fn index(self) -> usize {
        self as usize
    }
    #[inline]
    fn from_index(i: usize) -> Option<Self> {
        u16::try_from(i).ok()
    }
}

/// A weight normalised from `u8`: the value is `q / 255` (glTF `UNSIGNED_BYTE`,
/// normalized).
#[repr(transparent)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Unorm8(pub u8);

/// A weight normalised from `u16`: the value is `q / 65535` (glTF `UNSIGNED_SHORT`,
/// normalized).
#[repr(transparent)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Unorm16(pub u16);

/// A weight type: `f32`, [`Unorm8`] or [`Unorm16`] (glTF WEIGHTS_n component types).
///
/// Quantised weights are dequantised as `q as f32 / MAX` (a correctly rounded IEEE
/// division, the glTF formula), so every backend sees the same `f32` weight.
pub trait Weight:
    bytemuck::Pod + Default + core::fmt::Debug + Send + Sync + sealed::WeightRepr
{
    /// The type's name as this crate prints it: `"f32"`, `"u8n"` or `"u16n"`.
    const NAME: &'static str;
    /// The weight as `f32`.
    fn to_f32(self) -> f32;
}

impl Weight for f32 {
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }
}

impl sealed::WeightRepr for f32 {
    const QUANTUM_MAX: u32 = 0;

    #[inline(always)]
    fn quantum(self) -> i32 {
        0
    }

    #[inline(always)]
    fn dequantize(w: &[f32], out: &mut [f32]) {
        for (o, &w) in out.iter_mut().zip(w) {
            *o = w;
        }
    }

    fn normalize_vertex(ws: &mut [Self]) {
        let sum = ws.iter().fold(0.0f32, |s, &w| s + w);
        if sum > 0.0 && sum.is_finite() {
            for w in ws.iter_mut() {
                *w /= sum;
            }
        } else if let Some((first, rest)) = ws.split_first_mut() {
            // All zero (or, with huge weights, an overflowing sum: fall back to the
            // largest weight's share computed in f64).
            if sum == 0.0 {
                *first = 1.0;
                rest.iter_mut().for_each(|w| *w = 0.0);
            } else {
                let sum64: f64 = ws.iter().map(|&w| f64::from(w)).sum();
                for w in ws.iter_mut() {
                    *w = (f64::from(*w) / sum64) as f32;
                }
            }
        }
    }
}

macro_rules! unorm_weight {
    ($t:ty, $max:expr, $name:literal) => {
        impl Weight for $t {
            const NAME: &'static str = $name;
            #[inline(always)]
            fn to_f32(self) -> f32 {
                self.0 as f32 / $max as f32
            }
        }

        impl sealed::WeightRepr for $t {
            const QUANTUM_MAX: u32 = $max;

            #[inline(always)]
            fn quantum(self) -> i32 {
                i32::from(self.0)
            }

            /// `q · (1/MAX)` in `f64`, rounded once to `f32`: the same bits as the
            /// contract's correctly rounded `q / MAX` for every `q` (no `f32` midpoint
            /// lies within the `f64` product's error of any `q / MAX`; the unit test
            /// `f64_reciprocal_is_the_division` checks all 2^8 and 2^16 values), and a
            /// multiply where the division would bind the staging loop.
            #[inline(always)]
            fn dequantize(w: &[Self], out: &mut [f32]) {
                const RECIPROCAL: f64 = 1.0 / $max as f64;
                for (o, w) in out.iter_mut().zip(w) {
                    *o = (f64::from(w.0) * RECIPROCAL) as f32;
                }
            }

            fn normalize_vertex(ws: &mut [Self]) {
                normalize_quantized(ws, $max, |w| u64::from(w.0), |q| Self(q as _));
            }
        }
    };
}
unorm_weight!(Unorm8, 255u32, "u8n");
unorm_weight!(Unorm16, 65535u32, "u16n");

/// Largest-remainder rescaling of integer weights so they add up to exactly `max`.
/// Ties in the remainder go to the lower slot, so the result is deterministic.
fn normalize_quantized<W: Copy>(
    ws: &mut [W],
    max: u32,
    get: impl Fn(W) -> u64,
    put: impl Fn(u64) -> W,
) {
    let max = u64::from(max);
    let sum: u64 = ws.iter().map(|&w| get(w)).sum();
    if sum == 0 {
        for (i, w) in ws.iter_mut().enumerate() {
            *w = put(if i == 0 { max } else { 0 });
        }
        return;
    }
    let mut rem = [0u64; MAX_INFLUENCES];
    let mut total = 0u64;
    for (i, w) in ws.iter_mut().enumerate() {
        let scaled = get(*w) * max;
        let q = scaled / sum;
        rem[i] = scaled % sum;
        total += q;
        *w = put(q);
    }
    // total ≤ max and max − total < number of slots: hand out the missing units to the
    // largest remainders.
    for _ in total..max {
        let mut best = 0;
        for i in 1..ws.len() {
            if rem[i] > rem[best] {
                best = i;
            }
        }
        rem[best] = 0;
        ws[best] = put(get(ws[best]) + 1);
    }
}

/// How [`Influences::new`](super::Influences::new) treats each vertex's weight sum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WeightSumPolicy {
    /// Only require finite, non-negative weights. Sums other than one scale the skinned
    /// vertex (a rest pose under identity joints moves toward the origin); that is the
    /// caller's decision.
    Unchecked,
    /// Also require `|Σw − 1| ≤ tolerance` for every vertex, and report an all-zero
    /// vertex as [`Error::ZeroWeights`].
    NearOne {
        /// The largest accepted `|Σw − 1|`.
        tolerance: f32,
    },
}

impl WeightSumPolicy {
    /// `NearOne` with [`SUM_TOLERANCE`].
    pub const DEFAULT: Self = Self::NearOne { tolerance: SUM_TOLERANCE };
}

impl Default for WeightSumPolicy {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Rescales every vertex's weights so they sum to one, in place: `f32` weights are
/// divided by their sum; quantised weights are redistributed (largest remainder) so
/// their integers add up to exactly 255 or 65535, the rounding of which is otherwise a
/// visible source of artefacts (a vertex whose `u8` weights sum to 254 shrinks toward
/// the origin by 1/255).
///
/// A vertex whose weights are all zero becomes a rigid binding to its slot-0 joint
/// (weight one there, zero elsewhere): the vertex then follows a real joint instead of
/// collapsing to the origin, and slot 0 is where exporters put the dominant joint.
///
/// `planes[k]` is slot `k`'s weight plane (any mutable container of slices: `&mut [W]`,
/// `Vec<W>`, `[W; N]`); all must have the same length.
///
/// # Errors
/// [`Error::InfluenceCount`], [`Error::LengthMismatch`], or for `f32`
/// [`Error::WeightNotFinite`] / [`Error::WeightNegative`] naming the first bad weight.
/// Nothing is written on error.
pub fn normalize_weights<W: Weight>(planes: &mut [impl AsMut<[W]>]) -> Result<(), Error> {
    let slots = planes.len();
    if slots == 0 || slots > MAX_INFLUENCES {
        return Err(Error::InfluenceCount { found: slots });
    }
    let len = planes[0].as_mut().len();
    for (slot, p) in planes.iter_mut().enumerate() {
        check_len(Stream::Weights { slot }, len, p.as_mut().len())?;
    }
    for vertex in 0..len {
        for (slot, p) in planes.iter_mut().enumerate() {
            let value = p.as_mut()[vertex].to_f32();
            if !value.is_finite() {
                return Err(Error::WeightNotFinite { vertex, slot, value });
            }
            if value < 0.0 {
                return Err(Error::WeightNegative { vertex, slot, value });
            }
        }
    }
    let mut buf = [W::default(); MAX_INFLUENCES];
    for v in 0..len {
        for (k, p) in planes.iter_mut().enumerate() {
            buf[k] = p.as_mut()[v];
        }
        W::normalize_vertex(&mut buf[..slots]);
        for (k, p) in planes.iter_mut().enumerate() {
            p.as_mut()[v] = buf[k];
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::sealed::WeightRepr;
    use super::*;

    #[test]
    fn quantized_normalization_sums_exactly() {
        let mut a = [Unorm8(100), Unorm8(100), Unorm8(54), Unorm8(0)];
        Unorm8::normalize_vertex(&mut a);
        assert_eq!(a.iter().map(|w| u32::from(w.0)).sum::<u32>(), 255);
        let mut b = [Unorm16(1), Unorm16(1), Unorm16(1)];
        Unorm16::normalize_vertex(&mut b);
        assert_eq!(b.iter().map(|w| u32::from(w.0)).sum::<u32>(), 65535);
        assert_eq!(b, [Unorm16(21845), Unorm16(21845), Unorm16(21845)]);
        let mut z = [Unorm8(0); 4];
        Unorm8::normalize_vertex(&mut z);
        assert_eq!(z, [Unorm8(255), Unorm8(0), Unorm8(0), Unorm8(0)]);
        let mut f = [0.0f32, 0.0];
        f32::normalize_vertex(&mut f);
        assert_eq!(f, [1.0, 0.0]);
        let mut g = [1.0f32, 3.0];
        f32::normalize_vertex(&mut g);
        assert_eq!(g, [0.25, 0.75]);
    }

    /// The staging path's division-free dequantisation gives the contract's bits
    /// (`q as f32 / MAX`, correctly rounded) for every value of both types, and `f32`
    /// weights pass through unchanged.
    #[test]
    fn f64_reciprocal_is_the_division() {
        let u8s: std::vec::Vec<Unorm8> = (0..=u8::MAX).map(Unorm8).collect();
        let u16s: std::vec::Vec<Unorm16> = (0..=u16::MAX).map(Unorm16).collect();
        let mut out = std::vec![f32::NAN; u16s.len()];
        Unorm8::dequantize(&u8s, &mut out);
        for (q, o) in u8s.iter().zip(&out) {
            assert_eq!(o.to_bits(), (f32::from(q.0) / 255.0).to_bits(), "Unorm8({})", q.0);
        }
        Unorm16::dequantize(&u16s, &mut out);
        for (q, o) in u16s.iter().zip(&out) {
            assert_eq!(o.to_bits(), (f32::from(q.0) / 65535.0).to_bits(), "Unorm16({})", q.0);
            assert_eq!(o.to_bits(), q.to_f32().to_bits());
        }
        let f = [0.0f32, -0.0, 0.25, 1.0, f32::MIN_POSITIVE];
        f32::dequantize(&f, &mut out);
        assert!(f.iter().zip(&out).all(|(a, b)| a.to_bits() == b.to_bits()));
    }
}
