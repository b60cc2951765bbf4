//! Skeletons: hierarchy validation, bind and inverse-bind matrices, and the per-frame
//! computation of the skinning palette.
//!
//! # Hierarchy
//! Joints are numbered `0..n` and described by one parent entry each,
//! `parents[i]: Option<u16>`. `None` marks a root explicitly (a skeleton may have
//! several roots, i.e. be a forest); `Some(p)` names the parent, which must come
//! **before** its child (`p < i`). That single rule rules out self-references, forward
//! references and cycles (every cycle contains an edge from a lower index to a higher
//! one), and it lets every per-frame computation be one forward pass in index order:
//! when joint `i` is reached, its parent is already done. [`validate_parents`] checks
//! it once; glTF skins, sorted parents-first, satisfy it.
//!
//! # Bind pose and the palette
//! Each frame, a joint's **local** transform `Lᵢ` (relative to its parent) is composed
//! into its **model-space** transform
//!
//! ```text
//! Cᵢ = root · Lᵢ           (roots)
//! Cᵢ = C_parent(i) · Lᵢ    (everyone else)
//! ```
//!
//! and the skinning matrix of the joint is
//!
//! ```text
//! Kᵢ = Cᵢ · Bᵢ⁻¹
//! ```
//!
//! where `Bᵢ` is the joint's model-space transform in the bind (rest) pose — the pose
//! the mesh was modelled in — and `Bᵢ⁻¹` its inverse, the *inverse bind matrix* that
//! glTF stores. `Kᵢ` maps a bind-pose vertex to where the posed joint carries it; in the
//! bind pose itself (`Cᵢ = Bᵢ`) every `Kᵢ` is the identity. [`Skeleton`] borrows the
//! parents and inverse binds; [`invert_bind_matrices`] turns bind matrices into
//! inverse binds once, at construction; [`OwnedSkeleton`] (feature `alloc`) owns both.
//!
//! Local transforms can be given as [`Affine3A`], [`Mat4`] (its affine part) or [`Trs`]
//! (translation, rotation, scale), or any type implementing [`LocalTransform`].
//!
//! # Articulated bodies
//! A body of rigid links rotating about joint pivots needs no bind matrix at all. With
//! `Pᵢ` the pivot of joint `i` in the rest configuration and `ωᵢ` its rotation vector
//! (axis × angle, rest model-frame axes),
//!
//! ```text
//! Aᵢ = root · A(ωᵢ, Pᵢ)             (roots)
//! Aᵢ = A_parent(i) · A(ωᵢ, Pᵢ)      (everyone else)
//! A(ω, P) = [R(ω), P − R(ω)P]       (rotation about P, crate::math::rotation_about_point)
//! ```
//!
//! maps rest positions directly to posed ones, so `Aᵢ` *is* the skinning matrix
//! ([`ArticulatedBody`]). It is the same palette as that of the bind-matrix skeleton
//! with bind frames at the pivots, `Bᵢ = T(Pᵢ)`, and local transforms
//! `Lᵢ = T(Pᵢ − P_parent) · R(ωᵢ)` (`P_parent = 0` for roots):
//! `Cᵢ Bᵢ⁻¹ = C_parent B_parent⁻¹ · T(Pᵢ) R(ωᵢ) T(−Pᵢ) = A_parent · A(ωᵢ, Pᵢ)` by
//! induction. [`ArticulatedBody::bind_pose_inverse_binds`] and
//! [`ArticulatedBody::local_transforms`] produce that equivalent skeleton, so the two
//! routes can be compared.
//!
//! # Cost
//! A palette is computed once per frame, before skinning: one affine product per joint
//! for the hierarchy and one for the bind inverse, into caller-provided buffers. Nothing
//! here allocates per frame (only [`OwnedSkeleton`]'s constructors allocate), and every
//! length is checked before anything is written.

#[cfg(feature = "alloc")]
use alloc::vec::Vec;
use glam::{Affine3A, Mat3A, Mat4, Quat, Vec3, Vec3A};

use crate::error::{Error, Stream, check_len};
use crate::math::{axis_angle, rotation_about_point};
use crate::palette::JointMatrix;

/// The largest number of joints a skeleton may have: every joint must be addressable by
/// a `u16` parent index (and a `u16` joint index in the influence planes).
pub const MAX_JOINTS: usize = 65536;

/// Checks a joint hierarchy: at most [`MAX_JOINTS`] joints, and every parent a joint
/// that comes before its child.
///
/// `None` is a root; there may be any number of roots (including none, for an empty
/// skeleton).
///
/// # Errors
/// Joints are checked in index order and the first problem is reported:
/// * [`Error::TooManyJoints`] if `parents.len() > MAX_JOINTS`;
/// * [`Error::ParentOutOfRange`] if a parent index is `>= parents.len()`;
/// * [`Error::ParentOrder`] if a parent index is `>=` its joint's index (a
///   self-reference, a forward reference, or part of a cycle).
///
/// ```
/// use skinning::skeleton::validate_parents;
/// use skinning::error::Error;
/// assert!(validate_parents(&[None, Some(0), Some(1), None, Some(3)]).is_ok());
/// assert_eq!(
///     validate_parents(&[Some(1), Some(0)]),
///     Err(Error::ParentOrder { joint: 0, parent: 1 })
/// );
/// ```
pub fn validate_parents(parents: &[Option<u16>]) -> Result<(), Error> {
    let joint_count = parents.len();
    if joint_count > MAX_JOINTS {
        return Err(Error::TooManyJoints { count: joint_count, max: MAX_JOINTS });
    }
    for (joint, parent) in parents.iter().enumerate() {
        if let Some(parent) = *parent {
            let parent = usize::from(parent);
            if parent >= joint_count {
                return Err(Error::ParentOutOfRange { joint, parent, joint_count });
            }
            if parent >= joint {
                return Err(Error::ParentOrder { joint, parent });
            }
        }
    }
    Ok(())
}

/// What [`Skeleton`] and [`ArticulatedBody`] share: `new` (the parents validated, one
/// `$field` per joint) and the hierarchy's accessors.
macro_rules! hierarchy {
    ($ty:ident, $field:ident: $t:ty, $stream:expr, $what:literal) => {
        impl<'a> $ty<'a> {
            #[doc = concat!("Validates and wraps a hierarchy and its ", $what, ", one per joint.")]
            ///
            /// # Errors
            /// * any error of [`validate_parents`];
            #[doc = concat!(
                                "* [`Error::LengthMismatch`] (`stream: ", stringify!($stream),
                                "`, `expected: parents.len()`) if the counts differ."
                            )]
            pub fn new(parents: &'a [Option<u16>], $field: &'a [$t]) -> Result<Self, Error> {
                validate_parents(parents)?;
                check_len($stream, parents.len(), $field.len())?;
                Ok(Self { parents, $field })
            }

            /// The number of joints.
            #[inline]
            pub fn joint_count(&self) -> usize {
                self.parents.len()
            }

            /// The parent of each joint (`None` for roots); every parent index is smaller
            /// than its joint's.
            #[inline]
            pub fn parents(&self) -> &'a [Option<u16>] {
                self.parents
            }
        }
    };
}

/// The one forward pass of both hierarchies ([`Skeleton`] and [`ArticulatedBody`]), after
/// the caller checked its own per-joint input: checks `world` and `palette`, then for
/// each joint in index order `world[i] = base · local(i)` (`base` = `root` for a root,
/// else `world[parent]`, already this frame's since parents come first) and
/// `palette[i] = skin(i, world[i])`. Nothing is written on error.
fn forward_pass(
    parents: &[Option<u16>],
    root: Affine3A,
    world: &mut [Affine3A],
    palette: &mut [JointMatrix],
    local: impl Fn(usize) -> Affine3A,
    skin: impl Fn(usize, Affine3A) -> Affine3A,
) -> Result<(), Error> {
    check_len(Stream::WorldTransforms, parents.len(), world.len())?;
    check_len(Stream::Palette, parents.len(), palette.len())?;
    for (i, &parent) in parents.iter().enumerate() {
        let base = match parent {
            None => root,
            Some(p) => world[usize::from(p)],
        };
        let c = base * local(i);
        world[i] = c;
        palette[i] = JointMatrix::from(skin(i, c));
    }
    Ok(())
}

/// The inverse of a bind matrix, or `None` if it is singular: the 3×3 determinant is
/// zero or not finite, or the inverse has a non-finite entry.
#[inline]
fn invert_bind(bind: &Affine3A) -> Option<Affine3A> {
    let det = bind.matrix3.determinant();
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inverse = bind.inverse();
    inverse.is_finite().then_some(inverse)
}

/// Inverts bind matrices `Bᵢ` (model-space joint transforms in the bind pose) into the
/// inverse bind matrices `Bᵢ⁻¹` a [`Skeleton`] uses: `out[i] = binds[i].inverse()`.
///
/// Meant to be run once, when a skeleton is built from bind matrices rather than from
/// inverse binds (glTF stores the inverses already).
///
/// # Errors
/// Nothing is written to `out` on error: every matrix is checked before the first
/// is written.
/// * [`Error::LengthMismatch`] (`stream: Stream::InverseBinds`, `expected:
///   binds.len()`, `found: out.len()`) if the lengths differ;
/// * [`Error::SingularBind`] for the first joint whose 3×3 determinant is zero or not
///   finite, or whose inverse is not finite (e.g. a near-singular matrix or a
///   non-finite translation).
pub fn invert_bind_matrices(binds: &[Affine3A], out: &mut [Affine3A]) -> Result<(), Error> {
    check_len(Stream::InverseBinds, binds.len(), out.len())?;
    if let Some(joint) = binds.iter().position(|b| invert_bind(b).is_none()) {
        return Err(Error::SingularBind { joint });
    }
    for (o, b) in out.iter_mut().zip(binds) {
        // Same deterministic computation as the check above, so it succeeds.
        *o = b.inverse();
    }
    Ok(())
}

/// A validated joint hierarchy with its inverse bind matrices, borrowed.
///
/// Built by [`Skeleton::new`] (or [`OwnedSkeleton::as_skeleton`]), which checks the
/// hierarchy and the lengths once; [`Skeleton::compute_palette`] then turns each frame's
/// local transforms into a skinning palette. Copying a `Skeleton` copies two slice
/// references.
#[derive(Clone, Copy, Debug)]
pub struct Skeleton<'a> {
    parents: &'a [Option<u16>],
    inverse_binds: &'a [Affine3A],
}

hierarchy!(Skeleton, inverse_binds: Affine3A, Stream::InverseBinds, "inverse bind matrices `Bᵢ⁻¹`");

impl<'a> Skeleton<'a> {
    /// The inverse bind matrix `Bᵢ⁻¹` of each joint.
    #[inline]
    pub fn inverse_binds(&self) -> &'a [Affine3A] {
        self.inverse_binds
    }

    /// Computes one frame's model-space joint transforms and skinning palette from the
    /// joints' local transforms:
    ///
    /// ```text
    /// Cᵢ = root · Lᵢ          (roots)       world[i]   = Cᵢ
    /// Cᵢ = C_parent(i) · Lᵢ   (others)      palette[i] = Cᵢ · Bᵢ⁻¹
    /// ```
    ///
    /// `root` places the whole skeleton (pass [`Affine3A::IDENTITY`] to skin in model
    /// space). `world` is an output as well as the pass's working storage: the model-space
    /// joint transforms are useful for attachments (a sword in a hand) and for debug
    /// drawing. Parents come first, so this is one forward pass: one pair of affine
    /// products per joint, no allocation, no recursion.
    ///
    /// Non-finite transforms are not an error: the arithmetic propagates them into the
    /// joint's and its descendants' outputs.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `locals`, `world` and `palette` all have exactly
    /// [`joint_count`](Self::joint_count) elements (checked in that order, streams
    /// [`Stream::LocalTransforms`], [`Stream::WorldTransforms`], [`Stream::Palette`]).
    /// All lengths are checked before anything is written, so on error neither `world`
    /// nor `palette` has been touched.
    ///
    /// # Example
    /// A two-joint arm: the shoulder at the origin, the elbow one unit along x, both
    /// bent a quarter turn about z.
    ///
    /// ```
    /// use glam::{Affine3A, Quat, Vec3, Vec3A};
    /// use skinning::palette::JointMatrix;
    /// use skinning::skeleton::{Skeleton, Trs};
    ///
    /// // Bind pose: shoulder at the origin, elbow at (1, 0, 0).
    /// let parents = [None, Some(0)];
    /// let inverse_binds = [
    ///     Affine3A::IDENTITY,
    ///     Affine3A::from_translation(Vec3::new(-1.0, 0.0, 0.0)),
    /// ];
    /// let skeleton = Skeleton::new(&parents, &inverse_binds)?;
    ///
    /// let bend = Quat::from_rotation_z(core::f32::consts::FRAC_PI_2);
    /// let locals = [
    ///     Trs { rotation: bend, ..Trs::IDENTITY },
    ///     Trs { translation: Vec3::X, rotation: bend, ..Trs::IDENTITY },
    /// ];
    /// let mut world = [Affine3A::IDENTITY; 2];
    /// let mut palette = [JointMatrix::IDENTITY; 2];
    /// skeleton.compute_palette(&locals, Affine3A::IDENTITY, &mut world, &mut palette)?;
    ///
    /// // The elbow has swung to (0, 1, 0) ...
    /// let elbow = world[1].transform_point3a(Vec3A::ZERO);
    /// assert!((elbow - Vec3A::Y).abs().max_element() < 1e-6);
    /// // ... and the wrist, bound at (2, 0, 0) to the forearm, has gone to (-1, 1, 0).
    /// let wrist = palette[1].transform_point(Vec3A::new(2.0, 0.0, 0.0));
    /// assert!((wrist - Vec3A::new(-1.0, 1.0, 0.0)).abs().max_element() < 1e-6);
    /// # Ok::<(), skinning::error::Error>(())
    /// ```
    pub fn compute_palette<L: LocalTransform>(
        &self,
        locals: &[L],
        root: Affine3A,
        world: &mut [Affine3A],
        palette: &mut [JointMatrix],
    ) -> Result<(), Error> {
        check_len(Stream::LocalTransforms, self.joint_count(), locals.len())?;
        forward_pass(
            self.parents,
            root,
            world,
            palette,
            |i| locals[i].to_affine(),
            |i, c| c * self.inverse_binds[i],
        )
    }
}

/// A validated joint hierarchy with its inverse bind matrices, owned (feature `alloc`).
///
/// The owning counterpart of [`Skeleton`]: build it once from a hierarchy and either
/// inverse binds or bind matrices, then borrow a [`Skeleton`] from it each frame with
/// [`as_skeleton`](Self::as_skeleton).
#[cfg(feature = "alloc")]
#[derive(Clone, Debug, PartialEq)]
pub struct OwnedSkeleton {
    parents: Vec<Option<u16>>,
    inverse_binds: Vec<Affine3A>,
}

#[cfg(feature = "alloc")]
impl OwnedSkeleton {
    /// Validates and takes ownership of a hierarchy and its inverse bind matrices
    /// `Bᵢ⁻¹` (what glTF stores).
    ///
    /// # Errors
    /// Those of [`Skeleton::new`].
    pub fn from_inverse_binds(
        parents: Vec<Option<u16>>,
        inverse_binds: Vec<Affine3A>,
    ) -> Result<Self, Error> {
        Skeleton::new(&parents, &inverse_binds)?;
        Ok(Self { parents, inverse_binds })
    }

    /// Validates a hierarchy and builds it from bind matrices `Bᵢ` (model-space joint
    /// transforms in the bind pose), inverting them once with [`invert_bind_matrices`].
    ///
    /// # Errors
    /// * any error of [`validate_parents`];
    /// * [`Error::LengthMismatch`] (`stream: Stream::InverseBinds`, `expected:
    ///   parents.len()`, `found: binds.len()`) if the counts differ;
    /// * [`Error::SingularBind`] for the first bind matrix that cannot be inverted.
    pub fn from_bind_matrices(
        parents: Vec<Option<u16>>,
        binds: &[Affine3A],
    ) -> Result<Self, Error> {
        validate_parents(&parents)?;
        check_len(Stream::InverseBinds, parents.len(), binds.len())?;
        let mut inverse_binds = alloc::vec![Affine3A::IDENTITY; binds.len()];
        invert_bind_matrices(binds, &mut inverse_binds)?;
        Ok(Self { parents, inverse_binds })
    }

    /// Borrows the skeleton (no checks: they were done at construction).
    #[inline]
    pub fn as_skeleton(&self) -> Skeleton<'_> {
        Skeleton { parents: &self.parents, inverse_binds: &self.inverse_binds }
    }
}

/// A local joint transform as translation, rotation and (non-uniform) scale, the form
/// glTF nodes and most animation clips use. It stands for `T · R · S`: scale first,
/// then rotate, then translate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trs {
    /// The translation `T`.
    pub translation: Vec3,
    /// The rotation `R`, a unit quaternion.
    pub rotation: Quat,
    /// The per-axis scale `S`.
    pub scale: Vec3,
}

impl Trs {
    /// No translation, no rotation, unit scale.
    pub const IDENTITY: Self =
        Self { translation: Vec3::ZERO, rotation: Quat::IDENTITY, scale: Vec3::ONE };

    /// The affine map `T · R · S`
    /// ([`Affine3A::from_scale_rotation_translation`]).
    #[inline]
    pub fn to_affine(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

impl Default for Trs {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl From<Trs> for Affine3A {
    #[inline]
    fn from(trs: Trs) -> Self {
        trs.to_affine()
    }
}

/// Anything that can serve as a joint's local transform in
/// [`Skeleton::compute_palette`]: it only has to say which affine map it is.
///
/// Implemented for [`Affine3A`] (itself), [`Mat4`] (its affine part: the top three
/// rows; the bottom row is ignored) and [`Trs`] (`T · R · S`).
pub trait LocalTransform: Copy {
    /// The affine map this transform stands for.
    fn to_affine(&self) -> Affine3A;
}

impl LocalTransform for Affine3A {
    #[inline]
    fn to_affine(&self) -> Affine3A {
        *self
    }
}

impl LocalTransform for Mat4 {
    /// The top three rows (`Affine3A::from_mat4`); the bottom row, `[0, 0, 0, 1]` for
    /// every affine matrix, is not looked at.
    #[inline]
    fn to_affine(&self) -> Affine3A {
        Affine3A::from_mat4(*self)
    }
}

impl LocalTransform for Trs {
    #[inline]
    fn to_affine(&self) -> Affine3A {
        Trs::to_affine(self)
    }
}

/// A validated hierarchy of rigid links with joint pivots, borrowed: a skeleton posed
/// by rotations about pivots, with no bind matrices.
///
/// `pivots[i]` is joint `i`'s pivot `Pᵢ` in the rest configuration (model space).
/// Each frame, [`compute_palette`](Self::compute_palette) takes one rotation vector
/// `ωᵢ` per joint and composes `Aᵢ = A_parent(i) · A(ωᵢ, Pᵢ)`, which maps rest
/// positions directly to posed ones (see the [module docs](crate::skeleton)).
#[derive(Clone, Copy, Debug)]
pub struct ArticulatedBody<'a> {
    parents: &'a [Option<u16>],
    pivots: &'a [Vec3A],
}

hierarchy!(ArticulatedBody, pivots: Vec3A, Stream::Pivots, "rest-configuration pivots `Pᵢ`");

impl<'a> ArticulatedBody<'a> {
    /// The pivot `Pᵢ` of each joint in the rest configuration.
    #[inline]
    pub fn pivots(&self) -> &'a [Vec3A] {
        self.pivots
    }

    /// Computes one frame's palette from each joint's rotation vector `ωᵢ` (axis ×
    /// angle in radians, rest model-frame axes):
    ///
    /// ```text
    /// Aᵢ = root · A(ωᵢ, Pᵢ)             (roots)
    /// Aᵢ = A_parent(i) · A(ωᵢ, Pᵢ)      (others)
    /// world[i] = palette[i] = Aᵢ
    /// ```
    ///
    /// with `A(ω, P)` the rotation about `P` ([`crate::math::rotation_about_point`]).
    /// `Aᵢ` maps rest positions straight to posed positions, so it is the skinning
    /// matrix itself: no bind matrix is involved. Note that `world[i]` is therefore
    /// `Aᵢ`, not a joint frame: the posed pivot is `world[i].transform_point3a(Pᵢ)`,
    /// and the equivalent bind-matrix skeleton's model-space transform is
    /// `Cᵢ = Aᵢ · T(Pᵢ)`.
    ///
    /// One forward pass, no allocation. Non-finite input is not an error; it
    /// propagates.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `rotations`, `world` and `palette` all have
    /// exactly [`joint_count`](Self::joint_count) elements (checked in that order,
    /// streams [`Stream::Rotations`], [`Stream::WorldTransforms`],
    /// [`Stream::Palette`]). Nothing is written on error.
    pub fn compute_palette(
        &self,
        rotations: &[Vec3A],
        root: Affine3A,
        world: &mut [Affine3A],
        palette: &mut [JointMatrix],
    ) -> Result<(), Error> {
        check_len(Stream::Rotations, self.joint_count(), rotations.len())?;
        let local = |i: usize| rotation_about_point(rotations[i], self.pivots[i]);
        forward_pass(self.parents, root, world, palette, local, |_, a| a)
    }

    /// The inverse bind matrices of the equivalent bind-matrix skeleton, whose bind
    /// frame of each joint sits at its pivot: `Bᵢ = T(Pᵢ)`, so
    /// `out[i] = Bᵢ⁻¹ = T(−Pᵢ)`.
    ///
    /// Together with [`local_transforms`](Self::local_transforms) and the same parents,
    /// a [`Skeleton`] built from these gives the same palette as
    /// [`compute_palette`](Self::compute_palette), up to rounding.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] (`stream: Stream::InverseBinds`) unless `out` has
    /// exactly [`joint_count`](Self::joint_count) elements; nothing is written then.
    pub fn bind_pose_inverse_binds(&self, out: &mut [Affine3A]) -> Result<(), Error> {
        check_len(Stream::InverseBinds, self.joint_count(), out.len())?;
        for (o, &pivot) in out.iter_mut().zip(self.pivots) {
            *o = Affine3A { matrix3: Mat3A::IDENTITY, translation: -pivot };
        }
        Ok(())
    }

    /// The local transforms of the equivalent bind-matrix skeleton (see
    /// [`bind_pose_inverse_binds`](Self::bind_pose_inverse_binds)) for one frame's
    /// rotations:
    ///
    /// ```text
    /// out[i] = Lᵢ = T(Pᵢ − P_parent(i)) · R(ωᵢ)      (P_parent = 0 for roots)
    /// ```
    ///
    /// with `R(ω)` from [`crate::math::axis_angle`].
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `rotations` ([`Stream::Rotations`]) and `out`
    /// ([`Stream::LocalTransforms`]) both have exactly
    /// [`joint_count`](Self::joint_count) elements; nothing is written then.
    pub fn local_transforms(&self, rotations: &[Vec3A], out: &mut [Affine3A]) -> Result<(), Error> {
        let n = self.joint_count();
        check_len(Stream::Rotations, n, rotations.len())?;
        check_len(Stream::LocalTransforms, n, out.len())?;
        let joints = out.iter_mut().zip(rotations).zip(self.parents).zip(self.pivots);
        for (((o, &omega), &parent), &pivot) in joints {
            let parent_pivot = match parent {
                None => Vec3A::ZERO,
                Some(p) => self.pivots[usize::from(p)],
            };
            *o = Affine3A { matrix3: axis_angle(omega), translation: pivot - parent_pivot };
        }
        Ok(())
    }
}
