//! Axis-aligned bounding boxes of skinned positions, computed inside the kernel.
//!
//! [`SkinOutput::with_bounds`](crate::SkinOutput::with_bounds) asks a skinning call for
//! the box of the positions it writes; the kernel keeps a per-lane minimum and maximum
//! of the position registers it is about to store and reduces them once per call, so
//! the box costs no second pass over the output.
//!
//! # Policy
//! - The box is exactly the component-wise minimum and maximum over the skinned
//!   positions of the call (`==` on every `f32`), on every backend and for every split
//!   of a job into pieces whose boxes are [merged](Aabb::merge).
//! - **NaN** components are skipped: a vertex whose `x` is NaN still contributes its
//!   `y` and `z`. (With validated influences NaN comes only from a non-finite palette.)
//!   Infinities count like any other value.
//! - A call with no vertex, or with only NaN in a component, gives that component the
//!   empty range `min = +∞`, `max = −∞` ([`Aabb::EMPTY`]; [`Aabb::is_empty`]).
//! - A bound that is zero is `+0.0`: `−0.0` and `+0.0` are equal, and which one a SIMD
//!   minimum keeps depends on the order it meets them, so the box is canonicalised to
//!   keep its bits the same on every backend and for every split.

use glam::Vec3;

/// An axis-aligned box: `min` and `max` corners, component-wise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// The smallest coordinate on each axis.
    pub min: Vec3,
    /// The largest coordinate on each axis.
    pub max: Vec3,
}

impl Default for Aabb {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl Aabb {
    /// The box of no points: `min = +∞`, `max = −∞`, the identity of [`Aabb::merge`].
    pub const EMPTY: Aabb = Aabb { min: Vec3::INFINITY, max: Vec3::NEG_INFINITY };

    /// Whether some axis has no point (`min > max` there).
    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
    }

    /// The box of one point (NaN components skipped, as in a skinning call).
    pub fn from_point(p: Vec3) -> Aabb {
        Aabb::EMPTY.include(p)
    }

    /// This box grown to contain `p` (NaN components of `p` skipped).
    pub fn include(self, p: Vec3) -> Aabb {
        let (min, max) = (self.min.to_array(), self.max.to_array());
        let p = p.to_array();
        Aabb {
            min: Vec3::from_array(core::array::from_fn(|i| lesser(p[i], min[i]))),
            max: Vec3::from_array(core::array::from_fn(|i| greater(p[i], max[i]))),
        }
        .canonical()
    }

    /// The box of the points of both: what one call over both pieces of a split job
    /// gives. [`Aabb::EMPTY`] is its identity; NaN corners are skipped.
    pub fn merge(self, other: Aabb) -> Aabb {
        self.raw_merge(other).canonical()
    }

    /// [`Aabb::merge`] without canonicalising zeros (the kernel's running form).
    pub(crate) fn raw_merge(self, other: Aabb) -> Aabb {
        let (amin, amax) = (self.min.to_array(), self.max.to_array());
        let (bmin, bmax) = (other.min.to_array(), other.max.to_array());
        Aabb {
            min: Vec3::from_array(core::array::from_fn(|i| lesser(bmin[i], amin[i]))),
            max: Vec3::from_array(core::array::from_fn(|i| greater(bmax[i], amax[i]))),
        }
    }

    /// `−0.0` bounds as `+0.0` (`x + 0.0` is `x` for every other value, and `+∞`/`−∞`
    /// stay); see the module's policy.
    pub(crate) fn canonical(self) -> Aabb {
        Aabb { min: self.min + Vec3::ZERO, max: self.max + Vec3::ZERO }
    }
}

/// `if x < acc { x } else { acc }`: the minimum the kernel's lanes compute (a NaN `x`
/// keeps `acc`).
#[inline(always)]
pub(crate) fn lesser(x: f32, acc: f32) -> f32 {
    if x < acc { x } else { acc }
}

/// `if x > acc { x } else { acc }`: the maximum the kernel's lanes compute.
#[inline(always)]
pub(crate) fn greater(x: f32, acc: f32) -> f32 {
    if x > acc { x } else { acc }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_is_the_identity_of_merge() {
        let b = Aabb { min: Vec3::new(-1.0, 0.0, 2.0), max: Vec3::new(1.0, 3.0, 2.0) };
        assert_eq!(Aabb::EMPTY.merge(b), b);
        assert_eq!(b.merge(Aabb::EMPTY), b);
        assert!(Aabb::EMPTY.is_empty());
        assert!(!b.is_empty());
    }

    #[test]
    fn nan_components_are_skipped_and_zeros_are_positive() {
        let b = Aabb::from_point(Vec3::new(f32::NAN, -0.0, 5.0));
        assert!(b.min.x == f32::INFINITY && b.max.x == f32::NEG_INFINITY);
        assert_eq!(b.min.y.to_bits(), 0.0f32.to_bits());
        assert_eq!(b.max.y.to_bits(), 0.0f32.to_bits());
        assert_eq!((b.min.z, b.max.z), (5.0, 5.0));
        assert!(b.is_empty(), "x has no point");
        let c = b.include(Vec3::new(f32::NEG_INFINITY, 1.0, f32::NAN));
        assert_eq!(c.min, Vec3::new(f32::NEG_INFINITY, 0.0, 5.0));
        assert_eq!(c.max, Vec3::new(f32::NEG_INFINITY, 1.0, 5.0));
    }
}
