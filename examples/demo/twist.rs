//! The candy-wrapper picture: a limb twisted half a turn between two joints, skinned
//! with linear blend skinning and with dual quaternion skinning.
//!
//! The limb is a capped-off tube along x (length 1.8, radius 0.2, its axis at height
//! 0.6 above the floor). Joint 0 holds the near half still; joint 1 turns the far half
//! 180° about the limb's own axis (a rotation about a fixed point, `A(ω, P)`); the
//! weight of joint 1 rises smoothly across the middle third. LBS blends the two
//! matrices, and at the middle ring `(I + R(π)) / 2` has a zero cross-section: the tube
//! pinches to a line. DQS blends the rigid motions and keeps every ring round.

use glam::{Affine3A, Quat, Vec3};
use skinning::{DualQuat, JointMatrix, Vec3Buffer};

const RINGS: usize = 73;
const AROUND: usize = 48;
const LENGTH: f32 = 1.8;
const RADIUS: f32 = 0.2;
const HEIGHT: f32 = 0.6;

/// The limb's rest pose and its two-joint skin.
pub struct Limb {
    pub positions: Vec3Buffer,
    pub normals: Vec3Buffer,
    /// Joint of each slot (slot 0: joint 0, slot 1: joint 1) and its weight.
    pub joints: [Vec<u8>; 2],
    pub weights: [Vec<f32>; 2],
    pub triangles: Vec<[u32; 3]>,
    /// The joints' colours blended by weight, with a dark stripe along one side so the
    /// twist shows.
    pub albedo: Vec<Vec3>,
}

pub fn limb(joint_color: impl Fn(usize) -> Vec3) -> Limb {
    let (mut pos, mut nrm, mut w1, mut albedo) = (vec![], vec![], vec![], vec![]);
    for ring in 0..RINGS {
        let u = ring as f32 / (RINGS - 1) as f32;
        let x = (u - 0.5) * LENGTH;
        let t = ((u - 1.0 / 3.0) * 3.0).clamp(0.0, 1.0);
        let w = t * t * (3.0 - 2.0 * t);
        for k in 0..AROUND {
            let a = std::f32::consts::TAU * k as f32 / AROUND as f32;
            let radial = Vec3::new(0.0, a.cos(), a.sin());
            pos.push(Vec3::new(x, HEIGHT, 0.0) + radial * RADIUS);
            nrm.push(radial);
            w1.push(w);
            let stripe = if k < AROUND / 6 { 0.35 } else { 1.0 };
            albedo.push((joint_color(0) * (1.0 - w) + joint_color(1) * w) * stripe);
        }
    }
    let mut triangles = Vec::with_capacity(2 * (RINGS - 1) * AROUND);
    for ring in 0..RINGS - 1 {
        for k in 0..AROUND {
            let v = |r: usize, k: usize| (r * AROUND + k % AROUND) as u32;
            let (a, b, c, d) = (v(ring, k), v(ring, k + 1), v(ring + 1, k), v(ring + 1, k + 1));
            triangles.push([a, c, b]);
            triangles.push([b, c, d]);
        }
    }
    let n = pos.len();
    Limb {
        positions: Vec3Buffer::from_vec3(&pos),
        normals: Vec3Buffer::from_vec3(&nrm),
        joints: [vec![0; n], vec![1; n]],
        weights: [w1.iter().map(|w| 1.0 - w).collect(), w1],
        triangles,
        albedo,
    }
}

/// Joint 0 at rest and joint 1 turned half a turn about the limb's axis, as matrices
/// (LBS) and as dual quaternions (DQS).
pub fn palettes() -> Result<([JointMatrix; 2], [DualQuat; 2]), skinning::Error> {
    let axis_point = Vec3::new(0.0, HEIGHT, 0.0);
    let r = Quat::from_rotation_x(std::f32::consts::PI);
    // A(ω, P) = [R, P − R·P]: the rotation about the axis through P.
    let twist = Affine3A::from_rotation_translation(r, axis_point - r * axis_point);
    let matrices = [JointMatrix::IDENTITY, JointMatrix::from(twist)];
    let mut dq = [DualQuat::IDENTITY; 2];
    skinning::dual_quats_from_matrices(&matrices, &mut dq)?;
    Ok((matrices, dq))
}

/// The least radius of any ring of a skinned limb, relative to the rest radius.
pub fn thinnest_ring(positions: skinning::Vec3Planes<'_>) -> f32 {
    let [_, y, z] = positions.planes();
    (0..RINGS)
        .map(|ring| {
            (ring * AROUND..(ring + 1) * AROUND)
                .map(|v| ((y[v] - HEIGHT).powi(2) + z[v].powi(2)).sqrt())
                .fold(f32::INFINITY, f32::min)
        })
        .fold(f32::INFINITY, f32::min)
        / RADIUS
}
