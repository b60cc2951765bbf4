//! [`Influences`]: validated joint and weight planes, the kernel's input contract.

use core::ops::Range;

use super::{JointIndex, MAX_INFLUENCES, Weight, WeightSumPolicy};
use crate::error::{Error, Stream, check_len, check_range};

/// The slot count of `joints` joint planes and `weights` weight planes: 1–8, and equal.
fn check_slots(joints: usize, weights: usize) -> Result<usize, Error> {
    if joints == 0 || joints > MAX_INFLUENCES {
        return Err(Error::InfluenceCount { found: joints });
    }
    if weights != joints {
        return Err(Error::SlotCountMismatch { joints, weights });
    }
    Ok(joints)
}

/// Validated influence planes: `K` joint planes and `K` weight planes of equal length,
/// every joint below the skeleton's joint count, every weight finite and non-negative.
///
/// Validation runs once, here, in O(vertices × K); skinning then checks only that the
/// palette covers [`Influences::max_joint`], in O(1). Build it once per mesh and keep it.
///
/// ```
/// use skinning::{Influences, Unorm8, WeightSumPolicy};
/// let joints0 = [0u8, 1, 2];
/// let joints1 = [1u8, 0, 0];
/// let weights0 = [Unorm8(255), Unorm8(128), Unorm8(0)];
/// let weights1 = [Unorm8(0), Unorm8(127), Unorm8(255)];
/// let infl = Influences::new(&[&joints0, &joints1], &[&weights0, &weights1], 3, WeightSumPolicy::DEFAULT)?;
/// assert_eq!((infl.len(), infl.slots(), infl.max_joint()), (3, 2, Some(2)));
/// # Ok::<(), skinning::Error>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Influences<'a, J, W> {
    joints: [&'a [J]; MAX_INFLUENCES],
    weights: [&'a [W]; MAX_INFLUENCES],
    slots: usize,
    len: usize,
    max_joint: Option<u32>,
}

impl<'a, J: JointIndex, W: Weight> Influences<'a, J, W> {
    /// A view of planes already known to be valid (derived from validated influences by
    /// moving slots of each vertex, as compaction does). `max_joint` is theirs.
    pub(crate) fn from_validated(
        joints: [&'a [J]; MAX_INFLUENCES],
        weights: [&'a [W]; MAX_INFLUENCES],
        slots: usize,
        len: usize,
        max_joint: Option<u32>,
    ) -> Self {
        Self { joints, weights, slots, len, max_joint }
    }

    /// Validates and views influence planes: `joints[k]` and `weights[k]` are slot `k`.
    ///
    /// # Errors
    /// In the order checked: [`Error::InfluenceCount`] (not 1..=8 slots),
    /// [`Error::SlotCountMismatch`], [`Error::LengthMismatch`] (a plane's length differs
    /// from `joints[0]`'s), then per vertex in order [`Error::JointOutOfRange`],
    /// [`Error::WeightNotFinite`], [`Error::WeightNegative`], and with
    /// [`WeightSumPolicy::NearOne`] [`Error::ZeroWeights`] and [`Error::WeightSum`].
    pub fn new(
        joints: &[&'a [J]],
        weights: &[&'a [W]],
        joint_count: usize,
        policy: WeightSumPolicy,
    ) -> Result<Self, Error> {
        let slots = check_slots(joints.len(), weights.len())?;
        let len = joints[0].len();
        for slot in 0..slots {
            check_len(Stream::Joints { slot }, len, joints[slot].len())?;
            check_len(Stream::Weights { slot }, len, weights[slot].len())?;
        }
        let mut max_joint: Option<u32> = None;
        for vertex in 0..len {
            let mut sum = 0.0f32;
            let mut all_zero = true;
            for slot in 0..slots {
                let j = joints[slot][vertex].index();
                if j >= joint_count {
                    return Err(Error::JointOutOfRange {
                        vertex,
                        slot,
                        joint: j as u32,
                        joint_count,
                    });
                }
                max_joint = Some(max_joint.map_or(j as u32, |m| m.max(j as u32)));
                let w = weights[slot][vertex].to_f32();
                if !w.is_finite() {
                    return Err(Error::WeightNotFinite { vertex, slot, value: w });
                }
                if w < 0.0 {
                    return Err(Error::WeightNegative { vertex, slot, value: w });
                }
                all_zero &= w == 0.0;
                sum += w;
            }
            if let WeightSumPolicy::NearOne { tolerance } = policy {
                if all_zero {
                    return Err(Error::ZeroWeights { vertex });
                }
                // Written so that a NaN tolerance rejects rather than accepts.
                let within = (sum - 1.0).abs() <= tolerance;
                if !within {
                    return Err(Error::WeightSum { vertex, sum });
                }
            }
        }
        let mut j: [&'a [J]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
        let mut w: [&'a [W]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
        j[..slots].copy_from_slice(joints);
        w[..slots].copy_from_slice(weights);
        Ok(Self { joints: j, weights: w, slots, len, max_joint })
    }

    /// [`Influences::new`] for planes held in any container of slices — owned
    /// `Vec<Vec<J>>`, arrays of arrays `[[J; N]; K]`, `[Vec<J>; K]` — without collecting a
    /// `Vec<&[J]>` first.
    ///
    /// ```
    /// use skinning::{Influences, WeightSumPolicy};
    /// let joints: Vec<Vec<u16>> = vec![vec![0, 1], vec![1, 0]];
    /// let weights = [[0.75f32, 0.5], [0.25, 0.5]];
    /// let infl = Influences::from_planes(&joints, &weights, 2, WeightSumPolicy::DEFAULT)?;
    /// assert_eq!((infl.len(), infl.slots()), (2, 2));
    /// # Ok::<(), skinning::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`Influences::new`].
    pub fn from_planes<P: AsRef<[J]>, Q: AsRef<[W]>>(
        joints: &'a [P],
        weights: &'a [Q],
        joint_count: usize,
        policy: WeightSumPolicy,
    ) -> Result<Self, Error> {
        let slots = check_slots(joints.len(), weights.len())?;
        let jp: [&'a [J]; MAX_INFLUENCES] =
            core::array::from_fn(|k| joints.get(k).map_or(&[][..], AsRef::as_ref));
        let wp: [&'a [W]; MAX_INFLUENCES] =
            core::array::from_fn(|k| weights.get(k).map_or(&[][..], AsRef::as_ref));
        Self::new(&jp[..slots], &wp[..slots], joint_count, policy)
    }

    /// Number of vertices.
    #[inline]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no vertices.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Influence slots per vertex (`K`).
    #[inline]
    pub fn slots(&self) -> usize {
        self.slots
    }
    /// Vertices `range` of these influences, in O(1) and without re-validation: the
    /// whole view's [`max_joint`](Self::max_joint) stays the piece's bound (a valid one,
    /// perhaps not the tightest). A job split into pieces, each skinned with its own
    /// sub-range views, gives the same bits as the whole job on every backend.
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `range` is not within `0..len()`.
    pub fn slice(&self, range: Range<usize>) -> Result<Self, Error> {
        check_range(range.start, range.end, self.len)?;
        // Slots past `slots` are empty planes and stay empty.
        let (mut joints, mut weights) = (self.joints, self.weights);
        for (j, w) in joints.iter_mut().zip(&mut weights).take(self.slots) {
            (*j, *w) = (&j[range.clone()], &w[range.clone()]);
        }
        Ok(Self { joints, weights, slots: self.slots, len: range.len(), max_joint: self.max_joint })
    }

    /// The vertices before `mid` and from `mid` on, in O(1) (see [`slice`](Self::slice)).
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `mid > len()`.
    pub fn split_at(&self, mid: usize) -> Result<(Self, Self), Error> {
        Ok((self.slice(0..mid)?, self.slice(mid..self.len)?))
    }

    /// The largest joint index any vertex uses (`None` when there are no vertices).
    #[inline]
    pub fn max_joint(&self) -> Option<u32> {
        self.max_joint
    }

    /// The joint planes, one per slot.
    #[inline]
    pub fn joint_planes(&self) -> &[&'a [J]] {
        &self.joints[..self.slots]
    }

    /// The weight planes, one per slot.
    #[inline]
    pub fn weight_planes(&self) -> &[&'a [W]] {
        &self.weights[..self.slots]
    }

    /// Vertex `v`'s joint and weight in `slot`, or `None` out of range.
    #[inline]
    pub fn get(&self, v: usize, slot: usize) -> Option<(J, W)> {
        if slot >= self.slots {
            return None;
        }
        Some((*self.joints[slot].get(v)?, *self.weights[slot].get(v)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::streams::WeightSumPolicy;

    #[test]
    fn influences_report_the_bad_vertex() {
        let j = [0u16, 1, 5];
        let w = [1.0f32, 1.0, 1.0];
        let e = Influences::new(&[&j], &[&w], 3, WeightSumPolicy::DEFAULT).unwrap_err();
        assert_eq!(e, Error::JointOutOfRange { vertex: 2, slot: 0, joint: 5, joint_count: 3 });
        let w2 = [1.0f32, f32::NAN, 1.0];
        let e = Influences::new(&[&j], &[&w2], 6, WeightSumPolicy::Unchecked).unwrap_err();
        assert!(matches!(e, Error::WeightNotFinite { vertex: 1, slot: 0, .. }));
    }
}
