//! Influences whose joint and weight types are known only at run time (every glTF
//! loader's situation): an enum over the six sealed pairs, dispatched once per call.
//!
//! [`AnyInfluences`] wraps a typed [`Influences`] view; [`AnyInfluenceBuffer`] (`alloc`)
//! owns one, built from glTF sets whose component types ([`JointSet`], [`WeightSet`])
//! come from the file. Code that needs the concrete types (compaction, a custom loop)
//! gets them through [`InfluencesVisitor`].

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

#[cfg(feature = "alloc")]
use super::{GltfSet, InfluenceBuffer, WeightSumPolicy};
use super::{Influences, JointIndex, Unorm8, Unorm16, Weight};
#[cfg(feature = "alloc")]
use crate::error::Error;

/// Something to do with influences of concrete types: [`AnyInfluences::visit`] calls
/// [`visit`](Self::visit) with the types the enum holds. The way to reach generic code
/// (say [`crate::CompactBuffer::new`]) from run-time-typed influences.
///
/// ```
/// use skinning::{AnyInfluences, Influences, InfluencesVisitor, JointIndex, Weight, WeightSumPolicy};
/// struct Slots;
/// impl InfluencesVisitor for Slots {
///     type Output = usize;
///     fn visit<J: JointIndex, W: Weight>(self, i: &Influences<'_, J, W>) -> usize {
///         i.slots()
///     }
/// }
/// let (j, w) = ([0u8, 1], [1.0f32, 1.0]);
/// let any = AnyInfluences::from(Influences::new(&[&j], &[&w], 2, WeightSumPolicy::DEFAULT)?);
/// assert_eq!(any.visit(Slots), 1);
/// # Ok::<(), skinning::Error>(())
/// ```
pub trait InfluencesVisitor {
    /// What the visit returns.
    type Output;
    /// Called once, with the concrete influences.
    fn visit<J: JointIndex, W: Weight>(self, influences: &Influences<'_, J, W>) -> Self::Output;
}

macro_rules! any_influences {
    ($($variant:ident($j:ty, $w:ty),)*) => {
        /// A validated [`Influences`] view of any of the six joint/weight type pairs.
        /// Skin it with [`crate::skin_any`] or [`crate::Backend::skin_any`]: the type is
        /// matched once per call, then the call is exactly [`crate::skin`].
        #[derive(Clone, Copy, Debug)]
        #[allow(missing_docs)]
        pub enum AnyInfluences<'a> {
            $($variant(Influences<'a, $j, $w>),)*
        }

        $(impl<'a> From<Influences<'a, $j, $w>> for AnyInfluences<'a> {
            fn from(i: Influences<'a, $j, $w>) -> Self {
                AnyInfluences::$variant(i)
            }
        })*

        impl AnyInfluences<'_> {
            /// Calls `v` with the concrete influences.
            pub fn visit<V: InfluencesVisitor>(&self, v: V) -> V::Output {
                match self {
                    $(AnyInfluences::$variant(i) => v.visit(i),)*
                }
            }
        }

        /// Owned, validated influences of any of the six joint/weight type pairs
        /// (`alloc` feature): what a loader keeps when the file chooses the types.
        #[cfg(feature = "alloc")]
        #[derive(Clone, Debug, PartialEq)]
        #[allow(missing_docs)]
        pub enum AnyInfluenceBuffer {
            $($variant(InfluenceBuffer<$j, $w>),)*
        }

        $(#[cfg(feature = "alloc")]
        impl From<InfluenceBuffer<$j, $w>> for AnyInfluenceBuffer {
            fn from(b: InfluenceBuffer<$j, $w>) -> Self {
                AnyInfluenceBuffer::$variant(b)
            }
        })*

        #[cfg(feature = "alloc")]
        impl AnyInfluenceBuffer {
            /// A validated view for skinning, in O(1).
            pub fn view(&self) -> AnyInfluences<'_> {
                match self {
                    $(AnyInfluenceBuffer::$variant(b) => AnyInfluences::$variant(b.view()),)*
                }
            }

            /// Rescales weights so every vertex sums to one
            /// ([`InfluenceBuffer::normalize`]).
            pub fn normalize(&mut self) {
                match self {
                    $(AnyInfluenceBuffer::$variant(b) => b.normalize(),)*
                }
            }
        }
    };
}

any_influences! {
    U8F32(u8, f32),
    U8Unorm8(u8, Unorm8),
    U8Unorm16(u8, Unorm16),
    U16F32(u16, f32),
    U16Unorm8(u16, Unorm8),
    U16Unorm16(u16, Unorm16),
}

/// The common accessors, through [`AnyInfluences::visit`].
macro_rules! visit_fn {
    ($(#[$doc:meta])* $name:ident -> $t:ty, |$i:ident| $e:expr) => {
        $(#[$doc])*
        pub fn $name(&self) -> $t {
            struct V;
            impl InfluencesVisitor for V {
                type Output = $t;
                fn visit<J: JointIndex, W: Weight>(self, $i: &Influences<'_, J, W>) -> $t {
                    $e
                }
            }
            self.visit(V)
        }
    };
}

impl AnyInfluences<'_> {
    visit_fn!(
        /// Number of vertices.
        len -> usize, |i| i.len()
    );
    visit_fn!(
        /// Influence slots per vertex (`K`).
        slots -> usize, |i| i.slots()
    );
    visit_fn!(
        /// The largest joint index any vertex uses.
        max_joint -> Option<u32>, |i| i.max_joint()
    );
    visit_fn!(
        /// The joint type's glTF name: `"u8"` or `"u16"`.
        joint_type -> &'static str, |_i| J::NAME
    );
    visit_fn!(
        /// The weight type's name: `"f32"`, `"u8n"` or `"u16n"`.
        weight_type -> &'static str, |_i| W::NAME
    );

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One glTF `JOINTS_n` accessor, in the component type the file stores.
#[derive(Clone, Copy, Debug)]
pub enum JointSet<'a> {
    /// `UNSIGNED_BYTE`.
    U8(&'a [[u8; 4]]),
    /// `UNSIGNED_SHORT`.
    U16(&'a [[u16; 4]]),
}

/// One glTF `WEIGHTS_n` accessor, in the component type the file stores.
#[derive(Clone, Copy, Debug)]
pub enum WeightSet<'a> {
    /// `FLOAT`.
    F32(&'a [[f32; 4]]),
    /// `UNSIGNED_BYTE`, normalized.
    Unorm8(&'a [[Unorm8; 4]]),
    /// `UNSIGNED_SHORT`, normalized.
    Unorm16(&'a [[Unorm16; 4]]),
}

#[cfg(feature = "alloc")]
impl AnyInfluenceBuffer {
    /// Builds planes from glTF sets whose component types the file chose:
    /// `sets[s] = (JOINTS_s, WEIGHTS_s)`. Sets of one type keep it; mixed sets are
    /// widened exactly to the common type (`u8` joints to `u16`; quantised weights to
    /// the `f32` the kernel would dequantise them to, so the results are the same bits).
    ///
    /// # Errors
    /// As [`InfluenceBuffer::from_gltf`].
    pub fn from_gltf(
        sets: &[(JointSet<'_>, WeightSet<'_>)],
        joint_count: usize,
        policy: WeightSumPolicy,
    ) -> Result<Self, Error> {
        let all_u8 = sets.iter().all(|(j, _)| matches!(j, JointSet::U8(_)));
        if all_u8 {
            let js: Vec<&[[u8; 4]]> =
                sets.iter().map(|(j, _)| if let JointSet::U8(j) = j { *j } else { &[] }).collect();
            Self::with_weights(&js, sets, joint_count, policy)
        } else {
            let wide: Vec<alloc::borrow::Cow<'_, [[u16; 4]]>> = sets
                .iter()
                .map(|(j, _)| match j {
                    JointSet::U8(j) => j.iter().map(|v| v.map(u16::from)).collect(),
                    JointSet::U16(j) => alloc::borrow::Cow::Borrowed(*j),
                })
                .collect();
            let js: Vec<&[[u16; 4]]> = wide.iter().map(|c| &c[..]).collect();
            Self::with_weights(&js, sets, joint_count, policy)
        }
    }

    /// The weight half of [`from_gltf`](Self::from_gltf), for joints of type `J`.
    fn with_weights<J: JointIndex>(
        joints: &[&[[J; 4]]],
        sets: &[(JointSet<'_>, WeightSet<'_>)],
        joint_count: usize,
        policy: WeightSumPolicy,
    ) -> Result<Self, Error>
    where
        InfluenceBuffer<J, f32>: Into<Self>,
        InfluenceBuffer<J, Unorm8>: Into<Self>,
        InfluenceBuffer<J, Unorm16>: Into<Self>,
    {
        fn typed<J: JointIndex, W: Weight>(
            joints: &[&[[J; 4]]],
            weights: &[&[[W; 4]]],
            joint_count: usize,
            policy: WeightSumPolicy,
        ) -> Result<InfluenceBuffer<J, W>, Error> {
            let sets: Vec<GltfSet<'_, J, W>> =
                joints.iter().copied().zip(weights.iter().copied()).collect();
            InfluenceBuffer::from_gltf(&sets, joint_count, policy)
        }
        let pick = |f: fn(&WeightSet<'_>) -> bool| sets.iter().all(|(_, w)| f(w));
        if pick(|w| matches!(w, WeightSet::Unorm8(_))) {
            let ws: Vec<&[[Unorm8; 4]]> = sets
                .iter()
                .map(|(_, w)| if let WeightSet::Unorm8(w) = w { *w } else { &[] })
                .collect();
            return typed(joints, &ws, joint_count, policy).map(Into::into);
        }
        if pick(|w| matches!(w, WeightSet::Unorm16(_))) {
            let ws: Vec<&[[Unorm16; 4]]> = sets
                .iter()
                .map(|(_, w)| if let WeightSet::Unorm16(w) = w { *w } else { &[] })
                .collect();
            return typed(joints, &ws, joint_count, policy).map(Into::into);
        }
        let wide: Vec<alloc::borrow::Cow<'_, [[f32; 4]]>> = sets
            .iter()
            .map(|(_, w)| match w {
                WeightSet::F32(w) => alloc::borrow::Cow::Borrowed(*w),
                WeightSet::Unorm8(w) => w.iter().map(|v| v.map(Weight::to_f32)).collect(),
                WeightSet::Unorm16(w) => w.iter().map(|v| v.map(Weight::to_f32)).collect(),
            })
            .collect();
        let ws: Vec<&[[f32; 4]]> = wide.iter().map(|c| &c[..]).collect();
        typed(joints, &ws, joint_count, policy).map(Into::into)
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.view().len()
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Influence slots per vertex.
    pub fn slots(&self) -> usize {
        self.view().slots()
    }
}
