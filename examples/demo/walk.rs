//! A procedural walk cycle: one rotation vector ω per joint as a smooth function of
//! time, plus the root transform.
//!
//! The rotations follow [`skinning::skeleton::ArticulatedBody`]'s convention: `ωᵢ` is
//! axis × angle in the rest pose's model axes, applied about joint `i`'s rest pivot and
//! then carried along by its parent. Since the rest pose is a T-pose facing +Z, a
//! rotation about +X swings a hanging limb backward, about +Y turns to the character's
//! left, and about +Z tilts a limb toward the character's left. Joints that need two
//! motions (the shoulders: lower the arm, then swing it) compose quaternions and convert
//! the product back to a rotation vector.

use std::f32::consts::{PI, TAU};

use glam::{Affine3A, Quat, Vec3, Vec3A};

use crate::character::Rig;

/// Seconds per walk cycle (two steps).
pub const CYCLE: f32 = 1.0;

/// A bump of width `w` centred on phase 0 (phases wrap around the cycle).
fn bump(phase: f32, w: f32) -> f32 {
    let x = (phase + PI).rem_euclid(TAU) - PI;
    (-(x / w) * (x / w)).exp()
}

fn set(omega: &mut [Vec3A], joint: u16, w: Vec3) {
    omega[usize::from(joint)] = w.into();
}

fn set_quat(omega: &mut [Vec3A], joint: u16, q: Quat) {
    set(omega, joint, q.to_scaled_axis());
}

/// Writes every joint's rotation at time `t` (seconds) into `omega` (one per joint)
/// and returns the root transform. Allocation-free.
pub fn pose(rig: &Rig, t: f32, omega: &mut [Vec3A]) -> Affine3A {
    omega.fill(Vec3A::ZERO);
    // Phase π/2: the left leg is at full forward stride at t = 0.
    let phi = TAU * t / CYCLE + PI / 2.0;
    let (sin, cos) = phi.sin_cos();

    // Pelvis: twist with the stride, rock side to side, tilt forward a little.
    set(omega, rig.pelvis, Vec3::new(0.06, -0.10 * sin, 0.05 * cos));
    // Spine: lean, breathe, and counter-twist the shoulders against the hips.
    let breath = 0.025 * (TAU * t / 3.2).sin();
    for &j in &rig.spine {
        set(omega, j, Vec3::new(0.02 + breath, 0.06 * sin, -0.02 * cos));
    }
    // Neck and head: look around slowly, keep the gaze level.
    let turn = 0.5 * (TAU * t / 4.4).sin();
    set(omega, rig.neck, Vec3::new(-0.05, 0.4 * turn, 0.0));
    set(omega, rig.head, Vec3::new(-0.08 + 0.03 * (2.0 * phi).cos(), 0.6 * turn - 0.05 * sin, 0.0));

    for (k, side) in rig.sides.iter().enumerate() {
        let s = side.sign;
        // The right side runs half a cycle behind the left.
        let p = phi + PI * k as f32;
        let sp = p.sin();

        // Arms: lowered from the T-pose (mostly at the shoulder), swinging opposite to the
        // leg on the same side, elbows bending as the arm comes forward.
        set(omega, side.clavicle, Vec3::new(0.0, 0.0, -s * (0.32 + 0.3 * breath)));
        let swing = 0.38 * sp;
        set_quat(
            omega,
            side.shoulder,
            Quat::from_rotation_x(swing) * Quat::from_rotation_z(-s * 0.95),
        );
        let bend = 0.35 + 0.3 * (0.5 - 0.5 * sp);
        set(omega, side.elbow, Vec3::new(0.0, -s * bend, 0.0));
        set(omega, side.wrist, Vec3::new(0.0, -s * 0.1, -s * 0.15));
        for (i, f) in side.fingers.iter().enumerate() {
            let curl = 0.35 + 0.08 * i as f32;
            set(omega, f[0], Vec3::new(0.0, 0.0, -s * curl));
            set(omega, f[1], Vec3::new(0.0, 0.0, -s * (curl + 0.25)));
        }
        set(omega, side.thumb[0], Vec3::new(0.0, s * 0.25, -s * 0.1));
        set(omega, side.thumb[1], Vec3::new(0.0, 0.0, -s * 0.3));

        // Legs: the thigh is fully forward at p = π/2 (heel strike) and fully back at
        // p = −π/2 (toe-off). The knee flexes most early in the swing that follows
        // toe-off and a little after heel strike; the ankle pushes off before toe-off
        // (toes down, the toes bending up) and lifts the toes through the swing.
        set(omega, side.hip, Vec3::new(-0.42 * sp, 0.0, s * 0.03));
        let knee = 0.08 + 0.95 * bump(p + 0.55, 0.85) + 0.15 * bump(p - 2.1, 0.5);
        set(omega, side.knee, Vec3::new(knee, 0.0, 0.0));
        let ankle =
            -0.12 * bump(p - 1.57, 0.6) + 0.4 * bump(p + 1.75, 0.5) - 0.3 * bump(p + 0.1, 0.7);
        set(omega, side.ankle, Vec3::new(ankle, 0.0, 0.0));
        set(omega, side.toe, Vec3::new(-0.45 * bump(p + 1.85, 0.45), 0.0, 0.0));
    }

    // Tail: a travelling wave side to side, bobbing with the steps.
    for (i, &j) in rig.tail.iter().enumerate() {
        let lag = 0.7 * i as f32;
        let wag = 0.2 * (phi - lag).sin();
        let lift = 0.05 + 0.04 * (2.0 * phi - lag).sin();
        set(omega, j, Vec3::new(lift, wag, 0.0));
    }

    // Walking on the spot: the body dips at double support (full stride, cos 2φ = −1)
    // and sways over the standing leg.
    let dip = -0.034 * (1.0 - (2.0 * phi).cos());
    Affine3A::from_translation(Vec3::new(-0.02 * cos, dip, 0.0))
}
