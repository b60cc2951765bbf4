//! The procedural character: a fox-like biped built from swept tubes.
//!
//! Coordinates are metres, +Y up, the character faces +Z and its left is +X. The rest
//! (bind) pose is a T-pose. Every body part is one closed tube swept along a smooth
//! path (a Catmull–Rom curve through the part's joint pivots): rings of vertices with an
//! elliptical cross-section whose radii follow a profile, closed at both ends by
//! rounded caps that end in a single pole vertex, so the surface has no holes.
//!
//! Skin weights are computed along each tube's path: the path is cut into bone
//! intervals at the projections of its joints' pivots, and a ring at arc length `s` gets
//! the weight `exp(−(d/σ)²)` from every bone, with `d` the distance from `s` to that
//! bone's interval (zero inside it). At a pivot the two adjacent bones are 50/50; short
//! bones (the spine, the tail) blend over three or four joints. The four largest weights
//! are kept and rescaled with [`skinning::normalize_weights`], and the result is validated
//! by [`InfluenceBuffer::from_planes`] under [`WeightSumPolicy::DEFAULT`].

use std::f32::consts::{FRAC_PI_2, TAU};

use glam::{Vec3, Vec3A};
use skinning::{
    Error, InfluenceBuffer, PlaneLayout, Vec3Buffer, WeightSumPolicy, deinterleave_slots,
    normalize_weights,
};

/// Influence slots per vertex.
pub const SLOTS: usize = 4;

/// Ring spacing along every path, in metres.
const SPACING: f32 = 0.0055;

/// The joints of one side of the body.
#[derive(Clone, Copy, Debug)]
pub struct Side {
    /// +1 for the left side (+X), −1 for the right.
    pub sign: f32,
    /// Collarbone: parent of the shoulder, child of the chest.
    pub clavicle: u16,
    /// Upper arm.
    pub shoulder: u16,
    /// Forearm.
    pub elbow: u16,
    /// Hand (palm).
    pub wrist: u16,
    /// Three fingers, two joints each (knuckle, middle).
    pub fingers: [[u16; 2]; 3],
    /// Thumb, two joints.
    pub thumb: [u16; 2],
    /// Thigh.
    pub hip: u16,
    /// Shin.
    pub knee: u16,
    /// Foot.
    pub ankle: u16,
    /// Toes.
    pub toe: u16,
}

/// Named joint indices, for the animation.
#[derive(Clone, Copy, Debug)]
pub struct Rig {
    /// The root: hips.
    pub pelvis: u16,
    /// Lower, middle and upper spine (the last one is the chest).
    pub spine: [u16; 3],
    /// Neck.
    pub neck: u16,
    /// Head (with snout, ears and eyes).
    pub head: u16,
    /// Left (+X) and right (−X) limbs.
    pub sides: [Side; 2],
    /// Tail, base to tip.
    pub tail: [u16; 5],
}

/// The complete skinned character: skeleton, bind-pose mesh and influences.
pub struct Character {
    /// Parent of each joint (parents come first).
    pub parents: Vec<Option<u16>>,
    /// Rest pivot of each joint.
    pub pivots: Vec<Vec3A>,
    /// Named joints.
    pub rig: Rig,
    /// Bind-pose positions.
    pub positions: Vec3Buffer,
    /// Bind-pose unit normals.
    pub normals: Vec3Buffer,
    /// Per-vertex albedo (sRGB, 0..1), for the picture.
    pub albedo: Vec<Vec3>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Validated, normalised influences: `SLOTS` per vertex.
    pub influences: InfluenceBuffer<u8, f32>,
}

/// Builds the character.
///
/// # Errors
/// Only if the construction is inconsistent (a bug in this file): the crate's
/// validation of the influences is reported as is.
pub fn build() -> Result<Character, Error> {
    let mut sk = SkeletonBuilder::default();
    let rig = skeleton(&mut sk);
    // Influences store joints as `u8`.
    if sk.parents.len() > usize::from(u8::MAX) + 1 {
        return Err(Error::TooManyJoints {
            count: sk.parents.len(),
            max: usize::from(u8::MAX) + 1,
        });
    }
    let mut mesh = MeshBuilder::default();
    body(&mut mesh, &sk, &rig);
    mesh.compute_normals();
    let joint_count = sk.parents.len();

    // Interleaved per-vertex groups → plane-major slots (`planes[k * n + v]`).
    let n = mesh.positions.len();
    let mut joints = vec![0u8; n * SLOTS];
    let mut weights = vec![0.0f32; n * SLOTS];
    deinterleave_slots(&mesh.joints, &mut joints)?;
    deinterleave_slots(&mesh.weights, &mut weights)?;
    {
        let mut planes: Vec<&mut [f32]> = weights.chunks_exact_mut(n.max(1)).collect();
        normalize_weights(&mut planes)?;
    }
    let influences = InfluenceBuffer::from_planes(
        joints,
        weights,
        PlaneLayout { slots: SLOTS, vertices: n },
        joint_count,
        WeightSumPolicy::DEFAULT,
    )?;

    Ok(Character {
        parents: sk.parents,
        pivots: sk.pivots,
        rig,
        positions: Vec3Buffer::from_vec3(&mesh.positions),
        normals: Vec3Buffer::from_vec3(&mesh.normals),
        albedo: mesh.albedo,
        triangles: mesh.triangles,
        influences,
    })
}

#[derive(Default)]
struct SkeletonBuilder {
    parents: Vec<Option<u16>>,
    pivots: Vec<Vec3A>,
}

impl SkeletonBuilder {
    fn add(&mut self, parent: Option<u16>, pivot: Vec3) -> u16 {
        // At most a few dozen joints: the index always fits.
        let index = self.parents.len() as u16;
        self.parents.push(parent);
        self.pivots.push(pivot.into());
        index
    }

    fn pivot(&self, joint: u16) -> Vec3 {
        self.pivots[usize::from(joint)].into()
    }
}

const FINGER_Z: [f32; 3] = [0.026, 0.0, -0.026];
const FINGER_LEN: [f32; 3] = [0.085, 0.092, 0.072];

fn thumb_dir(s: f32) -> Vec3 {
    Vec3::new(s * 0.55, -0.2, 0.8).normalize()
}

/// The tail's path: base to tip (the first five points are its joints' pivots).
const TAIL: [Vec3; 7] = [
    Vec3::new(0.0, 0.95, -0.09),
    Vec3::new(0.0, 0.90, -0.23),
    Vec3::new(0.0, 0.85, -0.38),
    Vec3::new(0.0, 0.82, -0.53),
    Vec3::new(0.0, 0.83, -0.68),
    Vec3::new(0.0, 0.87, -0.82),
    Vec3::new(0.0, 0.93, -0.93),
];

fn skeleton(sk: &mut SkeletonBuilder) -> Rig {
    let pelvis = sk.add(None, Vec3::new(0.0, 0.98, 0.0));
    let s0 = sk.add(Some(pelvis), Vec3::new(0.0, 1.08, -0.005));
    let s1 = sk.add(Some(s0), Vec3::new(0.0, 1.20, -0.01));
    let chest = sk.add(Some(s1), Vec3::new(0.0, 1.32, -0.005));
    let neck = sk.add(Some(chest), Vec3::new(0.0, 1.50, -0.01));
    let head = sk.add(Some(neck), Vec3::new(0.0, 1.61, 0.0));

    let arm = |sk: &mut SkeletonBuilder, s: f32| {
        let clavicle = sk.add(Some(chest), Vec3::new(s * 0.035, 1.45, -0.005));
        let shoulder = sk.add(Some(clavicle), Vec3::new(s * 0.19, 1.45, -0.01));
        let elbow = sk.add(Some(shoulder), Vec3::new(s * 0.46, 1.45, -0.02));
        let wrist = sk.add(Some(elbow), Vec3::new(s * 0.71, 1.45, -0.005));
        let mut fingers = [[0; 2]; 3];
        for (f, z) in fingers.iter_mut().zip(FINGER_Z) {
            let knuckle = sk.add(Some(wrist), Vec3::new(s * 0.795, 1.45, z));
            let middle = sk.add(Some(knuckle), Vec3::new(s * 0.835, 1.45, z));
            *f = [knuckle, middle];
        }
        let t0 = Vec3::new(s * 0.735, 1.443, 0.03);
        let thumb0 = sk.add(Some(wrist), t0);
        let thumb1 = sk.add(Some(thumb0), t0 + 0.035 * thumb_dir(s));
        (clavicle, shoulder, elbow, wrist, fingers, [thumb0, thumb1])
    };
    let left_arm = arm(sk, 1.0);
    let right_arm = arm(sk, -1.0);

    let mut sides =
        [left_arm, right_arm].map(|(clavicle, shoulder, elbow, wrist, fingers, thumb)| Side {
            sign: 0.0,
            clavicle,
            shoulder,
            elbow,
            wrist,
            fingers,
            thumb,
            hip: 0,
            knee: 0,
            ankle: 0,
            toe: 0,
        });
    for (side, s) in sides.iter_mut().zip([1.0f32, -1.0]) {
        side.sign = s;
        side.hip = sk.add(Some(pelvis), Vec3::new(s * 0.09, 0.93, 0.0));
        side.knee = sk.add(Some(side.hip), Vec3::new(s * 0.095, 0.52, 0.012));
        side.ankle = sk.add(Some(side.knee), Vec3::new(s * 0.10, 0.09, -0.01));
        side.toe = sk.add(Some(side.ankle), Vec3::new(s * 0.10, 0.025, 0.135));
    }

    let mut tail = [0; 5];
    let mut parent = pelvis;
    for (t, &p) in tail.iter_mut().zip(&TAIL) {
        parent = sk.add(Some(parent), p);
        *t = parent;
    }
    Rig { pelvis, spine: [s0, s1, chest], neck, head, sides, tail }
}

/// Colours (sRGB).
const FUR: Vec3 = Vec3::new(0.86, 0.45, 0.16);
const CREAM: Vec3 = Vec3::new(0.96, 0.90, 0.80);
const DARK: Vec3 = Vec3::new(0.20, 0.14, 0.12);
const BLACK: Vec3 = Vec3::new(0.04, 0.035, 0.03);

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn body(mesh: &mut MeshBuilder, sk: &SkeletonBuilder, rig: &Rig) {
    let [s0, s1, chest] = rig.spine;

    // Torso, neck and head: one tube from the crotch to the crown.
    let (bottom, top) = (0.86f32, 1.83f32);
    let u = |y: f32| (y - bottom) / (top - bottom);
    let torso_keys = [
        Key::new(u(0.86), 0.12, 0.10).shift(0.0, -0.01),
        Key::new(u(0.95), 0.165, 0.12).shift(0.0, -0.01),
        Key::new(u(1.08), 0.14, 0.105),
        Key::new(u(1.22), 0.155, 0.115).shift(0.0, 0.005),
        Key::new(u(1.34), 0.18, 0.125).shift(0.0, 0.012),
        Key::new(u(1.43), 0.17, 0.11),
        Key::new(u(1.49), 0.075, 0.07),
        Key::new(u(1.56), 0.055, 0.058),
        Key::new(u(1.63), 0.085, 0.095).shift(0.0, 0.01),
        Key::new(u(1.71), 0.098, 0.108).shift(0.0, 0.005),
        Key::new(u(1.83), 0.09, 0.10),
    ];
    let torso_color = |u: f32, dir: Vec3| {
        // A cream bib on the chest and throat.
        let y = bottom + u * (top - bottom);
        let front = smoothstep(0.35, 0.75, dir.z)
            * smoothstep(1.12, 1.22, y)
            * (1.0 - smoothstep(1.58, 1.64, y));
        FUR.lerp(CREAM, front)
    };
    mesh.tube(
        &Tube {
            points: &[Vec3::new(0.0, bottom, 0.0), Vec3::new(0.0, top, 0.0)],
            keys: &torso_keys,
            reference: Vec3::X,
            around: 72,
            caps: [0.07, 0.10],
            blend: 0.05,
            color: &torso_color,
        },
        &chain(sk, rig.pelvis, &[s0, s1, chest, rig.neck, rig.head]),
    );

    // Head accessories, rigid on the head.
    let head_only = chain(sk, rig.head, &[]);
    mesh.tube(
        &Tube {
            points: &[Vec3::new(0.0, 1.675, 0.03), Vec3::new(0.0, 1.655, 0.20)],
            keys: &[
                Key::new(0.0, 0.052, 0.05),
                Key::new(0.6, 0.036, 0.032),
                Key::new(1.0, 0.022, 0.02),
            ],
            reference: Vec3::X,
            around: 32,
            caps: [0.04, 0.02],
            blend: 0.05,
            color: &|u, dir: Vec3| {
                FUR.lerp(CREAM, smoothstep(0.3, 0.6, u) * smoothstep(0.2, -0.3, dir.y))
            },
        },
        &head_only,
    );
    sphere(mesh, Vec3::new(0.0, 1.66, 0.215), 0.016, BLACK, &head_only);
    for s in [1.0f32, -1.0] {
        sphere(mesh, Vec3::new(s * 0.045, 1.725, 0.095), 0.017, BLACK, &head_only);
        mesh.tube(
            &Tube {
                points: &[Vec3::new(s * 0.045, 1.76, -0.02), Vec3::new(s * 0.085, 1.90, -0.03)],
                keys: &[
                    Key::new(0.0, 0.045, 0.016),
                    Key::new(0.5, 0.035, 0.013),
                    Key::new(1.0, 0.01, 0.008),
                ],
                reference: Vec3::X,
                around: 24,
                caps: [0.02, 0.02],
                blend: 0.05,
                color: &|u, _| FUR.lerp(DARK, smoothstep(0.55, 0.8, u)),
            },
            &head_only,
        );
    }

    for side in &rig.sides {
        let s = side.sign;
        // Arm: from inside the chest, through shoulder, elbow and wrist, to the palm.
        let (x0, x1) = (0.05f32, 0.815f32);
        let u = |x: f32| (x - x0) / (x1 - x0);
        let arm_keys = [
            // (vertical radius, front-back radius)
            Key::new(u(0.05), 0.06, 0.06),
            Key::new(u(0.19), 0.062, 0.062),
            Key::new(u(0.30), 0.05, 0.052),
            Key::new(u(0.46), 0.036, 0.039),
            Key::new(u(0.57), 0.04, 0.04),
            Key::new(u(0.70), 0.026, 0.034),
            Key::new(u(0.76), 0.02, 0.046),
            Key::new(u(0.815), 0.017, 0.044),
        ];
        let arm_color = |u: f32, _| FUR.lerp(DARK, smoothstep(0.78, 0.86, u));
        mesh.tube(
            &Tube {
                points: &[Vec3::new(s * x0, 1.45, -0.005), Vec3::new(s * x1, 1.45, 0.0)],
                keys: &arm_keys,
                reference: Vec3::Y,
                around: 40,
                caps: [0.05, 0.017],
                blend: 0.055,
                color: &arm_color,
            },
            &chain(sk, rig.spine[2], &[side.clavicle, side.shoulder, side.elbow, side.wrist]),
        );
        // Fingers.
        for ((f, z), len) in side.fingers.iter().zip(FINGER_Z).zip(FINGER_LEN) {
            let start = Vec3::new(s * 0.775, 1.45, z);
            mesh.tube(
                &Tube {
                    points: &[start, start + Vec3::X * (s * len)],
                    keys: &[Key::new(0.0, 0.0115, 0.0125), Key::new(1.0, 0.0095, 0.0105)],
                    reference: Vec3::Y,
                    around: 14,
                    caps: [0.01, 0.009],
                    blend: 0.012,
                    color: &|_, _| DARK,
                },
                &chain(sk, side.wrist, f),
            );
        }
        let t0 = sk.pivot(side.thumb[0]);
        mesh.tube(
            &Tube {
                points: &[t0 - 0.02 * thumb_dir(s), t0 + 0.075 * thumb_dir(s)],
                keys: &[Key::new(0.0, 0.014, 0.015), Key::new(1.0, 0.011, 0.011)],
                reference: Vec3::Y,
                around: 14,
                caps: [0.012, 0.01],
                blend: 0.012,
                color: &|_, _| DARK,
            },
            &chain(sk, side.wrist, &side.thumb),
        );

        // Leg: from inside the pelvis through the knee to below the ankle.
        let leg_points = [
            Vec3::new(s * 0.09, 1.0, 0.0),
            sk.pivot(side.knee),
            Vec3::new(s * 0.10, 0.055, -0.012),
        ];
        let leg_keys = [
            // (front-back radius, side radius)
            Key::new(0.0, 0.085, 0.08),
            Key::new(0.1, 0.09, 0.085),
            Key::new(0.32, 0.07, 0.066),
            Key::new(0.5, 0.05, 0.048),
            Key::new(0.61, 0.058, 0.05).shift(0.0, -0.008),
            Key::new(0.88, 0.036, 0.033),
            Key::new(1.0, 0.034, 0.032),
        ];
        mesh.tube(
            &Tube {
                points: &leg_points,
                keys: &leg_keys,
                reference: Vec3::Z,
                around: 40,
                caps: [0.06, 0.03],
                blend: 0.05,
                color: &|u, _| FUR.lerp(DARK, smoothstep(0.68, 0.8, u)),
            },
            &chain(sk, rig.pelvis, &[side.hip, side.knee, side.ankle]),
        );
        // Foot: heel to toe tip along +Z, flat underneath.
        let foot_keys = [
            // (height radius, width radius)
            Key::new(0.0, 0.034, 0.034).shift(0.01, 0.0),
            Key::new(0.3, 0.04, 0.042).shift(0.012, 0.0),
            Key::new(0.72, 0.026, 0.05),
            Key::new(1.0, 0.018, 0.038),
        ];
        mesh.tube(
            &Tube {
                points: &[Vec3::new(s * 0.10, 0.035, -0.055), Vec3::new(s * 0.10, 0.022, 0.21)],
                keys: &foot_keys,
                reference: Vec3::Y,
                around: 32,
                caps: [0.03, 0.018],
                blend: 0.025,
                color: &|_, _| DARK,
            },
            &chain(sk, side.ankle, &[side.toe]),
        );
    }

    // Bushy tail with a white tip.
    mesh.tube(
        &Tube {
            points: &TAIL,
            keys: &[
                Key::new(0.0, 0.045, 0.045),
                Key::new(0.2, 0.07, 0.07),
                Key::new(0.5, 0.095, 0.095),
                Key::new(0.8, 0.075, 0.075),
                Key::new(1.0, 0.03, 0.03),
            ],
            reference: Vec3::X,
            around: 40,
            caps: [0.04, 0.06],
            blend: 0.06,
            color: &|u, _| FUR.lerp(CREAM, smoothstep(0.78, 0.86, u)),
        },
        &chain(sk, rig.pelvis, &rig.tail),
    );
}

/// A small sphere (a tube with two hemispherical caps), rigid on `bones`.
fn sphere(mesh: &mut MeshBuilder, center: Vec3, r: f32, color: Vec3, bones: &Chain) {
    let d = Vec3::Z * (r * 0.999);
    mesh.tube(
        &Tube {
            points: &[center - d, center + d],
            keys: &[Key::new(0.0, r, r), Key::new(1.0, r, r)],
            reference: Vec3::X,
            around: 16,
            caps: [r * 0.999, r * 0.999],
            blend: 1.0,
            color: &|_, _| color,
        },
        bones,
    );
}

/// A cross-section key: at fraction `u` of the path, ellipse radii `a` (along the
/// tube's reference axis) and `b` (the other one), centre shifted by `offset` in model
/// space.
#[derive(Clone, Copy)]
struct Key {
    u: f32,
    a: f32,
    b: f32,
    offset: Vec3,
}

impl Key {
    const fn new(u: f32, a: f32, b: f32) -> Self {
        Self { u, a, b, offset: Vec3::ZERO }
    }

    /// Shifts the centre by `dy` up and `dz` forward.
    const fn shift(mut self, dy: f32, dz: f32) -> Self {
        self.offset = Vec3::new(0.0, dy, dz);
        self
    }
}

/// Cubic Hermite interpolation of one key channel, slopes from neighbouring keys.
fn profile(keys: &[Key], u: f32, f: impl Fn(&Key) -> f32) -> f32 {
    let n = keys.len();
    if n == 1 || u <= keys[0].u {
        return f(&keys[0]);
    }
    if u >= keys[n - 1].u {
        return f(&keys[n - 1]);
    }
    let i = keys.windows(2).position(|w| u < w[1].u).unwrap_or(n - 2);
    let slope = |k: usize| {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        (f(&keys[b]) - f(&keys[a])) / (keys[b].u - keys[a].u)
    };
    let (k0, k1) = (&keys[i], &keys[i + 1]);
    let h = k1.u - k0.u;
    let t = (u - k0.u) / h;
    let (t2, t3) = (t * t, t * t * t);
    (2.0 * t3 - 3.0 * t2 + 1.0) * f(k0)
        + (t3 - 2.0 * t2 + t) * h * slope(i)
        + (-2.0 * t3 + 3.0 * t2) * f(k1)
        + (t3 - t2) * h * slope(i + 1)
}

/// A smooth path: a Catmull–Rom curve through control points, resampled densely by arc
/// length.
struct Path {
    points: Vec<Vec3>,
    tangents: Vec<Vec3>,
    arc: Vec<f32>,
}

impl Path {
    fn new(ctrl: &[Vec3]) -> Self {
        const STEPS: usize = 64;
        let n = ctrl.len();
        let at = |i: isize| ctrl[i.clamp(0, n as isize - 1) as usize];
        let mut points = Vec::with_capacity((n - 1) * STEPS + 1);
        for i in 0..n as isize - 1 {
            let (p0, p1, p2, p3) = (at(i - 1), at(i), at(i + 1), at(i + 2));
            for k in 0..STEPS {
                let t = k as f32 / STEPS as f32;
                let (t2, t3) = (t * t, t * t * t);
                points.push(
                    0.5 * ((2.0 * p1)
                        + (p2 - p0) * t
                        + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2
                        + (3.0 * p1 - p0 - 3.0 * p2 + p3) * t3),
                );
            }
        }
        points.push(ctrl[n - 1]);
        let mut arc = vec![0.0f32; points.len()];
        for i in 1..points.len() {
            arc[i] = arc[i - 1] + points[i].distance(points[i - 1]);
        }
        let last = points.len() - 1;
        let tangents = (0..points.len())
            .map(|i| {
                (points[(i + 1).min(last)] - points[i.saturating_sub(1)]).normalize_or(Vec3::Y)
            })
            .collect();
        Self { points, tangents, arc }
    }

    fn length(&self) -> f32 {
        self.arc[self.arc.len() - 1]
    }

    /// Point and unit tangent at arc length `s`.
    fn at(&self, s: f32) -> (Vec3, Vec3) {
        let i = self.arc.partition_point(|&a| a <= s).clamp(1, self.arc.len() - 1) - 1;
        let span = self.arc[i + 1] - self.arc[i];
        let t = if span > 0.0 { ((s - self.arc[i]) / span).clamp(0.0, 1.0) } else { 0.0 };
        let p = self.points[i].lerp(self.points[i + 1], t);
        let d = self.tangents[i].lerp(self.tangents[i + 1], t).normalize_or(self.tangents[i]);
        (p, d)
    }

    /// Arc length of the path point nearest to `p`.
    fn project(&self, p: Vec3) -> f32 {
        let mut best = (f32::INFINITY, 0.0);
        for (q, &s) in self.points.iter().zip(&self.arc) {
            let d = q.distance_squared(p);
            if d < best.0 {
                best = (d, s);
            }
        }
        best.1
    }
}

/// Which joints drive a tube: `parent` before the first pivot, then each joint from its
/// pivot on (the last one to the end).
struct Chain {
    joints: Vec<u16>,
    pivots: Vec<Vec3>,
}

fn chain(sk: &SkeletonBuilder, parent: u16, joints: &[u16]) -> Chain {
    let mut all = vec![parent];
    all.extend_from_slice(joints);
    Chain { pivots: joints.iter().map(|&j| sk.pivot(j)).collect(), joints: all }
}

/// One bone's interval along a tube's path.
struct Bone {
    joint: u8,
    start: f32,
    end: f32,
}

struct Tube<'a> {
    /// Control points of the path.
    points: &'a [Vec3],
    /// Cross-section profile.
    keys: &'a [Key],
    /// The first ellipse axis is this direction made perpendicular to the path.
    reference: Vec3,
    /// Vertices per ring.
    around: usize,
    /// Lengths of the rounded caps at the start and the end of the path.
    caps: [f32; 2],
    /// Weight falloff σ along the path, in metres.
    blend: f32,
    /// Albedo at path fraction `u` for a vertex whose offset from the ring centre points
    /// along the unit vector `dir`.
    color: &'a dyn Fn(f32, Vec3) -> Vec3,
}

#[derive(Default)]
struct MeshBuilder {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    albedo: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    joints: Vec<[u8; SLOTS]>,
    weights: Vec<[f32; SLOTS]>,
}

impl MeshBuilder {
    fn tube(&mut self, tube: &Tube<'_>, chain: &Chain) {
        let path = Path::new(tube.points);
        let len = path.length();

        // Bone intervals, from the projections of the pivots onto the path.
        let cuts: Vec<f32> = chain.pivots.iter().map(|&p| path.project(p)).collect();
        let bones: Vec<Bone> = chain
            .joints
            .iter()
            .enumerate()
            .map(|(i, &j)| Bone {
                // `build` checked that every joint index fits.
                joint: j as u8,
                start: if i == 0 { f32::NEG_INFINITY } else { cuts[i - 1] },
                end: cuts.get(i).copied().unwrap_or(f32::INFINITY),
            })
            .collect();
        let influence = |s: f32| {
            let mut w: Vec<(f32, u8)> = bones
                .iter()
                .map(|b| {
                    let d = (b.start - s).max(s - b.end).max(0.0) / tube.blend;
                    ((-d * d).exp(), b.joint)
                })
                .collect();
            w.sort_by(|a, b| b.0.total_cmp(&a.0));
            let mut joints = [w[0].1; SLOTS];
            let mut weights = [0.0; SLOTS];
            for (k, &(wk, jk)) in w.iter().take(SLOTS).enumerate() {
                joints[k] = jk;
                weights[k] = wk;
            }
            (joints, weights)
        };

        // Stations along the path: (arc length, radius scale) with rounded caps.
        let [c0, c1] = tube.caps;
        let mut stations = Vec::new();
        let cap_rings = |c: f32| ((FRAC_PI_2 * c / SPACING).ceil() as usize).max(4);
        let n0 = cap_rings(c0);
        for k in 1..=n0 {
            let th = FRAC_PI_2 * k as f32 / n0 as f32;
            stations.push((c0 * (1.0 - th.cos()), th.sin()));
        }
        let middle = (len - c0 - c1).max(0.0);
        let nm = (middle / SPACING).ceil().max(1.0) as usize;
        for k in 1..nm {
            stations.push((c0 + middle * k as f32 / nm as f32, 1.0));
        }
        let n1 = cap_rings(c1);
        for k in (1..=n1).rev() {
            let th = FRAC_PI_2 * k as f32 / n1 as f32;
            stations.push((len - c1 * (1.0 - th.cos()), th.sin()));
        }

        let offset = |u: f32| {
            Vec3::new(
                profile(tube.keys, u, |k| k.offset.x),
                profile(tube.keys, u, |k| k.offset.y),
                profile(tube.keys, u, |k| k.offset.z),
            )
        };
        let push = |m: &mut Self, p: Vec3, s: f32, dir: Vec3| {
            let u = s / len;
            let (j, w) = influence(s);
            m.positions.push(p);
            m.normals.push(Vec3::ZERO);
            m.albedo.push((tube.color)(u, dir));
            m.joints.push(j);
            m.weights.push(w);
        };

        let base = self.positions.len() as u32;
        let (p0, t0) = path.at(0.0);
        push(self, p0 + offset(0.0), 0.0, -t0);
        for &(s, scale) in &stations {
            let u = s / len;
            let (c, t) = path.at(s);
            let c = c + offset(u);
            let a = (tube.reference - t * tube.reference.dot(t))
                .normalize_or(t.any_orthonormal_vector());
            let b = t.cross(a);
            let ra = profile(tube.keys, u, |k| k.a) * scale;
            let rb = profile(tube.keys, u, |k| k.b) * scale;
            for j in 0..tube.around {
                let (sin, cos) = (TAU * j as f32 / tube.around as f32).sin_cos();
                push(
                    self,
                    c + a * (ra * cos) + b * (rb * sin),
                    s,
                    (a * cos + b * sin).normalize_or_zero(),
                );
            }
        }
        let (p1, t1) = path.at(len);
        push(self, p1 + offset(1.0), len, t1);

        // Triangles: a fan at each pole, quads between rings.
        let n = tube.around as u32;
        let rings = stations.len() as u32;
        let ring = |r: u32, j: u32| base + 1 + r * n + j % n;
        let last = base + 1 + rings * n;
        for j in 0..n {
            self.triangles.push([base, ring(0, j + 1), ring(0, j)]);
        }
        for r in 0..rings - 1 {
            for j in 0..n {
                self.triangles.push([ring(r, j), ring(r, j + 1), ring(r + 1, j)]);
                self.triangles.push([ring(r, j + 1), ring(r + 1, j + 1), ring(r + 1, j)]);
            }
        }
        for j in 0..n {
            self.triangles.push([ring(rings - 1, j), ring(rings - 1, j + 1), last]);
        }
    }

    /// Area-weighted vertex normals.
    fn compute_normals(&mut self) {
        for &[a, b, c] in &self.triangles {
            let (a, b, c) = (a as usize, b as usize, c as usize);
            let n = (self.positions[b] - self.positions[a])
                .cross(self.positions[c] - self.positions[a]);
            self.normals[a] += n;
            self.normals[b] += n;
            self.normals[c] += n;
        }
        for n in &mut self.normals {
            *n = n.normalize_or(Vec3::Y);
        }
    }
}
