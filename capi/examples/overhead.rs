//! What calling through the C ABI costs over calling the Rust API: the same mesh, the
//! same buffers, the same process, 10,000 vertices, K = 4, positions + normals (`u16`
//! joints, `f32` weights), the detected backend. The C call goes through a function
//! pointer the optimiser cannot see through, with every check of the C layer (pointers,
//! overlap, the influences' token, `catch_unwind`).
//!
//! ```sh
//! cargo run --release -p skinning-capi --example overhead            # 201 rounds
//! cargo run --release -p skinning-capi --example overhead -- --quick # a smoke run
//! cargo run --release -p skinning-capi --example overhead -- --quick --fixed # 0 vertices only
//! valgrind --tool=callgrind target/release/examples/overhead --count   # instructions
//! ```
//!
//! Rounds interleave the two calls (the order alternates), each timing a batch of
//! calls (about 2 ms); the figure is the median over rounds of the per-round ratio
//! C / Rust, so a noisy neighbour slows both sides of a round alike. The ratio of the
//! two sides' fastest batches is printed beside it (on a loaded machine the least
//! disturbed batch is the best estimate of the cost). A benchmark, not a test:
//! nothing here asserts a time.

use std::hint::black_box;
use std::time::Instant;

use skinning::glam::{Affine3A, Quat, Vec3};
use skinning::*;
use skinning_capi::*;

const VERTICES: usize = 10_000;
const SLOTS: usize = 4;
const JOINTS: usize = 64;

type CSkin = unsafe extern "C" fn(
    *const skinning_joint_matrix,
    usize,
    *const skinning_influences,
    *const skinning_input,
    *const skinning_output,
    skinning_backend,
    skinning_flags,
    *mut skinning_error_info,
) -> skinning_status;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    // Only the fixed cost of a call (for instruction counts under callgrind).
    let fixed_only = std::env::args().any(|a| a == "--fixed");
    // Ten calls of each side and nothing else, for instruction counts under callgrind
    // (`rust_calls` and `c_calls` inclusive).
    let count_only = std::env::args().any(|a| a == "--count");
    let rounds = if quick { 5 } else { 201 };

    // The mesh: a deterministic cloud, four influences a vertex summing to one.
    let mut s = 0x2545_F491_4F6C_DD1Du64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    let pos: Vec<Vec3> =
        (0..VERTICES).map(|_| Vec3::new(next(), next(), next()) * 2.0 - 1.0).collect();
    let nrm: Vec<Vec3> = pos.iter().map(|p| p.normalize_or(Vec3::Z)).collect();
    let joints: Vec<Vec<u16>> = (0..SLOTS)
        .map(|_| (0..VERTICES).map(|_| (next() * JOINTS as f32) as u16 % JOINTS as u16).collect())
        .collect();
    let mut weights: Vec<Vec<f32>> =
        (0..SLOTS).map(|_| (0..VERTICES).map(|_| next() + 0.01).collect()).collect();
    normalize_weights(&mut weights).expect("finite weights");
    let palette: Vec<JointMatrix> = (0..JOINTS)
        .map(|j| {
            let r = Quat::from_rotation_y(j as f32 * 0.1) * Quat::from_rotation_x(j as f32 * 0.05);
            JointMatrix::from(Affine3A::from_rotation_translation(r, Vec3::splat(j as f32 * 0.01)))
        })
        .collect();
    let (rest, normals) = (Vec3Buffer::from_vec3(&pos), Vec3Buffer::from_vec3(&nrm));
    let (mut out_p, mut out_n) = (Vec3Buffer::zeroed(VERTICES), Vec3Buffer::zeroed(VERTICES));

    // The Rust side.
    let infl = Influences::from_planes(&joints, &weights, JOINTS, WeightSumPolicy::DEFAULT)
        .expect("valid");
    let input = SkinInput::new(rest.planes()).with_normals(normals.planes());

    // The C side, on the same planes.
    let mut desc: skinning_influences_desc = zeroed_desc();
    desc.joint_type = SKINNING_JOINT_U16;
    desc.weight_type = SKINNING_WEIGHT_F32;
    (desc.slots, desc.vertex_count, desc.joint_count) = (SLOTS, VERTICES, JOINTS);
    for k in 0..SLOTS {
        desc.joints[k] = joints[k].as_ptr().cast();
        desc.weights[k] = weights[k].as_ptr().cast();
    }
    let mut c_infl = skinning_influences { opaque: [0; 40] };
    // SAFETY: the descriptor points to live planes of the declared types and lengths.
    let status = unsafe { skinning_influences_init(&mut c_infl, &desc, std::ptr::null_mut()) };
    assert_eq!(status, SKINNING_OK);
    let planes3 = |p: &Vec3Buffer| skinning_vec3_planes {
        x: p.x().as_ptr(),
        y: p.y().as_ptr(),
        z: p.z().as_ptr(),
        len: VERTICES,
    };
    let none4 = skinning_vec4_planes {
        x: std::ptr::null(),
        y: std::ptr::null(),
        z: std::ptr::null(),
        w: std::ptr::null(),
        len: 0,
    };
    let c_input =
        skinning_input { positions: planes3(&rest), normals: planes3(&normals), tangents: none4 };
    // One set of output planes for both sides (so both see the same memory layout),
    // reached only through these pointers from here on.
    let ptrs = |p: &mut Vec3Buffer| p.planes_mut().planes_mut().map(|s| s.as_mut_ptr());
    let (op, on) = (ptrs(&mut out_p), ptrs(&mut out_n));
    let mut_planes = |[x, y, z]: [*mut f32; 3]| skinning_vec3_planes_mut { x, y, z, len: VERTICES };
    let none4m = skinning_vec4_planes_mut {
        x: std::ptr::null_mut(),
        y: std::ptr::null_mut(),
        z: std::ptr::null_mut(),
        w: std::ptr::null_mut(),
        len: 0,
    };
    let c_output = skinning_output {
        positions: mut_planes(op),
        normals: mut_planes(on),
        tangents: none4m,
        bounds: std::ptr::null_mut(),
    };
    let view = |[x, y, z]: [*mut f32; 3]| {
        // SAFETY: the planes of `out_p` / `out_n`, `VERTICES` floats each, reached
        // through no other reference while the view lives.
        let s = |p: *mut f32| unsafe { std::slice::from_raw_parts_mut(p, VERTICES) };
        Vec3PlanesMut::new(s(x), s(y), s(z)).expect("equal lengths")
    };
    // SAFETY: as above, read while no view exists.
    let read = |p: *mut f32| unsafe { std::slice::from_raw_parts(p, VERTICES).to_vec() };
    let c_palette: &[skinning_joint_matrix] = bytemuck::cast_slice(&palette);
    let c_skin: CSkin = black_box(skinning_skin_lbs);

    let mut rust_call = |n: usize| {
        for _ in 0..n {
            let mut o = SkinOutput::new(view(op)).with_normals(view(on));
            skin(black_box(&palette), &infl, &input, &mut o, SkinOptions::default())
                .expect("valid");
        }
    };
    let c_call = |n: usize| {
        for _ in 0..n {
            // SAFETY: every pointer is to a live buffer of the length it states; the
            // outputs are the Rust side's buffers, not borrowed while this runs.
            let st = unsafe {
                c_skin(
                    c_palette.as_ptr(),
                    c_palette.len(),
                    &c_infl,
                    &c_input,
                    &c_output,
                    SKINNING_BACKEND_AUTO,
                    0,
                    std::ptr::null_mut(),
                )
            };
            assert_eq!(st, SKINNING_OK);
        }
    };

    if !fixed_only {
        // Same bits first.
        rust_call(1);
        let rust_out = [read(op[0]), read(on[2])];
        c_call(1);
        assert!(rust_out == [read(op[0]), read(on[2])], "C and Rust outputs differ");
        if count_only {
            rust_calls(&mut rust_call, 10);
            c_calls(&c_call, 10);
            return;
        }

        // Batches of about 2 ms (from the fastest of a few trial calls).
        let per_call = (0..20)
            .map(|_| {
                let t = Instant::now();
                rust_call(1);
                t.elapsed().as_secs_f64()
            })
            .fold(f64::MAX, f64::min);
        let batch = ((0.002 / per_call) as usize).max(4);
        let (mut ratios, mut rust_t, mut c_t) = (Vec::new(), Vec::new(), Vec::new());
        for round in 0..rounds {
            let time = |f: &mut dyn FnMut(usize)| {
                let t = Instant::now();
                f(batch);
                t.elapsed().as_secs_f64() / batch as f64
            };
            let (r, c) = if round % 2 == 0 {
                let r = time(&mut rust_call);
                (r, time(&mut |n| c_call(n)))
            } else {
                let c = time(&mut |n| c_call(n));
                (time(&mut rust_call), c)
            };
            ratios.push(c / r);
            rust_t.push(r);
            c_t.push(c);
        }
        let min = |v: &[f64]| v.iter().copied().fold(f64::MAX, f64::min);
        let best = min(&c_t) / min(&rust_t);
        let ratio = median(&mut ratios);
        println!(
            "10k vertices, K=4, P+N, u16/f32, backend {}: Rust {:.1} us/call, C ABI {:.1} us/call \
             (medians; fastest {:.1} / {:.1}); C/Rust: median of {rounds} per-round ratios {ratio:.4}, \
             fastest batches {best:.4} (batches of {batch})",
            Backend::detect(),
            median(&mut rust_t) * 1e6,
            median(&mut c_t) * 1e6,
            min(&rust_t) * 1e6,
            min(&c_t) * 1e6,
        );
    }

    // The fixed cost of one call: an empty mesh, so only validation and dispatch run.
    let empty = Influences::<u16, f32>::new(&[&[]], &[&[]], JOINTS, WeightSumPolicy::DEFAULT)
        .expect("valid");
    desc.vertex_count = 0;
    let mut c_empty = skinning_influences { opaque: [0; 40] };
    // SAFETY: as above, with no vertices.
    let status = unsafe { skinning_influences_init(&mut c_empty, &desc, std::ptr::null_mut()) };
    assert_eq!(status, SKINNING_OK);
    let no3 = Vec3Planes::EMPTY;
    let e_in = SkinInput::new(no3).with_normals(no3);
    let zero3 = skinning_vec3_planes { len: 0, ..c_input.positions };
    let e_cin = skinning_input { positions: zero3, normals: zero3, tangents: none4 };
    let zero3m = skinning_vec3_planes_mut { len: 0, ..c_output.positions };
    let e_cout = skinning_output { positions: zero3m, normals: zero3m, ..c_output };
    let calls = if quick { 20_000 } else { 1_000_000 };
    let (mut fr, mut fc) = (Vec::new(), Vec::new());
    for _ in 0..if quick { 3 } else { 11 } {
        let t = Instant::now();
        for _ in 0..calls {
            let (mut a, mut b, mut c) = ([0f32; 0], [0f32; 0], [0f32; 0]);
            let (mut d, mut e, mut f) = ([0f32; 0], [0f32; 0], [0f32; 0]);
            let mut o = SkinOutput::new(Vec3PlanesMut::new(&mut a, &mut b, &mut c).expect("equal"))
                .with_normals(Vec3PlanesMut::new(&mut d, &mut e, &mut f).expect("equal"));
            skin(black_box(&palette), &empty, &e_in, &mut o, SkinOptions::default())
                .expect("valid");
        }
        fr.push(t.elapsed().as_secs_f64() / calls as f64);
        let t = Instant::now();
        for _ in 0..calls {
            // SAFETY: as above; every stream is empty.
            let st = unsafe {
                c_skin(
                    c_palette.as_ptr(),
                    c_palette.len(),
                    &c_empty,
                    &e_cin,
                    &e_cout,
                    0,
                    0,
                    std::ptr::null_mut(),
                )
            };
            assert_eq!(st, SKINNING_OK);
        }
        fc.push(t.elapsed().as_secs_f64() / calls as f64);
    }
    println!(
        "fixed cost of a call (0 vertices): Rust {:.0} ns, C ABI {:.0} ns",
        median(&mut fr) * 1e9,
        median(&mut fc) * 1e9
    );
}

/// `n` Rust calls, as one function callgrind can count.
#[inline(never)]
fn rust_calls(f: &mut dyn FnMut(usize), n: usize) {
    f(n)
}

/// `n` C ABI calls, as one function callgrind can count.
#[inline(never)]
fn c_calls(f: &dyn Fn(usize), n: usize) {
    f(n)
}

/// A zeroed descriptor (every pointer NULL, every count 0): the C way to start one.
fn zeroed_desc() -> skinning_influences_desc {
    skinning_influences_desc {
        joint_type: 0,
        weight_type: 0,
        slots: 0,
        vertex_count: 0,
        joint_count: 0,
        weight_sums: SKINNING_WEIGHT_SUMS_DEFAULT,
        tolerance: 0.0,
        joints: [std::ptr::null(); SKINNING_MAX_INFLUENCES],
        weights: [std::ptr::null(); SKINNING_MAX_INFLUENCES],
    }
}
