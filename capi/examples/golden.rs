//! Writes the golden file the C test (`capi/tests/skin_test.c`) checks itself against:
//! a skeleton and a mesh, every input as bits, and what the Rust API returns for them.
//!
//! ```sh
//! cargo run --release -p skinning-capi --example golden -- target/capi/golden.bin
//! ```
//!
//! # Format
//! Little-endian. The magic `SKGOLD01`, then records, each `tag[4] u32 elem_size
//! u64 count` followed by `count × elem_size` bytes, in this order:
//!
//! - skeleton: `PARS` (u16 parents, 0xFFFF roots), `IBRW`/`IBCL` (inverse binds, 3×4
//!   rows / 4×4 columns), `LCRW`/`LCCL` (locals), `RTRW`/`RTCL` (the root), and what
//!   `Skeleton::compute_palette` gives: `WDRW`/`WDCL` (world transforms), `PALT` (the
//!   palette, 12 floats a joint) and `DUAL` (`dual_quats_from_matrices` of it, 8 floats);
//! - mesh: `POSX POSY POSZ NRMX NRMY NRMZ TANX TANY TANZ TANW` (f32 planes);
//! - `NCAS` (u32: the number of cases), then per case `CASE` (u32 joint type, weight
//!   type, slots, streams (1 positions, 2 + normals, 3 + tangents), flags, joint count),
//!   the `slots` joint planes `JPLN` and weight planes `WPLN`, and for LBS then DQS the
//!   skinned `OPOS` (x, y, z planes one after the other), `ONRM` and `OTAN` when the
//!   streams include them, and `OBOX` (min xyz, max xyz).
//!
//! The values use the C header's codes (`SKINNING_JOINT_U8 = 1`, ...).

use std::io::Write;

use skinning::glam::{Affine3A, Mat4, Quat, Vec3};
use skinning::skeleton::Skeleton;
use skinning::*;

// xorshift64, the root tests' generator: the file is the same on every run.
#[path = "../../tests/support/rng.rs"]
mod rng;
use rng::Rng;

/// Vertices of the mesh: not a multiple of 16, so every backend runs a tail.
const VERTICES: usize = 1003;
/// Joints of the skeleton (fits `u8` joint indices).
const JOINTS: usize = 40;

struct Out(Vec<u8>);

impl Out {
    fn record<T: bytemuck::NoUninit>(&mut self, tag: &[u8; 4], data: &[T]) {
        self.0.extend_from_slice(tag);
        self.0.extend_from_slice(&(size_of::<T>() as u32).to_le_bytes());
        self.0.extend_from_slice(&(data.len() as u64).to_le_bytes());
        self.0.extend_from_slice(bytemuck::cast_slice(data));
    }
}

fn rows(a: &[Affine3A]) -> Vec<f32> {
    a.iter().flat_map(|m| JointMatrix::from(*m).to_array()).collect()
}

fn cols(a: &[Affine3A]) -> Vec<f32> {
    a.iter().flat_map(|m| Mat4::from(*m).to_cols_array()).collect()
}

fn rigid(rng: &mut Rng, reach: f32) -> Affine3A {
    let axis = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
    let axis = axis.try_normalize().unwrap_or(Vec3::Z);
    let t = Vec3::new(rng.range(-reach, reach), rng.range(-reach, reach), rng.range(-reach, reach));
    Affine3A::from_rotation_translation(Quat::from_axis_angle(axis, rng.range(-3.0, 3.0)), t)
}

/// One influence configuration's joint and weight planes, as the C test reads them.
struct Planes {
    joints: Vec<Vec<u16>>,
    weights: Vec<Vec<f32>>,
}

fn planes(rng: &mut Rng, slots: usize) -> Planes {
    let joints =
        (0..slots).map(|_| (0..VERTICES).map(|_| rng.below(JOINTS) as u16).collect()).collect();
    let mut weights: Vec<Vec<f32>> = (0..slots)
        .map(|_| (0..VERTICES).map(|_| if rng.f() < 0.3 { 0.0 } else { rng.f() }).collect())
        .collect();
    normalize_weights(&mut weights).expect("finite, non-negative weights");
    Planes { joints, weights }
}

/// Skins one configuration with the Rust API (the detected backend, checked against
/// scalar) and records the outputs.
fn skin_case<P: PaletteEntry, J: JointIndex, W: Weight>(
    out: &mut Out,
    palette: &[P],
    infl: &Influences<'_, J, W>,
    input: &SkinInput<'_>,
    streams: u32,
    options: SkinOptions,
) {
    let mut results = Vec::new();
    for backend in [Backend::detect(), Backend::Scalar] {
        let (mut p, mut n, mut t) = (
            Vec3Buffer::zeroed(VERTICES),
            Vec3Buffer::zeroed(VERTICES),
            Vec4Buffer::zeroed(VERTICES),
        );
        let mut bounds = Aabb::EMPTY;
        let mut o = SkinOutput::new(p.planes_mut()).with_bounds(&mut bounds);
        if streams >= 2 {
            o = o.with_normals(n.planes_mut());
        }
        if streams >= 3 {
            o = o.with_tangents(t.planes_mut());
        }
        backend.skin(palette, infl, input, &mut o, options).expect("valid inputs");
        let flat3 = |b: &Vec3Buffer| [b.x(), b.y(), b.z()].concat();
        let tan = [t.x(), t.y(), t.z(), t.w()].concat();
        results.push((flat3(&p), flat3(&n), tan, bounds));
    }
    let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
    let (p, n, t, b) = &results[0];
    let s = &results[1];
    assert!(
        bits(p) == bits(&s.0) && bits(n) == bits(&s.1) && bits(t) == bits(&s.2),
        "backends differ"
    );
    out.record(b"OPOS", p);
    if streams >= 2 {
        out.record(b"ONRM", n);
    }
    if streams >= 3 {
        out.record(b"OTAN", t);
    }
    let bx = [b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z];
    out.record(b"OBOX", &bx);
}

/// The planes of `p` in the types `J` and `W`.
fn typed<J: JointIndex, W: Weight + FromF32>(p: &Planes) -> (Vec<Vec<J>>, Vec<Vec<W>>) {
    let joints = p
        .joints
        .iter()
        .map(|j| j.iter().map(|&i| J::from_index(usize::from(i)).expect("fits")).collect())
        .collect();
    let mut weights: Vec<Vec<W>> =
        p.weights.iter().map(|w| w.iter().map(|&x| W::quantise(x)).collect()).collect();
    normalize_weights(&mut weights).expect("finite, non-negative weights");
    (joints, weights)
}

/// Quantisation of a weight in [0, 1].
trait FromF32 {
    fn quantise(x: f32) -> Self;
}
impl FromF32 for f32 {
    fn quantise(x: f32) -> Self {
        x
    }
}
impl FromF32 for Unorm8 {
    fn quantise(x: f32) -> Self {
        Unorm8((x * 255.0).round() as u8)
    }
}
impl FromF32 for Unorm16 {
    fn quantise(x: f32) -> Self {
        Unorm16((x * 65535.0).round() as u16)
    }
}

#[allow(clippy::too_many_arguments)]
fn config<J: JointIndex, W: Weight + FromF32>(
    out: &mut Out,
    p: &Planes,
    codes: [u32; 2],
    streams: u32,
    flags: u32,
    lbs: &[JointMatrix],
    dqs: &[DualQuat],
    input: &SkinInput<'_>,
) {
    let (joints, weights) = typed::<J, W>(p);
    let slots = joints.len();
    out.record(b"CASE", &[codes[0], codes[1], slots as u32, streams, flags, JOINTS as u32]);
    for j in &joints {
        out.record(b"JPLN", j);
    }
    for w in &weights {
        out.record(b"WPLN", w);
    }
    let infl = Influences::from_planes(&joints, &weights, JOINTS, WeightSumPolicy::DEFAULT)
        .expect("valid");
    let options = SkinOptions::default().with_renormalize(flags & 1 != 0);
    skin_case(out, lbs, &infl, input, streams, options);
    skin_case(out, dqs, &infl, input, streams, options);
}

fn main() {
    let path = std::env::args().nth(1).unwrap_or_else(|| "target/capi/golden.bin".into());
    let mut rng = Rng(0x5EED_CAB1_2024_0016);
    let mut out = Out(b"SKGOLD01".to_vec());

    // A skeleton of rigid joints (so the palette also converts to dual quaternions),
    // a few roots, every parent before its child.
    let parents: Vec<Option<u16>> =
        (0..JOINTS).map(|i| if i % 13 == 0 { None } else { Some(rng.below(i) as u16) }).collect();
    let inverse_binds: Vec<Affine3A> = (0..JOINTS).map(|_| rigid(&mut rng, 2.0)).collect();
    let locals: Vec<Affine3A> = (0..JOINTS).map(|_| rigid(&mut rng, 0.5)).collect();
    let root = rigid(&mut rng, 1.0);
    let skeleton = Skeleton::new(&parents, &inverse_binds).expect("valid skeleton");
    let mut world = vec![Affine3A::IDENTITY; JOINTS];
    let mut palette = vec![JointMatrix::IDENTITY; JOINTS];
    skeleton.compute_palette(&locals, root, &mut world, &mut palette).expect("lengths");
    let mut dq = vec![DualQuat::IDENTITY; JOINTS];
    dual_quats_from_matrices(&palette, &mut dq).expect("rigid palette");
    let pars: Vec<u16> = parents.iter().map(|p| p.unwrap_or(0xFFFF)).collect();
    out.record(b"PARS", &pars);
    out.record(b"IBRW", &rows(&inverse_binds));
    out.record(b"IBCL", &cols(&inverse_binds));
    out.record(b"LCRW", &rows(&locals));
    out.record(b"LCCL", &cols(&locals));
    out.record(b"RTRW", &rows(&[root]));
    out.record(b"RTCL", &cols(&[root]));
    out.record(b"WDRW", &rows(&world));
    out.record(b"WDCL", &cols(&world));
    let pal: Vec<f32> = palette.iter().flat_map(|m| m.to_array()).collect();
    out.record(b"PALT", &pal);
    let dual: Vec<f32> = dq.iter().flat_map(|d| d.real.into_iter().chain(d.dual)).collect();
    out.record(b"DUAL", &dual);

    // The mesh: positions in a box, unit normals, unit tangents with handedness ±1.
    let mut v3 = |len: f32| -> Vec<Vec3> {
        (0..VERTICES)
            .map(|_| {
                let v = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
                if len > 0.0 { v.try_normalize().unwrap_or(Vec3::X) * len } else { v * 3.0 }
            })
            .collect()
    };
    let (pos, nrm, tan) = (v3(0.0), v3(1.0), v3(1.0));
    let pos = Vec3Buffer::from_vec3(&pos);
    let nrm = Vec3Buffer::from_vec3(&nrm);
    let tan4: Vec<[f32; 4]> = tan
        .iter()
        .enumerate()
        .map(|(i, t)| [t.x, t.y, t.z, if i % 3 == 0 { -1.0 } else { 1.0 }])
        .collect();
    let tan = Vec4Buffer::from_interleaved(&tan4);
    for (tag, plane) in [
        (b"POSX", pos.x()),
        (b"POSY", pos.y()),
        (b"POSZ", pos.z()),
        (b"NRMX", nrm.x()),
        (b"NRMY", nrm.y()),
        (b"NRMZ", nrm.z()),
        (b"TANX", tan.x()),
        (b"TANY", tan.y()),
        (b"TANZ", tan.z()),
        (b"TANW", tan.w()),
    ] {
        out.record(tag, plane);
    }
    let input = SkinInput::new(pos.planes()).with_normals(nrm.planes()).with_tangents(tan.planes());

    // Every joint type × weight type × slot count; the stream sets and the
    // renormalisation flag rotate through them.
    out.record(b"NCAS", &[2u32 * 3 * 8]);
    let mut case = 0u32;
    for jt in [1u32, 2] {
        for wt in [1u32, 2, 3] {
            for slots in 1..=8 {
                let p = planes(&mut rng, slots);
                let streams = 1 + case % 3;
                let flags = (case / 3) % 2;
                macro_rules! run {
                    ($j:ty, $w:ty) => {
                        config::<$j, $w>(
                            &mut out,
                            &p,
                            [jt, wt],
                            streams,
                            flags,
                            &palette,
                            &dq,
                            &input,
                        )
                    };
                }
                match (jt, wt) {
                    (1, 1) => run!(u8, f32),
                    (1, 2) => run!(u8, Unorm8),
                    (1, _) => run!(u8, Unorm16),
                    (_, 1) => run!(u16, f32),
                    (_, 2) => run!(u16, Unorm8),
                    _ => run!(u16, Unorm16),
                }
                case += 1;
            }
        }
    }
    if let Some(dir) = std::path::Path::new(&path).parent() {
        std::fs::create_dir_all(dir).expect("output directory");
    }
    std::fs::File::create(&path)
        .and_then(|mut f| f.write_all(&out.0))
        .expect("write the golden file");
    println!(
        "golden: {case} cases, {VERTICES} vertices, {JOINTS} joints, {} bytes -> {path}",
        out.0.len()
    );
}
