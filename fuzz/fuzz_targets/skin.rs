//! Untrusted skinning: arbitrary bytes become a vertex count, 0…9 influence slots of
//! every joint type (`u8`, `u16`) and weight type (`f32`, `Unorm8`, `Unorm16`), a
//! palette, optional normals and tangents and the options, pushed through the
//! validating API (`Influences::new`, `Vec3Planes::new`, …, `Backend::skin`, `skin`).
//!
//! Checked on every input:
//! * nothing panics;
//! * `Influences::new` returns exactly the documented first error, or succeeds with the
//!   right `len`, `slots` and `max_joint`;
//! * a `skin` call fails exactly when some stream length, missing input or the palette
//!   justifies it, every backend (and `skin`) with the same error, and then no output
//!   plane is touched (all are prefilled with a sentinel);
//! * on success every available backend and `skin` write every requested output
//!   element with the bits of the arithmetic contract (a reference model, so scalar is
//!   checked too, and an element left unwritten shows up as the sentinel), tangent w
//!   copied bit for bit, and no unrequested plane touched;
//! * unavailable backends report `BackendUnavailable` and write nothing;
//! * with `FLAG_DQS` all of the above for dual quaternion skinning: each palette entry's
//!   first eight floats become a `DualQuat`, and the model is the DQS contract;
//! * the box every call asks for (`SkinOutput::with_bounds`) is exactly the NaN-skipping
//!   min/max of the positions written (zeros as `+0.0`), and is untouched on error;
//! * the same call cut in two at a vertex the flags pick, through the sub-range views
//!   (`Influences::split_at`, `SkinInput::slice`, `SkinOutput::split_at`), writes the
//!   same values and its merged boxes give the same box bits;
//! * the same call into an interleaved vertex buffer (`skin_vertex_buffer`, a layout the
//!   flags pick, with gaps) writes the same bits and box, and no byte outside the
//!   layout's attributes.
//!
//! Every plane (inputs, outputs, joints, weights, the palette) is its own heap block of
//! exactly its length, so a read or write past its end is caught by AddressSanitizer.
//!
//! # Input encoding (little-endian; reads past the end give zeros)
//! ```text
//! u8   types: bit 0 = u16 joints; (types >> 1) % 3 = f32 / Unorm8 / Unorm16 weights
//! u8   n = byte % 101 vertices
//! u8   slots = byte % 10 (0 and 9 are invalid on purpose)
//! u16  flags (see the FLAG_ constants)
//! u16  joint_count (usize::MAX with FLAG_HUGE_JOINT_COUNT)
//! u16  palette length, mod 300 (mod 65,537 with FLAG_BIG_PALETTE)
//! u8   d = byte % 9 distinct palette matrices, then d × 12 floats (rows of [K | t]):
//!      raw f32 with FLAG_RAW_PALETTE, else small (i16 / 256). palette[i] is
//!      mats[i % d] with i·(r + 1)/64 added to row r's t, so every entry differs
//!      (d = 0: pure translations by i)
//! [f32 tolerance, if FLAG_CUSTOM_TOLERANCE]
//! [u8 which = byte % 43, u8 sign, if FLAG_PERTURB: one plane one element longer
//!  (sign bit 0 clear) or shorter; see `Perturb`]
//! per slot: joint plane (u8 or u16 each; reduced mod joint_count + 1 unless
//!           FLAG_RAW_JOINTS), then per slot: weight plane (raw f32 bits with
//!           FLAG_RAW_WEIGHTS, else byte / 255; u8 / u16 for the quantised types)
//! 10 input planes: positions x y z, normals x y z, tangents x y z w (raw f32 with
//!           FLAG_RAW_VERTICES, else small)
//! ```
#![no_main]

use libfuzzer_sys::fuzz_target;
use skinning::*;
use skinning_fuzz::model::{self, CallShape, Vertices};
use skinning_fuzz::{
    Bytes, FuzzJoint, FuzzWeight, assert_result, exact, exact_filled, same, same_error, untouched,
};

const FLAG_SUM_CHECKED: u16 = 1 << 0;
const FLAG_CUSTOM_TOLERANCE: u16 = 1 << 1;
const FLAG_NORMALS_IN: u16 = 1 << 2;
const FLAG_NORMALS_OUT: u16 = 1 << 3;
const FLAG_TANGENTS_IN: u16 = 1 << 4;
const FLAG_TANGENTS_OUT: u16 = 1 << 5;
const FLAG_RENORMALIZE: u16 = 1 << 6;
const FLAG_PERTURB: u16 = 1 << 7;
const FLAG_RAW_JOINTS: u16 = 1 << 8;
const FLAG_RAW_WEIGHTS: u16 = 1 << 9;
const FLAG_RAW_PALETTE: u16 = 1 << 10;
const FLAG_RAW_VERTICES: u16 = 1 << 11;
const FLAG_HUGE_JOINT_COUNT: u16 = 1 << 12;
const FLAG_BIG_PALETTE: u16 = 1 << 13;
const FLAG_DQS: u16 = 1 << 14;

/// Two sentinels, alternated between runs: an element a backend forgot to write keeps
/// one of them, which no reference value matches (and the two runs then disagree).
const SENTINELS: [f32; 2] = [f32::from_bits(0x7f12_3456), f32::from_bits(0xc2bd_cafe)];

/// Which plane gets one element more or less: 0..8 joint plane k, 8..16 weight plane k,
/// 16..26 one input plane, 26..36 one output plane, 36..39 a whole input stream
/// (positions, normals, tangents), 39..42 a whole output stream, 42 one weight plane
/// too many or too few (slot count mismatch).
#[derive(Clone, Copy)]
struct Perturb {
    which: usize,
    longer: bool,
}

impl Perturb {
    fn len(self, target: usize, n: usize) -> usize {
        if self.which != target {
            n
        } else if self.longer || n == 0 {
            n + 1
        } else {
            n - 1
        }
    }
    /// Length of input (`out == false`) or output plane `i` of the ten.
    fn plane(self, out: bool, i: usize, n: usize) -> usize {
        let (single, stream) = if out { (26, 39) } else { (16, 36) };
        let s = stream + [0, 0, 0, 1, 1, 1, 2, 2, 2, 2][i];
        self.len(s, self.len(single + i, n))
    }
}

fn palette_from(b: &mut Bytes<'_>, len: usize, raw: bool) -> Box<[JointMatrix]> {
    let d = usize::from(b.u8() % 9);
    let mats: Vec<[[f32; 4]; 3]> =
        (0..d).map(|_| core::array::from_fn(|_| core::array::from_fn(|_| b.float(raw)))).collect();
    exact((0..len).map(|i| {
        let mut rows = mats.get(i % d.max(1)).copied().unwrap_or(JointMatrix::IDENTITY.rows);
        for (r, row) in rows.iter_mut().enumerate() {
            row[3] += (i * (r + 1)) as f32 / 64.0;
        }
        JointMatrix::from_rows(rows)
    }))
}

fn run<J: FuzzJoint, W: FuzzWeight>(b: &mut Bytes<'_>) {
    let n = usize::from(b.u8() % 101);
    let slots = usize::from(b.u8() % 10);
    let flags = b.u16();
    let has = |f: u16| flags & f != 0;
    let joint_count = usize::from(b.u16());
    let joint_count = if has(FLAG_HUGE_JOINT_COUNT) { usize::MAX } else { joint_count };
    // Small palettes unless asked: building 65,536 entries costs every execution.
    let palette_len = usize::from(b.u16()) % if has(FLAG_BIG_PALETTE) { 65_537 } else { 300 };
    let palette = palette_from(b, palette_len, has(FLAG_RAW_PALETTE));
    // DQS: the same entries' first eight floats as dual quaternions (any values: the
    // contract holds for every input).
    let dq: Option<Box<[DualQuat]>> = has(FLAG_DQS).then(|| {
        exact(palette.iter().map(|m| {
            let e = m.to_array();
            DualQuat { real: [e[0], e[1], e[2], e[3]], dual: [e[4], e[5], e[6], e[7]] }
        }))
    });
    let policy = match (has(FLAG_SUM_CHECKED), has(FLAG_CUSTOM_TOLERANCE)) {
        (false, _) => WeightSumPolicy::Unchecked,
        (true, false) => WeightSumPolicy::DEFAULT,
        (true, true) => WeightSumPolicy::NearOne { tolerance: b.f32() },
    };
    let perturb = if has(FLAG_PERTURB) {
        Perturb { which: usize::from(b.u8() % 43), longer: b.u8() & 1 == 0 }
    } else {
        Perturb { which: usize::MAX, longer: false }
    };

    // Influence planes, each its own exactly sized block.
    let modulus = joint_count.saturating_add(1);
    let joints: Vec<Box<[J]>> = (0..slots)
        .map(|k| {
            exact((0..perturb.len(k, n)).map(|_| {
                let j = J::read(b);
                if has(FLAG_RAW_JOINTS) { j } else { J::wrap(j.index() % modulus) }
            }))
        })
        .collect();
    let weight_slots = if perturb.which == 42 {
        if perturb.longer || slots == 0 { slots + 1 } else { slots - 1 }
    } else {
        slots
    };
    let weights: Vec<Box<[W]>> = (0..weight_slots)
        .map(|k| exact((0..perturb.len(8 + k, n)).map(|_| W::read(b, has(FLAG_RAW_WEIGHTS)))))
        .collect();
    let inputs: Vec<Box<[f32]>> = (0..10)
        .map(|i| exact((0..perturb.plane(false, i, n)).map(|_| b.float(has(FLAG_RAW_VERTICES)))))
        .collect();

    let jp: Vec<&[J]> = joints.iter().map(|p| &p[..]).collect();
    let wp: Vec<&[W]> = weights.iter().map(|p| &p[..]).collect();
    let result = Influences::new(&jp, &wp, joint_count, policy);
    let expected = model::influences_error(&jp, &wp, joint_count, policy);
    assert_result("Influences::new", &result, &expected);
    let Ok(infl) = result else { return };
    assert_eq!((infl.len(), infl.slots(), infl.max_joint()), (n, slots, model::max_joint(&jp)));
    assert!(infl.get(n, 0).is_none() && infl.get(0, slots).is_none());
    if n > 0 {
        let (j, w) = infl.get(n - 1, slots - 1).expect("in range");
        assert!(j == jp[slots - 1][n - 1] && same(w.to_f32(), wp[slots - 1][n - 1].to_f32()));
    }

    // Views of the input streams; a plane of another length is PlaneMismatch.
    let p = |i: usize| &inputs[i][..];
    let vec3 = |i: usize| {
        let r = Vec3Planes::new(p(i), p(i + 1), p(i + 2));
        check_planes(&r, [p(i).len(), p(i + 1).len(), p(i + 2).len()]);
        r.ok()
    };
    let Some(positions) = vec3(0) else { return };
    let mut input = SkinInput::new(positions);
    if has(FLAG_NORMALS_IN) {
        let Some(nrm) = vec3(3) else { return };
        input = input.with_normals(nrm);
    }
    if has(FLAG_TANGENTS_IN) {
        let r = Vec4Planes::new(p(6), p(7), p(8), p(9));
        check_planes(&r, [p(6).len(), p(7).len(), p(8).len(), p(9).len()]);
        let Ok(tan) = r else { return };
        input = input.with_tangents(tan);
    }
    let (nrm_out, tan_out) = (has(FLAG_NORMALS_OUT), has(FLAG_TANGENTS_OUT));
    let out_lens: [usize; 10] = core::array::from_fn(|i| perturb.plane(true, i, n));
    let differ =
        |r: core::ops::Range<usize>| out_lens[r.clone()].iter().any(|&l| l != out_lens[r.start]);
    if differ(0..3) || (nrm_out && differ(3..6)) || (tan_out && differ(6..10)) {
        // A mismatched output plane cannot even form a view: check that, then stop.
        let mut o: Vec<Box<[f32]>> = out_lens.iter().map(|&l| exact_filled(0.0, l)).collect();
        let [o0, o1, o2, o3, o4, o5, o6, o7, o8, o9] = &mut o[..] else { unreachable!() };
        let l = [o0.len(), o1.len(), o2.len()];
        check_planes(&Vec3PlanesMut::new(o0, o1, o2), l);
        let l = [o3.len(), o4.len(), o5.len()];
        check_planes(&Vec3PlanesMut::new(o3, o4, o5), l);
        let l = [o6.len(), o7.len(), o8.len(), o9.len()];
        check_planes(&Vec4PlanesMut::new(o6, o7, o8, o9), l);
        return;
    }

    // Why a skin call may fail: any of these, and only these (the model, from the docs).
    let reasons = model::skin_errors(&CallShape {
        vertices: n,
        max_joint: model::max_joint(&jp),
        palette_len: palette.len(),
        positions: p(0).len(),
        normals: input.normals.map(|_| p(3).len()),
        tangents: input.tangents.map(|_| p(6).len()),
        out_positions: out_lens[0],
        out_normals: nrm_out.then_some(out_lens[3]),
        out_tangents: tan_out.then_some(out_lens[6]),
    });
    let opts = SkinOptions::default().with_renormalize(has(FLAG_RENORMALIZE));
    let expected = reasons.is_empty().then(|| {
        let vertices = Vertices {
            positions: [p(0), p(1), p(2)],
            normals: nrm_out.then(|| [p(3), p(4), p(5)]),
            tangents: tan_out.then(|| [p(6), p(7), p(8), p(9)]),
        };
        match &dq {
            Some(dq) => model::skin_dq(dq, &jp, &wp, &vertices, opts.renormalize).into_planes(),
            None => model::skin(&palette, &jp, &wp, &vertices, opts.renormalize).into_planes(),
        }
    });

    let mut first_error: Option<Error> = None;
    // Every backend, available or not, then `skin` (the detected backend).
    let candidates = Backend::ALL.into_iter().map(Some).chain([None]);
    for (run, backend) in candidates.enumerate() {
        let sentinel = SENTINELS[run % 2];
        let name = backend.map_or("skin()", Backend::name);
        let mut out: Vec<Box<[f32]>> =
            out_lens.iter().map(|&l| exact_filled(sentinel, l)).collect();
        let mut aabb = Aabb { min: glam::Vec3::splat(sentinel), max: glam::Vec3::splat(sentinel) };
        let result = {
            let [o0, o1, o2, o3, o4, o5, o6, o7, o8, o9] = &mut out[..] else { unreachable!() };
            let mut output = SkinOutput::new(Vec3PlanesMut::new(o0, o1, o2).expect("equal"))
                .with_bounds(&mut aabb);
            if nrm_out {
                output = output.with_normals(Vec3PlanesMut::new(o3, o4, o5).expect("equal"));
            }
            if tan_out {
                output = output.with_tangents(Vec4PlanesMut::new(o6, o7, o8, o9).expect("equal"));
            }
            match (backend, &dq) {
                (Some(bk), None) => bk.skin(&palette, &infl, &input, &mut output, opts),
                (Some(bk), Some(dq)) => bk.skin(dq, &infl, &input, &mut output, opts),
                (None, None) => skin(&palette, &infl, &input, &mut output, opts),
                (None, Some(dq)) => skin(dq, &infl, &input, &mut output, opts),
            }
        };
        if let Some(bk) = backend
            && !bk.is_available()
        {
            assert_eq!(result, Err(Error::BackendUnavailable { backend: bk.name() }), "{name}");
            assert!(
                out.iter().all(|o| untouched(o, sentinel)),
                "{name}: written while unavailable"
            );
            continue;
        }
        match (&result, &expected) {
            (Err(e), None) => {
                assert!(
                    reasons.iter().any(|r| same_error(r, e)),
                    "{name}: {e:?}, not one of {reasons:?}"
                );
                match &first_error {
                    None => first_error = Some(*e),
                    Some(f) => {
                        assert!(same_error(f, e), "{name}: {e:?}, another backend gave {f:?}")
                    }
                }
                assert!(
                    out.iter().all(|o| untouched(o, sentinel)),
                    "{name}: output written on error {e:?}"
                );
                assert!(untouched(&aabb.min.to_array(), sentinel), "{name}: box written on error");
            }
            (Ok(()), Some(want)) => {
                for (i, (o, w)) in out.iter().zip(want).enumerate() {
                    match w {
                        None => {
                            assert!(untouched(o, sentinel), "{name}: unrequested plane {i} written")
                        }
                        // Tangent w is copied bit for bit, NaN payloads included.
                        Some(w) if i == 9 => {
                            for (v, (a, b)) in o.iter().zip(w).enumerate() {
                                assert_eq!(
                                    a.to_bits(),
                                    b.to_bits(),
                                    "{name}: tangent w of vertex {v}"
                                );
                            }
                        }
                        Some(w) => {
                            for (v, (&a, &b)) in o.iter().zip(w).enumerate() {
                                assert!(
                                    same(a, b),
                                    "{name}: plane {i}, vertex {v}: {a:e} ({:#x}), contract gives {b:e} ({:#x})",
                                    a.to_bits(),
                                    b.to_bits()
                                );
                            }
                        }
                    }
                }
                assert_eq!(box_bits(&aabb), expected_box(&out), "{name}: box");
                let bk = backend.unwrap_or_else(Backend::detect);
                let cut = usize::from(flags).wrapping_mul(31) % (n + 1);
                let (pieces, merged) = match &dq {
                    None => skin_cut(
                        bk, cut, &palette, &infl, &input, &out_lens, nrm_out, tan_out, opts,
                    ),
                    Some(dq) => {
                        skin_cut(bk, cut, dq, &infl, &input, &out_lens, nrm_out, tan_out, opts)
                    }
                };
                for (i, (a, b)) in out.iter().zip(&pieces).enumerate() {
                    if want[i].is_some() {
                        assert!(
                            a.iter().zip(b.iter()).all(|(&x, &y)| same(x, y)),
                            "{name}: cut at {cut}: plane {i}"
                        );
                    }
                }
                assert_eq!(box_bits(&merged), expected_box(&out), "{name}: cut at {cut}: box");
                let (vb, vb_box) = match &dq {
                    None => skin_vb(bk, flags, &palette, &infl, &input, nrm_out, tan_out, opts),
                    Some(dq) => skin_vb(bk, flags, dq, &infl, &input, nrm_out, tan_out, opts),
                };
                for (i, (a, b)) in out.iter().zip(&vb).enumerate() {
                    if want[i].is_some() {
                        assert!(
                            a.iter().zip(b.iter()).all(|(&x, &y)| x.to_bits() == y.to_bits()),
                            "{name}: vertex buffer: plane {i}"
                        );
                    }
                }
                assert_eq!(box_bits(&vb_box), expected_box(&out), "{name}: vertex buffer: box");
            }
            (Ok(()), None) => {
                panic!("{name}: Ok, but the call should fail with one of {reasons:?}")
            }
            (Err(e), Some(_)) => panic!("{name}: {e:?}, but the call is valid"),
        }
    }
}

/// The box the crate documents for the positions in `out[0..3]`: per axis the least and
/// greatest value that is not NaN (`±∞` when none), zeros as `+0.0`; as bits.
fn expected_box(out: &[Box<[f32]>]) -> [u32; 6] {
    let axis = |p: &[f32], least: bool| {
        let v = p.iter().copied().filter(|v| !v.is_nan()).fold(
            if least { f32::INFINITY } else { f32::NEG_INFINITY },
            |m, v| {
                if (least && v < m) || (!least && v > m) { v } else { m }
            },
        );
        if v == 0.0 { 0 } else { v.to_bits() }
    };
    core::array::from_fn(|i| axis(&out[i % 3], i < 3))
}

fn box_bits(b: &Aabb) -> [u32; 6] {
    let [a, c] = [b.min.to_array(), b.max.to_array()];
    [a[0], a[1], a[2], c[0], c[1], c[2]].map(f32::to_bits)
}

/// The call again as two pieces split at `cut`, each with its own box; the outputs and
/// the merged box.
#[allow(clippy::too_many_arguments)]
fn skin_cut<P: PaletteEntry, J: FuzzJoint, W: FuzzWeight>(
    bk: Backend,
    cut: usize,
    palette: &[P],
    infl: &Influences<'_, J, W>,
    input: &SkinInput<'_>,
    out_lens: &[usize; 10],
    nrm_out: bool,
    tan_out: bool,
    opts: SkinOptions,
) -> (Vec<Box<[f32]>>, Aabb) {
    let mut out: Vec<Box<[f32]>> = out_lens.iter().map(|&l| exact_filled(0.0, l)).collect();
    let [o0, o1, o2, o3, o4, o5, o6, o7, o8, o9] = &mut out[..] else { unreachable!() };
    let mut output = SkinOutput::new(Vec3PlanesMut::new(o0, o1, o2).expect("equal"));
    if nrm_out {
        output = output.with_normals(Vec3PlanesMut::new(o3, o4, o5).expect("equal"));
    }
    if tan_out {
        output = output.with_tangents(Vec4PlanesMut::new(o6, o7, o8, o9).expect("equal"));
    }
    let n = infl.len();
    let (head, tail) = output.split_at(cut).expect("cut within the mesh");
    let (ih, it) = infl.split_at(cut).expect("cut within the mesh");
    let mut boxes = [Aabb::EMPTY; 2];
    let [b0, b1] = &mut boxes;
    for (mut o, i, r, bx) in [(head, ih, 0..cut, b0), (tail, it, cut..n, b1)] {
        let inp = input.slice(r).expect("cut within the mesh");
        o = o.with_bounds(bx);
        bk.skin(palette, &i, &inp, &mut o, opts).expect("the whole call succeeded");
    }
    (out, boxes[0].merge(boxes[1]))
}

/// The call again into an interleaved vertex buffer (its own heap block of exactly
/// `n × stride` bytes, prefilled with a marker byte) whose layout the flags pick:
/// position, normal and tangent at offsets with gaps between and after them. Returns
/// the attributes read back as planes (in `out`'s order) and the box; checks that no
/// other byte was written.
#[allow(clippy::too_many_arguments)]
fn skin_vb<P: PaletteEntry, J: FuzzJoint, W: FuzzWeight>(
    bk: Backend,
    flags: u16,
    palette: &[P],
    infl: &Influences<'_, J, W>,
    input: &SkinInput<'_>,
    nrm_out: bool,
    tan_out: bool,
    opts: SkinOptions,
) -> (Vec<Vec<f32>>, Aabb) {
    let gap = usize::from(flags >> 8) % 5;
    let mut at = gap;
    let mut next = |on: bool, size: usize| {
        on.then(|| {
            let o = at;
            at += size + gap;
            o
        })
    };
    // Tangent first, then position, then normal: not the planar order.
    let tangent = next(tan_out, 16);
    let position = next(true, 12).expect("always");
    let normal = next(nrm_out, 12);
    let layout = VertexLayout { stride: at + gap, position, normal, tangent };
    let n = infl.len();
    let mut bytes = vec![0xC3u8; n * layout.stride].into_boxed_slice();
    let mut bounds = Aabb::EMPTY;
    let mut output = VertexBufferOutput::new(&mut bytes, layout).with_bounds(&mut bounds);
    bk.skin_vertex_buffer(palette, infl, input, &mut output, opts)
        .expect("the planar call succeeded");
    let mut planes = vec![Vec::new(); 10];
    let mut mine = vec![false; layout.stride];
    let attrs = [(Some(position), 0, 3), (normal, 3, 3), (tangent, 6, 4)];
    for (o, first, count) in attrs {
        let Some(o) = o else { continue };
        mine[o..o + 4 * count].fill(true);
        for c in 0..count {
            planes[first + c] = bytes
                .chunks_exact(layout.stride)
                .map(|v| f32::from_ne_bytes(v[o + 4 * c..o + 4 * c + 4].try_into().expect("4")))
                .collect();
        }
    }
    for (v, vertex) in bytes.chunks_exact(layout.stride).enumerate() {
        for (i, (&b, &m)) in vertex.iter().zip(&mine).enumerate() {
            assert!(m || b == 0xC3, "vertex buffer: vertex {v} byte {i} written");
        }
    }
    (planes, bounds)
}

/// A plane view constructor's result: what the model says planes of these lengths give.
fn check_planes<T: core::fmt::Debug, const N: usize>(r: &Result<T, Error>, lens: [usize; N]) {
    assert_result("plane view", r, &model::plane_error(&lens));
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let types = b.u8();
    match (types & 1, (types >> 1) % 3) {
        (0, 0) => run::<u8, f32>(&mut b),
        (0, 1) => run::<u8, Unorm8>(&mut b),
        (0, _) => run::<u8, Unorm16>(&mut b),
        (_, 0) => run::<u16, f32>(&mut b),
        (_, 1) => run::<u16, Unorm8>(&mut b),
        (_, _) => run::<u16, Unorm16>(&mut b),
    }
});
