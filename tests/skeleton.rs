//! Skeleton validation, inverse binds and palette computation (`skinning::skeleton`).

use glam::{Affine3A, DAffine3, DMat4, DQuat, DVec3, Mat3A, Mat4, Quat, Vec3, Vec3A};
use proptest::prelude::*;
use skinning::error::{Error, Stream};
use skinning::palette::JointMatrix;
#[cfg(feature = "alloc")]
use skinning::skeleton::OwnedSkeleton;
use skinning::skeleton::{
    ArticulatedBody, LocalTransform, MAX_JOINTS, Skeleton, Trs, invert_bind_matrices,
    validate_parents,
};

const EPS: f64 = f32::EPSILON as f64;

// ---------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------

/// A value no computation here produces, to detect writes.
fn sentinel_affine() -> Affine3A {
    Affine3A::from_cols_array(&[
        1234.5, -1.0, 2.0, 3.0, 1234.5, -4.0, 5.0, 6.0, 1234.5, 7.0, 8.0, 9.0,
    ])
}

fn sentinel_matrix() -> JointMatrix {
    JointMatrix::from_rows([[-4321.0; 4]; 3])
}

fn widen(a: &Affine3A) -> DAffine3 {
    DAffine3::from_cols_array(&a.to_cols_array().map(f64::from))
}

fn widen3(v: Vec3) -> DVec3 {
    DVec3::new(v.x.into(), v.y.into(), v.z.into())
}

/// The f64 `T·R·S` of a `Trs`, built from its widened (exact) components.
fn trs_f64(t: &Trs) -> DAffine3 {
    let q = t.rotation;
    DAffine3::from_scale_rotation_translation(
        widen3(t.scale),
        DQuat::from_xyzw(q.x.into(), q.y.into(), q.z.into(), q.w.into()),
        widen3(t.translation),
    )
}

/// The 12 entries of a palette matrix, column-major like `to_cols_array`.
fn entries(k: &JointMatrix) -> [f64; 12] {
    Affine3A::from(*k).to_cols_array().map(f64::from)
}

/// Largest entry-wise `|got − want|`, and the largest `|want|` entry.
fn err_and_mag(k: &JointMatrix, want: &DAffine3) -> (f64, f64) {
    let w = want.to_cols_array();
    let g = entries(k);
    let err = g.iter().zip(&w).map(|(g, w)| (g - w).abs()).fold(0.0, f64::max);
    let mag = w.iter().map(|w| w.abs()).fold(0.0, f64::max);
    (err, mag)
}

fn depths(parents: &[Option<u16>]) -> Vec<usize> {
    let mut d = vec![0usize; parents.len()];
    for i in 0..parents.len() {
        if let Some(p) = parents[i] {
            d[i] = d[usize::from(p)] + 1;
        }
    }
    d
}

/// The naive reference: joint i's model-space transform by walking up the parent chain
/// recursively, every time, in f64 (4×4 homogeneous matrices).
fn reference_world(parents: &[Option<u16>], locals: &[DMat4], root: DMat4, i: usize) -> DMat4 {
    match parents[i] {
        None => root * locals[i],
        Some(p) => reference_world(parents, locals, root, usize::from(p)) * locals[i],
    }
}

// ---------------------------------------------------------------------------------------
// Strategies
// ---------------------------------------------------------------------------------------

/// A random forest on `n` joints: joint 0 is a root; every later joint is a root with
/// probability 1/8, the child of the joint just before it with probability 1/2 (so deep
/// chains occur), else the child of a uniformly chosen earlier joint.
fn tree(n: usize) -> impl Strategy<Value = Vec<Option<u16>>> {
    prop::collection::vec((0u8..8, any::<u16>()), n).prop_map(|v| {
        v.into_iter()
            .enumerate()
            .map(|(i, (r, raw))| match r {
                _ if i == 0 => None,
                0 => None,
                1..=4 => Some(i as u16 - 1),
                _ => Some(raw % i as u16),
            })
            .collect()
    })
}

fn vec3(range: f32) -> impl Strategy<Value = Vec3> + Clone {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn vec3a(range: f32) -> impl Strategy<Value = Vec3A> + Clone {
    vec3(range).prop_map(Vec3A::from)
}

/// Any rotation: a rotation vector of angle up to ~ 2π.
fn quat() -> impl Strategy<Value = Quat> + Clone {
    vec3(3.7).prop_map(Quat::from_scaled_axis)
}

/// A local transform: translation in ±2, any rotation, scale in [0.8, 1.25] per axis
/// (non-uniform).
fn trs() -> impl Strategy<Value = Trs> + Clone {
    (vec3(2.0), quat(), (0.8f32..1.25, 0.8f32..1.25, 0.8f32..1.25)).prop_map(|(t, r, (x, y, z))| {
        Trs { translation: t, rotation: r, scale: Vec3::new(x, y, z) }
    })
}

/// A random forest with `n` in `1..=max` joints and `n` of each item.
fn forest_with<T: Strategy + Clone>(
    max: usize,
    item: T,
) -> impl Strategy<Value = (Vec<Option<u16>>, Vec<T::Value>)>
where
    T::Value: Clone + core::fmt::Debug,
{
    (1..=max).prop_flat_map(move |n| (tree(n), prop::collection::vec(item.clone(), n)))
}

// ---------------------------------------------------------------------------------------
// Hierarchy validation
// ---------------------------------------------------------------------------------------

#[test]
fn valid_hierarchies_are_accepted() {
    assert_eq!(validate_parents(&[]), Ok(()));
    assert_eq!(validate_parents(&[None]), Ok(()));
    // A chain, a branch, and a second root with its own subtree.
    assert_eq!(
        validate_parents(&[None, Some(0), Some(1), Some(0), None, Some(4), Some(2)]),
        Ok(())
    );
    // Roots only.
    assert_eq!(validate_parents(&[None; 5]), Ok(()));
}

#[test]
fn self_parent_is_parent_order() {
    assert_eq!(validate_parents(&[Some(0)]), Err(Error::ParentOrder { joint: 0, parent: 0 }));
    assert_eq!(
        validate_parents(&[None, Some(0), Some(2)]),
        Err(Error::ParentOrder { joint: 2, parent: 2 })
    );
}

#[test]
fn forward_reference_is_parent_order() {
    assert_eq!(
        validate_parents(&[None, Some(3), Some(0), None]),
        Err(Error::ParentOrder { joint: 1, parent: 3 })
    );
}

#[test]
fn cycle_is_parent_order() {
    // 0 → 1 → 0
    assert_eq!(
        validate_parents(&[Some(1), Some(0)]),
        Err(Error::ParentOrder { joint: 0, parent: 1 })
    );
    // 1 → 2 → 3 → 1 below a root: the back edge 1 → 3 is the first one found.
    assert_eq!(
        validate_parents(&[None, Some(3), Some(1), Some(2)]),
        Err(Error::ParentOrder { joint: 1, parent: 3 })
    );
}

#[test]
fn out_of_range_parent() {
    assert_eq!(
        validate_parents(&[None, Some(0), Some(3)]),
        Err(Error::ParentOutOfRange { joint: 2, parent: 3, joint_count: 3 })
    );
    assert_eq!(
        validate_parents(&[Some(u16::MAX)]),
        Err(Error::ParentOutOfRange { joint: 0, parent: 65535, joint_count: 1 })
    );
}

#[test]
fn too_many_joints() {
    let parents = vec![None; MAX_JOINTS + 1];
    let err = Err(Error::TooManyJoints { count: MAX_JOINTS + 1, max: MAX_JOINTS });
    assert_eq!(validate_parents(&parents), err);
    let binds = vec![Affine3A::IDENTITY; MAX_JOINTS + 1];
    assert_eq!(Skeleton::new(&parents, &binds).map(|_| ()), err);
    let pivots = vec![Vec3A::ZERO; MAX_JOINTS + 1];
    assert_eq!(ArticulatedBody::new(&parents, &pivots).map(|_| ()), err);

    // Exactly MAX_JOINTS is fine, even as one deep chain (u16 parents reach every joint).
    assert_eq!(MAX_JOINTS, usize::from(u16::MAX) + 1);
    let chain: Vec<Option<u16>> =
        (0..MAX_JOINTS).map(|i| i.checked_sub(1).map(|p| p as u16)).collect();
    assert_eq!(validate_parents(&chain), Ok(()));
    let skeleton = Skeleton::new(&chain, &binds[..MAX_JOINTS]).unwrap();
    let mut world = vec![Affine3A::IDENTITY; MAX_JOINTS];
    let mut palette = vec![JointMatrix::IDENTITY; MAX_JOINTS];
    let step = Affine3A::from_translation(Vec3::new(0.0, 1.0, 0.0));
    let locals = vec![step; MAX_JOINTS];
    skeleton.compute_palette(&locals, Affine3A::IDENTITY, &mut world, &mut palette).unwrap();
    assert_eq!(world[MAX_JOINTS - 1].translation, Vec3A::new(0.0, 65536.0, 0.0));
}

#[test]
fn constructors_report_parent_errors_before_lengths() {
    let parents = [None, Some(1)];
    let short = [Affine3A::IDENTITY];
    let err = Err(Error::ParentOrder { joint: 1, parent: 1 });
    assert_eq!(Skeleton::new(&parents, &short).map(|_| ()), err);
    assert_eq!(ArticulatedBody::new(&parents, &[Vec3A::ZERO]).map(|_| ()), err);
    #[cfg(feature = "alloc")]
    {
        assert_eq!(
            OwnedSkeleton::from_inverse_binds(parents.to_vec(), short.to_vec()).map(|_| ()),
            err
        );
        assert_eq!(OwnedSkeleton::from_bind_matrices(parents.to_vec(), &short).map(|_| ()), err);
    }
}

// ---------------------------------------------------------------------------------------
// Length mismatches (nothing written)
// ---------------------------------------------------------------------------------------

#[test]
fn skeleton_inverse_bind_count_mismatch() {
    let parents = [None, Some(0), Some(1)];
    let binds = [Affine3A::IDENTITY; 2];
    assert_eq!(
        Skeleton::new(&parents, &binds).map(|_| ()),
        Err(Error::LengthMismatch { stream: Stream::InverseBinds, expected: 3, found: 2 })
    );
    let binds = [Affine3A::IDENTITY; 4];
    assert_eq!(
        Skeleton::new(&parents, &binds).map(|_| ()),
        Err(Error::LengthMismatch { stream: Stream::InverseBinds, expected: 3, found: 4 })
    );
}

#[test]
fn articulated_pivot_count_mismatch() {
    let parents = [None, Some(0), Some(1)];
    assert_eq!(
        ArticulatedBody::new(&parents, &[Vec3A::ZERO; 4]).map(|_| ()),
        Err(Error::LengthMismatch { stream: Stream::Pivots, expected: 3, found: 4 })
    );
}

#[test]
fn compute_palette_length_mismatches_write_nothing() {
    let parents = [None, Some(0), Some(0)];
    let binds = [Affine3A::from_translation(Vec3::X); 3];
    let skeleton = Skeleton::new(&parents, &binds).unwrap();
    let locals = [Affine3A::from_rotation_z(0.3); 3];
    let root = Affine3A::IDENTITY;
    let mismatch = |stream, found| Err(Error::LengthMismatch { stream, expected: 3, found });

    // (locals, world, palette) lengths and the error each must give.
    let cases = [
        (2, 3, 3, mismatch(Stream::LocalTransforms, 2)),
        (4, 3, 3, mismatch(Stream::LocalTransforms, 4)),
        (3, 2, 3, mismatch(Stream::WorldTransforms, 2)),
        (3, 4, 3, mismatch(Stream::WorldTransforms, 4)),
        (3, 3, 2, mismatch(Stream::Palette, 2)),
        (3, 3, 4, mismatch(Stream::Palette, 4)),
        (0, 0, 0, mismatch(Stream::LocalTransforms, 0)),
    ];
    for (nl, nw, np, want) in cases {
        let locals = vec![locals[0]; nl];
        let mut world = vec![sentinel_affine(); nw];
        let mut palette = vec![sentinel_matrix(); np];
        assert_eq!(skeleton.compute_palette(&locals, root, &mut world, &mut palette), want);
        assert!(world.iter().all(|w| *w == sentinel_affine()), "world written");
        assert!(palette.iter().all(|k| *k == sentinel_matrix()), "palette written");
    }
    let mut world = [sentinel_affine(); 3];
    let mut palette = [sentinel_matrix(); 3];
    assert_eq!(skeleton.compute_palette(&locals, root, &mut world, &mut palette), Ok(()));
    assert!(world.iter().all(|w| *w != sentinel_affine()));
}

#[test]
fn articulated_length_mismatches_write_nothing() {
    let parents = [None, Some(0), Some(1)];
    let pivots = [Vec3A::ZERO, Vec3A::X, Vec3A::Y];
    let body = ArticulatedBody::new(&parents, &pivots).unwrap();
    let root = Affine3A::IDENTITY;
    let mismatch = |stream, found| Err(Error::LengthMismatch { stream, expected: 3, found });

    let cases = [
        (2, 3, 3, mismatch(Stream::Rotations, 2)),
        (4, 3, 3, mismatch(Stream::Rotations, 4)),
        (3, 2, 3, mismatch(Stream::WorldTransforms, 2)),
        (3, 3, 4, mismatch(Stream::Palette, 4)),
    ];
    for (nr, nw, np, want) in cases {
        let rotations = vec![Vec3A::new(0.1, 0.2, 0.3); nr];
        let mut world = vec![sentinel_affine(); nw];
        let mut palette = vec![sentinel_matrix(); np];
        assert_eq!(body.compute_palette(&rotations, root, &mut world, &mut palette), want);
        assert!(world.iter().all(|w| *w == sentinel_affine()));
        assert!(palette.iter().all(|k| *k == sentinel_matrix()));
    }

    for n in [2, 4] {
        let mut out = vec![sentinel_affine(); n];
        assert_eq!(body.bind_pose_inverse_binds(&mut out), mismatch(Stream::InverseBinds, n));
        assert!(out.iter().all(|w| *w == sentinel_affine()));
    }

    let rot3 = [Vec3A::new(0.1, 0.2, 0.3); 3];
    for (nr, no, want) in [
        (2, 3, mismatch(Stream::Rotations, 2)),
        (3, 2, mismatch(Stream::LocalTransforms, 2)),
        (3, 4, mismatch(Stream::LocalTransforms, 4)),
    ] {
        let mut out = vec![sentinel_affine(); no];
        assert_eq!(body.local_transforms(&vec![rot3[0]; nr], &mut out), want);
        assert!(out.iter().all(|w| *w == sentinel_affine()));
    }
}

// ---------------------------------------------------------------------------------------
// Inverse binds
// ---------------------------------------------------------------------------------------

#[test]
fn invert_bind_matrices_length_mismatch_writes_nothing() {
    let binds = [Affine3A::from_translation(Vec3::X); 3];
    for n in [0, 2, 4] {
        let mut out = vec![sentinel_affine(); n];
        assert_eq!(
            invert_bind_matrices(&binds, &mut out),
            Err(Error::LengthMismatch { stream: Stream::InverseBinds, expected: 3, found: n })
        );
        assert!(out.iter().all(|w| *w == sentinel_affine()));
    }
}

#[test]
fn singular_binds_are_rejected_and_nothing_written() {
    let good = Affine3A::from_scale_rotation_translation(
        Vec3::new(2.0, 0.5, 1.0),
        Quat::from_rotation_y(0.7),
        Vec3::new(1.0, -2.0, 3.0),
    );
    let rank2 = Affine3A {
        matrix3: Mat3A::from_cols(Vec3A::X, Vec3A::Y, Vec3A::new(1.0, 1.0, 0.0)),
        translation: Vec3A::ONE,
    };
    let zero_scale = Affine3A::from_scale(Vec3::new(1.0, 0.0, 1.0));
    let nan = Affine3A::from_scale(Vec3::new(1.0, f32::NAN, 1.0));
    let inf = Affine3A::from_scale(Vec3::new(1.0, f32::INFINITY, 1.0));
    // det = 1e-60 underflows to 0.
    let tiny = Affine3A::from_scale(Vec3::splat(1e-20));
    // det = 1e-39 is subnormal but non-zero; the inverse's 1e39 overflows.
    let subnormal = Affine3A::from_scale(Vec3::new(1e-39, 1.0, 1.0));
    let huge = Affine3A::from_scale(Vec3::splat(1e20)); // det overflows to inf
    let inf_translation = Affine3A::from_translation(Vec3::new(0.0, f32::INFINITY, 0.0));
    let nan_translation = Affine3A::from_translation(Vec3::new(f32::NAN, 0.0, 0.0));
    let singular = [
        Affine3A::ZERO,
        rank2,
        zero_scale,
        nan,
        inf,
        tiny,
        subnormal,
        huge,
        inf_translation,
        nan_translation,
    ];
    for (case, s) in singular.iter().enumerate() {
        // The singular matrix last, so a write-as-you-go implementation would be caught.
        for at in [0, 2] {
            let mut binds = [good; 3];
            binds[at] = *s;
            let mut out = [sentinel_affine(); 3];
            assert_eq!(
                invert_bind_matrices(&binds, &mut out),
                Err(Error::SingularBind { joint: at }),
                "case {case}"
            );
            assert!(out.iter().all(|w| *w == sentinel_affine()), "case {case}");
            #[cfg(feature = "alloc")]
            assert_eq!(
                OwnedSkeleton::from_bind_matrices(vec![None, Some(0), Some(1)], &binds),
                Err(Error::SingularBind { joint: at })
            );
        }
    }
    // The first singular joint is the one reported.
    let mut out = [sentinel_affine(); 3];
    assert_eq!(
        invert_bind_matrices(&[good, rank2, Affine3A::ZERO], &mut out),
        Err(Error::SingularBind { joint: 1 })
    );
}

#[test]
fn invert_bind_matrices_inverts() {
    let binds = [
        Affine3A::IDENTITY,
        Affine3A::from_translation(Vec3::new(0.0, 1.0, 0.0)),
        Affine3A::from_scale_rotation_translation(
            Vec3::new(2.0, 0.5, 1.5),
            Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0),
            Vec3::new(-3.0, 4.0, 0.5),
        ),
    ];
    let mut out = [sentinel_affine(); 3];
    invert_bind_matrices(&binds, &mut out).unwrap();
    for (b, inv) in binds.iter().zip(&out) {
        assert_eq!(*inv, b.inverse());
        assert!((*b * *inv).abs_diff_eq(Affine3A::IDENTITY, 1e-5));
    }
    invert_bind_matrices(&[], &mut []).unwrap();
}

#[cfg(feature = "alloc")]
#[test]
fn owned_skeleton_errors() {
    assert_eq!(
        OwnedSkeleton::from_inverse_binds(vec![None, Some(0)], vec![Affine3A::IDENTITY]),
        Err(Error::LengthMismatch { stream: Stream::InverseBinds, expected: 2, found: 1 })
    );
    assert_eq!(
        OwnedSkeleton::from_bind_matrices(vec![None, Some(0)], &[Affine3A::IDENTITY; 3]),
        Err(Error::LengthMismatch { stream: Stream::InverseBinds, expected: 2, found: 3 })
    );
    assert_eq!(
        OwnedSkeleton::from_bind_matrices(vec![None, Some(5)], &[Affine3A::IDENTITY; 2]),
        Err(Error::ParentOutOfRange { joint: 1, parent: 5, joint_count: 2 })
    );
    assert_eq!(
        OwnedSkeleton::from_inverse_binds(vec![Some(0)], vec![Affine3A::IDENTITY]),
        Err(Error::ParentOrder { joint: 0, parent: 0 })
    );
}

#[test]
fn accessors() {
    let parents = [None, Some(0)];
    let binds = [Affine3A::IDENTITY, Affine3A::from_translation(-Vec3::X)];
    let s = Skeleton::new(&parents, &binds).unwrap();
    assert_eq!(s.joint_count(), 2);
    assert_eq!(s.parents(), &parents);
    assert_eq!(s.inverse_binds(), &binds);
    let pivots = [Vec3A::ZERO, Vec3A::X];
    let b = ArticulatedBody::new(&parents, &pivots).unwrap();
    assert_eq!(b.joint_count(), 2);
    assert_eq!(b.parents(), &parents);
    assert_eq!(b.pivots(), &pivots);
    let empty = Skeleton::new(&[], &[]).unwrap();
    assert_eq!(empty.joint_count(), 0);
    let locals: [Affine3A; 0] = [];
    empty.compute_palette(&locals, Affine3A::IDENTITY, &mut [], &mut []).unwrap();
}

// ---------------------------------------------------------------------------------------
// Local transform types
// ---------------------------------------------------------------------------------------

#[test]
fn trs_identity_default_and_conversion() {
    assert_eq!(Trs::default(), Trs::IDENTITY);
    assert_eq!(Trs::IDENTITY.to_affine(), Affine3A::IDENTITY);
    let t = Trs {
        translation: Vec3::new(1.0, 2.0, 3.0),
        rotation: Quat::from_rotation_x(0.4),
        scale: Vec3::new(2.0, 1.0, 0.5),
    };
    let want = Affine3A::from_translation(t.translation)
        * Affine3A::from_quat(t.rotation)
        * Affine3A::from_scale(t.scale);
    assert!(t.to_affine().abs_diff_eq(want, 1e-6));
    assert_eq!(Affine3A::from(t), t.to_affine());
    assert_eq!(LocalTransform::to_affine(&t), t.to_affine());
    let m = Mat4::from(want);
    assert_eq!(LocalTransform::to_affine(&m), Affine3A::from_mat4(m));
    assert_eq!(LocalTransform::to_affine(&want), want);
}

#[test]
fn mat4_local_ignores_bottom_row() {
    let a = Affine3A::from_rotation_translation(Quat::from_rotation_z(1.0), Vec3::ONE);
    let mut m = Mat4::from(a);
    m.x_axis.w = 0.25;
    m.w_axis.w = 3.0;
    assert_eq!(LocalTransform::to_affine(&m), a);
}

// ---------------------------------------------------------------------------------------
// Palette semantics
// ---------------------------------------------------------------------------------------

#[test]
fn identity_locals_with_identity_binds_give_exact_identity() {
    let parents = [None, Some(0), Some(1), None, Some(3)];
    let binds = [Affine3A::IDENTITY; 5];
    let s = Skeleton::new(&parents, &binds).unwrap();
    let mut world = [sentinel_affine(); 5];
    let mut palette = [sentinel_matrix(); 5];
    s.compute_palette(&[Trs::IDENTITY; 5], Affine3A::IDENTITY, &mut world, &mut palette).unwrap();
    assert_eq!(world, [Affine3A::IDENTITY; 5]);
    assert_eq!(palette, [JointMatrix::IDENTITY; 5]);
}

#[test]
fn non_finite_input_propagates_without_error() {
    // 0 → 1 → 2, and 0 → 3: a NaN local at joint 1 reaches 1 and 2, not 0 or 3.
    let parents = [None, Some(0), Some(1), Some(0)];
    let binds = [Affine3A::IDENTITY; 4];
    let s = Skeleton::new(&parents, &binds).unwrap();
    let mut locals = [Affine3A::from_translation(Vec3::X); 4];
    locals[1].translation.y = f32::NAN;
    let mut world = [Affine3A::IDENTITY; 4];
    let mut palette = [JointMatrix::IDENTITY; 4];
    assert_eq!(s.compute_palette(&locals, Affine3A::IDENTITY, &mut world, &mut palette), Ok(()));
    let finite = |k: &JointMatrix| k.to_array().iter().all(|x| x.is_finite());
    assert!(finite(&palette[0]) && finite(&palette[3]));
    assert!(!finite(&palette[1]) && !finite(&palette[2]));
    assert!(!world[2].is_finite());

    let pivots = [Vec3A::ZERO; 4];
    let body = ArticulatedBody::new(&parents, &pivots).unwrap();
    let rotations = [Vec3A::ZERO, Vec3A::splat(f32::INFINITY), Vec3A::ZERO, Vec3A::ZERO];
    assert_eq!(
        body.compute_palette(&rotations, Affine3A::IDENTITY, &mut world, &mut palette),
        Ok(())
    );
    assert!(finite(&palette[0]) && finite(&palette[3]));
    assert!(!finite(&palette[1]) && !finite(&palette[2]));
}

#[test]
fn root_transform_moves_every_tree() {
    let parents = [None, Some(0), None];
    let binds = [Affine3A::IDENTITY; 3];
    let s = Skeleton::new(&parents, &binds).unwrap();
    let root = Affine3A::from_translation(Vec3::new(10.0, 0.0, 0.0));
    let locals = [Affine3A::from_translation(Vec3::Y); 3];
    let mut world = [Affine3A::IDENTITY; 3];
    let mut palette = [JointMatrix::IDENTITY; 3];
    s.compute_palette(&locals, root, &mut world, &mut palette).unwrap();
    assert_eq!(world[0].translation, Vec3A::new(10.0, 1.0, 0.0));
    assert_eq!(world[1].translation, Vec3A::new(10.0, 2.0, 0.0));
    assert_eq!(world[2].translation, Vec3A::new(10.0, 1.0, 0.0));
}

#[test]
fn two_link_arm_both_routes() {
    // Shoulder at the origin, elbow at (1,0,0); both turn a quarter turn about z. The
    // wrist, at (2,0,0) at rest, goes to (−1,1,0).
    let q = core::f32::consts::FRAC_PI_2;
    let parents = [None, Some(0)];
    let pivots = [Vec3A::ZERO, Vec3A::X];
    let rotations = [Vec3A::Z * q, Vec3A::Z * q];
    let body = ArticulatedBody::new(&parents, &pivots).unwrap();
    let mut world = [Affine3A::IDENTITY; 2];
    let mut palette = [JointMatrix::IDENTITY; 2];
    body.compute_palette(&rotations, Affine3A::IDENTITY, &mut world, &mut palette).unwrap();
    let wrist = palette[1].transform_point(Vec3A::new(2.0, 0.0, 0.0));
    assert!((wrist - Vec3A::new(-1.0, 1.0, 0.0)).abs().max_element() < 1e-6);
    assert_eq!(Affine3A::from(palette[1]), world[1]);
    // The posed elbow pivot.
    assert!((world[1].transform_point3a(Vec3A::X) - Vec3A::Y).abs().max_element() < 1e-6);

    let mut inverse_binds = [Affine3A::IDENTITY; 2];
    body.bind_pose_inverse_binds(&mut inverse_binds).unwrap();
    assert_eq!(inverse_binds[1], Affine3A::from_translation(-Vec3::X));
    let mut locals = [Affine3A::IDENTITY; 2];
    body.local_transforms(&rotations, &mut locals).unwrap();
    assert_eq!(locals[1].translation, Vec3A::X);
    let s = Skeleton::new(&parents, &inverse_binds).unwrap();
    let mut palette2 = [JointMatrix::IDENTITY; 2];
    s.compute_palette(&locals, Affine3A::IDENTITY, &mut world, &mut palette2).unwrap();
    let wrist2 = palette2[1].transform_point(Vec3A::new(2.0, 0.0, 0.0));
    assert!((wrist2 - wrist).abs().max_element() < 1e-6);
}

// ---------------------------------------------------------------------------------------
// Properties
// ---------------------------------------------------------------------------------------

/// Tolerance of the f32 palette against the f64 reference, per entry:
/// `|K − K_ref| ≤ 8·ε·(depth + 3)·(1 + max|K_ref|)`, where depth is the joint's
/// number of ancestors (depth + 3 products: root, the chain, the inverse bind; each
/// f32 `T·R·S` adds a few ε as well). Local scales are within [0.8, 1.25], translations
/// within ±2, so no partial product is far larger than the result's own scale.
fn reference_tolerance(depth: usize, mag: f64) -> f64 {
    8.0 * EPS * (depth as f64 + 3.0) * (1.0 + mag)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// `compute_palette` against a naive recursive f64 reference (each joint's world
    /// transform recomputed by walking up its parent chain).
    #[test]
    fn palette_matches_recursive_f64_reference(
        (parents, items) in forest_with(24, (trs(), trs())),
        root in trs(),
    ) {
        let n = parents.len();
        let locals: Vec<Trs> = items.iter().map(|x| x.0).collect();
        let inverse_binds: Vec<Affine3A> = items.iter().map(|x| x.1.to_affine()).collect();
        let s = Skeleton::new(&parents, &inverse_binds).unwrap();
        let mut world = vec![sentinel_affine(); n];
        let mut palette = vec![sentinel_matrix(); n];
        s.compute_palette(&locals, root.to_affine(), &mut world, &mut palette).unwrap();

        let locals64: Vec<DMat4> = locals.iter().map(|t| DMat4::from(trs_f64(t))).collect();
        let root64 = DMat4::from(trs_f64(&root));
        let depth = depths(&parents);
        for i in 0..n {
            let c = DAffine3::from_mat4(reference_world(&parents, &locals64, root64, i));
            let k = c * widen(&inverse_binds[i]);
            let (err, mag) = err_and_mag(&palette[i], &k);
            let tol = reference_tolerance(depth[i], mag);
            prop_assert!(err <= tol, "joint {} (depth {}): K error {:e} > {:e}", i, depth[i], err, tol);
            let (err, mag) = err_and_mag(&JointMatrix::from(world[i]), &c);
            let tol = reference_tolerance(depth[i], mag);
            prop_assert!(err <= tol, "joint {}: world error {:e} > {:e}", i, err, tol);
        }
    }

    /// With inverse binds the inverses of the bind-pose world transforms, posing the
    /// skeleton in its bind pose (the same locals and root) gives K = I within
    /// `8·ε·(depth + 3)·(1 + max|C|)·(1 + max|C⁻¹|)` per entry.
    #[test]
    fn bind_pose_gives_identity_palette(
        (parents, locals) in forest_with(24, trs()),
        root in trs(),
    ) {
        let n = parents.len();
        let root = root.to_affine();
        let identity_binds = vec![Affine3A::IDENTITY; n];
        let mut bind_world = vec![Affine3A::IDENTITY; n];
        let mut palette = vec![sentinel_matrix(); n];
        Skeleton::new(&parents, &identity_binds)
            .unwrap()
            .compute_palette(&locals, root, &mut bind_world, &mut palette)
            .unwrap();
        let mut inverse_binds = vec![sentinel_affine(); n];
        invert_bind_matrices(&bind_world, &mut inverse_binds).unwrap();

        let s = Skeleton::new(&parents, &inverse_binds).unwrap();
        let mut world = vec![sentinel_affine(); n];
        s.compute_palette(&locals, root, &mut world, &mut palette).unwrap();
        prop_assert_eq!(&world, &bind_world);
        let depth = depths(&parents);
        let max_abs = |a: &Affine3A| a.to_cols_array().iter().fold(0.0f64, |m, x| m.max(f64::from(x.abs())));
        for i in 0..n {
            let (err, _) = err_and_mag(&palette[i], &DAffine3::IDENTITY);
            let tol = 8.0 * EPS * (depth[i] as f64 + 3.0)
                * (1.0 + max_abs(&world[i])) * (1.0 + max_abs(&inverse_binds[i]));
            prop_assert!(err <= tol, "joint {}: |K − I| = {:e} > {:e}", i, err, tol);
        }
    }

    /// The articulated route and the equivalent bind-matrix skeleton give the same
    /// palette, within `8·ε·(depth + 3)·(1 + 5 + 3)` per entry, 5 and 3 bounding the
    /// pivot and root-translation components (the bind route adds and removes the pivot
    /// translations, which costs ε·|P| each).
    /// The bind route's world transforms are `Aᵢ·T(Pᵢ)`.
    #[test]
    fn articulated_route_equals_bind_matrix_route(
        (parents, joints) in forest_with(24, (vec3a(3.5), vec3a(5.0))),
        root in (quat(), vec3(3.0)),
    ) {
        let n = parents.len();
        let rotations: Vec<Vec3A> = joints.iter().map(|j| j.0).collect();
        let pivots: Vec<Vec3A> = joints.iter().map(|j| j.1).collect();
        let root = Affine3A::from_rotation_translation(root.0, root.1);
        let body = ArticulatedBody::new(&parents, &pivots).unwrap();
        let mut a_world = vec![sentinel_affine(); n];
        let mut a_palette = vec![sentinel_matrix(); n];
        body.compute_palette(&rotations, root, &mut a_world, &mut a_palette).unwrap();

        let mut inverse_binds = vec![sentinel_affine(); n];
        body.bind_pose_inverse_binds(&mut inverse_binds).unwrap();
        let mut locals = vec![sentinel_affine(); n];
        body.local_transforms(&rotations, &mut locals).unwrap();
        let s = Skeleton::new(&parents, &inverse_binds).unwrap();
        let mut b_world = vec![sentinel_affine(); n];
        let mut b_palette = vec![sentinel_matrix(); n];
        s.compute_palette(&locals, root, &mut b_world, &mut b_palette).unwrap();

        let depth = depths(&parents);
        let scale = 1.0 + 5.0 + 3.0;
        for i in 0..n {
            prop_assert_eq!(Affine3A::from(a_palette[i]), a_world[i]);
            let tol = 8.0 * EPS * (depth[i] as f64 + 3.0) * scale;
            let (err, _) = err_and_mag(&b_palette[i], &widen(&a_world[i]));
            prop_assert!(err <= tol, "joint {} (depth {}): {:e} > {:e}", i, depth[i], err, tol);
            let c = a_world[i] * Affine3A::from_translation(pivots[i].into());
            let (err, _) = err_and_mag(&JointMatrix::from(b_world[i]), &widen(&c));
            prop_assert!(err <= tol, "joint {}: world {:e} > {:e}", i, err, tol);
        }
    }

    /// `Trs`, `Mat4` and `Affine3A` locals describing the same transforms give
    /// bit-identical palettes and world transforms.
    #[test]
    fn trs_mat4_affine_locals_agree(
        (parents, items) in forest_with(16, (trs(), trs())),
        root in trs(),
    ) {
        let n = parents.len();
        let trs: Vec<Trs> = items.iter().map(|x| x.0).collect();
        let affine: Vec<Affine3A> = trs.iter().map(|t| Affine3A::from(*t)).collect();
        let mat4: Vec<Mat4> = affine.iter().map(|a| Mat4::from(*a)).collect();
        let inverse_binds: Vec<Affine3A> = items.iter().map(|x| x.1.to_affine()).collect();
        let s = Skeleton::new(&parents, &inverse_binds).unwrap();
        let root = root.to_affine();
        let run = |f: &dyn Fn(&mut [Affine3A], &mut [JointMatrix])| {
            let mut world = vec![sentinel_affine(); n];
            let mut palette = vec![sentinel_matrix(); n];
            f(&mut world, &mut palette);
            (world, palette)
        };
        let from_trs = run(&|w, p| s.compute_palette(&trs, root, w, p).unwrap());
        let from_affine = run(&|w, p| s.compute_palette(&affine, root, w, p).unwrap());
        let from_mat4 = run(&|w, p| s.compute_palette(&mat4, root, w, p).unwrap());
        prop_assert_eq!(&from_trs, &from_affine);
        prop_assert_eq!(&from_trs, &from_mat4);
    }
}

#[cfg(feature = "alloc")]
proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// `from_bind_matrices` is `from_inverse_binds` of the inverted matrices, exactly,
    /// and so gives the same palette.
    #[test]
    fn from_bind_matrices_equals_from_inverse_binds(
        (parents, items) in forest_with(24, (trs(), trs())),
    ) {
        let n = parents.len();
        let binds: Vec<Affine3A> = items.iter().map(|x| x.1.to_affine()).collect();
        let locals: Vec<Trs> = items.iter().map(|x| x.0).collect();
        let inverses: Vec<Affine3A> = binds.iter().map(|b| b.inverse()).collect();
        let a = OwnedSkeleton::from_bind_matrices(parents.clone(), &binds).unwrap();
        let b = OwnedSkeleton::from_inverse_binds(parents.clone(), inverses.clone()).unwrap();
        prop_assert_eq!(&a, &b);
        prop_assert_eq!(a.as_skeleton().inverse_binds(), &inverses[..]);
        prop_assert_eq!(a.as_skeleton().parents(), &parents[..]);
        let mut pa = vec![sentinel_matrix(); n];
        let mut pb = vec![sentinel_matrix(); n];
        let mut world = vec![sentinel_affine(); n];
        a.as_skeleton().compute_palette(&locals, Affine3A::IDENTITY, &mut world, &mut pa).unwrap();
        b.as_skeleton().compute_palette(&locals, Affine3A::IDENTITY, &mut world, &mut pb).unwrap();
        prop_assert_eq!(pa, pb);
    }
}
