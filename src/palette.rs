//! The skinning palette's element: one joint's skinning matrix K_i = C_i·B_i⁻¹ in the
//! layout every kernel reads.
//!
//! Only the layout and conversions live here; how a palette is computed is
//! [`crate::skeleton`]'s business, how it is applied is the kernel's.

use glam::{Affine3A, Mat3A, Mat4, Vec3A, Vec4};

pub use crate::dual_quat::DualQuat;

/// One joint's skinning matrix K = C·B⁻¹: the affine map from bind (rest) space to posed
/// model space, stored as three rows of `[m0, m1, m2, t]`.
///
/// # Layout
/// `#[repr(C, align(64))]`, 64 bytes, no padding:
///
/// ```text
/// offset  0: rows[0] = [K00, K01, K02, t0]
/// offset 16: rows[1] = [K10, K11, K12, t1]
/// offset 32: rows[2] = [K20, K21, K22, t2]
/// offset 48:           [  0,   0,   0,  1]   (the affine bottom row; never used)
/// ```
///
/// so `x' = K·x + t` reads row r as the dot product `rows[r] · (x, y, z, 1)`, and the
/// whole entry is the row-major 4×4 form of the transform. The kernel uses only the
/// three rows (AVX-512 loads the whole line and drops the fourth): the fourth is there
/// so an entry is one cache line. With 48-byte entries a joint's address took a shift
/// and an `lea` on top of the joint load, and a quarter of the 32-byte row loads split
/// two cache lines; 64-byte aligned entries measured 1.01–1.16× on AVX2 and AVX-512
/// (ARCHITECTURE.md, measured alternatives). A 64-joint palette is 4 KiB and stays in
/// L1. Build entries with [`JointMatrix::from_rows`], `From<Affine3A>` or
/// [`JointMatrix::from_mat4_affine`]; equality compares the three rows.
///
/// The type is [`bytemuck::Pod`], so a palette can be uploaded, memory-mapped or cast
/// to `&[f32]` (16 floats per joint, row-major 4×4) without copying.
///
/// ```
/// use glam::{Affine3A, Quat, Vec3};
/// use skinning::JointMatrix;
/// let a = Affine3A::from_rotation_translation(Quat::from_rotation_z(0.5), Vec3::new(1.0, 2.0, 3.0));
/// let k = JointMatrix::from(a);
/// assert_eq!(Affine3A::from(k), a);
/// assert_eq!(k.rows[0][3], 1.0);
/// ```
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct JointMatrix {
    /// Rows of the 3×4 matrix `[K | t]`; row r is `[K_r0, K_r1, K_r2, t_r]`.
    pub rows: [[f32; 4]; 3],
    /// `[0, 0, 0, 1]` from every constructor; not used by the kernel.
    bottom: [f32; 4],
}

const _: () = assert!(core::mem::size_of::<JointMatrix>() == 64);
const _: () = assert!(core::mem::align_of::<JointMatrix>() == 64);

/// The affine bottom row every constructor writes.
const BOTTOM: [f32; 4] = [0.0, 0.0, 0.0, 1.0];

impl PartialEq for JointMatrix {
    /// The three rows compared (the bottom row, which no constructor sets otherwise,
    /// is not part of the value).
    fn eq(&self, other: &Self) -> bool {
        self.rows == other.rows
    }
}

impl JointMatrix {
    /// The identity transform (a joint that has not moved from its bind pose).
    pub const IDENTITY: Self =
        Self::from_rows([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]);

    /// Builds the matrix from its rows (the bottom row `[0, 0, 0, 1]` is implied).
    #[inline]
    pub const fn from_rows(rows: [[f32; 4]; 3]) -> Self {
        Self { rows, bottom: BOTTOM }
    }

    /// Applies the matrix to a point in the kernel's arithmetic order (step 3 of
    /// [`crate::contract`]).
    #[inline]
    pub fn transform_point(&self, p: Vec3A) -> Vec3A {
        let r = &self.rows;
        let row = |i: usize| ((r[i][0] * p.x + r[i][1] * p.y) + r[i][2] * p.z) + r[i][3];
        Vec3A::new(row(0), row(1), row(2))
    }

    /// Applies the 3×3 part to a direction (normals, tangents), in the kernel's order.
    #[inline]
    pub fn transform_vector(&self, v: Vec3A) -> Vec3A {
        let r = &self.rows;
        let row = |i: usize| (r[i][0] * v.x + r[i][1] * v.y) + r[i][2] * v.z;
        Vec3A::new(row(0), row(1), row(2))
    }

    /// The 12 floats in storage order (row-major).
    #[inline]
    pub fn to_array(&self) -> [f32; 12] {
        bytemuck::cast(self.rows)
    }
}

impl Default for JointMatrix {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl From<Affine3A> for JointMatrix {
    #[inline]
    fn from(a: Affine3A) -> Self {
        let (m, t) = (a.matrix3, a.translation);
        Self::from_rows([
            [m.x_axis.x, m.y_axis.x, m.z_axis.x, t.x],
            [m.x_axis.y, m.y_axis.y, m.z_axis.y, t.y],
            [m.x_axis.z, m.y_axis.z, m.z_axis.z, t.z],
        ])
    }
}

impl From<JointMatrix> for Affine3A {
    #[inline]
    fn from(k: JointMatrix) -> Self {
        let r = k.rows;
        Affine3A {
            matrix3: Mat3A::from_cols(
                Vec3A::new(r[0][0], r[1][0], r[2][0]),
                Vec3A::new(r[0][1], r[1][1], r[2][1]),
                Vec3A::new(r[0][2], r[1][2], r[2][2]),
            ),
            translation: Vec3A::new(r[0][3], r[1][3], r[2][3]),
        }
    }
}

impl From<JointMatrix> for Mat4 {
    #[inline]
    fn from(k: JointMatrix) -> Self {
        let r = k.rows;
        Mat4::from_cols(
            Vec4::new(r[0][0], r[1][0], r[2][0], 0.0),
            Vec4::new(r[0][1], r[1][1], r[2][1], 0.0),
            Vec4::new(r[0][2], r[1][2], r[2][2], 0.0),
            Vec4::new(r[0][3], r[1][3], r[2][3], 1.0),
        )
    }
}

impl JointMatrix {
    /// Takes the top three rows of a 4×4 affine matrix. The bottom row is not looked at:
    /// it is `[0, 0, 0, 1]` for every affine transform; a projective one cannot be
    /// represented and would lose its bottom row.
    #[inline]
    pub fn from_mat4_affine(m: &Mat4) -> Self {
        let r = |i: usize| [m.x_axis[i], m.y_axis[i], m.z_axis[i], m.w_axis[i]];
        Self::from_rows([r(0), r(1), r(2)])
    }
}

/// A palette element: [`JointMatrix`] for linear blend skinning, [`DualQuat`] for dual
/// quaternion skinning. Every skinning entry point takes `&[P]` for either, so switching
/// method is switching the palette passed in; influences, streams and options stay.
///
/// Sealed: the kernel has one code path per element type.
pub trait PaletteEntry: sealed::Sealed + bytemuck::Pod {}

impl PaletteEntry for JointMatrix {}
impl PaletteEntry for DualQuat {}

pub(crate) use sealed::PaletteRef;

mod sealed {
    use super::{DualQuat, JointMatrix, PaletteEntry};

    /// Seals [`PaletteEntry`](super::PaletteEntry) and turns a typed palette into the
    /// kernel's [`PaletteRef`]. Public in a private module: unnameable outside the crate.
    pub trait Sealed: Sized {
        /// The palette as the kernel sees it.
        fn palette(p: &[Self]) -> PaletteRef<'_>;
    }
    impl Sealed for JointMatrix {
        fn palette(p: &[Self]) -> PaletteRef<'_> {
            PaletteRef::Matrices(p)
        }
    }
    impl Sealed for DualQuat {
        fn palette(p: &[Self]) -> PaletteRef<'_> {
            PaletteRef::DualQuats(p)
        }
    }

    /// A palette of either element type, as a validated job carries it: the method is
    /// chosen by one match per call (`crate::backend::select`).
    #[derive(Clone, Copy, Debug)]
    pub enum PaletteRef<'a> {
        /// Linear blend skinning.
        Matrices(&'a [JointMatrix]),
        /// Dual quaternion skinning.
        DualQuats(&'a [DualQuat]),
    }

    impl<'a> PaletteRef<'a> {
        /// The palette of a typed slice.
        pub(crate) fn of<P: PaletteEntry>(p: &'a [P]) -> Self {
            P::palette(p)
        }

        /// Number of joints.
        pub(crate) fn len(self) -> usize {
            match self {
                PaletteRef::Matrices(p) => p.len(),
                PaletteRef::DualQuats(p) => p.len(),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3};

    #[test]
    fn round_trips_through_glam() {
        let a = Affine3A::from_scale_rotation_translation(
            Vec3::new(1.5, 0.5, 2.0),
            Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.2, 2.0),
            Vec3::new(-4.0, 5.0, 6.5),
        );
        let k = JointMatrix::from(a);
        assert_eq!(Affine3A::from(k), a);
        let m = Mat4::from(a);
        assert_eq!(Mat4::from(k), m);
        assert_eq!(JointMatrix::from_mat4_affine(&m), k);
        let p = Vec3A::new(0.25, -3.0, 7.0);
        assert!((k.transform_point(p) - a.transform_point3a(p)).abs().max_element() < 1e-5);
        assert!((k.transform_vector(p) - a.transform_vector3a(p)).abs().max_element() < 1e-5);
    }

    #[test]
    fn identity_is_default_and_pod() {
        assert_eq!(JointMatrix::default(), JointMatrix::from(Affine3A::IDENTITY));
        let floats: &[f32] = bytemuck::cast_slice(core::slice::from_ref(&JointMatrix::IDENTITY));
        assert_eq!(floats.len(), 16);
        assert_eq!(floats[5], 1.0);
        // The row-major 4×4 form: the bottom row is the affine one.
        assert_eq!(floats[12..], [0.0, 0.0, 0.0, 1.0]);
        let mut other = JointMatrix::IDENTITY;
        bytemuck::cast_slice_mut::<JointMatrix, f32>(core::slice::from_mut(&mut other))[12] = 7.0;
        assert_eq!(other, JointMatrix::IDENTITY, "the bottom row is not part of the value");
        assert_eq!(JointMatrix::IDENTITY.to_array()[10], 1.0);
    }
}
