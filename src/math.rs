//! The math of deformation: rigid motions of a character's joints, written as
//! affine maps, built from axis–angle rotations.
//!
//! Everything glam already does — matrix and affine products, inverses, applying a
//! map to a point — is glam's (`*`, [`Affine3A::inverse`], [`Mat3A::transpose`],
//! [`Affine3A::transform_point3a`]). This module only adds what glam lacks: an
//! accurate, total Rodrigues formula, rotations about a pivot, the transport rules
//! for rotations under other rigid motions, and the two ways of composing a chain.
//!
//! # Affine maps and their 4x4 form
//!
//! A deformation of space is an affine map `x' = K x + t` (`K` a 3x3 matrix, `t` a
//! translation), stored as an [`Affine3A`]. In homogeneous coordinates it is the 4x4
//! matrix
//!
//! ```text
//! [x']   [K  t] [x]
//! [1 ] = [0  1] [1]
//! ```
//!
//! so composition is the matrix product, `(K1, t1)·(K2, t2) = (K1 K2, K1 t2 + t1)`, and
//! the inverse is `(K, t)⁻¹ = (K⁻¹, −K⁻¹ t)`. Both are glam's; [`affine_to_mat4`] and
//! [`mat4_to_affine`] convert between the two forms.
//!
//! # Rodrigues' formula
//!
//! A rotation is given by its rotation vector `ω = θ·e` (unit axis `e`, angle `θ`
//! in radians, right-handed). With `[ω]×` the cross-product matrix (`[ω]× x = ω × x`)
//!
//! ```text
//!          [  0   −ω_z   ω_y ]
//! [ω]×  =  [  ω_z   0   −ω_x ]          [ω]×² = ω ωᵀ − θ² I
//!          [ −ω_y  ω_x    0  ]
//!
//! R(ω) = I + a [ω]× + b [ω]×²,    a = sin θ / θ,   b = (1 − cos θ) / θ²
//!      = I + sin θ [e]× + (1 − cos θ) [e]×²
//! ```
//!
//! [`axis_angle`] evaluates this exactly at `ω = 0`, accurately for tiny `θ` (a
//! Taylor series for `a` and `b`, no division by `θ`) and finitely for every finite
//! `ω` (the unit-axis form with a scaled norm, so `θ²` never overflows).
//!
//! # Rotation about a fixed point
//!
//! Rotating by `ω` about a pivot `P` (rather than the origin) is
//! `x' = R(ω)(x − P) + P`, i.e.
//!
//! ```text
//! A(ω, P) = [ R(ω)   P − R(ω) P ]
//!           [  0         1      ]
//! ```
//!
//! which fixes `P`: [`rotation_about_point`].
//!
//! # Rotation about a rotated axis, and after a rigid transformation
//!
//! For a rotation `Q`, rotating about the carried axis `Qω` is the same as undoing
//! `Q`, rotating about `ω`, and redoing `Q`:
//!
//! ```text
//! R(Qω) = Q R(ω) Qᵀ                                  (rotation_about_rotated_axis)
//! ```
//!
//! The affine version: for a rigid `A₁ = [R₁, t₁]`,
//!
//! ```text
//! A₁ A(ω, P) A₁⁻¹ = A(R₁ ω, A₁ P)      i.e.   A(ω′, P′) A₁ = A₁ A(ω, P),
//!                                             ω′ = R₁ ω,  P′ = A₁ P
//! ```
//!
//! — a rotation applied *before* `A₁` in `A₁`'s input frame equals the rotation about
//! the transported axis and pivot applied *after* it ([`conjugate_rotation`]).
//!
//! # Intrinsic vs extrinsic chains
//!
//! A chain of joints with rotation vectors `ω₁ … ωₙ` (joint 1 the root) has two
//! equivalent descriptions:
//!
//! ```text
//! extrinsic (local):  E = R(ω₁) R(ω₂) … R(ωₙ)
//!                     each ωᵢ expressed in its parent's local frame
//!
//! intrinsic (world):  E = Wₙ … W₂ W₁,    W₁ = R(ω₁),
//!                     Wᵢ = R(Wᵢ₋₁ … W₁ ωᵢ)
//!                     each later axis first carried into the world frame by the
//!                     rotations before it
//! ```
//!
//! They are the same matrix: with `Eᵢ = R(ω₁)…R(ωᵢ)`, the rotated-axis rule gives
//! `Eᵢ = Eᵢ₋₁ R(ωᵢ) = (Eᵢ₋₁ R(ωᵢ) Eᵢ₋₁ᵀ) Eᵢ₋₁ = R(Eᵢ₋₁ ωᵢ) Eᵢ₋₁`, so `Wᵢ = R(Eᵢ₋₁ ωᵢ)`
//! and `Eₙ = Wₙ … W₁` by induction ([`chain_extrinsic`], [`chain_intrinsic`]).
//!
//! Engines use the **extrinsic** form: each joint's rotation is stored in its
//! parent's frame (the local transform `Lᵢ`), so the world transform is just
//! `Cᵢ = C_parent · Lᵢ`, one product per joint in parent→child order with no axis
//! transport at all. The intrinsic form is what a world-frame description of the same
//! motion gives ("rotate the forearm about where its axis points *now*"); it needs
//! every axis carried by the rotations before it, and yields the same matrix.
//!
//! With pivots the same holds for affine maps: `A(ω₁,P₁) A(ω₂,P₂) … A(ωₙ,Pₙ)`
//! ([`articulated_chain`]) is the map from rest positions to posed positions.

use glam::{Affine3A, Mat3A, Mat4, Vec3A, Vec4};

use crate::fmath::{sin_cos, sqrt};

/// `θ²` below which [`axis_angle`] uses the Taylor series for `a` and `b`
/// (`θ < 1/8`).
///
/// The series are truncated after the `θ⁴` term:
///
/// ```text
/// a = sin θ / θ         = 1   − θ²/6  + θ⁴/120 − θ⁶/5040  + …
/// b = (1 − cos θ) / θ²  = 1/2 − θ²/24 + θ⁴/720 − θ⁶/40320 + …
/// ```
///
/// The series alternate with decreasing terms, so the truncation error is below the
/// first omitted term. At `θ² = 1/64` that is `2⁻¹⁸/5040 ≈ 7.6e-10` for `a`
/// (`a ∈ [0.997, 1]`, whose ulp is `2⁻²⁴ ≈ 6.0e-8`: 0.013 ulp) and
/// `2⁻¹⁸/40320 ≈ 9.5e-11` for `b` (`b ≈ 0.4993`, ulp `2⁻²⁵ ≈ 3.0e-8`: 0.003 ulp),
/// so the result is limited only by the rounding of the few f32 operations. Going
/// further would not pay: at `θ = 1/4` the `a` truncation is already 0.8 ulp. Below
/// the threshold there is no `sin`/`cos` call and no division by `θ`; above it the
/// closed form is cancellation-free (see [`axis_angle`]), so the switch point does
/// not need to be pushed lower either.
const SERIES_THETA2: f32 = 1.0 / 64.0;

/// `(a, b) = (sin θ / θ, (1 − cos θ) / θ²)` from their Taylor series through the `θ⁴`
/// term, in Horner form in `t = θ²` (valid for `t < SERIES_THETA2`).
#[inline]
fn series_ab(t: f32) -> (f32, f32) {
    let a = 1.0 + t * (-1.0 / 6.0 + t * (1.0 / 120.0));
    let b = 0.5 + t * (-1.0 / 24.0 + t * (1.0 / 720.0));
    (a, b)
}

/// `I + α[v]× + β[v]×²`, written out (`[v]×² = v vᵀ − |v|² I`).
#[inline]
fn rodrigues(v: Vec3A, alpha: f32, beta: f32) -> Mat3A {
    let (x, y, z) = (v.x, v.y, v.z);
    let (bxy, bxz, byz) = (beta * (x * y), beta * (x * z), beta * (y * z));
    let (ax, ay, az) = (alpha * x, alpha * y, alpha * z);
    Mat3A::from_cols(
        Vec3A::new(1.0 - beta * (y * y + z * z), az + bxy, bxz - ay),
        Vec3A::new(bxy - az, 1.0 - beta * (x * x + z * z), ax + byz),
        Vec3A::new(ay + bxz, byz - ax, 1.0 - beta * (x * x + y * y)),
    )
}

/// The rotation `R(ω)` with rotation vector `omega = θ·e` (angle `θ = |ω|` radians,
/// right-handed about the unit axis `e`), by Rodrigues' formula
///
/// ```text
/// R = I + a [ω]× + b [ω]×²,   a = sin θ / θ,   b = (1 − cos θ) / θ²
/// ```
///
/// * `ω = 0` (either sign of zero) returns exactly [`Mat3A::IDENTITY`].
/// * For `θ < 1/8` (`θ² < 1/64`), `a` and `b` come from their Taylor series through
///   the `θ⁴` term (truncation error below 0.02 ulp; the choice is justified at the
///   threshold constant in the source), with no trigonometry and no division by
///   `θ`. Tiny and subnormal `ω` therefore give `I + [ω]×` to full relative accuracy
///   in the off-diagonal entries.
/// * Otherwise the unit-axis form `R = I + sin θ [e]× + (1 − cos θ) [e]×²` is used,
///   with `sin θ = 2 sin(θ/2) cos(θ/2)` and `1 − cos θ = 2 sin²(θ/2)` (no
///   cancellation), one `sin_cos` of `θ/2`. The norm is computed from `ω` scaled by
///   its largest component magnitude `m` — `θ/2 = (m/2)·|ω/m|` — so neither `θ²` nor
///   `θ` ever overflows: every finite `ω`, up to `f32::MAX` in each component, gives
///   a finite rotation matrix. (For `θ` beyond about `1e7` the angle's position
///   within a turn is below f32 resolution, so such a rotation is valid but
///   arbitrary.)
///
/// The result is orthogonal with determinant 1 to within about 10 ε
/// (`|RᵀR − I|` and `|det R − 1|` measured ≤ 11 ε over random axes and magnitudes,
/// the same as glam's quaternion path; ≤ 1.5 ε on the series branch), and
/// `axis_angle(-ω)` is exactly the transpose of `axis_angle(ω)`. Non-finite input
/// gives non-finite output.
pub fn axis_angle(omega: Vec3A) -> Mat3A {
    if omega == Vec3A::ZERO {
        return Mat3A::IDENTITY;
    }
    let t = omega.dot(omega);
    if t < SERIES_THETA2 {
        let (a, b) = series_ab(t);
        return rodrigues(omega, a, b);
    }
    // Large branch: unit axis and half angle from the scaled vector.
    let m = omega.abs().max_element();
    let u = omega / m; // largest component ±1, |u| ∈ [1, √3]
    let n = sqrt(u.dot(u));
    let e = u / n;
    let half = (0.5 * m) * n; // θ/2 ≤ (f32::MAX/2)·√3 < f32::MAX
    let (s, c) = sin_cos(half);
    rodrigues(e, 2.0 * s * c, 2.0 * s * s)
}

/// The rotation by `omega` about the fixed point `pivot`:
///
/// ```text
/// A(ω, P) = [ R(ω)   P − R(ω) P ]      x' = R(ω)(x − P) + P
///           [  0         1      ]
/// ```
///
/// with `R(ω)` from [`axis_angle`]. It maps `pivot` to itself (up to rounding).
pub fn rotation_about_point(omega: Vec3A, pivot: Vec3A) -> Affine3A {
    let r = axis_angle(omega);
    Affine3A { matrix3: r, translation: pivot - r * pivot }
}

/// The rotation about the axis `omega` carried by the rotation `q`: `R(Qω)`,
/// computed as `Q · R(ω) · Qᵀ`.
///
/// `q` must be a rotation (orthogonal, determinant 1); for such `q` this equals
/// `axis_angle(q * omega)` up to rounding. It is the change of frame for a rotation:
/// an axis given in a frame that has been rotated by `Q` is `Qω` in the outer frame.
pub fn rotation_about_rotated_axis(q: Mat3A, omega: Vec3A) -> Mat3A {
    q * axis_angle(omega) * q.transpose()
}

/// The rule "rotation after a rigid transformation": returns `(ω′, P′)` with
///
/// ```text
/// A(ω′, P′) · A₁ = A₁ · A(ω, P),    ω′ = R₁ ω,   P′ = A₁ P
/// ```
///
/// where `a1 = A₁ = [R₁, t₁]` must be rigid (`R₁` a rotation). Rotating about
/// `(ω, P)` in `A₁`'s input frame and then applying `A₁` is the same as applying `A₁`
/// and then rotating about the transported axis `ω′` and pivot `P′`. Equivalently
/// `A(ω′, P′) = A₁ A(ω, P) A₁⁻¹`.
pub fn conjugate_rotation(a1: &Affine3A, omega: Vec3A, pivot: Vec3A) -> (Vec3A, Vec3A) {
    (a1.matrix3 * omega, a1.transform_point3a(pivot))
}

/// The extrinsic (local-frame) chain `R(ω₁) R(ω₂) … R(ωₙ)`, each `ωᵢ` expressed in
/// its parent's local frame — how engines compose local joint rotations
/// (`Cᵢ = C_parent · Lᵢ`). The empty chain is the identity.
pub fn chain_extrinsic(omegas: &[Vec3A]) -> Mat3A {
    omegas.iter().fold(Mat3A::IDENTITY, |acc, &w| acc * axis_angle(w))
}

/// The intrinsic (world-frame) chain
///
/// ```text
/// Wₙ · … · W₂ · W₁,   W₁ = R(ω₁),   Wᵢ = R(Wᵢ₋₁ … W₁ ωᵢ)
/// ```
///
/// where each later axis is first carried into the world frame by the rotations
/// before it. This is the same matrix as [`chain_extrinsic`] of the same `omegas`
/// (see the module docs for the proof); in f32 the two differ only by rounding. The
/// running product `Wᵢ … W₁` is accumulated in place: no allocation. The empty chain
/// is the identity.
pub fn chain_intrinsic(omegas: &[Vec3A]) -> Mat3A {
    omegas.iter().fold(Mat3A::IDENTITY, |acc, &w| {
        // acc = Wᵢ₋₁ … W₁; the world axis of joint i is acc·ωᵢ.
        axis_angle(acc * w) * acc
    })
}

/// The articulated chain `A₁ A₂ … Aₙ` with `Aᵢ = A(ωᵢ, Pᵢ)` ([`rotation_about_point`]),
/// joint 1 the root.
///
/// `pivots` are the joints' positions in the **rest** configuration, and each `ωᵢ`
/// is expressed in rest model-frame axes (the joint's local axes when its rest frame
/// is axis-aligned; otherwise carry the local axis with the rest orientation `Qᵢ`
/// first, `Qᵢ ωᵢ`, cf. [`rotation_about_rotated_axis`]). If the slices differ in
/// length, the extra entries of the longer one are ignored (the chain has
/// `min(omegas.len(), pivots.len())` joints); the empty chain is the identity.
///
/// The result maps a rest-pose point rigidly attached to link `n` directly to its
/// posed position, with no bind (inverse rest) matrix. Applied to a point, the
/// factors act child-first: `Aₙ` rotates about `Pₙ` while every ancestor is still at
/// rest, so `Pₙ` is where that joint really is; then `Aₙ₋₁` rotates about `Pₙ₋₁`,
/// which only descendants have moved so far, and so on to the root. Each factor thus
/// acts on a configuration in which its own pivot is still at its rest position, so
/// the rest pivots are the right ones. Equivalently, with rest joint frames
/// `Bᵢ = T(Pᵢ)` and local transforms `Lᵢ = T(Pᵢ − P_parent) R(ωᵢ)`, the usual skinning
/// matrix is `Cᵢ Bᵢ⁻¹ = C_parent B_parent⁻¹ · T(Pᵢ) R(ωᵢ) T(−Pᵢ) = A₁ … Aᵢ` by
/// induction: the bind inverse is already folded into each `A(ωᵢ, Pᵢ)`. By
/// [`conjugate_rotation`], the same map is the world-frame product of rotations about
/// the posed axes `R₁…Rᵢ₋₁ωᵢ` and posed pivots `A₁…Aᵢ₋₁Pᵢ`.
pub fn articulated_chain(omegas: &[Vec3A], pivots: &[Vec3A]) -> Affine3A {
    omegas
        .iter()
        .zip(pivots)
        .fold(Affine3A::IDENTITY, |acc, (&w, &p)| acc * rotation_about_point(w, p))
}

/// The 4x4 homogeneous form `[K t; 0 1]` of the affine map `a` (`x' = Kx + t`).
///
/// Composition and inversion are glam's in either form (`*` and `inverse()` on
/// [`Affine3A`] or [`Mat4`]); this only changes the representation. The conversion
/// is exact.
pub fn affine_to_mat4(a: &Affine3A) -> Mat4 {
    Mat4::from(*a)
}

/// The affine map of a 4x4 homogeneous matrix `[K t; 0 1]`, or `None` if its bottom
/// row is not exactly `[0, 0, 0, 1]` (a projective matrix, or a NaN there; `-0.0`
/// counts as zero).
///
/// The conversion is exact, and the inverse of [`affine_to_mat4`]. Composition and
/// inversion are glam's (`*` and `inverse()`).
pub fn mat4_to_affine(m: &Mat4) -> Option<Affine3A> {
    (m.row(3) == Vec4::W).then(|| Affine3A::from_mat4(*m))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DMat3, DVec3};

    const EPS: f32 = f32::EPSILON;

    /// Rodrigues in f64 from the exact (widened) f32 input: the reference.
    fn reference(omega: Vec3A) -> DMat3 {
        let w = DVec3::new(omega.x as f64, omega.y as f64, omega.z as f64);
        let theta = libm::sqrt(w.dot(w));
        if theta == 0.0 {
            return DMat3::IDENTITY;
        }
        let e = w / theta;
        let k = DMat3::from_cols(
            DVec3::new(0.0, e.z, -e.y),
            DVec3::new(-e.z, 0.0, e.x),
            DVec3::new(e.y, -e.x, 0.0),
        );
        let s = libm::sin(0.5 * theta);
        DMat3::IDENTITY + k * libm::sin(theta) + k * k * (2.0 * s * s)
    }

    fn theta(omega: Vec3A) -> f64 {
        let w = DVec3::new(omega.x as f64, omega.y as f64, omega.z as f64);
        libm::sqrt(w.dot(w))
    }

    /// Largest `|r − ref| / (|ref| + scale)` over the nine entries, in units of ε.
    fn err_ulps(r: Mat3A, reference: DMat3, scale: f64) -> f64 {
        let mut worst = 0.0f64;
        for c in 0..3 {
            for i in 0..3 {
                let got = r.col(c)[i] as f64;
                let want = reference.col(c)[i];
                let e = (got - want).abs() / ((want.abs() + scale) * EPS as f64);
                worst = worst.max(e);
            }
        }
        worst
    }

    fn orthogonality_error(r: Mat3A) -> f32 {
        let d = r.transpose() * r - Mat3A::IDENTITY;
        d.x_axis.abs().max(d.y_axis.abs()).max(d.z_axis.abs()).max_element()
    }

    #[test]
    fn zero_is_exact_identity() {
        for w in [Vec3A::ZERO, Vec3A::new(-0.0, 0.0, -0.0), Vec3A::splat(-0.0)] {
            let r = axis_angle(w);
            let bits = |m: Mat3A| m.to_cols_array().map(f32::to_bits);
            assert_eq!(bits(r), bits(Mat3A::IDENTITY));
        }
        assert_eq!(
            rotation_about_point(Vec3A::ZERO, Vec3A::new(1.0, 2.0, 3.0)),
            Affine3A::IDENTITY
        );
    }

    /// Series branch: every entry within 4 ε of the f64 reference, relative to the
    /// entry's magnitude plus θ (the size of the terms summed into an off-diagonal
    /// entry). For tiny θ this is a *relative* check of `I + [ω]×`.
    #[test]
    fn small_angles_match_f64_reference() {
        let dirs = [
            Vec3A::X,
            Vec3A::new(0.3, -0.5, 0.8),
            Vec3A::new(-1.0, 1.0, 1.0),
            Vec3A::new(1e-3, 2.0, -0.7),
        ];
        // 1e-40 (subnormal) … 0.12, just under the threshold θ < 1/8.
        let mags = [
            1e-40f32, 1e-30, 1e-20, 1e-12, 1e-9, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 3e-3, 1e-2, 3e-2,
            0.06, 0.1, 0.12,
        ];
        for d in dirs {
            let e = d.normalize();
            for m in mags {
                let w = e * m;
                let th = theta(w);
                let err = err_ulps(axis_angle(w), reference(w), th);
                assert!(err <= 4.0, "ω = {w:?}: {err} ε");
                assert!(th < 0.125);
            }
        }
        // Subnormal: exactly I + [ω]× (α = 1, the [ω]×² terms vanish).
        let w = Vec3A::new(1e-40, -2e-40, 3e-40);
        let r = axis_angle(w);
        assert_eq!(r.col(0), Vec3A::new(1.0, w.z, -w.y));
        assert_eq!(r.col(1), Vec3A::new(-w.z, 1.0, w.x));
        assert_eq!(r.col(2), Vec3A::new(w.y, -w.x, 1.0));
    }

    /// The truncated series are within 1 ulp of the f64 `sin θ/θ` and
    /// `(1 − cos θ)/θ²` everywhere below the threshold (the truncation itself is
    /// ≤ 0.013 ulp; the rest is the rounding of the Horner steps).
    #[test]
    fn series_coefficients_within_one_ulp() {
        let ulp = |x: f32| f32::from_bits(x.to_bits() + 1) - x;
        let n = 4096;
        for k in 0..n {
            let t = SERIES_THETA2 * k as f32 / n as f32;
            let th = libm::sqrt(t as f64);
            let (a_ref, b_ref) = if th == 0.0 {
                (1.0, 0.5)
            } else {
                let s = libm::sin(0.5 * th);
                (libm::sin(th) / th, 2.0 * s * s / (th * th))
            };
            let (a, b) = series_ab(t);
            assert!((a as f64 - a_ref).abs() <= ulp(a) as f64, "t = {t}: a = {a} vs {a_ref}");
            assert!((b as f64 - b_ref).abs() <= ulp(b) as f64, "t = {t}: b = {b} vs {b_ref}");
        }
        assert_eq!(series_ab(0.0), (1.0, 0.5));
    }

    /// Both sides of the θ = 1/8 switch agree with the reference, so the branches join
    /// continuously (within 4 ε absolute).
    #[test]
    fn threshold_is_continuous() {
        let e = Vec3A::new(0.48, -0.6, 0.64); // unit
        let below = f32::from_bits(0.125f32.to_bits() - 4);
        let above = f32::from_bits(0.125f32.to_bits() + 4);
        for th in [below, 0.125, above] {
            let w = e * th;
            let err = err_ulps(axis_angle(w), reference(w), 1.0);
            assert!(err <= 4.0, "θ = {th}: {err} ε");
        }
        let jump = axis_angle(e * below) - axis_angle(e * above);
        let jmax = jump.x_axis.abs().max(jump.y_axis.abs()).max(jump.z_axis.abs());
        assert!(jmax.max_element() <= 8.0 * EPS, "{jump:?}");
    }

    /// Closed-form branch: within 16 ε·max(1, θ) absolute of the reference (the f32
    /// angle itself carries ~θ·ε error, hence the θ factor).
    #[test]
    fn moderate_and_large_angles_match_f64_reference() {
        let dirs = [Vec3A::Z, Vec3A::new(0.3, -0.5, 0.8), Vec3A::new(-1.0, 1.0, 1.0)];
        for d in dirs {
            let e = d.normalize();
            for m in [0.2f32, 0.5, 1.0, 2.0, 3.0, core::f32::consts::PI, 4.0, 6.0, 10.0, 100.0] {
                let w = e * m;
                let th = theta(w);
                let err = abs_err(axis_angle(w), reference(w)) / (EPS as f64 * th.max(1.0));
                assert!(err <= 16.0, "ω = {w:?}: {err} ε·θ");
            }
        }
    }

    fn abs_err(r: Mat3A, reference: DMat3) -> f64 {
        let mut worst = 0.0f64;
        for c in 0..3 {
            for i in 0..3 {
                worst = worst.max((r.col(c)[i] as f64 - reference.col(c)[i]).abs());
            }
        }
        worst
    }

    /// RᵀR = I and det R = 1 within 16 ε (the closed form's rounding of sin, cos and
    /// the unit axis measures up to 11 ε, as glam's quaternion path does), and
    /// within 2 ε on the series branch (θ < 1/8), from subnormal to f32::MAX.
    #[test]
    fn orthogonal_across_magnitudes() {
        let dirs = [
            Vec3A::X,
            Vec3A::new(0.3, -0.5, 0.8),
            Vec3A::new(-1.0, 1.0, 1.0),
            Vec3A::new(1.0, 1e-3, -1e-6),
        ];
        let mut m = 1e-40f32;
        while m.is_finite() {
            for d in dirs {
                let w = d * m;
                let r = axis_angle(w);
                assert!(r.is_finite(), "ω = {w:?}");
                let tol = if w.length_squared() < SERIES_THETA2 { 2.0 } else { 16.0 } * EPS;
                let o = orthogonality_error(r);
                assert!(o <= tol, "ω = {w:?}: RᵀR − I = {o}");
                let det = r.determinant();
                assert!((det - 1.0).abs() <= tol, "ω = {w:?}: det = {det}");
            }
            m *= 3.7;
        }
    }

    #[test]
    fn huge_finite_omega_is_finite_rotation() {
        for w in [
            Vec3A::splat(1e30),
            Vec3A::new(1e30, -3e29, 7e25),
            Vec3A::splat(f32::MAX),
            Vec3A::new(f32::MAX, -f32::MAX, 0.0),
            Vec3A::new(f32::MAX, 1.0, 1e-30),
            Vec3A::new(2e19, 2e19, 2e19), // θ² overflows f32
        ] {
            let r = axis_angle(w);
            assert!(r.is_finite(), "ω = {w:?}");
            assert!(orthogonality_error(r) <= 16.0 * EPS, "ω = {w:?}");
            assert!((r.determinant() - 1.0).abs() <= 16.0 * EPS, "ω = {w:?}");
            // Still a rotation about the axis of ω: the axis is fixed.
            let e = w / w.abs().max_element();
            let e = e / e.length();
            assert!((r * e - e).abs().max_element() <= 4.0 * EPS, "ω = {w:?}");
        }
    }

    #[test]
    fn negated_omega_is_exact_transpose() {
        for w in [
            Vec3A::new(1e-5, 2e-5, -3e-5),
            Vec3A::new(0.05, -0.07, 0.02),
            Vec3A::new(0.7, 1.1, -0.3),
            Vec3A::new(30.0, -2.0, 5.0),
        ] {
            assert_eq!(axis_angle(-w), axis_angle(w).transpose(), "ω = {w:?}");
        }
    }

    #[test]
    fn quarter_turns_are_the_textbook_matrices() {
        let q = core::f32::consts::FRAC_PI_2;
        let r = axis_angle(Vec3A::Z * q);
        assert!((r * Vec3A::X - Vec3A::Y).abs().max_element() <= 2.0 * EPS);
        assert!((r * Vec3A::Y + Vec3A::X).abs().max_element() <= 2.0 * EPS);
        assert_eq!(r * Vec3A::Z, Vec3A::Z);
        let r = axis_angle(Vec3A::X * q);
        assert!((r * Vec3A::Y - Vec3A::Z).abs().max_element() <= 2.0 * EPS);
    }

    #[test]
    fn rotation_about_point_fixes_pivot() {
        for (w, p) in [
            (Vec3A::new(0.3, -1.2, 0.5), Vec3A::new(1.0, 2.0, 3.0)),
            (Vec3A::new(1e-4, 0.0, 2e-4), Vec3A::new(-50.0, 10.0, 7.0)),
            (Vec3A::new(3.0, 3.0, -3.0), Vec3A::new(0.25, -0.5, 1000.0)),
        ] {
            let a = rotation_about_point(w, p);
            let moved = a.transform_point3a(p);
            let tol = 4.0 * EPS * (1.0 + p.abs().max_element());
            assert!((moved - p).abs().max_element() <= tol, "{moved:?} vs {p:?}");
            assert_eq!(a.matrix3, axis_angle(w));
            // A point off the pivot moves like its offset under R.
            let x = p + Vec3A::new(1.0, 0.0, 0.0);
            let want = p + axis_angle(w) * Vec3A::X;
            assert!((a.transform_point3a(x) - want).abs().max_element() <= tol);
        }
    }

    #[test]
    fn two_link_arm_poses_from_rest_without_bind_matrix() {
        // Shoulder at the origin, elbow at (1,0,0), wrist at (2,0,0); both joints turn
        // a quarter turn about z.
        let q = core::f32::consts::FRAC_PI_2;
        let omegas = [Vec3A::Z * q, Vec3A::Z * q];
        let pivots = [Vec3A::ZERO, Vec3A::X];
        let a = articulated_chain(&omegas, &pivots);
        let wrist = a.transform_point3a(Vec3A::new(2.0, 0.0, 0.0));
        assert!((wrist - Vec3A::new(-1.0, 1.0, 0.0)).abs().max_element() <= 8.0 * EPS);
        // Link 1 alone (the elbow) only sees the shoulder.
        let a1 = articulated_chain(&omegas[..1], &pivots);
        let elbow = a1.transform_point3a(Vec3A::X);
        assert!((elbow - Vec3A::Y).abs().max_element() <= 4.0 * EPS);
        // Shorter slice wins.
        assert_eq!(articulated_chain(&omegas, &pivots[..1]), a1);
        assert_eq!(articulated_chain(&[], &pivots), Affine3A::IDENTITY);
    }

    #[test]
    fn mat4_with_projective_row_is_rejected() {
        let a = rotation_about_point(Vec3A::new(0.1, 0.2, 0.3), Vec3A::ONE);
        let mut m = affine_to_mat4(&a);
        assert_eq!(mat4_to_affine(&m), Some(a));
        m.x_axis.w = 1e-30;
        assert_eq!(mat4_to_affine(&m), None);
        let mut m = affine_to_mat4(&a);
        m.w_axis.w = 2.0;
        assert_eq!(mat4_to_affine(&m), None);
        m.w_axis.w = f32::NAN;
        assert_eq!(mat4_to_affine(&m), None);
        // A perspective projection: bottom row [0, 0, −1, 0].
        let proj = Mat4::from_cols(
            Vec4::new(1.0, 0.0, 0.0, 0.0),
            Vec4::new(0.0, 1.0, 0.0, 0.0),
            Vec4::new(0.0, 0.0, -1.0, -1.0),
            Vec4::new(0.0, 0.0, -0.2, 0.0),
        );
        assert_eq!(mat4_to_affine(&proj), None);
    }
}
