//! Skeletons and the math behind them, from untrusted data: arbitrary parent arrays
//! (roots, chains, cycles, self- and forward references, out-of-range parents, up to
//! 70,000 joints), arbitrary transforms (raw floats: NaN, ±inf, singular), pivots and
//! axis-angles, through `validate_parents`, `Skeleton::new`, `OwnedSkeleton`,
//! `invert_bind_matrices`, `Skeleton::compute_palette` (with `Affine3A`, `Trs` and
//! `Mat4` locals), `ArticulatedBody` and `skinning::math`.
//!
//! Checked on every input:
//! * nothing panics;
//! * every fallible call returns exactly the documented first error (validation in
//!   joint order, lengths in the documented order), and then its outputs, prefilled
//!   with a sentinel, are untouched;
//! * on success every output element is written with what the documented formula
//!   gives (`Cᵢ = C_parent·Lᵢ`, `Kᵢ = Cᵢ·Bᵢ⁻¹`, `Aᵢ = A_parent·A(ωᵢ, Pᵢ)`, `Bᵢ⁻¹ =
//!   Bᵢ.inverse()`, …), bit for bit (any NaN equals any NaN); the owned skeleton
//!   agrees with the borrowed one; `Mat4` locals ignore their bottom row; on a plain
//!   chain the body's last transform is `math::articulated_chain`;
//! * for small, bounded inputs the articulated body and its equivalent bind-matrix
//!   skeleton give the same palette up to rounding;
//! * `math`: `axis_angle` gives exactly the identity for ω = ±0, a finite rotation
//!   (orthogonal, det 1, fixing ω's axis, the right angle) for every finite ω, exactly
//!   the transpose for −ω, and a non-finite matrix for non-finite ω;
//!   `rotation_about_point` fixes its pivot; the rotated-axis, conjugation and
//!   intrinsic/extrinsic chain identities hold up to rounding; the 4×4 conversions
//!   round-trip exactly and reject every non-affine bottom row.
//!
//! # Input encoding (little-endian; reads past the end give zeros)
//! ```text
//! u8   mode: bit 0 = big skeleton
//! n    joints: u24 % 70,001 when big, else u8 % 33
//! u8   m = byte % 17 parent codes, each u8 tag + u16 value; joint i uses code i % m
//!      (m = 0: a chain). tag % 5: 0 None, 1 Some(value), 2 Some(i − 1), 3 Some(i),
//!      4 Some((i − 1) / 2), indices wrapped to u16
//! u8   which = byte % 13 length to get wrong (0 none, see `Perturb`), u8 sign
//! u8   count % 9 local transforms (transform encoding below), cycled over the joints
//! u8   count % 9 bind matrices, cycled (used as inverse binds and as binds)
//!      1 root transform
//! u8   count % 9 Trs locals: u8 raw flag + translation 3, rotation 4, scale 3 floats
//! u8   count % 9 Mat4 bottom rows: u8 raw flag + 4 floats (the Mat4 locals are the
//!      affine locals with these bottom rows)
//! u8   count % 9 rotation vectors ω, u8 count % 9 pivots P (vector encoding below)
//! transform: u8 kind % 4: 0 identity; 1 12 small floats (columns); 2 12 raw floats;
//!      3 rotation_about_point(small ω, small P) (rigid)
//! vector:    u8 kind % 3: 0 three small floats; 1 three raw floats; 2 three bytes
//!      indexing `SPECIAL` (0, −0, ±inf, NaN, f32::MAX, subnormals, 2e19, π, …)
//! small:     i16 / 256
//! ```
#![no_main]

use glam::{Affine3A, Mat3A, Mat4, Quat, Vec3, Vec3A, Vec4};
use libfuzzer_sys::fuzz_target;
use skinning::error::{Error, Stream};
use skinning::math;
use skinning::palette::JointMatrix;
use skinning::skeleton::{
    ArticulatedBody, LocalTransform, MAX_JOINTS, OwnedSkeleton, Skeleton, Trs,
    invert_bind_matrices, validate_parents,
};
use skinning_fuzz::{Bytes, assert_result, exact, exact_filled, same_slice};

const EPS: f64 = f32::EPSILON as f64;
const S: f32 = f32::from_bits(0x7f12_3456);
const SENTINEL_MATRIX: JointMatrix = JointMatrix::from_rows([[S; 4]; 3]);

/// Values the "special" vector encoding picks from.
const SPECIAL: [f32; 16] = [
    0.0,
    -0.0,
    f32::INFINITY,
    f32::NEG_INFINITY,
    f32::NAN,
    f32::MAX,
    -f32::MAX,
    f32::MIN_POSITIVE,
    1e-45,
    1e-40,
    2e19,
    1e30,
    core::f32::consts::PI,
    0.125,
    1e7,
    1.0,
];

/// One length made wrong by one element: 1 inverse binds (`Skeleton::new`), 2 pivots
/// (`ArticulatedBody::new`), 3 locals, 4 world, 5 palette (skeleton), 6 rotations,
/// 7 world, 8 palette (body), 9 `invert_bind_matrices` output, 10
/// `bind_pose_inverse_binds` output, 11 `local_transforms` output, 12 binds
/// (`OwnedSkeleton::from_bind_matrices`).
#[derive(Clone, Copy)]
struct Perturb {
    which: u8,
    longer: bool,
}

impl Perturb {
    fn len(self, target: u8, n: usize) -> usize {
        if self.which != target {
            n
        } else if self.longer || n == 0 {
            n + 1
        } else {
            n - 1
        }
    }
}

fn transform(b: &mut Bytes<'_>) -> Affine3A {
    match b.u8() % 4 {
        0 => Affine3A::IDENTITY,
        k @ (1 | 2) => Affine3A::from_cols_array(&core::array::from_fn(|_| b.float(k == 2))),
        _ => {
            let w = Vec3A::new(b.small(), b.small(), b.small());
            let p = Vec3A::new(b.small(), b.small(), b.small());
            math::rotation_about_point(w, p)
        }
    }
}

fn vector(b: &mut Bytes<'_>) -> Vec3A {
    let k = b.u8() % 3;
    let mut c = || match k {
        0 => b.small(),
        1 => b.f32(),
        _ => SPECIAL[usize::from(b.u8()) % SPECIAL.len()],
    };
    Vec3A::new(c(), c(), c())
}

fn list<T>(b: &mut Bytes<'_>, mut item: impl FnMut(&mut Bytes<'_>) -> T) -> Vec<T> {
    let count = b.u8() % 9;
    (0..count).map(|_| item(b)).collect()
}

/// `len` elements cycling through `items` (`default` when there are none), exactly
/// allocated.
fn cycle<T: Copy>(items: &[T], default: T, len: usize) -> Box<[T]> {
    exact((0..len).map(|i| if items.is_empty() { default } else { items[i % items.len()] }))
}

fn sentinel_affine() -> Affine3A {
    Affine3A::from_cols_array(&[S; 12])
}

fn affine_same(a: &Affine3A, b: &Affine3A) -> bool {
    same_slice(&a.to_cols_array(), &b.to_cols_array())
}

fn matrix_same(a: &JointMatrix, b: &JointMatrix) -> bool {
    same_slice(&a.to_array(), &b.to_array())
}

fn affine_untouched(a: &[Affine3A]) -> bool {
    a.iter().all(|a| a.to_cols_array().iter().all(|v| v.to_bits() == S.to_bits()))
}

fn matrix_untouched(a: &[JointMatrix]) -> bool {
    a.iter().all(|m| m.to_array().iter().all(|v| v.to_bits() == S.to_bits()))
}

/// The largest magnitude, infinite if any value is not finite.
fn max_abs(v: &[f32]) -> f64 {
    v.iter()
        .fold(0.0f64, |m, &x| if x.is_finite() { m.max(f64::from(x).abs()) } else { f64::INFINITY })
}

fn len_error(stream: Stream, expected: usize, found: usize) -> Option<Error> {
    (expected != found).then_some(Error::LengthMismatch { stream, expected, found })
}

/// `validate_parents` as documented: too many joints, then per joint in order a parent
/// out of range, then one not before its child.
fn expected_parents(parents: &[Option<u16>]) -> Option<Error> {
    let joint_count = parents.len();
    if joint_count > MAX_JOINTS {
        return Some(Error::TooManyJoints { count: joint_count, max: MAX_JOINTS });
    }
    parents.iter().enumerate().find_map(|(joint, &p)| {
        let parent = usize::from(p?);
        if parent >= joint_count {
            Some(Error::ParentOutOfRange { joint, parent, joint_count })
        } else if parent >= joint {
            Some(Error::ParentOrder { joint, parent })
        } else {
            None
        }
    })
}

/// A bind matrix is singular when its 3×3 determinant is zero or not finite, or its
/// inverse has a non-finite entry (the documented rule).
fn singular(b: &Affine3A) -> bool {
    let det = b.matrix3.determinant();
    det == 0.0 || !det.is_finite() || !b.inverse().is_finite()
}

fn expected_inverse(binds: &[Affine3A], out_len: usize) -> Option<Error> {
    len_error(Stream::InverseBinds, binds.len(), out_len)
        .or_else(|| binds.iter().position(singular).map(|joint| Error::SingularBind { joint }))
}

struct Input {
    parents: Box<[Option<u16>]>,
    perturb: Perturb,
    locals: Vec<Affine3A>,
    binds: Vec<Affine3A>,
    root: Affine3A,
    trs: Vec<Trs>,
    bottoms: Vec<Vec4>,
    rotations: Vec<Vec3A>,
    pivots: Vec<Vec3A>,
}

fn decode(b: &mut Bytes<'_>) -> Input {
    let mode = b.u8();
    let n = if mode & 1 != 0 { (b.u24() % 70_001) as usize } else { usize::from(b.u8() % 33) };
    // The unoptimised build CI fuzzes for 60 s spends up to two minutes on one valid
    // skeleton of tens of thousands of joints (a libFuzzer timeout, not a finding): there,
    // valid sizes above 4,096 are folded below it. Sizes past `MAX_JOINTS`, rejected up
    // front, stay; optimised builds (the long runs) keep the whole range.
    let n = if cfg!(debug_assertions) && n > 4_096 && n <= MAX_JOINTS { n % 4_096 } else { n };
    let codes: Vec<(u8, u16)> = (0..b.u8() % 17).map(|_| (b.u8() % 5, b.u16())).collect();
    let parents = exact((0..n).map(|i| {
        let (tag, value) = if codes.is_empty() { (2, 0) } else { codes[i % codes.len()] };
        match (tag, i) {
            (2, 0) if codes.is_empty() => None,
            (0, _) => None,
            (1, _) => Some(value),
            (2, _) => Some(i.wrapping_sub(1) as u16),
            (3, _) => Some(i as u16),
            _ => Some((i.wrapping_sub(1) / 2) as u16),
        }
    }));
    let perturb = Perturb { which: b.u8() % 13, longer: b.u8() & 1 == 0 };
    let locals = list(b, transform);
    let binds = list(b, transform);
    let root = transform(b);
    let trs = list(b, |b| {
        let raw = b.u8() & 1 != 0;
        let translation = Vec3::new(b.float(raw), b.float(raw), b.float(raw));
        let rotation = Quat::from_xyzw(b.float(raw), b.float(raw), b.float(raw), b.float(raw));
        let scale = Vec3::new(b.float(raw), b.float(raw), b.float(raw));
        Trs { translation, rotation, scale }
    });
    let bottoms = list(b, |b| {
        let raw = b.u8() & 1 != 0;
        Vec4::new(b.float(raw), b.float(raw), b.float(raw), b.float(raw))
    });
    let rotations = list(b, vector);
    let pivots = list(b, vector);
    Input { parents, perturb, locals, binds, root, trs, bottoms, rotations, pivots }
}

/// One frame's model-space transforms and palette.
type Frame = (Box<[Affine3A]>, Box<[JointMatrix]>);

/// `Skeleton::compute_palette` with one kind of local transform, against the formula;
/// returns the palette on success.
fn skeleton_palette<L: LocalTransform>(
    what: &str,
    skeleton: &Skeleton<'_>,
    locals: &[L],
    model: impl Fn(&L) -> Affine3A,
    inp: &Input,
) -> Option<Frame> {
    let n = skeleton.joint_count();
    let mut world = exact_filled(sentinel_affine(), inp.perturb.len(4, n));
    let mut palette = exact_filled(SENTINEL_MATRIX, inp.perturb.len(5, n));
    let r = skeleton.compute_palette(locals, inp.root, &mut world, &mut palette);
    let expected = len_error(Stream::LocalTransforms, n, locals.len())
        .or_else(|| len_error(Stream::WorldTransforms, n, world.len()))
        .or_else(|| len_error(Stream::Palette, n, palette.len()));
    assert_result(what, &r, &expected);
    if r.is_err() {
        assert!(affine_untouched(&world) && matrix_untouched(&palette), "{what}: written on error");
        return None;
    }
    let mut c: Vec<Affine3A> = Vec::with_capacity(n);
    for i in 0..n {
        let base = skeleton.parents()[i].map_or(inp.root, |p| c[usize::from(p)]);
        let ci = base * model(&locals[i]);
        assert!(affine_same(&world[i], &ci), "{what}: world[{i}] {:?} vs {ci:?}", world[i]);
        let k = JointMatrix::from(ci * skeleton.inverse_binds()[i]);
        assert!(matrix_same(&palette[i], &k), "{what}: palette[{i}] {:?} vs {k:?}", palette[i]);
        c.push(ci);
    }
    Some((world, palette))
}

fn check_skeleton(inp: &Input) {
    let parents = &inp.parents[..];
    let n = parents.len();
    let pr = validate_parents(parents);
    let parents_error = expected_parents(parents);
    assert_result("validate_parents", &pr, &parents_error);

    // Bind matrices → inverse binds.
    let binds = cycle(&inp.binds, Affine3A::IDENTITY, n);
    let mut inverse = exact_filled(sentinel_affine(), inp.perturb.len(9, n));
    let r = invert_bind_matrices(&binds, &mut inverse);
    assert_result("invert_bind_matrices", &r, &expected_inverse(&binds, inverse.len()));
    if r.is_ok() {
        for (i, (o, b)) in inverse.iter().zip(&binds[..]).enumerate() {
            assert!(o.is_finite(), "inverse bind {i} not finite: {o:?}");
            assert!(affine_same(o, &b.inverse()), "inverse bind {i}: {o:?}");
        }
    } else {
        assert!(affine_untouched(&inverse), "invert_bind_matrices wrote on error");
    }
    let owned_binds = cycle(&inp.binds, Affine3A::IDENTITY, inp.perturb.len(12, n));
    let owned = OwnedSkeleton::from_bind_matrices(parents.to_vec(), &owned_binds);
    let expected = parents_error
        .or_else(|| len_error(Stream::InverseBinds, n, owned_binds.len()))
        .or_else(|| expected_inverse(&owned_binds, n));
    assert_result("OwnedSkeleton::from_bind_matrices", &owned, &expected);
    if let Ok(o) = &owned {
        let s = o.as_skeleton();
        assert!(s.parents() == parents);
        for (i, (a, b)) in s.inverse_binds().iter().zip(&owned_binds[..]).enumerate() {
            assert!(affine_same(a, &b.inverse()), "owned inverse bind {i}");
        }
    }

    // The borrowed skeleton over the binds used as inverse binds.
    let inverse_binds = cycle(&inp.binds, Affine3A::IDENTITY, inp.perturb.len(1, n));
    let skeleton = Skeleton::new(parents, &inverse_binds);
    let expected =
        parents_error.or_else(|| len_error(Stream::InverseBinds, n, inverse_binds.len()));
    assert_result("Skeleton::new", &skeleton, &expected);
    let owned = OwnedSkeleton::from_inverse_binds(parents.to_vec(), inverse_binds.to_vec());
    assert_result("OwnedSkeleton::from_inverse_binds", &owned, &expected);
    let (Ok(skeleton), Ok(owned)) = (skeleton, owned) else { return };
    assert_eq!(skeleton.joint_count(), n);

    let locals = cycle(&inp.locals, Affine3A::IDENTITY, inp.perturb.len(3, n));
    let affine = skeleton_palette("Affine3A locals", &skeleton, &locals, |l| *l, inp);
    let owned_out = skeleton_palette("owned skeleton", &owned.as_skeleton(), &locals, |l| *l, inp);
    if let (Some((w1, p1)), Some((w2, p2))) = (&affine, &owned_out) {
        assert!(w1.iter().zip(&w2[..]).all(|(a, b)| affine_same(a, b)));
        assert!(p1.iter().zip(&p2[..]).all(|(a, b)| matrix_same(a, b)));
    }
    let trs = cycle(&inp.trs, Trs::IDENTITY, inp.perturb.len(3, n));
    let model =
        |t: &Trs| Affine3A::from_scale_rotation_translation(t.scale, t.rotation, t.translation);
    skeleton_palette("Trs locals", &skeleton, &trs, model, inp);
    // Mat4 locals: the affine locals' top rows, any bottom row; it must not matter.
    let mat4s = exact(locals.iter().enumerate().map(|(i, l)| {
        let mut m = Mat4::from(*l);
        if !inp.bottoms.is_empty() {
            let r = inp.bottoms[i % inp.bottoms.len()];
            (m.x_axis.w, m.y_axis.w, m.z_axis.w, m.w_axis.w) = (r.x, r.y, r.z, r.w);
        }
        m
    }));
    let from_mat4 =
        skeleton_palette("Mat4 locals", &skeleton, &mat4s, |m| Affine3A::from_mat4(*m), inp);
    if let (Some((w1, p1)), Some((w2, p2))) = (&affine, &from_mat4) {
        assert!(w1.iter().zip(&w2[..]).all(|(a, b)| affine_same(a, b)), "Mat4 bottom row was used");
        assert!(p1.iter().zip(&p2[..]).all(|(a, b)| matrix_same(a, b)), "Mat4 bottom row was used");
    }
}

fn check_body(inp: &Input) {
    let parents = &inp.parents[..];
    let n = parents.len();
    let pivots = cycle(&inp.pivots, Vec3A::ZERO, inp.perturb.len(2, n));
    let body = ArticulatedBody::new(parents, &pivots);
    let expected = expected_parents(parents).or_else(|| len_error(Stream::Pivots, n, pivots.len()));
    assert_result("ArticulatedBody::new", &body, &expected);
    let Ok(body) = body else { return };
    assert_eq!(body.joint_count(), n);

    let rotations = cycle(&inp.rotations, Vec3A::ZERO, inp.perturb.len(6, n));
    let mut world = exact_filled(sentinel_affine(), inp.perturb.len(7, n));
    let mut palette = exact_filled(SENTINEL_MATRIX, inp.perturb.len(8, n));
    let r = body.compute_palette(&rotations, inp.root, &mut world, &mut palette);
    let expected = len_error(Stream::Rotations, n, rotations.len())
        .or_else(|| len_error(Stream::WorldTransforms, n, world.len()))
        .or_else(|| len_error(Stream::Palette, n, palette.len()));
    assert_result("ArticulatedBody::compute_palette", &r, &expected);
    let body_ok = r.is_ok();
    if body_ok {
        for i in 0..n {
            let base = parents[i].map_or(inp.root, |p| world[usize::from(p)]);
            let a = base * math::rotation_about_point(rotations[i], pivots[i]);
            assert!(affine_same(&world[i], &a), "body world[{i}]: {:?} vs {a:?}", world[i]);
            assert!(matrix_same(&palette[i], &JointMatrix::from(a)), "body palette[{i}]");
        }
        // A plain chain from an identity root is math::articulated_chain.
        let chain =
            parents.iter().enumerate().all(|(i, &p)| p == i.checked_sub(1).map(|q| q as u16));
        if n > 0 && chain && affine_same(&inp.root, &Affine3A::IDENTITY) {
            let a = math::articulated_chain(&rotations, &pivots);
            assert!(
                affine_same(&a, &world[n - 1]),
                "articulated_chain {a:?} vs {:?}",
                world[n - 1]
            );
        }
    } else {
        assert!(affine_untouched(&world) && matrix_untouched(&palette), "body: written on error");
    }

    let mut ib = exact_filled(sentinel_affine(), inp.perturb.len(10, n));
    let r = body.bind_pose_inverse_binds(&mut ib);
    assert_result("bind_pose_inverse_binds", &r, &len_error(Stream::InverseBinds, n, ib.len()));
    if r.is_ok() {
        for (o, p) in ib.iter().zip(&pivots[..]) {
            let want = Affine3A { matrix3: Mat3A::IDENTITY, translation: -*p };
            assert!(affine_same(o, &want), "bind_pose_inverse_binds: {o:?} for pivot {p:?}");
        }
    } else {
        assert!(affine_untouched(&ib), "bind_pose_inverse_binds wrote on error");
    }
    let mut locals = exact_filled(sentinel_affine(), inp.perturb.len(11, n));
    let r = body.local_transforms(&rotations, &mut locals);
    let expected = len_error(Stream::Rotations, n, rotations.len())
        .or_else(|| len_error(Stream::LocalTransforms, n, locals.len()));
    assert_result("local_transforms", &r, &expected);
    if r.is_err() {
        assert!(affine_untouched(&locals), "local_transforms wrote on error");
        return;
    }
    for i in 0..n {
        let parent_pivot = parents[i].map_or(Vec3A::ZERO, |p| pivots[usize::from(p)]);
        let want = Affine3A {
            matrix3: math::axis_angle(rotations[i]),
            translation: pivots[i] - parent_pivot,
        };
        assert!(affine_same(&locals[i], &want), "local_transforms[{i}]");
    }

    // The equivalent bind-matrix skeleton gives the same palette, up to rounding, on
    // small bounded inputs.
    let rmax = max_abs(&inp.root.to_cols_array());
    let pmax = max_abs(&pivots.iter().flat_map(|p| p.to_array()).collect::<Vec<_>>());
    let wmax = max_abs(&rotations.iter().flat_map(|w| w.to_array()).collect::<Vec<_>>());
    if !(body_ok && ib.len() == n && n <= 16 && rmax <= 16.0 && pmax <= 1000.0 && wmax <= 16.0) {
        return;
    }
    let skeleton = Skeleton::new(parents, &ib).expect("validated parents, right length");
    let mut w2 = exact_filled(sentinel_affine(), n);
    let mut p2 = exact_filled(SENTINEL_MATRIX, n);
    skeleton.compute_palette(&locals, inp.root, &mut w2, &mut p2).expect("right lengths");
    let d = (n + 1) as f64;
    let tol = 16.0 * EPS * d * d * (1.0 + pmax) * (1.0 + rmax);
    for i in 0..n {
        let (a, b) = (palette[i].to_array(), p2[i].to_array());
        let err =
            a.iter().zip(&b).fold(0.0f64, |m, (&x, &y)| m.max((f64::from(x) - f64::from(y)).abs()));
        assert!(err <= tol, "joint {i}: body {a:?} vs skeleton {b:?} ({err:e} > {tol:e})");
    }
}

fn mat3_f64(r: &Mat3A) -> [[f64; 3]; 3] {
    // [column][row]
    r.to_cols_array_2d().map(|c| c.map(f64::from))
}

fn check_axis_angle(w: Vec3A) {
    let r = math::axis_angle(w);
    if w == Vec3A::ZERO {
        assert!(
            same_slice(&r.to_cols_array(), &Mat3A::IDENTITY.to_cols_array()),
            "R({w:?}) = {r:?}"
        );
        return;
    }
    if !w.is_finite() {
        assert!(!r.is_finite(), "R({w:?}) = {r:?} is finite");
        return;
    }
    assert!(r.is_finite(), "R({w:?}) = {r:?}");
    let t = math::axis_angle(-w).to_cols_array();
    assert!(same_slice(&t, &r.transpose().to_cols_array()), "R(−ω) is not R(ω)ᵀ for ω = {w:?}");
    let m = mat3_f64(&r);
    let mut ortho = 0.0f64;
    for i in 0..3 {
        for j in 0..3 {
            let dot: f64 = (0..3).map(|k| m[i][k] * m[j][k]).sum();
            ortho = ortho.max((dot - if i == j { 1.0 } else { 0.0 }).abs());
        }
    }
    let det = f64::from(r.determinant());
    assert!(
        ortho <= 32.0 * EPS && (det - 1.0).abs() <= 32.0 * EPS,
        "R({w:?}): RᵀR − I = {ortho:e}, det = {det}"
    );
    // The axis is fixed, and the angle is |ω| (trace 1 + 2 cos θ) where f32 can hold it.
    let wd = [w.x, w.y, w.z].map(f64::from);
    let scale = wd.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let u = wd.map(|c| c / scale);
    let norm = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    let e = u.map(|c| c / norm);
    let theta = scale * norm;
    let moved = (0..3).fold(0.0f64, |a, row| {
        let re: f64 = (0..3).map(|col| m[col][row] * e[col]).sum();
        a.max((re - e[row]).abs())
    });
    assert!(moved <= 32.0 * EPS, "R({w:?}) moves its axis by {moved:e}");
    if theta <= 100.0 {
        let trace = m[0][0] + m[1][1] + m[2][2];
        let want = 1.0 + 2.0 * theta.cos();
        assert!(
            (trace - want).abs() <= 64.0 * EPS * theta.max(1.0),
            "R({w:?}): trace {trace} vs {want}"
        );
    }
}

fn bounded(v: Vec3A, limit: f32) -> bool {
    v.is_finite() && v.abs().max_element() <= limit
}

fn close(a: &Affine3A, b: &Affine3A, tol: f64) -> bool {
    let (a, b) = (a.to_cols_array(), b.to_cols_array());
    a.iter().zip(&b).all(|(&x, &y)| (f64::from(x) - f64::from(y)).abs() <= tol)
}

fn check_math(inp: &Input) {
    for bits in 0..8u32 {
        let z = |k: u32| if bits >> k & 1 != 0 { -0.0 } else { 0.0 };
        check_axis_angle(Vec3A::new(z(0), z(1), z(2)));
    }
    for &w in &inp.rotations {
        check_axis_angle(w);
    }
    for (&w, &p) in inp.rotations.iter().zip(inp.pivots.iter().cycle()) {
        let a = math::rotation_about_point(w, p);
        let r = math::axis_angle(w);
        assert!(same_slice(&a.matrix3.to_cols_array(), &r.to_cols_array()), "A(ω, P) rotation");
        if w.is_finite() && p.is_finite() && p.abs().max_element() <= f32::MAX / 8.0 {
            assert!(a.is_finite(), "A({w:?}, {p:?}) = {a:?}");
            let moved = (a.transform_point3a(p) - p).abs().max_element();
            let pmax = f64::from(p.abs().max_element());
            assert!(
                f64::from(moved) <= 64.0 * EPS * pmax.max(1.0),
                "A({w:?}, {p:?}) moves its pivot by {moved}"
            );
        }
    }
    // Pairs: the rotated-axis rule and conjugation by a rigid motion.
    for pair in inp.rotations.windows(2) {
        let (wa, wb) = (pair[0], pair[1]);
        if !(bounded(wa, 16.0) && bounded(wb, 16.0)) {
            continue;
        }
        let q = math::axis_angle(wa);
        let r = math::rotation_about_rotated_axis(q, wb);
        let want = math::axis_angle(q * wb);
        let err = (r - want).abs().to_cols_array().iter().fold(0.0f32, |m, &x| m.max(x));
        assert!(r.is_finite() && err <= 1e-4, "R(Qω) for {wa:?}, {wb:?}: {err}");
        let (pa, pb) = (inp.pivots.first().copied(), inp.pivots.last().copied());
        let (pa, pb) = (pa.unwrap_or(Vec3A::ONE), pb.unwrap_or(Vec3A::NEG_Y));
        if !(bounded(pa, 1000.0) && bounded(pb, 1000.0)) {
            continue;
        }
        let a1 = math::rotation_about_point(wa, pa);
        let (w2, p2) = math::conjugate_rotation(&a1, wb, pb);
        let lhs = math::rotation_about_point(w2, p2) * a1;
        let rhs = a1 * math::rotation_about_point(wb, pb);
        let size = 1.0 + f64::from(pa.abs().max_element() + pb.abs().max_element());
        let turns = 1.0 + f64::from(wa.length() + wb.length());
        assert!(
            close(&lhs, &rhs, 32.0 * EPS * turns * size),
            "conjugate_rotation: {lhs:?} vs {rhs:?}"
        );
    }
    // Chains.
    let ext = math::chain_extrinsic(&inp.rotations);
    let fold = inp.rotations.iter().fold(Mat3A::IDENTITY, |acc, &w| acc * math::axis_angle(w));
    assert!(
        same_slice(&ext.to_cols_array(), &fold.to_cols_array()),
        "chain_extrinsic is not the product"
    );
    if inp.rotations.iter().all(|&w| bounded(w, 16.0)) {
        let int = math::chain_intrinsic(&inp.rotations);
        let turns: f64 = inp.rotations.iter().map(|w| f64::from(w.length())).sum();
        let tol = 32.0 * EPS * (inp.rotations.len() as f64 + turns);
        let err = (ext - int).abs().to_cols_array().iter().fold(0.0f32, |m, &x| m.max(x));
        assert!(
            ext.is_finite() && int.is_finite() && f64::from(err) <= tol,
            "chains differ by {err}"
        );
    }
    let chain = math::articulated_chain(&inp.rotations, &inp.pivots);
    let fold = inp
        .rotations
        .iter()
        .zip(&inp.pivots)
        .fold(Affine3A::IDENTITY, |acc, (&w, &p)| acc * math::rotation_about_point(w, p));
    assert!(affine_same(&chain, &fold), "articulated_chain is not the product");
    // 4×4 forms.
    for a in inp.locals.iter().chain(&inp.binds).chain([&inp.root]) {
        let m = math::affine_to_mat4(a);
        let back = math::mat4_to_affine(&m).expect("affine bottom row");
        let bits = |a: &Affine3A| a.to_cols_array().map(f32::to_bits);
        assert_eq!(bits(a), bits(&back), "4×4 round trip of {a:?}");
        for r in &inp.bottoms {
            let mut m = m;
            (m.x_axis.w, m.y_axis.w, m.z_axis.w, m.w_axis.w) = (r.x, r.y, r.z, r.w);
            let affine_row = r.x == 0.0 && r.y == 0.0 && r.z == 0.0 && r.w == 1.0;
            match math::mat4_to_affine(&m) {
                Some(b) => assert!(affine_row && affine_same(a, &b), "bottom row {r:?} accepted"),
                None => assert!(!affine_row, "bottom row {r:?} rejected"),
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let inp = decode(&mut Bytes::new(data));
    check_skeleton(&inp);
    check_body(&inp);
    check_math(&inp);
});
