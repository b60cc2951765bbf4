//! Conversions from interleaved (glTF-style) data into the SoA planes the kernel reads:
//! joints `[u8; N]` / `[u16; N]` and weights `[f32; N]` / `[Unorm8; N]` /
//! `[Unorm16; N]` for N = 0…9 (0 and 9 invalid) through `deinterleave_slots`,
//! `InfluenceBuffer::from_interleaved::<N>`, `InfluenceBuffer::from_gltf` (zero to
//! three sets of four), `InfluenceBuffer::from_planes`, then `normalize_weights` and
//! `InfluenceBuffer::normalize`; plus the vector buffers' interleave/deinterleave.
//!
//! Checked on every input:
//! * nothing panics, and every fallible call returns exactly the documented first
//!   error (its outputs, prefilled with a sentinel, untouched);
//! * on success the planes hold exactly the interleaved input, plane-major
//!   (`plane[k][v] = src[v][k]`), and the three constructors agree with each other;
//! * after normalisation quantised weights sum to exactly 255 / 65535 per vertex
//!   (largest remainder: each within one unit of its exact share, unchanged when the
//!   sum was already exact), `f32` weights to 1 within 1e-5 and in proportion; an
//!   all-zero vertex becomes `[1, 0, …]`; joints are unchanged, and the normalised
//!   buffer passes the default weight-sum check.
//!
//! # Input encoding (little-endian; reads past the end give zeros)
//! ```text
//! u8   types: bit 0 = u16 joints; (types >> 1) % 3 = f32 / Unorm8 / Unorm16 weights
//! u8   N = byte % 10 slots per vertex
//! u8   n = byte % 65 vertices
//! u16  flags (see the FLAG_ constants; bits 5–6 = number of glTF sets, 0…3)
//! u16  joint_count (usize::MAX with FLAG_HUGE_JOINT_COUNT)
//! [f32 tolerance, if FLAG_CUSTOM_TOLERANCE]
//! u8   which = byte % 10 length to get wrong (0 none, see `Perturb`), u8 sign
//! n × 8 joints (u8 or u16; reduced mod joint_count + 1 unless FLAG_RAW_JOINTS),
//!      vertex-major: vertex v's slots 0..8
//! n × 8 weights (raw f32 bits with FLAG_RAW_WEIGHTS, else byte / 255; u8 / u16)
//! u8   m = byte % 9 vectors: each u8 raw flag + 4 floats (raw or i16 / 256)
//! ```
#![no_main]

use glam::Vec3;
use libfuzzer_sys::fuzz_target;
use skinning::*;
use skinning_fuzz::model;
use skinning_fuzz::{Bytes, FuzzJoint, FuzzWeight, assert_result, exact, exact_filled, same_slice};

const FLAG_SUM_CHECKED: u16 = 1 << 0;
const FLAG_CUSTOM_TOLERANCE: u16 = 1 << 1;
const FLAG_RAW_WEIGHTS: u16 = 1 << 2;
const FLAG_RAW_JOINTS: u16 = 1 << 3;
const FLAG_HUGE_JOINT_COUNT: u16 = 1 << 4;
const SETS_SHIFT: u16 = 5;

const SENTINEL: f32 = f32::from_bits(0x7f12_3456);

/// One length made wrong by one element: 1 `deinterleave_slots` outputs, 2 the weight
/// groups of `from_interleaved`, 3 set 0's weights and 4 the last set's joints in
/// `from_gltf`, 5 the joint and 6 the weight vector of `from_planes`, 7 the last plane
/// given to `normalize_weights`, 8 the source of `deinterleave_from`, 9 the destination
/// of `interleave_into`.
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

struct Input<J, W> {
    n: usize,
    sets: usize,
    joint_count: usize,
    policy: WeightSumPolicy,
    perturb: Perturb,
    /// Vertex-major, eight slots per vertex.
    joints: Vec<J>,
    weights: Vec<W>,
    vectors: Vec<[f32; 4]>,
}

impl<J: FuzzJoint, W: FuzzWeight> Input<J, W> {
    fn joint(&self, v: usize, k: usize) -> J {
        if v < self.n && k < 8 { self.joints[v * 8 + k] } else { J::default() }
    }
    fn weight(&self, v: usize, k: usize) -> W {
        if v < self.n && k < 8 { self.weights[v * 8 + k] } else { W::default() }
    }
    /// `len` interleaved groups of `N` (past the pool: defaults), exactly allocated.
    fn groups<T, const N: usize>(
        &self,
        len: usize,
        f: impl Fn(usize, usize) -> T,
    ) -> Box<[[T; N]]> {
        exact((0..len).map(|v| core::array::from_fn(|k| f(v, k))))
    }
}

fn decode<J: FuzzJoint, W: FuzzWeight>(b: &mut Bytes<'_>) -> (usize, Input<J, W>) {
    let slots = usize::from(b.u8() % 10);
    let n = usize::from(b.u8() % 65);
    let flags = b.u16();
    let has = |f: u16| flags & f != 0;
    let joint_count = usize::from(b.u16());
    let joint_count = if has(FLAG_HUGE_JOINT_COUNT) { usize::MAX } else { joint_count };
    let policy = match (has(FLAG_SUM_CHECKED), has(FLAG_CUSTOM_TOLERANCE)) {
        (false, _) => WeightSumPolicy::Unchecked,
        (true, false) => WeightSumPolicy::DEFAULT,
        (true, true) => WeightSumPolicy::NearOne { tolerance: b.f32() },
    };
    let perturb = Perturb { which: b.u8() % 10, longer: b.u8() & 1 == 0 };
    let modulus = joint_count.saturating_add(1);
    let joints = (0..n * 8)
        .map(|_| {
            let j = J::read(b);
            if has(FLAG_RAW_JOINTS) { j } else { J::wrap(j.index() % modulus) }
        })
        .collect();
    let weights = (0..n * 8).map(|_| W::read(b, has(FLAG_RAW_WEIGHTS))).collect();
    let vectors = (0..b.u8() % 9)
        .map(|_| {
            let raw = b.u8() & 1 != 0;
            core::array::from_fn(|_| b.float(raw))
        })
        .collect();
    let sets = usize::from(flags >> SETS_SHIFT & 3);
    (slots, Input { n, sets, joint_count, policy, perturb, joints, weights, vectors })
}

fn joints_same<J: JointIndex + PartialEq>(a: &[J], b: &[J]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x == y)
}

fn weights_same<W: FuzzWeight>(a: &[W], b: &[W]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.bits() == y.bits())
}

fn buffers_same<J: FuzzJoint, W: FuzzWeight>(
    a: &InfluenceBuffer<J, W>,
    b: &InfluenceBuffer<J, W>,
) -> bool {
    (a.len(), a.slots()) == (b.len(), b.slots())
        && joints_same(a.joints(), b.joints())
        && weights_same(a.weights(), b.weights())
}

/// The buffer holds exactly `joints` / `weights` (plane-major, `slots` planes of `n`).
fn check_buffer<J: FuzzJoint, W: FuzzWeight>(
    what: &str,
    buf: &InfluenceBuffer<J, W>,
    joints: &[J],
    weights: &[W],
    slots: usize,
    n: usize,
) {
    assert_eq!((buf.len(), buf.slots(), buf.is_empty()), (n, slots, n == 0), "{what}");
    assert!(joints_same(buf.joints(), joints), "{what}: joint planes differ from the input");
    assert!(weights_same(buf.weights(), weights), "{what}: weight planes differ from the input");
    let view = buf.view();
    assert_eq!((view.len(), view.slots()), (n, slots), "{what}: view");
    let jp: Vec<&[J]> = if n == 0 { vec![&[]; slots] } else { joints.chunks(n).collect() };
    assert_eq!(view.max_joint(), model::max_joint(&jp), "{what}: view max_joint");
    for (k, (a, b)) in view.joint_planes().iter().zip(&jp).enumerate() {
        assert!(joints_same(a, b), "{what}: view joint plane {k}");
    }
}

/// One vertex after normalisation: quantised weights add up to exactly MAX, each
/// within one unit of its exact share (unchanged if the sum was already MAX); `f32`
/// weights sum to 1 within 1e-5, each its share of the sum; all-zero → `[1, 0, …]`.
fn check_normalized<W: FuzzWeight>(what: &str, v: usize, before: &[W], after: &[W]) {
    match W::MAX {
        Some(max) => {
            let sum: u64 = before.iter().map(|w| w.bits()).sum();
            let got: Vec<u64> = after.iter().map(|w| w.bits()).collect();
            assert_eq!(got.iter().sum::<u64>(), max, "{what}: vertex {v}: {before:?} → {after:?}");
            if sum == 0 {
                assert!(
                    got[0] == max && got[1..].iter().all(|&q| q == 0),
                    "{what}: vertex {v}: zero → {got:?}"
                );
            } else if sum == max {
                assert!(
                    weights_same(before, after),
                    "{what}: vertex {v}: exact {before:?} changed to {after:?}"
                );
            } else {
                for (w, &q) in before.iter().zip(&got) {
                    let floor = w.bits() * max / sum;
                    assert!(
                        q == floor || q == floor + 1,
                        "{what}: vertex {v}: {before:?} → {got:?}"
                    );
                }
            }
        }
        None => {
            let b: Vec<f64> = before.iter().map(|w| f64::from(w.to_f32())).collect();
            let a: Vec<f32> = after.iter().map(|w| w.to_f32()).collect();
            if b.iter().all(|&w| w == 0.0) {
                let want: Vec<f32> = (0..a.len()).map(|k| if k == 0 { 1.0 } else { 0.0 }).collect();
                assert!(same_slice(&a, &want), "{what}: vertex {v}: zero → {a:?}");
                return;
            }
            let sum: f64 = b.iter().sum();
            let total: f64 = a.iter().map(|&w| f64::from(w)).sum();
            assert!(
                (total - 1.0).abs() <= 1e-5,
                "{what}: vertex {v}: {b:?} → {a:?} sums to {total}"
            );
            for (&w, &x) in b.iter().zip(&a) {
                let share = w / sum;
                let err = (f64::from(x) - share).abs();
                assert!(
                    x >= 0.0 && err <= 16.0 * f64::from(f32::EPSILON) * share + 1e-38,
                    "{what}: vertex {v}: {b:?} → {a:?}"
                );
            }
        }
    }
}

/// `normalize_weights` as documented: the slot count, then each plane's length against
/// plane 0, then the first non-finite or negative weight (vertex by vertex, slots in
/// order).
fn expected_normalize<W: Weight>(planes: &[&mut [W]]) -> Option<Error> {
    let slots = planes.len();
    if slots == 0 || slots > MAX_INFLUENCES {
        return Some(Error::InfluenceCount { found: slots });
    }
    let len = planes[0].len();
    for (slot, p) in planes.iter().enumerate() {
        if p.len() != len {
            return Some(Error::LengthMismatch {
                stream: Stream::Weights { slot },
                expected: len,
                found: p.len(),
            });
        }
    }
    for vertex in 0..len {
        for (slot, p) in planes.iter().enumerate() {
            let value = p[vertex].to_f32();
            if !value.is_finite() {
                return Some(Error::WeightNotFinite { vertex, slot, value });
            }
            if value < 0.0 {
                return Some(Error::WeightNegative { vertex, slot, value });
            }
        }
    }
    None
}

/// The calls whose slot count is a const generic, for one `N`: everything else is
/// checked by `run` with the width as a plain number (one instance per type pair, not per
/// `N`, keeps the build small).
struct Interleaved<J, W> {
    deinterleave_joints: (Result<(), Error>, Box<[J]>),
    deinterleave_weights: (Result<(), Error>, Box<[W]>),
    from_interleaved: Result<InfluenceBuffer<J, W>, Error>,
    weight_groups: usize,
}

fn interleaved<J: FuzzJoint, W: FuzzWeight, const N: usize>(
    inp: &Input<J, W>,
) -> Interleaved<J, W> {
    let (n, p) = (inp.n, inp.perturb);
    let ja: Box<[[J; N]]> = inp.groups(n, |v, k| inp.joint(v, k));
    let wa: Box<[[W; N]]> = inp.groups(n, |v, k| inp.weight(v, k));
    let mut jout = exact_filled(J::wrap(0xa5), p.len(1, N * n));
    let rj = deinterleave_slots(&ja, &mut jout);
    let mut wout = exact_filled(W::sentinel(), p.len(1, N * n));
    let rw = deinterleave_slots(&wa, &mut wout);
    let nw = p.len(2, n);
    let wa2: Box<[[W; N]]> = inp.groups(nw, |v, k| inp.weight(v, k));
    Interleaved {
        deinterleave_joints: (rj, jout),
        deinterleave_weights: (rw, wout),
        from_interleaved: InfluenceBuffer::from_interleaved(&ja, &wa2, inp.joint_count, inp.policy),
        weight_groups: nw,
    }
}

fn run<J: FuzzJoint, W: FuzzWeight>(inp: &Input<J, W>, width: usize) {
    let n = inp.n;
    let p = inp.perturb;
    let calls = match width {
        0 => interleaved::<J, W, 0>(inp),
        1 => interleaved::<J, W, 1>(inp),
        2 => interleaved::<J, W, 2>(inp),
        3 => interleaved::<J, W, 3>(inp),
        4 => interleaved::<J, W, 4>(inp),
        5 => interleaved::<J, W, 5>(inp),
        6 => interleaved::<J, W, 6>(inp),
        7 => interleaved::<J, W, 7>(inp),
        8 => interleaved::<J, W, 8>(inp),
        _ => interleaved::<J, W, 9>(inp),
    };
    // The planes every conversion must produce: plane-major, `width` planes of `n`.
    let jplanes: Vec<J> = (0..width).flat_map(|k| (0..n).map(move |v| inp.joint(v, k))).collect();
    let wplanes: Vec<W> = (0..width).flat_map(|k| (0..n).map(move |v| inp.weight(v, k))).collect();
    let jp: Vec<&[J]> = (0..width).map(|k| &jplanes[k * n..(k + 1) * n]).collect();
    let wp: Vec<&[W]> = (0..width).map(|k| &wplanes[k * n..(k + 1) * n]).collect();
    let influences_error = model::influences_error(&jp, &wp, inp.joint_count, inp.policy);

    // deinterleave_slots, joints and weights.
    let len_error = |expected: usize, found: usize| {
        (expected != found).then_some(Error::LengthMismatch {
            stream: Stream::Interleaved,
            expected,
            found,
        })
    };
    let (r, jout) = &calls.deinterleave_joints;
    assert_result("deinterleave_slots (joints)", r, &len_error(width * n, jout.len()));
    if r.is_ok() {
        assert!(joints_same(jout, &jplanes), "deinterleave_slots: joint planes differ");
    } else {
        assert!(jout.iter().all(|&j| j == J::wrap(0xa5)), "deinterleave_slots wrote on error");
    }
    let (r, wout) = &calls.deinterleave_weights;
    assert_result("deinterleave_slots (weights)", r, &len_error(width * n, wout.len()));
    if r.is_ok() {
        assert!(weights_same(wout, &wplanes), "deinterleave_slots: weight planes differ");
    } else {
        assert!(
            wout.iter().all(|w| w.bits() == W::sentinel().bits()),
            "deinterleave_slots wrote on error"
        );
    }

    // from_interleaved::<N>, N = width.
    let nw = calls.weight_groups;
    let from_interleaved = calls.from_interleaved;
    let expected = if width == 0 || width > MAX_INFLUENCES {
        Some(Error::InfluenceCount { found: width })
    } else if nw != n {
        Some(Error::LengthMismatch { stream: Stream::Weights { slot: 0 }, expected: n, found: nw })
    } else {
        influences_error
    };
    assert_result("from_interleaved", &from_interleaved, &expected);
    if let Ok(buf) = &from_interleaved {
        check_buffer("from_interleaved", buf, &jplanes, &wplanes, width, n);
    }

    // from_gltf with 0…3 sets of four (pool slots 4s..4s + 4).
    let sets = inp.sets;
    let gj: Vec<Box<[[J; 4]]>> = (0..sets)
        .map(|s| {
            let len = if s + 1 == sets { p.len(4, n) } else { n };
            inp.groups(len, |v, k| inp.joint(v, 4 * s + k))
        })
        .collect();
    let gw: Vec<Box<[[W; 4]]>> = (0..sets)
        .map(|s| inp.groups(if s == 0 { p.len(3, n) } else { n }, |v, k| inp.weight(v, 4 * s + k)))
        .collect();
    let gsets: Vec<skinning::streams::GltfSet<'_, J, W>> =
        gj.iter().zip(&gw).map(|(j, w)| (&j[..], &w[..])).collect();
    let gltf = InfluenceBuffer::from_gltf(&gsets, inp.joint_count, inp.policy);
    let slots = 4 * sets;
    let gjp: Vec<J> = (0..slots).flat_map(|k| (0..n).map(move |v| inp.joint(v, k))).collect();
    let gwp: Vec<W> = (0..slots).flat_map(|k| (0..n).map(move |v| inp.weight(v, k))).collect();
    let expected = if sets == 0 || slots > MAX_INFLUENCES {
        Some(Error::InfluenceCount { found: slots })
    } else {
        let len = gsets[0].0.len();
        gsets
            .iter()
            .enumerate()
            .find_map(|(s, (j, w))| {
                let mismatch = |stream, found: usize| {
                    (found != len).then_some(Error::LengthMismatch { stream, expected: len, found })
                };
                mismatch(Stream::Joints { slot: 4 * s }, j.len())
                    .or_else(|| mismatch(Stream::Weights { slot: 4 * s }, w.len()))
            })
            .or_else(|| {
                let jp: Vec<&[J]> = (0..slots).map(|k| &gjp[k * n..(k + 1) * n]).collect();
                let wp: Vec<&[W]> = (0..slots).map(|k| &gwp[k * n..(k + 1) * n]).collect();
                model::influences_error(&jp, &wp, inp.joint_count, inp.policy)
            })
    };
    assert_result("from_gltf", &gltf, &expected);
    if let Ok(buf) = &gltf {
        check_buffer("from_gltf", buf, &gjp, &gwp, slots, n);
        if let Ok(other) = &from_interleaved
            && slots == width
        {
            assert!(buffers_same(buf, other), "from_gltf and from_interleaved disagree");
        }
    }

    // from_planes.
    let jv: Vec<J> =
        (0..p.len(5, width * n)).map(|i| jplanes.get(i).copied().unwrap_or_default()).collect();
    let wv: Vec<W> =
        (0..p.len(6, width * n)).map(|i| wplanes.get(i).copied().unwrap_or_default()).collect();
    let (jlen, wlen) = (jv.len(), wv.len());
    let from_planes = InfluenceBuffer::from_planes(
        jv,
        wv,
        PlaneLayout { slots: width, vertices: n },
        inp.joint_count,
        inp.policy,
    );
    let expected = if width == 0 || width > MAX_INFLUENCES {
        Some(Error::InfluenceCount { found: width })
    } else if jlen != width * n {
        Some(Error::LengthMismatch {
            stream: Stream::Joints { slot: 0 },
            expected: width * n,
            found: jlen,
        })
    } else if wlen != width * n {
        Some(Error::LengthMismatch {
            stream: Stream::Weights { slot: 0 },
            expected: width * n,
            found: wlen,
        })
    } else {
        influences_error
    };
    assert_result("from_planes", &from_planes, &expected);
    if let Ok(buf) = &from_planes {
        check_buffer("from_planes", buf, &jplanes, &wplanes, width, n);
        if let Ok(other) = &from_interleaved {
            assert!(buffers_same(buf, other), "from_planes and from_interleaved disagree");
        }
    }

    // normalize_weights on `width` planes (the last one perhaps of another length).
    let mut planes: Vec<Box<[W]>> = (0..width)
        .map(|k| {
            let len = if k + 1 == width { p.len(7, n) } else { n };
            exact((0..len).map(|v| inp.weight(v, k)))
        })
        .collect();
    let before: Vec<Box<[W]>> = planes.clone();
    let mut views: Vec<&mut [W]> = planes.iter_mut().map(|p| &mut p[..]).collect();
    let expected = expected_normalize(&views);
    let r = normalize_weights(&mut views);
    assert_result("normalize_weights", &r, &expected);
    if r.is_err() {
        assert!(
            planes.iter().zip(&before).all(|(a, b)| weights_same(a, b)),
            "normalize_weights wrote on error"
        );
    } else {
        // Success means every plane had the first one's length (with one plane, that
        // may differ from `n`).
        for v in 0..planes.first().map_or(0, |p| p.len()) {
            let b: Vec<W> = before.iter().map(|p| p[v]).collect();
            let a: Vec<W> = planes.iter().map(|p| p[v]).collect();
            check_normalized("normalize_weights", v, &b, &a);
        }
    }

    // InfluenceBuffer::normalize: the same, joints untouched, and the result passes the
    // default sum check.
    if let Ok(mut buf) = from_interleaved {
        buf.normalize();
        assert!(joints_same(buf.joints(), &jplanes), "normalize changed joints");
        for v in 0..n {
            let b: Vec<W> = (0..width).map(|k| wplanes[k * n + v]).collect();
            let a: Vec<W> = (0..width).map(|k| buf.weights()[k * n + v]).collect();
            check_normalized("InfluenceBuffer::normalize", v, &b, &a);
        }
        if r.is_ok() && p.which != 7 {
            let flat: Vec<W> = planes.iter().flat_map(|p| p.iter().copied()).collect();
            assert!(weights_same(buf.weights(), &flat), "normalize and normalize_weights disagree");
        }
        let wp: Vec<&[W]> =
            if n == 0 { vec![&[]; width] } else { buf.weights().chunks(n).collect() };
        let jp: Vec<&[J]> =
            if n == 0 { vec![&[]; width] } else { buf.joints().chunks(n).collect() };
        let r = Influences::new(&jp, &wp, inp.joint_count, WeightSumPolicy::DEFAULT);
        assert!(r.is_ok(), "normalised weights fail the default sum check: {r:?}");
    }
}

/// The vector buffers: interleave and deinterleave round trips, length errors writing
/// nothing, and planes resized apart reported.
fn vectors(inp_vectors: &[[f32; 4]], p: Perturb) {
    let m = inp_vectors.len();
    let v3: Box<[[f32; 3]]> = exact(inp_vectors.iter().map(|v| [v[0], v[1], v[2]]));
    let bits3 = |v: &[[f32; 3]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    let bits4 = |v: &[[f32; 4]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    let buf = Vec3Buffer::from_interleaved(&v3);
    assert_eq!((buf.len(), buf.is_empty()), (m, m == 0));
    assert_eq!(bits3(&buf.to_interleaved()), bits3(&v3), "Vec3Buffer round trip");
    let glam: Vec<Vec3> = v3.iter().map(|&v| Vec3::from_array(v)).collect();
    let from_vec3 = Vec3Buffer::from_vec3(&glam);
    let back: Vec<[f32; 3]> = from_vec3.to_vec3().iter().map(|v| v.to_array()).collect();
    assert_eq!(bits3(&back), bits3(&v3), "Vec3Buffer vec3 round trip");

    let mut dst = exact_filled([SENTINEL; 3], p.len(9, m));
    let r = buf.planes().interleave_into(&mut dst);
    let len_error = |expected: usize, found: usize| {
        (expected != found).then_some(Error::LengthMismatch {
            stream: Stream::Interleaved,
            expected,
            found,
        })
    };
    assert_result("Vec3Planes::interleave_into", &r, &len_error(m, dst.len()));
    if r.is_ok() {
        assert_eq!(bits3(&dst), bits3(&v3));
    } else {
        assert!(
            dst.iter().flatten().all(|x| x.to_bits() == SENTINEL.to_bits()),
            "interleave_into wrote on error"
        );
    }

    let src = exact((0..p.len(8, m)).map(|i| v3.get(i).copied().unwrap_or([1.0; 3])));
    let mut z = Vec3Buffer::zeroed(m);
    let r = z.planes_mut().deinterleave_from(&src);
    assert_result("Vec3PlanesMut::deinterleave_from", &r, &len_error(m, src.len()));
    let zero3 = vec![[0.0f32; 3]; m];
    assert_eq!(bits3(&z.to_interleaved()), bits3(if r.is_ok() { &v3 } else { &zero3 }));
    let src_glam: Vec<Vec3> = src.iter().map(|&v| Vec3::from_array(v)).collect();
    let mut z = Vec3Buffer::zeroed(m);
    let r = z.planes_mut().deinterleave_from_vec3(&src_glam);
    assert_result("Vec3PlanesMut::deinterleave_from_vec3", &r, &len_error(m, src.len()));
    assert_eq!(bits3(&z.to_interleaved()), bits3(if r.is_ok() { &v3 } else { &zero3 }));

    // Owned buffers keep their planes in one allocation: a clone is equal, and its
    // views have the buffer's length in every plane.
    let copy = buf.clone();
    assert_eq!(bits3(&copy.to_interleaved()), bits3(&buf.to_interleaved()), "clone");
    assert!(copy.planes().planes().iter().all(|p| p.len() == m));

    let v4: Box<[[f32; 4]]> = exact(inp_vectors.iter().copied());
    let buf = Vec4Buffer::from_interleaved(&v4);
    assert_eq!((buf.len(), buf.is_empty()), (m, m == 0));
    assert_eq!(bits4(&buf.to_interleaved()), bits4(&v4), "Vec4Buffer round trip");
    let mut dst = exact_filled([SENTINEL; 4], p.len(9, m));
    let r = buf.planes().interleave_into(&mut dst);
    assert_result("Vec4Planes::interleave_into", &r, &len_error(m, dst.len()));
    if r.is_ok() {
        assert_eq!(bits4(&dst), bits4(&v4));
    } else {
        assert!(
            dst.iter().flatten().all(|x| x.to_bits() == SENTINEL.to_bits()),
            "interleave_into wrote on error"
        );
    }
    let src = exact((0..p.len(8, m)).map(|i| v4.get(i).copied().unwrap_or([1.0; 4])));
    let mut z = Vec4Buffer::zeroed(m);
    let r = z.planes_mut().deinterleave_from(&src);
    assert_result("Vec4PlanesMut::deinterleave_from", &r, &len_error(m, src.len()));
    let zero4 = vec![[0.0f32; 4]; m];
    assert_eq!(bits4(&z.to_interleaved()), bits4(if r.is_ok() { &v4 } else { &zero4 }));
    assert_eq!((buf.planes().len(), buf.w().len()), (m, m));
}

fn types<J: FuzzJoint, W: FuzzWeight>(b: &mut Bytes<'_>) {
    let (width, inp) = decode::<J, W>(b);
    run(&inp, width);
    vectors(&inp.vectors, inp.perturb);
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let t = b.u8();
    match (t & 1, (t >> 1) % 3) {
        (0, 0) => types::<u8, f32>(&mut b),
        (0, 1) => types::<u8, Unorm8>(&mut b),
        (0, _) => types::<u8, Unorm16>(&mut b),
        (_, 0) => types::<u16, f32>(&mut b),
        (_, 1) => types::<u16, Unorm8>(&mut b),
        (_, _) => types::<u16, Unorm16>(&mut b),
    }
});
