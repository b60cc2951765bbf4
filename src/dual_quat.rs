//! Dual quaternions: the palette element of dual quaternion skinning (DQS, Kavan et al.,
//! "Skinning with Dual Quaternions", 2007).
//!
//! A unit dual quaternion `q̂ = q₀ + ε q_ε` is a rigid motion: `q₀` the rotation, and
//! `q_ε = ½ (t, 0) q₀` the translation `t` applied after it. Blending the dual
//! quaternions of a vertex's joints and normalising the result gives a rigid motion
//! again, so a twisted forearm keeps its volume where linear blend skinning's blended
//! matrix collapses it (the "candy wrapper").
//!
//! # Making a palette
//! Compute the matrix palette as for linear blend skinning ([`crate::skeleton`]), then
//! convert it once per frame with [`dual_quats_from_matrices`] (no allocation). Skinning
//! with a `&[DualQuat]` palette instead of a `&[JointMatrix]` one is the only change:
//! every entry point ([`crate::skin`], [`crate::skin_compact`], [`crate::Mesh::skin`], …)
//! takes either, and the palette's element type picks the method.
//!
//! # Scale and shear
//! A dual quaternion has no room for scale or shear. A skinning matrix whose 3×3 part is
//! not a rotation (within [`RIGID_TOLERANCE`]) is refused with [`Error::NotRigid`],
//! naming the joint and how far from a rotation it is: never silently turned into a
//! different motion. Scale that a rig carries consistently in its hierarchy and its
//! inverse binds (a root scaled by 0.01 and inverse binds by 100, as exporters write
//! centimetre rigs) cancels in `K = C·B⁻¹`, so those palettes convert; a rig that
//! animates scale needs linear blend skinning. ARCHITECTURE.md says why this policy
//! and not Kavan's separated scale pass.
//!
//! # Arithmetic
//! The kernel's DQS arithmetic, bit for bit on every backend, is stated in
//! [`crate::contract`] beside LBS's; [`DualQuat::transform_point`] follows it for one
//! joint of weight 1.

use glam::{Affine3A, Mat3A, Quat, Vec3, Vec3A};

use crate::error::{Error, Stream, check_len};
use crate::palette::JointMatrix;

/// How far a skinning matrix's 3×3 part `M` may be from a rotation for
/// [`DualQuat::from_rigid`] and [`dual_quats_from_matrices`] to accept it: the deviation
/// `max(max |MᵀM − I|, |det M − 1|)` must not exceed it.
///
/// `1e-4` is about a thousand times the rounding that float palettes accumulate through
/// a deep hierarchy (measured: below `2e-6` on the real models of the test suite), and
/// a scale of `1 ± 5e-5`: a dual quaternion of such a matrix moves a vertex at distance
/// `r` from the joint by at most about `5e-5 · r` from where the matrix would.
pub const RIGID_TOLERANCE: f32 = 1e-4;

/// One joint's rigid motion as a unit dual quaternion: `real` the rotation quaternion,
/// `dual` half the translation (as a pure quaternion) times it.
///
/// # Layout
/// `#[repr(C, align(16))]`, 32 bytes, no padding:
///
/// ```text
/// offset  0: real = [x, y, z, w]    (glam::Quat order)
/// offset 16: dual = [x, y, z, w]
/// ```
///
/// Each half is one aligned 128-bit load, the whole one 256-bit load; a 64-joint palette
/// is 2 KiB. The type is [`bytemuck::Pod`].
///
/// ```
/// use glam::{Quat, Vec3, Vec3A};
/// use skinning::{DualQuat, JointMatrix};
/// let q = DualQuat::from_rotation_translation(Quat::from_rotation_z(1.0), Vec3::new(1.0, 2.0, 3.0));
/// let m = JointMatrix::from(glam::Affine3A::from_rotation_translation(Quat::from_rotation_z(1.0), Vec3::new(1.0, 2.0, 3.0)));
/// assert_eq!(DualQuat::from_rigid(&m).map(|d| d.translation()), Some(q.translation()));
/// let p = Vec3A::new(0.5, -1.0, 2.0);
/// assert!((q.transform_point(p) - m.transform_point(p)).length() < 1e-5);
/// ```
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DualQuat {
    /// The rotation quaternion `[x, y, z, w]`.
    pub real: [f32; 4],
    /// `½ (t, 0) · real`, `[x, y, z, w]`.
    pub dual: [f32; 4],
}

const _: () = assert!(core::mem::size_of::<DualQuat>() == 32);
const _: () = assert!(core::mem::align_of::<DualQuat>() == 16);

impl Default for DualQuat {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl DualQuat {
    /// No motion.
    pub const IDENTITY: Self = Self { real: [0.0, 0.0, 0.0, 1.0], dual: [0.0; 4] };

    /// The rigid motion "rotate by `rotation`, then translate by `translation`".
    /// `rotation` should be unit length (glam's constructors give one); it is stored as
    /// given.
    pub fn from_rotation_translation(rotation: Quat, translation: Vec3) -> Self {
        let t = Quat::from_xyzw(translation.x, translation.y, translation.z, 0.0);
        let d = (t * rotation) * 0.5;
        Self { real: rotation.to_array(), dual: d.to_array() }
    }

    /// The dual quaternion of a rigid skinning matrix, or `None` if its 3×3 part is more
    /// than [`RIGID_TOLERANCE`] from a rotation ([`DualQuat::rigid_deviation`]) or not
    /// finite.
    pub fn from_rigid(m: &JointMatrix) -> Option<Self> {
        (Self::rigid_deviation(m) <= RIGID_TOLERANCE).then(|| Self::from_matrix_unchecked(m))
    }

    /// The dual quaternion of a rigid glam transform (a skeleton's world transform, say),
    /// or `None` as for [`DualQuat::from_rigid`].
    pub fn from_affine(a: &Affine3A) -> Option<Self> {
        Self::from_rigid(&JointMatrix::from(*a))
    }

    /// How far `m`'s 3×3 part `M` is from a rotation: `max(max |MᵀM − I|, |det M − 1|)`
    /// (0 for a rotation, about `2ε` for a scale of `1 + ε`, 2 for a reflection, NaN if
    /// `m` is not finite).
    pub fn rigid_deviation(m: &JointMatrix) -> f32 {
        let a = Affine3A::from(*m).matrix3;
        let g = a.transpose() * a;
        let off = (g - Mat3A::IDENTITY).to_cols_array();
        let mut dev = (a.determinant() - 1.0).abs();
        for e in off {
            // `max` by comparison, so a NaN anywhere makes the result NaN.
            let e = e.abs();
            if e > dev || e.is_nan() {
                dev = e;
            }
        }
        if dev.is_nan() || !m.to_array().iter().all(|e| e.is_finite()) { f32::NAN } else { dev }
    }

    fn from_matrix_unchecked(m: &JointMatrix) -> Self {
        let a = Affine3A::from(*m);
        let r = Quat::from_mat3a(&a.matrix3).normalize();
        Self::from_rotation_translation(r, a.translation.into())
    }

    /// The rotation (the real part).
    pub fn rotation(&self) -> Quat {
        Quat::from_array(self.real)
    }

    /// The translation: `2 · vec(dual · real*)`, divided by `|real|²` so it is exact for
    /// a dual quaternion that is not unit length.
    pub fn translation(&self) -> Vec3 {
        let (r, d) = (Quat::from_array(self.real), Quat::from_array(self.dual));
        let t = d * r.conjugate();
        Vec3::new(t.x, t.y, t.z) * (2.0 / r.length_squared())
    }

    /// The rigid matrix the kernel turns this dual quaternion into (step 3 of the DQS
    /// contract in [`crate::contract`], with one joint of weight 1): normalised by its
    /// real part's squared length, so any non-zero multiple gives the same motion.
    pub fn to_matrix(&self) -> JointMatrix {
        let mut b = [0.0f32; 8];
        b[..4].copy_from_slice(&self.real);
        b[4..].copy_from_slice(&self.dual);
        JointMatrix::from_rows(blended_rows(b))
    }

    /// Applies the motion to a point, exactly as the kernel does for a vertex with this
    /// one joint at weight 1.
    pub fn transform_point(&self, p: Vec3A) -> Vec3A {
        self.to_matrix().transform_point(p)
    }
}

impl From<DualQuat> for JointMatrix {
    fn from(q: DualQuat) -> Self {
        q.to_matrix()
    }
}

/// Step 3 of the DQS contract for one vertex: the blended dual quaternion
/// `b = [x, y, z, w, dx, dy, dz, dw]` to the rows of the rigid matrix it stands for.
/// The kernel computes the same operations over lanes (`kernel::dq_matrix`).
pub(crate) fn blended_rows(b: [f32; 8]) -> [[f32; 4]; 3] {
    let [x, y, z, w, dx, dy, dz, dw] = b;
    let (xx, yy, zz, ww) = (x * x, y * y, z * z, w * w);
    let s = 2.0 / (((xx + yy) + zz) + ww);
    let (xy, xz, yz, wx, wy, wz) = (x * y, x * z, y * z, w * x, w * y, w * z);
    let t0 = s * ((w * dx - dw * x) + (y * dz - z * dy));
    let t1 = s * ((w * dy - dw * y) + (z * dx - x * dz));
    let t2 = s * ((w * dz - dw * z) + (x * dy - y * dx));
    [
        [1.0 - s * (yy + zz), s * (xy - wz), s * (xz + wy), t0],
        [s * (xy + wz), 1.0 - s * (xx + zz), s * (yz - wx), t1],
        [s * (xz - wy), s * (yz + wx), 1.0 - s * (xx + yy), t2],
    ]
}

/// Converts a matrix palette into a dual quaternion palette, once per frame, without
/// allocating: `out[i]` is the dual quaternion of `matrices[i]`.
///
/// # Errors
/// - [`Error::LengthMismatch`] (`Stream::Palette`) unless `out` has `matrices.len()`
///   entries.
/// - [`Error::NotRigid`] for the first matrix whose 3×3 part is more than
///   [`RIGID_TOLERANCE`] from a rotation or not finite (scale, shear, reflection):
///   dual quaternions cannot represent it (see the [module docs](self)).
///
/// On error `out` is untouched.
///
/// ```
/// use glam::{Affine3A, Quat, Vec3};
/// use skinning::*;
/// let palette = [
///     JointMatrix::IDENTITY,
///     JointMatrix::from(Affine3A::from_rotation_translation(Quat::from_rotation_x(0.5), Vec3::Y)),
/// ];
/// let mut dq = [DualQuat::IDENTITY; 2];
/// dual_quats_from_matrices(&palette, &mut dq)?;
/// assert_eq!(dq[0], DualQuat::IDENTITY);
///
/// let scaled = [JointMatrix::from(Affine3A::from_scale(Vec3::splat(2.0)))];
/// assert!(matches!(
///     dual_quats_from_matrices(&scaled, &mut dq[..1]),
///     Err(Error::NotRigid { joint: 0, .. })
/// ));
/// # Ok::<(), skinning::Error>(())
/// ```
pub fn dual_quats_from_matrices(
    matrices: &[JointMatrix],
    out: &mut [DualQuat],
) -> Result<(), Error> {
    check_len(Stream::Palette, matrices.len(), out.len())?;
    for (joint, m) in matrices.iter().enumerate() {
        let deviation = DualQuat::rigid_deviation(m);
        // NaN (a non-finite matrix) fails too.
        if deviation.is_nan() || deviation > RIGID_TOLERANCE {
            return Err(Error::NotRigid { joint, deviation });
        }
    }
    for (o, m) in out.iter_mut().zip(matrices) {
        *o = DualQuat::from_matrix_unchecked(m);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_and_layout() {
        assert_eq!(DualQuat::default(), DualQuat::IDENTITY);
        assert_eq!(DualQuat::IDENTITY.to_matrix(), JointMatrix::IDENTITY);
        let f: &[f32] = bytemuck::cast_slice(core::slice::from_ref(&DualQuat::IDENTITY));
        assert_eq!(f, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn round_trips_rigid_matrices() {
        let r = Quat::from_euler(glam::EulerRot::ZYX, 0.4, -1.1, 2.5);
        let t = Vec3::new(3.0, -2.0, 0.5);
        let m = JointMatrix::from(Affine3A::from_rotation_translation(r, t));
        assert!(DualQuat::rigid_deviation(&m) < 1e-6);
        let q = DualQuat::from_rigid(&m).unwrap();
        assert_eq!(DualQuat::from_affine(&Affine3A::from_rotation_translation(r, t)), Some(q));
        assert!((q.translation() - t).abs().max_element() < 1e-5);
        let back = q.to_matrix().to_array();
        for (a, b) in back.iter().zip(m.to_array()) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
        // Any non-zero multiple is the same motion.
        let mut twice = q;
        twice.real = twice.real.map(|e| e * -2.0);
        twice.dual = twice.dual.map(|e| e * -2.0);
        let p = Vec3A::new(1.0, 2.0, -3.0);
        assert!((twice.transform_point(p) - q.transform_point(p)).length() < 1e-5);
    }

    #[test]
    fn refuses_scale_shear_reflection_and_nan() {
        let cases = [
            Affine3A::from_scale(Vec3::new(1.0, 1.0, 1.01)),
            Affine3A::from_scale(Vec3::new(-1.0, 1.0, 1.0)),
            Affine3A::from_mat3(glam::Mat3::from_cols(Vec3::X, Vec3::new(0.01, 1.0, 0.0), Vec3::Z)),
        ];
        for a in cases {
            let m = JointMatrix::from(a);
            assert!(DualQuat::from_rigid(&m).is_none(), "{a:?}");
        }
        let mut nan = JointMatrix::IDENTITY;
        nan.rows[1][3] = f32::NAN;
        assert!(DualQuat::rigid_deviation(&nan).is_nan());
        let mut out = [DualQuat::IDENTITY; 2];
        let e = dual_quats_from_matrices(&[JointMatrix::IDENTITY, nan], &mut out).unwrap_err();
        assert!(matches!(e, Error::NotRigid { joint: 1, deviation } if deviation.is_nan()));
        let mirrored = JointMatrix::from(Affine3A::from_scale(Vec3::new(-1.0, 1.0, 1.0)));
        assert_eq!(DualQuat::rigid_deviation(&mirrored), 2.0);
        // Tiny rounding passes.
        let near = JointMatrix::from(Affine3A::from_scale(Vec3::splat(1.0 + 1e-6)));
        assert!(DualQuat::from_rigid(&near).is_some());
    }

    #[test]
    fn short_output_is_an_error_and_untouched() {
        let mut out = [DualQuat::IDENTITY; 1];
        let e = dual_quats_from_matrices(&[JointMatrix::IDENTITY; 2], &mut out).unwrap_err();
        assert_eq!(e, Error::LengthMismatch { stream: Stream::Palette, expected: 2, found: 1 });
    }
}
