//! Properties of `skinning::math`: the chain formulations agree, the transport rules
//! hold, `axis_angle` agrees with glam's quaternion path, and the 4x4 form round-trips.
//!
//! Tolerances are in units of `ε = f32::EPSILON` and scale with what the f32 inputs
//! can carry: an angle `θ` computed in f32 is off by about `θ·ε`, so rotation checks
//! use `k·ε·(1 + θ)`, summed over the joints of a chain; translations additionally
//! scale with the magnitudes of the points and offsets involved.

use glam::{Affine3A, Mat3A, Mat4, Quat, Vec3, Vec3A, Vec4};
use proptest::prelude::*;
use skinning::math::{
    affine_to_mat4, articulated_chain, axis_angle, chain_extrinsic, chain_intrinsic,
    conjugate_rotation, mat4_to_affine, rotation_about_point, rotation_about_rotated_axis,
};

const EPS: f32 = f32::EPSILON;

/// Largest absolute entry difference.
fn mat_diff(a: Mat3A, b: Mat3A) -> f32 {
    let d = a - b;
    d.x_axis.abs().max(d.y_axis.abs()).max(d.z_axis.abs()).max_element()
}

fn vec_diff(a: Vec3A, b: Vec3A) -> f32 {
    (a - b).abs().max_element()
}

fn theta(w: Vec3A) -> f32 {
    w.length()
}

/// Rotation vectors from tiny (series branch) through several turns.
fn arb_omega() -> impl Strategy<Value = Vec3A> {
    let dir = (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0);
    let mag = prop_oneof![
        Just(0.0f32),
        1e-7f32..1e-3,
        1e-3f32..0.125,
        0.125f32..std::f32::consts::PI,
        std::f32::consts::PI..12.0,
    ];
    (dir, mag).prop_map(|((x, y, z), m)| {
        let d = Vec3A::new(x, y, z);
        let n = d.length();
        if n < 1e-3 { Vec3A::X * m } else { d * (m / n) }
    })
}

fn arb_point() -> impl Strategy<Value = Vec3A> {
    (-10.0f32..10.0, -10.0f32..10.0, -10.0f32..10.0).prop_map(|(x, y, z)| Vec3A::new(x, y, z))
}

/// A rotation from glam's own path (unit quaternion), independent of `axis_angle`.
fn arb_rotation() -> impl Strategy<Value = Mat3A> {
    (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0)
        .prop_filter("non-degenerate quaternion", |&(x, y, z, w)| {
            x * x + y * y + z * z + w * w > 1e-2
        })
        .prop_map(|(x, y, z, w)| Mat3A::from_quat(Quat::from_xyzw(x, y, z, w).normalize()))
}

fn arb_rigid() -> impl Strategy<Value = Affine3A> {
    (arb_rotation(), arb_point()).prop_map(|(r, t)| Affine3A { matrix3: r, translation: t })
}

/// Any finite affine map (not necessarily rigid) for the exact round trip.
fn arb_affine() -> impl Strategy<Value = Affine3A> {
    prop::array::uniform12(-1e3f32..1e3).prop_map(|v| Affine3A::from_cols_array(&v))
}

fn chain_tol(omegas: &[Vec3A]) -> f32 {
    16.0 * EPS * omegas.iter().map(|&w| 1.0 + theta(w)).sum::<f32>()
}

proptest! {
    /// The world-frame (intrinsic) and local-frame (extrinsic) chains are the same
    /// matrix, within 16 ε·Σ(1 + θᵢ), for 1..=6 joints.
    #[test]
    fn intrinsic_equals_extrinsic(omegas in prop::collection::vec(arb_omega(), 1..=6)) {
        let e = chain_extrinsic(&omegas);
        let i = chain_intrinsic(&omegas);
        let tol = chain_tol(&omegas);
        prop_assert!(mat_diff(e, i) <= tol, "diff {} > tol {}", mat_diff(e, i), tol);
        // And both are still rotations.
        prop_assert!(mat_diff(e.transpose() * e, Mat3A::IDENTITY) <= tol);
        prop_assert!((i.determinant() - 1.0).abs() <= tol);
    }

    /// A(ω′, P′)·A₁ = A₁·A(ω, P) with (ω′, P′) = conjugate_rotation(A₁, ω, P).
    #[test]
    fn conjugation_rule(a1 in arb_rigid(), w in arb_omega(), p in arb_point()) {
        let (w2, p2) = conjugate_rotation(&a1, w, p);
        prop_assert!(vec_diff(w2, a1.matrix3 * w) == 0.0);
        prop_assert!(vec_diff(p2, a1.transform_point3a(p)) == 0.0);
        let lhs = rotation_about_point(w2, p2) * a1;
        let rhs = a1 * rotation_about_point(w, p);
        let rtol = 16.0 * EPS * (1.0 + theta(w));
        let scale = 1.0 + p.abs().max_element() + a1.translation.abs().max_element();
        prop_assert!(mat_diff(lhs.matrix3, rhs.matrix3) <= rtol);
        prop_assert!(
            vec_diff(lhs.translation, rhs.translation) <= 2.0 * rtol * scale,
            "{:?} vs {:?}", lhs.translation, rhs.translation
        );
        // The transported pivot is fixed by the transported rotation.
        let fixed = rotation_about_point(w2, p2).transform_point3a(p2);
        prop_assert!(vec_diff(fixed, p2) <= rtol * scale);
    }

    /// R(Qω) = Q R(ω) Qᵀ, within 16 ε·(1 + θ).
    #[test]
    fn rotated_axis_rule(q in arb_rotation(), w in arb_omega()) {
        let lhs = axis_angle(q * w);
        let rhs = rotation_about_rotated_axis(q, w);
        let tol = 16.0 * EPS * (1.0 + theta(w));
        prop_assert!(mat_diff(lhs, rhs) <= tol, "diff {} > tol {}", mat_diff(lhs, rhs), tol);
    }

    /// axis_angle agrees with glam's Quat::from_scaled_axis → Mat3A, within
    /// 16 ε·(1 + θ); and is exactly the identity where glam's is.
    #[test]
    fn axis_angle_matches_glam_quat(w in arb_omega()) {
        let ours = axis_angle(w);
        let glams = Mat3A::from_quat(Quat::from_scaled_axis(Vec3::from(w)));
        let tol = 16.0 * EPS * (1.0 + theta(w));
        prop_assert!(mat_diff(ours, glams) <= tol, "diff {} > tol {}", mat_diff(ours, glams), tol);
        if w == Vec3A::ZERO {
            prop_assert_eq!(ours, Mat3A::IDENTITY);
        }
        // The axis is fixed.
        prop_assert!(vec_diff(ours * w, w) <= tol * (1.0 + theta(w)));
    }

    /// affine → mat4 → affine is exact; the 4x4 form maps homogeneous points the same.
    #[test]
    fn affine_mat4_round_trip(a in arb_affine(), b in arb_affine(), x in arb_point()) {
        let m = affine_to_mat4(&a);
        prop_assert_eq!(m.row(3), Vec4::W);
        prop_assert_eq!(mat4_to_affine(&m), Some(a));
        prop_assert_eq!(affine_to_mat4(&mat4_to_affine(&m).unwrap()), m);
        let hx = m * Vec4::new(x.x, x.y, x.z, 1.0);
        prop_assert_eq!(hx.w, 1.0);
        let ax = a.transform_point3a(x);
        let tol = 8.0 * EPS * 1e3 * (1.0 + 3.0 * x.abs().max_element());
        prop_assert!(vec_diff(Vec3A::new(hx.x, hx.y, hx.z), ax) <= tol);
        // Composition is glam's in either form; both agree.
        let ab = mat4_to_affine(&(affine_to_mat4(&a) * affine_to_mat4(&b)));
        prop_assert!(ab.is_some());
        let ab = ab.unwrap();
        let want = a * b;
        let tol = 8.0 * EPS * 3e6;
        prop_assert!(mat_diff(ab.matrix3, want.matrix3) <= tol);
        prop_assert!(vec_diff(ab.translation, want.translation) <= tol);
    }

    /// A 4x4 matrix whose bottom row is not [0,0,0,1] is rejected.
    #[test]
    fn projective_mat4_rejected(a in arb_affine(), i in 0usize..4, v in -1e3f32..1e3) {
        let mut m = affine_to_mat4(&a);
        let mut c = m.col(i);
        let want = if i == 3 { 1.0 } else { 0.0 };
        prop_assume!(v != want);
        c.w = v;
        *m.col_mut(i) = c;
        prop_assert_eq!(mat4_to_affine(&m), None);
    }

    /// articulated_chain equals the product of rotation_about_point (associated
    /// right-to-left here), its linear part is chain_extrinsic, it equals the
    /// world-frame product of rotations about the transported axes and pivots, and
    /// mismatched lengths use the shorter.
    #[test]
    fn articulated_chain_is_product_of_pivot_rotations(
        omegas in prop::collection::vec(arb_omega(), 0..=6),
        pivots in prop::collection::vec(arb_point(), 0..=6),
    ) {
        let n = omegas.len().min(pivots.len());
        let a = articulated_chain(&omegas, &pivots);
        prop_assert_eq!(a, articulated_chain(&omegas[..n], &pivots[..n]));

        let product = omegas[..n]
            .iter()
            .zip(&pivots[..n])
            .rev()
            .fold(Affine3A::IDENTITY, |acc, (&w, &p)| rotation_about_point(w, p) * acc);
        let rtol = chain_tol(&omegas[..n]);
        let ttol = rtol * 10.0 * (1.0 + n as f32);
        prop_assert!(mat_diff(a.matrix3, product.matrix3) <= rtol);
        prop_assert!(vec_diff(a.translation, product.translation) <= ttol);
        prop_assert!(mat_diff(a.matrix3, chain_extrinsic(&omegas[..n])) <= rtol);

        // World-frame form: rotate about posed axes and pivots, composing on the left.
        let world = omegas[..n]
            .iter()
            .zip(&pivots[..n])
            .fold(Affine3A::IDENTITY, |acc, (&w, &p)| {
                let (w2, p2) = conjugate_rotation(&acc, w, p);
                rotation_about_point(w2, p2) * acc
            });
        prop_assert!(mat_diff(a.matrix3, world.matrix3) <= rtol);
        prop_assert!(vec_diff(a.translation, world.translation) <= ttol);
        if n == 0 {
            prop_assert_eq!(a, Affine3A::IDENTITY);
        }
        // No tearing at joints: pivot i is where the parent chain puts it.
        for i in 0..n {
            let parent = articulated_chain(&omegas[..i], &pivots).transform_point3a(pivots[i]);
            let child = articulated_chain(&omegas[..=i], &pivots).transform_point3a(pivots[i]);
            prop_assert!(vec_diff(parent, child) <= ttol, "joint {}: {:?} vs {:?}", i, parent, child);
        }
    }
}

/// A 4-joint robot arm (shoulder yaw, shoulder pitch, elbow, wrist roll), each
/// joint's axis in its parent's frame: the engine (extrinsic) and world-frame
/// (intrinsic) descriptions give the same orientation, and the articulated chain
/// places the end effector where the world-frame construction does.
#[test]
fn robot_arm_four_joints() {
    let omegas = [Vec3A::Y * 0.7, Vec3A::Z * -1.1, Vec3A::Z * 1.9, Vec3A::X * 2.5];
    let pivots = [
        Vec3A::new(0.0, 1.0, 0.0),
        Vec3A::new(0.0, 1.0, 0.0),
        Vec3A::new(1.0, 1.0, 0.0),
        Vec3A::new(2.0, 1.0, 0.0),
    ];
    let e = chain_extrinsic(&omegas);
    let i = chain_intrinsic(&omegas);
    assert!(mat_diff(e, i) <= chain_tol(&omegas), "{e:?} vs {i:?}");

    // Hand-built world frame: rotation 2 about the axis carried by rotation 1, etc.
    let w1 = axis_angle(omegas[0]);
    let w2 = axis_angle(w1 * omegas[1]);
    let w3 = axis_angle(w2 * w1 * omegas[2]);
    let w4 = axis_angle(w3 * w2 * w1 * omegas[3]);
    assert!(mat_diff(w4 * w3 * w2 * w1, e) <= chain_tol(&omegas));

    // End effector at (2.5, 1, 0) in rest: only the first three joints move it off
    // the roll axis, the wrist roll keeps it (it lies on the roll axis).
    let tip = Vec3A::new(2.5, 1.0, 0.0);
    let a = articulated_chain(&omegas, &pivots);
    let a3 = articulated_chain(&omegas[..3], &pivots);
    let posed = a.transform_point3a(tip);
    assert!(vec_diff(posed, a3.transform_point3a(tip)) <= 64.0 * EPS);
    // Bone lengths are preserved: |tip − wrist| and |wrist − elbow| in the pose.
    let wrist = a.transform_point3a(pivots[3]);
    let elbow = a.transform_point3a(pivots[2]);
    assert!(((posed - wrist).length() - 0.5).abs() <= 16.0 * EPS);
    assert!(((wrist - elbow).length() - 1.0).abs() <= 16.0 * EPS);
    // The shoulder (both root joints' pivot) does not move for the links it joins.
    let a2 = articulated_chain(&omegas[..2], &pivots);
    assert!(vec_diff(a2.transform_point3a(pivots[0]), pivots[0]) <= 16.0 * EPS);
    // Each joint sits at the same place seen from the parent link and the child link.
    for i in 1..4 {
        let parent = articulated_chain(&omegas[..i], &pivots).transform_point3a(pivots[i]);
        let child = articulated_chain(&omegas[..=i], &pivots).transform_point3a(pivots[i]);
        assert!(vec_diff(parent, child) <= 32.0 * EPS, "joint {i}: {parent:?} vs {child:?}");
    }
}

#[test]
fn identity_and_empty_chains() {
    assert_eq!(chain_extrinsic(&[]), Mat3A::IDENTITY);
    assert_eq!(chain_intrinsic(&[]), Mat3A::IDENTITY);
    assert_eq!(articulated_chain(&[], &[]), Affine3A::IDENTITY);
    assert_eq!(chain_intrinsic(&[Vec3A::ZERO; 4]), Mat3A::IDENTITY);
    assert_eq!(affine_to_mat4(&Affine3A::IDENTITY), Mat4::IDENTITY);
    assert_eq!(mat4_to_affine(&Mat4::IDENTITY), Some(Affine3A::IDENTITY));
}
