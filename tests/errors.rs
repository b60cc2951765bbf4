//! The error contract: one test per way input can be wrong, each asserting the exact
//! variant and its fields, and — for every skinning error, on every backend this machine
//! runs — that no output element has been written.

use glam::{Affine3A, Mat3A, Vec3, Vec3A};
use skinning::skeleton::{
    ArticulatedBody, MAX_JOINTS, OwnedSkeleton, Skeleton, invert_bind_matrices, validate_parents,
};
use skinning::*;

/// A quiet NaN with a payload no computation produces: an element still holding these
/// bits was not written.
const SENTINEL_BITS: u32 = 0x7fc0_dead;
const SENTINEL: f32 = f32::from_bits(SENTINEL_BITS);

/// Vertex count of the test meshes: two full AVX-512 blocks plus a tail of 5, so every
/// backend runs both its block and its tail path.
#[cfg(not(miri))]
const N: usize = 37;
/// Under miri (`.ci/miri`: no AVX-512, every operation interpreted): two full AVX2
/// blocks plus a tail of 5.
#[cfg(miri)]
const N: usize = 21;

/// Bind-pose input planes, each stream with its own length.
struct Inputs {
    pos: [Vec<f32>; 3],
    nrm: Option<[Vec<f32>; 3]>,
    tan: Option<[Vec<f32>; 4]>,
}

fn plane(len: usize, seed: usize) -> Vec<f32> {
    (0..len).map(|i| ((i * 7 + seed * 13) % 23) as f32 * 0.125 - 1.0).collect()
}

impl Inputs {
    fn new(pos: usize, nrm: Option<usize>, tan: Option<usize>) -> Self {
        Self {
            pos: [plane(pos, 0), plane(pos, 1), plane(pos, 2)],
            nrm: nrm.map(|n| [plane(n, 3), plane(n, 4), plane(n, 5)]),
            tan: tan.map(|n| {
                let w = (0..n).map(|i| if i % 3 == 0 { -1.0 } else { 1.0 }).collect();
                [plane(n, 6), plane(n, 7), plane(n, 8), w]
            }),
        }
    }

    fn all(n: usize) -> Self {
        Self::new(n, Some(n), Some(n))
    }

    fn view(&self) -> SkinInput<'_> {
        let [x, y, z] = &self.pos;
        let mut i = SkinInput::new(Vec3Planes::new(x, y, z).unwrap());
        if let Some([x, y, z]) = &self.nrm {
            i = i.with_normals(Vec3Planes::new(x, y, z).unwrap());
        }
        if let Some([x, y, z, w]) = &self.tan {
            i = i.with_tangents(Vec4Planes::new(x, y, z, w).unwrap());
        }
        i
    }
}

/// Output planes prefilled with the sentinel. Each stream is a window `[PAD..PAD+len]`
/// into a longer buffer, so writes just outside the window are caught too.
struct Outputs {
    pos: [Vec<f32>; 3],
    nrm: Option<[Vec<f32>; 3]>,
    tan: Option<[Vec<f32>; 4]>,
}

const PAD: usize = 3;

fn sentinels(len: usize) -> Vec<f32> {
    vec![SENTINEL; len + 2 * PAD]
}

impl Outputs {
    fn new(pos: usize, nrm: Option<usize>, tan: Option<usize>) -> Self {
        Self {
            pos: core::array::from_fn(|_| sentinels(pos)),
            nrm: nrm.map(|n| core::array::from_fn(|_| sentinels(n))),
            tan: tan.map(|n| core::array::from_fn(|_| sentinels(n))),
        }
    }

    fn all(n: usize) -> Self {
        Self::new(n, Some(n), Some(n))
    }

    fn view(&mut self) -> SkinOutput<'_> {
        fn win(v: &mut [f32]) -> &mut [f32] {
            let n = v.len();
            &mut v[PAD..n - PAD]
        }
        let [x, y, z] = &mut self.pos;
        let mut o = SkinOutput::new(Vec3PlanesMut::new(win(x), win(y), win(z)).unwrap());
        if let Some([x, y, z]) = &mut self.nrm {
            o = o.with_normals(Vec3PlanesMut::new(win(x), win(y), win(z)).unwrap());
        }
        if let Some([x, y, z, w]) = &mut self.tan {
            o = o.with_tangents(Vec4PlanesMut::new(win(x), win(y), win(z), win(w)).unwrap());
        }
        o
    }

    fn planes(&self) -> Vec<(&'static str, &[f32])> {
        let mut v: Vec<(&'static str, &[f32])> = Vec::new();
        for (name, p) in ["pos.x", "pos.y", "pos.z"].into_iter().zip(&self.pos) {
            v.push((name, p));
        }
        if let Some(n) = &self.nrm {
            for (name, p) in ["nrm.x", "nrm.y", "nrm.z"].into_iter().zip(n) {
                v.push((name, p));
            }
        }
        if let Some(t) = &self.tan {
            for (name, p) in ["tan.x", "tan.y", "tan.z", "tan.w"].into_iter().zip(t) {
                v.push((name, p));
            }
        }
        v
    }

    #[track_caller]
    fn assert_untouched(&self, what: &str) {
        for (name, p) in self.planes() {
            for (i, f) in p.iter().enumerate() {
                assert_eq!(f.to_bits(), SENTINEL_BITS, "{what}: {name}[{i}] was written: {f:e}");
            }
        }
    }

    /// Every element inside the windows written, nothing outside them.
    #[track_caller]
    fn assert_written(&self, what: &str) {
        for (name, p) in self.planes() {
            let n = p.len();
            for (i, f) in p.iter().enumerate() {
                let inside = (PAD..n - PAD).contains(&i);
                assert_eq!(
                    f.to_bits() != SENTINEL_BITS,
                    inside,
                    "{what}: {name}[{i}] = {f:e} (inside the window: {inside})"
                );
            }
        }
    }
}

/// Output stream lengths: positions, normals, tangents.
type Spec = (usize, Option<usize>, Option<usize>);

/// Every way to call the kernel that must behave the same: each available backend,
/// through `Backend::skin` and (for the detected one) `skin`, with and without
/// renormalisation.
fn calls() -> Vec<(String, Option<Backend>, SkinOptions)> {
    let mut v = Vec::new();
    for renormalize in [false, true] {
        let o = SkinOptions::default().with_renormalize(renormalize);
        for b in Backend::available() {
            v.push((format!("{b} (renormalize {renormalize})"), Some(b), o));
        }
        v.push((format!("skin() (renormalize {renormalize})"), None, o));
    }
    assert!(v.len() >= 4, "the scalar backend is always available");
    v
}

fn call<J: JointIndex, W: Weight>(
    backend: Option<Backend>,
    palette: &[JointMatrix],
    infl: &Influences<'_, J, W>,
    input: &SkinInput<'_>,
    out: &mut Outputs,
    o: SkinOptions,
) -> Result<(), Error> {
    let mut view = out.view();
    match backend {
        Some(b) => b.skin(palette, infl, input, &mut view, o),
        None => skin(palette, infl, input, &mut view, o),
    }
}

/// Asserts `want` from every backend and that no output element was written.
#[track_caller]
fn assert_rejected<J: JointIndex, W: Weight>(
    palette: &[JointMatrix],
    infl: &Influences<'_, J, W>,
    input: &Inputs,
    out: Spec,
    want: Error,
) {
    let input = input.view();
    for (what, backend, o) in calls() {
        let mut outs = Outputs::new(out.0, out.1, out.2);
        let r = call(backend, palette, infl, &input, &mut outs, o);
        assert_eq!(r, Err(want), "{what}");
        outs.assert_untouched(&what);
    }
}

/// Asserts success on every backend, every output element written, and all backends
/// agreeing bit for bit (any NaN equal to any NaN). Returns the scalar outputs.
#[track_caller]
fn assert_skins<J: JointIndex, W: Weight>(
    palette: &[JointMatrix],
    infl: &Influences<'_, J, W>,
    input: &Inputs,
    out: Spec,
) -> Outputs {
    let view = input.view();
    let mut reference: [Option<Outputs>; 2] = [None, None];
    for (what, backend, o) in calls() {
        let mut outs = Outputs::new(out.0, out.1, out.2);
        call(backend, palette, infl, &view, &mut outs, o).unwrap_or_else(|e| panic!("{what}: {e}"));
        outs.assert_written(&what);
        let slot = &mut reference[usize::from(o.renormalize)];
        match slot {
            None => *slot = Some(outs),
            Some(r) => {
                for ((name, a), (_, b)) in r.planes().into_iter().zip(outs.planes()) {
                    for (i, (x, y)) in a.iter().zip(b).enumerate() {
                        assert!(
                            x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                            "{what}: {name}[{i}] = {y:e}, scalar gave {x:e}"
                        );
                    }
                }
            }
        }
    }
    reference[0].take().unwrap()
}

/// A valid mesh: `N` vertices, 3 slots of `u16` joints into a 5-joint palette.
struct Mesh {
    joints: [Vec<u16>; 3],
    weights: [Vec<f32>; 3],
    palette: Vec<JointMatrix>,
}

impl Mesh {
    fn new(n: usize) -> Self {
        let joints = core::array::from_fn(|k| (0..n).map(|v| ((v + 2 * k) % 5) as u16).collect());
        let weights = [vec![0.5; n], vec![0.25; n], vec![0.25; n]];
        let palette = (0..5)
            .map(|j| {
                let a = Affine3A::from_scale_rotation_translation(
                    Vec3::splat(1.0 + j as f32 * 0.25),
                    glam::Quat::from_rotation_y(j as f32 * 0.3),
                    Vec3::new(j as f32, 0.5, -1.0),
                );
                JointMatrix::from(a)
            })
            .collect();
        Self { joints, weights, palette }
    }

    fn influences(&self) -> Influences<'_, u16, f32> {
        let j: Vec<&[u16]> = self.joints.iter().map(|p| &p[..]).collect();
        let w: Vec<&[f32]> = self.weights.iter().map(|p| &p[..]).collect();
        Influences::new(&j, &w, self.palette.len(), WeightSumPolicy::DEFAULT).unwrap()
    }
}

fn full(n: usize) -> Spec {
    (n, Some(n), Some(n))
}

// ---------------------------------------------------------------------------------
// The fixture itself
// ---------------------------------------------------------------------------------

#[test]
fn valid_call_writes_every_output_element() {
    // The counterpart of every rejection below: the same mesh with correct lengths is
    // accepted and every output element (and nothing around it) is written.
    let m = Mesh::new(N);
    assert_skins(&m.palette, &m.influences(), &Inputs::all(N), full(N));
    assert_skins(&m.palette, &m.influences(), &Inputs::new(N, None, None), (N, None, None));
    assert_skins(&m.palette, &m.influences(), &Inputs::all(N), (N, Some(N), None));
    assert_skins(&m.palette, &m.influences(), &Inputs::all(N), (N, None, Some(N)));
}

// ---------------------------------------------------------------------------------
// Stream lengths
// ---------------------------------------------------------------------------------

fn length(stream: Stream, expected: usize, found: usize) -> Error {
    Error::LengthMismatch { stream, expected, found }
}

#[test]
fn input_positions_length_mismatch() {
    let m = Mesh::new(N);
    for found in [0, N - 1, N + 1] {
        let input = Inputs::new(found, Some(N), Some(N));
        assert_rejected(
            &m.palette,
            &m.influences(),
            &input,
            full(N),
            length(Stream::Positions, N, found),
        );
    }
}

#[test]
fn input_normals_length_mismatch() {
    let m = Mesh::new(N);
    for found in [0, N - 1, N + 1] {
        let input = Inputs::new(N, Some(found), Some(N));
        assert_rejected(
            &m.palette,
            &m.influences(),
            &input,
            full(N),
            length(Stream::Normals, N, found),
        );
        // Checked even when only positions are skinned.
        assert_rejected(
            &m.palette,
            &m.influences(),
            &input,
            (N, None, None),
            length(Stream::Normals, N, found),
        );
    }
}

#[test]
fn input_tangents_length_mismatch() {
    let m = Mesh::new(N);
    for found in [0, N - 1, N + 1] {
        let input = Inputs::new(N, Some(N), Some(found));
        assert_rejected(
            &m.palette,
            &m.influences(),
            &input,
            full(N),
            length(Stream::Tangents, N, found),
        );
        // Checked even when only positions are skinned.
        assert_rejected(
            &m.palette,
            &m.influences(),
            &input,
            (N, None, None),
            length(Stream::Tangents, N, found),
        );
    }
}

#[test]
fn output_positions_shorter_than_input() {
    let m = Mesh::new(N);
    for found in [0, 1, N - 1, N + 1] {
        assert_rejected(
            &m.palette,
            &m.influences(),
            &Inputs::all(N),
            (found, Some(N), Some(N)),
            length(Stream::OutPositions, N, found),
        );
    }
}

#[test]
fn output_normals_shorter_than_input() {
    let m = Mesh::new(N);
    for found in [0, 1, N - 1, N + 1] {
        assert_rejected(
            &m.palette,
            &m.influences(),
            &Inputs::all(N),
            (N, Some(found), Some(N)),
            length(Stream::OutNormals, N, found),
        );
    }
}

#[test]
fn output_tangents_shorter_than_input() {
    let m = Mesh::new(N);
    for found in [0, 1, N - 1, N + 1] {
        assert_rejected(
            &m.palette,
            &m.influences(),
            &Inputs::all(N),
            (N, Some(N), Some(found)),
            length(Stream::OutTangents, N, found),
        );
    }
}

#[test]
fn planes_of_one_stream_differ_in_length() {
    // A stream whose planes disagree cannot even become a view, so no call is made and
    // nothing can be written. Each plane in turn is the odd one out (x is the reference).
    let pm = |axis, expected, found| Error::PlaneMismatch { axis, expected, found };
    let ok = plane(N, 0);
    for (i, axis) in ['y', 'z', 'w'].into_iter().enumerate() {
        for found in [0, N - 1, N + 1] {
            let odd = plane(found, 1);
            let p = |k: usize| if k == i + 1 { &odd[..] } else { &ok[..] };
            if axis != 'w' {
                assert_eq!(Vec3Planes::new(p(0), p(1), p(2)).unwrap_err(), pm(axis, N, found));
            }
            assert_eq!(Vec4Planes::new(p(0), p(1), p(2), p(3)).unwrap_err(), pm(axis, N, found));
            let mut out: Vec<Vec<f32>> =
                (0..4).map(|k| vec![SENTINEL; if k == i + 1 { found } else { N }]).collect();
            let [x, y, z, w] = &mut out[..] else { unreachable!() };
            if axis != 'w' {
                assert_eq!(Vec3PlanesMut::new(x, y, z).unwrap_err(), pm(axis, N, found));
            }
            assert_eq!(Vec4PlanesMut::new(x, y, z, w).unwrap_err(), pm(axis, N, found));
            assert!(out.iter().flatten().all(|f| f.to_bits() == SENTINEL_BITS));
        }
    }
    // Owned buffers cannot hold planes of different lengths (one allocation, private
    // planes), so their views are infallible and always agree on the length.
    let b = Vec3Buffer::zeroed(N);
    assert_eq!(b.planes().planes().map(<[f32]>::len), [N; 3]);
    let t = Vec4Buffer::zeroed(N);
    assert_eq!((t.planes().len(), t.w().len()), (N, N));
}

#[test]
fn unrequested_input_streams_are_checked_too() {
    // Normals and tangents are read only when their output is given, but a given input
    // of the wrong length is an error either way (a bug in the caller's data), normals
    // first.
    let m = Mesh::new(N);
    let input = Inputs::new(N, Some(1), Some(N + 4));
    assert_rejected(
        &m.palette,
        &m.influences(),
        &input,
        (N, None, None),
        length(Stream::Normals, N, 1),
    );
    let input = Inputs::new(N, None, Some(N + 4));
    assert_rejected(
        &m.palette,
        &m.influences(),
        &input,
        (N, None, None),
        length(Stream::Tangents, N, N + 4),
    );
}

#[test]
fn joint_planes_of_different_lengths() {
    let j = [0u8; 4];
    let short = [0u8; 3];
    let w = [0.25f32; 4];
    let e = Influences::new(&[&j, &j, &short], &[&w, &w, &w], 1, WeightSumPolicy::Unchecked);
    assert_eq!(e.unwrap_err(), length(Stream::Joints { slot: 2 }, 4, 3));
    let long = [0u8; 6];
    let e = Influences::new(&[&j, &long], &[&w, &w], 1, WeightSumPolicy::Unchecked);
    assert_eq!(e.unwrap_err(), length(Stream::Joints { slot: 1 }, 4, 6));
    // Slot 0's joint plane is the reference: its weight plane is compared against it.
    let e = Influences::new(&[&short, &short], &[&w, &w], 1, WeightSumPolicy::Unchecked);
    assert_eq!(e.unwrap_err(), length(Stream::Weights { slot: 0 }, 3, 4));
}

#[test]
fn weight_planes_of_different_lengths() {
    let j = [0u8; 4];
    let w = [0.25f32; 4];
    let short = [0.25f32; 1];
    let e =
        Influences::new(&[&j, &j, &j, &j], &[&w, &w, &w, &short], 1, WeightSumPolicy::Unchecked);
    assert_eq!(e.unwrap_err(), length(Stream::Weights { slot: 3 }, 4, 1));
    let empty: [f32; 0] = [];
    let e = Influences::new(&[&j, &j], &[&w, &empty], 1, WeightSumPolicy::Unchecked);
    assert_eq!(e.unwrap_err(), length(Stream::Weights { slot: 1 }, 4, 0));
    // Slot k's joints are checked before slot k's weights, and slot by slot.
    let js = [0u8; 2];
    let e = Influences::new(&[&j, &j, &js], &[&w, &short, &w], 1, WeightSumPolicy::Unchecked);
    assert_eq!(e.unwrap_err(), length(Stream::Weights { slot: 1 }, 4, 1));
    // normalize_weights names the slot too, and writes nothing.
    let mut a = [2.0f32; 3];
    let mut b = [2.0f32; 2];
    assert_eq!(
        normalize_weights(&mut [&mut a[..], &mut b[..]]),
        Err(length(Stream::Weights { slot: 1 }, 3, 2))
    );
    assert_eq!((a, b), ([2.0; 3], [2.0; 2]));
}

// ---------------------------------------------------------------------------------
// Slot counts and sizes
// ---------------------------------------------------------------------------------

#[test]
fn influence_count_zero_or_nine() {
    let j = [0u8; 2];
    let w = [1.0f32; 2];
    let none: [&[u8]; 0] = [];
    let nonew: [&[f32]; 0] = [];
    assert_eq!(
        Influences::new(&none, &nonew, 1, WeightSumPolicy::Unchecked).unwrap_err(),
        Error::InfluenceCount { found: 0 }
    );
    // Slot count is checked before the weight planes are looked at.
    assert_eq!(
        Influences::new(&none, &[&w[..]], 1, WeightSumPolicy::Unchecked).unwrap_err(),
        Error::InfluenceCount { found: 0 }
    );
    let j9: [&[u8]; 9] = [&j; 9];
    let w9: [&[f32]; 9] = [&w; 9];
    assert_eq!(
        Influences::new(&j9, &w9, 1, WeightSumPolicy::Unchecked).unwrap_err(),
        Error::InfluenceCount { found: 9 }
    );
    let w8: [&[f32]; 8] = [&w; 8];
    assert_eq!(
        Influences::new(&j9, &w8, 1, WeightSumPolicy::Unchecked).unwrap_err(),
        Error::InfluenceCount { found: 9 }
    );
    // Eight is fine.
    let j8: [&[u8]; 8] = [&j; 8];
    let z = [0.0f32; 2];
    let mut w8 = [&z[..]; 8];
    w8[0] = &w;
    assert!(Influences::new(&j8, &w8, 1, WeightSumPolicy::DEFAULT).is_ok());

    // The same rule everywhere a slot count is given.
    let mut p9: Vec<&mut [f32]> = Vec::new();
    let mut store = [[1.0f32; 1]; 9];
    for s in store.iter_mut() {
        p9.push(&mut s[..]);
    }
    assert_eq!(normalize_weights(&mut p9), Err(Error::InfluenceCount { found: 9 }));
    assert_eq!(store, [[1.0]; 9]);
    let mut none: [&mut [f32]; 0] = [];
    assert_eq!(normalize_weights(&mut none), Err(Error::InfluenceCount { found: 0 }));
    assert_eq!(
        InfluenceBuffer::<u8, f32>::from_planes(
            vec![],
            vec![],
            PlaneLayout { slots: 9, vertices: 0 },
            1,
            WeightSumPolicy::DEFAULT
        ),
        Err(Error::InfluenceCount { found: 9 })
    );
    assert_eq!(
        InfluenceBuffer::<u8, f32>::from_planes(
            vec![],
            vec![],
            PlaneLayout { slots: 0, vertices: 0 },
            1,
            WeightSumPolicy::DEFAULT
        ),
        Err(Error::InfluenceCount { found: 0 })
    );
    let ji: [[u8; 9]; 1] = [[0; 9]];
    let wi: [[f32; 9]; 1] = [[0.0; 9]];
    assert_eq!(
        InfluenceBuffer::from_interleaved(&ji, &wi, 1, WeightSumPolicy::Unchecked),
        Err(Error::InfluenceCount { found: 9 })
    );
}

#[test]
fn joint_and_weight_slot_counts_differ() {
    let j = [0u8; 2];
    let w = [0.5f32; 2];
    assert_eq!(
        Influences::new(&[&j, &j], &[&w, &w, &w], 1, WeightSumPolicy::Unchecked).unwrap_err(),
        Error::SlotCountMismatch { joints: 2, weights: 3 }
    );
    assert_eq!(
        Influences::new(&[&j, &j, &j], &[&w], 1, WeightSumPolicy::Unchecked).unwrap_err(),
        Error::SlotCountMismatch { joints: 3, weights: 1 }
    );
    let none: [&[f32]; 0] = [];
    assert_eq!(
        Influences::new(&[&j], &none, 1, WeightSumPolicy::Unchecked).unwrap_err(),
        Error::SlotCountMismatch { joints: 1, weights: 0 }
    );
    let w9: [&[f32]; 9] = [&w; 9];
    let j8: [&[u8]; 8] = [&j; 8];
    assert_eq!(
        Influences::new(&j8, &w9, 1, WeightSumPolicy::Unchecked).unwrap_err(),
        Error::SlotCountMismatch { joints: 8, weights: 9 }
    );
}

#[test]
fn vertex_count_times_slots_overflows() {
    // Zero-sized groups: a slice of usize::MAX vertices that occupies no memory.
    static HUGE: [[(); 2]; usize::MAX] = [[(); 2]; usize::MAX];
    assert_eq!(
        deinterleave_slots(&HUGE, &mut []),
        Err(Error::SizeOverflow { vertices: usize::MAX, influences: 2 })
    );
    let half: &[[(); 2]] = &HUGE[..usize::MAX / 2 + 1];
    assert_eq!(
        deinterleave_slots(half, &mut []),
        Err(Error::SizeOverflow { vertices: usize::MAX / 2 + 1, influences: 2 })
    );
    // Just below the overflow the length check takes over.
    let fits: &[[(); 2]] = &HUGE[..usize::MAX / 2];
    assert_eq!(
        deinterleave_slots(fits, &mut []),
        Err(Error::LengthMismatch {
            stream: Stream::Interleaved,
            expected: usize::MAX - 1,
            found: 0
        })
    );
    // from_planes takes the vertex count as a number.
    for slots in [2usize, 8] {
        let len = usize::MAX / slots + 1;
        assert_eq!(
            InfluenceBuffer::<u16, f32>::from_planes(
                vec![],
                vec![],
                PlaneLayout { slots, vertices: len },
                1,
                WeightSumPolicy::DEFAULT
            ),
            Err(Error::SizeOverflow { vertices: len, influences: slots })
        );
    }
    assert_eq!(
        InfluenceBuffer::<u8, Unorm8>::from_planes(
            vec![],
            vec![],
            PlaneLayout { slots: 1, vertices: usize::MAX },
            1,
            WeightSumPolicy::DEFAULT
        ),
        Err(length(Stream::Joints { slot: 0 }, usize::MAX, 0))
    );
}

// ---------------------------------------------------------------------------------
// Joints and palette
// ---------------------------------------------------------------------------------

#[test]
fn joint_out_of_range() {
    let j0 = [0u16, 1, 2, 4];
    let j1 = [4u16, 3, 1, 5];
    let w = [0.5f32; 4];
    assert_eq!(
        Influences::new(&[&j0, &j1], &[&w, &w], 5, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::JointOutOfRange { vertex: 3, slot: 1, joint: 5, joint_count: 5 }
    );
    // The first bad influence in vertex order, then slot order.
    assert_eq!(
        Influences::new(&[&j0, &j1], &[&w, &w], 3, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::JointOutOfRange { vertex: 0, slot: 1, joint: 4, joint_count: 3 }
    );
    // Checked before the weights of the same slot (weight NaN there).
    let wn = [0.5f32, 0.5, 0.5, f32::NAN];
    assert_eq!(
        Influences::new(&[&j0, &j1], &[&w, &wn], 5, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::JointOutOfRange { vertex: 3, slot: 1, joint: 5, joint_count: 5 }
    );
    // Extremes of both index types; a zero-joint skeleton has no valid joint.
    assert_eq!(
        Influences::new(&[&[255u8][..]], &[&[1.0f32][..]], 255, WeightSumPolicy::DEFAULT)
            .unwrap_err(),
        Error::JointOutOfRange { vertex: 0, slot: 0, joint: 255, joint_count: 255 }
    );
    assert_eq!(
        Influences::new(
            &[&[65535u16][..]],
            &[&[Unorm16(65535)][..]],
            65535,
            WeightSumPolicy::DEFAULT
        )
        .unwrap_err(),
        Error::JointOutOfRange { vertex: 0, slot: 0, joint: 65535, joint_count: 65535 }
    );
    assert_eq!(
        Influences::new(&[&[0u8][..]], &[&[Unorm8(255)][..]], 0, WeightSumPolicy::DEFAULT)
            .unwrap_err(),
        Error::JointOutOfRange { vertex: 0, slot: 0, joint: 0, joint_count: 0 }
    );
    // A zero weight does not excuse a bad joint.
    assert_eq!(
        Influences::new(
            &[&[0u8][..], &[9][..]],
            &[&[1.0f32][..], &[0.0][..]],
            9,
            WeightSumPolicy::DEFAULT
        )
        .unwrap_err(),
        Error::JointOutOfRange { vertex: 0, slot: 1, joint: 9, joint_count: 9 }
    );
}

#[test]
fn palette_shorter_than_largest_joint() {
    let n = N;
    // Influences validated against 10 joints, largest used joint 7.
    let j0: Vec<u16> = (0..n).map(|v| (v % 4) as u16).collect();
    let j1: Vec<u16> = (0..n).map(|v| if v == 20 { 7 } else { 1 }).collect();
    let w0 = vec![0.75f32; n];
    let w1 = vec![0.25f32; n];
    let infl = Influences::new(&[&j0, &j1], &[&w0, &w1], 10, WeightSumPolicy::DEFAULT).unwrap();
    assert_eq!(infl.max_joint(), Some(7));
    let input = Inputs::all(n);
    for len in [0usize, 1, 7] {
        let palette = vec![JointMatrix::IDENTITY; len];
        assert_rejected(
            &palette,
            &infl,
            &input,
            full(n),
            Error::PaletteTooShort { max_joint: 7, palette_len: len },
        );
    }
    // Eight matrices cover joint 7.
    assert_skins(&[JointMatrix::IDENTITY; 8], &infl, &input, full(n));

    // The same with u8 joints and Unorm8 weights, and a zero weight on the largest joint.
    let j0: Vec<u8> = vec![0; n];
    let j1: Vec<u8> = (0..n).map(|v| if v == n - 1 { 200 } else { 0 }).collect();
    let w0 = vec![Unorm8(255); n];
    let w1 = vec![Unorm8(0); n];
    let infl = Influences::new(&[&j0, &j1], &[&w0, &w1], 256, WeightSumPolicy::DEFAULT).unwrap();
    assert_rejected(
        &vec![JointMatrix::IDENTITY; 200],
        &infl,
        &input,
        full(n),
        Error::PaletteTooShort { max_joint: 200, palette_len: 200 },
    );
    assert_skins(&vec![JointMatrix::IDENTITY; 201], &infl, &input, full(n));
}

// ---------------------------------------------------------------------------------
// Weights
// ---------------------------------------------------------------------------------

fn weight_error(bad: f32, vertex: usize, slot: usize, policy: WeightSumPolicy) -> Error {
    let j = [0u8; 4];
    let mut w = [[0.5f32; 4]; 2];
    w[slot][vertex] = bad;
    Influences::new(&[&j, &j], &[&w[0], &w[1]], 1, policy).unwrap_err()
}

#[test]
fn weight_nan() {
    for policy in [WeightSumPolicy::DEFAULT, WeightSumPolicy::Unchecked] {
        for nan in [f32::NAN, -f32::NAN, f32::from_bits(0x7f80_0001)] {
            match weight_error(nan, 2, 1, policy) {
                Error::WeightNotFinite { vertex: 2, slot: 1, value } => {
                    assert_eq!(value.to_bits(), nan.to_bits())
                }
                e => panic!("{e:?}"),
            }
        }
    }
}

#[test]
fn weight_positive_infinity() {
    for policy in [WeightSumPolicy::DEFAULT, WeightSumPolicy::Unchecked] {
        assert_eq!(
            weight_error(f32::INFINITY, 1, 0, policy),
            Error::WeightNotFinite { vertex: 1, slot: 0, value: f32::INFINITY }
        );
    }
}

#[test]
fn weight_negative_infinity() {
    // Not finite is reported before negative.
    for policy in [WeightSumPolicy::DEFAULT, WeightSumPolicy::Unchecked] {
        assert_eq!(
            weight_error(f32::NEG_INFINITY, 3, 1, policy),
            Error::WeightNotFinite { vertex: 3, slot: 1, value: f32::NEG_INFINITY }
        );
    }
}

#[test]
fn weight_negative() {
    for policy in [WeightSumPolicy::DEFAULT, WeightSumPolicy::Unchecked] {
        for neg in [-0.25f32, -f32::from_bits(1), -f32::MAX, -f32::MIN_POSITIVE] {
            assert_eq!(
                weight_error(neg, 0, 1, policy),
                Error::WeightNegative { vertex: 0, slot: 1, value: neg }
            );
        }
    }
}

#[test]
fn weight_negative_zero_is_accepted() {
    let j = [0u8; 2];
    let w0 = [1.0f32, -0.0];
    let w1 = [-0.0f32, 1.0];
    for policy in [WeightSumPolicy::DEFAULT, WeightSumPolicy::Unchecked] {
        let infl = Influences::new(&[&j, &j], &[&w0, &w1], 1, policy).unwrap();
        assert_eq!(infl.len(), 2);
    }
    let mut a = w0;
    let mut b = w1;
    normalize_weights(&mut [&mut a[..], &mut b[..]]).unwrap();
    assert_eq!((bits(&a), bits(&b)), (bits(&w0), bits(&w1)));
    // And it skins.
    let n = N;
    let j = vec![0u16; n];
    let w0 = vec![1.0f32; n];
    let w1 = vec![-0.0f32; n];
    let infl = Influences::new(&[&j, &j], &[&w0, &w1], 1, WeightSumPolicy::DEFAULT).unwrap();
    assert_skins(&[JointMatrix::IDENTITY], &infl, &Inputs::all(n), full(n));
}

#[test]
fn weight_errors_report_the_first_in_vertex_then_slot_order() {
    let j = [0u8; 3];
    let w0 = [1.0f32, 1.0, -1.0];
    let w1 = [0.0f32, f32::NAN, 0.0];
    let e = Influences::new(&[&j, &j], &[&w0, &w1], 1, WeightSumPolicy::Unchecked).unwrap_err();
    assert!(matches!(e, Error::WeightNotFinite { vertex: 1, slot: 1, value } if value.is_nan()));
    // Within a vertex, a bad weight beats the sum check.
    let w0 = [2.0f32, 1.0, 1.0];
    let w1 = [-1.0f32, 0.0, 0.0];
    assert_eq!(
        Influences::new(&[&j, &j], &[&w0, &w1], 1, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::WeightNegative { vertex: 0, slot: 1, value: -1.0 }
    );
}

#[test]
fn weight_sum_outside_tolerance() {
    let j = [0u8; 3];
    let w0 = [0.5f32, 0.5, 0.5];
    let w1 = [0.5f32, 0.499, 0.503];
    assert_eq!(
        Influences::new(&[&j, &j], &[&w0, &w1], 1, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::WeightSum { vertex: 2, sum: 0.5 + 0.503 }
    );
    assert!(Influences::new(&[&j, &j], &[&w0, &w1], 1, WeightSumPolicy::Unchecked).is_ok());
    // Quantised: a u8 vertex summing to 254.
    let q0 = [Unorm8(255), Unorm8(127)];
    let q1 = [Unorm8(0), Unorm8(127)];
    assert_eq!(
        Influences::new(&[&j[..2], &j[..2]], &[&q0, &q1], 1, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::WeightSum { vertex: 1, sum: 127.0 / 255.0 + 127.0 / 255.0 }
    );
    // Sums above one too.
    let w = [1.5f32];
    assert_eq!(
        Influences::new(&[&j[..1]], &[&w], 1, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::WeightSum { vertex: 0, sum: 1.5 }
    );
}

#[test]
fn all_zero_weights() {
    let j = [0u16; 3];
    let w0 = [1.0f32, 0.0, 0.5];
    let w1 = [0.0f32, 0.0, 0.5];
    assert_eq!(
        Influences::new(&[&j, &j], &[&w0, &w1], 1, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::ZeroWeights { vertex: 1 }
    );
    let q = [Unorm16(65535), Unorm16(65535), Unorm16(0)];
    assert_eq!(
        Influences::new(&[&j], &[&q], 1, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::ZeroWeights { vertex: 2 }
    );
    // Unchecked accepts it; the vertex then collapses to the origin.
    let infl = Influences::new(&[&j, &j], &[&w0, &w1], 1, WeightSumPolicy::Unchecked).unwrap();
    assert_eq!(infl.len(), 3);
}

#[test]
fn normalize_weights_rejects_bad_weights_and_writes_nothing() {
    let mut a = [2.0f32, 1.0, 3.0];
    let mut b = [2.0f32, 1.0, f32::INFINITY];
    assert_eq!(
        normalize_weights(&mut [&mut a[..], &mut b[..]]),
        Err(Error::WeightNotFinite { vertex: 2, slot: 1, value: f32::INFINITY })
    );
    assert_eq!((a, b), ([2.0, 1.0, 3.0], [2.0, 1.0, f32::INFINITY]));
    let mut b = [2.0f32, -0.5, 0.0];
    assert_eq!(
        normalize_weights(&mut [&mut a[..], &mut b[..]]),
        Err(Error::WeightNegative { vertex: 1, slot: 1, value: -0.5 })
    );
    assert_eq!((a, b), ([2.0, 1.0, 3.0], [2.0, -0.5, 0.0]));
    let mut b = [f32::NAN, 0.0, 0.0];
    let e = normalize_weights(&mut [&mut a[..], &mut b[..]]).unwrap_err();
    assert!(matches!(e, Error::WeightNotFinite { vertex: 0, slot: 1, value } if value.is_nan()));
    assert_eq!(a, [2.0, 1.0, 3.0]);
}

// ---------------------------------------------------------------------------------
// Missing inputs
// ---------------------------------------------------------------------------------

#[test]
fn output_normals_without_input_normals() {
    let m = Mesh::new(N);
    assert_rejected(
        &m.palette,
        &m.influences(),
        &Inputs::new(N, None, Some(N)),
        full(N),
        Error::MissingInput { stream: Stream::Normals },
    );
    assert_rejected(
        &m.palette,
        &m.influences(),
        &Inputs::new(N, None, None),
        (N, Some(N), None),
        Error::MissingInput { stream: Stream::Normals },
    );
}

#[test]
fn output_tangents_without_input_tangents() {
    let m = Mesh::new(N);
    assert_rejected(
        &m.palette,
        &m.influences(),
        &Inputs::new(N, Some(N), None),
        full(N),
        Error::MissingInput { stream: Stream::Tangents },
    );
    assert_rejected(
        &m.palette,
        &m.influences(),
        &Inputs::new(N, None, None),
        (N, None, Some(N)),
        Error::MissingInput { stream: Stream::Tangents },
    );
}

// ---------------------------------------------------------------------------------
// Skeletons
// ---------------------------------------------------------------------------------

/// Runs a hierarchy through every constructor that validates one.
#[track_caller]
fn assert_parents(parents: &[Option<u16>], want: Result<(), Error>) {
    assert_eq!(validate_parents(parents), want, "validate_parents");
    let binds = vec![Affine3A::IDENTITY; parents.len()];
    let pivots = vec![Vec3A::ZERO; parents.len()];
    assert_eq!(Skeleton::new(parents, &binds).map(|_| ()), want, "Skeleton::new");
    assert_eq!(ArticulatedBody::new(parents, &pivots).map(|_| ()), want, "ArticulatedBody::new");
    assert_eq!(
        OwnedSkeleton::from_inverse_binds(parents.to_vec(), binds.clone()).map(|_| ()),
        want,
        "OwnedSkeleton::from_inverse_binds"
    );
    assert_eq!(
        OwnedSkeleton::from_bind_matrices(parents.to_vec(), &binds).map(|_| ()),
        want,
        "OwnedSkeleton::from_bind_matrices"
    );
}

#[test]
fn parents_with_cycles() {
    assert_parents(&[Some(1), Some(0)], Err(Error::ParentOrder { joint: 0, parent: 1 }));
    assert_parents(
        &[None, Some(2), Some(3), Some(1)],
        Err(Error::ParentOrder { joint: 1, parent: 2 }),
    );
}

#[test]
fn parents_with_forward_references() {
    assert_parents(&[None, Some(2), None], Err(Error::ParentOrder { joint: 1, parent: 2 }));
    assert_parents(&[Some(3), None, None, None], Err(Error::ParentOrder { joint: 0, parent: 3 }));
}

#[test]
fn parents_with_self_references() {
    assert_parents(&[Some(0)], Err(Error::ParentOrder { joint: 0, parent: 0 }));
    assert_parents(&[None, Some(0), Some(2)], Err(Error::ParentOrder { joint: 2, parent: 2 }));
}

#[test]
fn parents_out_of_range() {
    assert_parents(
        &[None, Some(5)],
        Err(Error::ParentOutOfRange { joint: 1, parent: 5, joint_count: 2 }),
    );
    assert_parents(
        &[None, Some(0), Some(3)],
        Err(Error::ParentOutOfRange { joint: 2, parent: 3, joint_count: 3 }),
    );
    // Out of range is reported before order for the same joint, and joints are checked
    // in index order.
    assert_parents(
        &[Some(u16::MAX)],
        Err(Error::ParentOutOfRange { joint: 0, parent: 65535, joint_count: 1 }),
    );
    assert_parents(&[Some(1), Some(9)], Err(Error::ParentOrder { joint: 0, parent: 1 }));
}

#[test]
fn valid_hierarchies() {
    assert_parents(&[], Ok(()));
    assert_parents(&[None], Ok(()));
    assert_parents(&[None, Some(0), Some(1), None, Some(3), Some(0)], Ok(()));
}

#[test]
fn more_than_65536_joints() {
    assert_eq!(MAX_JOINTS, 65536);
    let mut parents = vec![None; MAX_JOINTS + 1];
    let want = Error::TooManyJoints { count: 65537, max: 65536 };
    assert_parents(&parents, Err(want));
    // Checked before anything else, even a bad parent.
    parents[1] = Some(1);
    assert_eq!(validate_parents(&parents), Err(want));
    // Exactly 65536, each joint the child of the previous, is fine.
    let chain: Vec<Option<u16>> =
        (0..MAX_JOINTS).map(|i| if i == 0 { None } else { Some((i - 1) as u16) }).collect();
    assert_parents(&chain, Ok(()));
}

#[test]
fn singular_bind_matrix() {
    let ok = Affine3A::from_translation(Vec3::new(1.0, 2.0, 3.0));
    let cases = [
        ("zero 3x3", Affine3A { matrix3: Mat3A::ZERO, translation: Vec3A::ONE }),
        (
            "rank 2",
            Affine3A {
                matrix3: Mat3A::from_diagonal(Vec3::new(1.0, 1.0, 0.0)),
                translation: Vec3A::ZERO,
            },
        ),
        (
            "NaN entry",
            Affine3A {
                matrix3: Mat3A::from_diagonal(Vec3::new(1.0, f32::NAN, 1.0)),
                translation: Vec3A::ZERO,
            },
        ),
        (
            "infinite entry",
            Affine3A {
                matrix3: Mat3A::from_diagonal(Vec3::new(f32::INFINITY, 1.0, 1.0)),
                translation: Vec3A::ZERO,
            },
        ),
        ("NaN translation", Affine3A::from_translation(Vec3::new(0.0, f32::NAN, 0.0))),
        ("infinite translation", Affine3A::from_translation(Vec3::new(f32::INFINITY, 0.0, 0.0))),
        ("determinant underflows", Affine3A::from_scale(Vec3::splat(1e-20))),
    ];
    for (name, bad) in cases {
        let binds = [ok, ok, bad, bad];
        let mut out = [Affine3A::from_scale(Vec3::splat(7.0)); 4];
        assert_eq!(
            invert_bind_matrices(&binds, &mut out),
            Err(Error::SingularBind { joint: 2 }),
            "{name}"
        );
        assert_eq!(out, [Affine3A::from_scale(Vec3::splat(7.0)); 4], "{name}: out was written");
        assert_eq!(
            OwnedSkeleton::from_bind_matrices(vec![None, Some(0), Some(1), None], &binds),
            Err(Error::SingularBind { joint: 2 }),
            "{name}"
        );
    }
    // Length first, nothing written.
    let mut out = [Affine3A::IDENTITY; 2];
    assert_eq!(invert_bind_matrices(&[ok; 3], &mut out), Err(length(Stream::InverseBinds, 3, 2)));
    assert_eq!(out, [Affine3A::IDENTITY; 2]);
    assert_eq!(
        OwnedSkeleton::from_bind_matrices(vec![None, Some(0)], &[ok]),
        Err(length(Stream::InverseBinds, 2, 1))
    );
    // Invertible matrices invert.
    let mut out = [Affine3A::IDENTITY; 1];
    invert_bind_matrices(&[ok], &mut out).unwrap();
    assert_eq!(out[0], Affine3A::from_translation(Vec3::new(-1.0, -2.0, -3.0)));
}

// ---------------------------------------------------------------------------------
// Backends
// ---------------------------------------------------------------------------------

#[test]
fn backend_unavailable() {
    let m = Mesh::new(N);
    let infl = m.influences();
    let input = Inputs::all(N);
    let missing: Vec<Backend> = Backend::ALL.into_iter().filter(|b| !b.is_available()).collect();
    let available: Vec<Backend> = Backend::available().collect();
    assert_eq!(missing.len() + available.len(), Backend::ALL.len());
    assert!(available.contains(&Backend::Scalar));
    assert!(available.contains(&Backend::detect()));
    if missing.is_empty() {
        eprintln!("every backend is available here; BackendUnavailable cannot be provoked");
        assert!(Backend::ALL.iter().all(|b| b.is_available()));
        return;
    }
    for b in missing {
        for o in [SkinOptions::default(), SkinOptions::default().with_renormalize(true)] {
            let mut outs = Outputs::all(N);
            let r = b.skin(&m.palette, &infl, &input.view(), &mut outs.view(), o);
            assert_eq!(r, Err(Error::BackendUnavailable { backend: b.name() }), "{b}");
            outs.assert_untouched(b.name());
            // Reported even when the call is otherwise invalid (checked first), and
            // even for an empty call.
            let mut short = Outputs::all(N - 1);
            let r = b.skin(&m.palette, &infl, &input.view(), &mut short.view(), o);
            assert_eq!(r, Err(Error::BackendUnavailable { backend: b.name() }), "{b}");
            short.assert_untouched(b.name());
            let empty =
                Influences::<u8, f32>::new(&[&[]], &[&[]], 0, WeightSumPolicy::DEFAULT).unwrap();
            let mut none = Outputs::all(0);
            let r =
                b.skin(&[] as &[JointMatrix], &empty, &Inputs::all(0).view(), &mut none.view(), o);
            assert_eq!(r, Err(Error::BackendUnavailable { backend: b.name() }), "{b}");
            none.assert_untouched(b.name());
        }
    }
}

// ---------------------------------------------------------------------------------
// Empty inputs
// ---------------------------------------------------------------------------------

#[test]
fn zero_vertices_is_ok_and_writes_nothing() {
    let (ej, ew): ([&[u8]; 4], [&[Unorm8]; 4]) = ([&[]; 4], [&[]; 4]);
    let e8 = Influences::new(&ej, &ew, 3, WeightSumPolicy::DEFAULT).unwrap();
    let e16 = Influences::<u16, f32>::new(&[&[]], &[&[]], 0, WeightSumPolicy::DEFAULT).unwrap();
    let palette = [JointMatrix::IDENTITY; 3];
    for (what, backend, o) in calls() {
        for spec in [full(0), (0, None, None), (0, Some(0), None)] {
            let input = Inputs::all(0);
            let mut outs = Outputs::new(spec.0, spec.1, spec.2);
            assert_eq!(call(backend, &palette, &e8, &input.view(), &mut outs, o), Ok(()), "{what}");
            outs.assert_untouched(&what);
            // An empty palette is enough for no vertices.
            assert_eq!(call(backend, &[], &e16, &input.view(), &mut outs, o), Ok(()), "{what}");
            assert_eq!(call(backend, &[], &e8, &input.view(), &mut outs, o), Ok(()), "{what}");
            outs.assert_untouched(&what);
        }
        // Lengths are still checked with no vertices.
        let mut outs = Outputs::new(1, None, None);
        assert_eq!(
            call(backend, &[], &e16, &Inputs::all(0).view(), &mut outs, o),
            Err(length(Stream::OutPositions, 0, 1)),
            "{what}"
        );
        outs.assert_untouched(&what);
        let mut outs = Outputs::new(0, Some(0), None);
        assert_eq!(
            call(backend, &[], &e16, &Inputs::new(0, None, None).view(), &mut outs, o),
            Err(Error::MissingInput { stream: Stream::Normals }),
            "{what}"
        );
        outs.assert_untouched(&what);
    }
}

// ---------------------------------------------------------------------------------
// Non-finite palettes
// ---------------------------------------------------------------------------------

#[test]
fn non_finite_palette_values_are_not_an_error() {
    // Joint 0 finite, joints 1–3 each with one special value; vertex v uses joint
    // v % 4 with weight 1 and joint (v + 1) % 4 with weight 0.
    let n = N;
    let mut palette = [JointMatrix::IDENTITY; 4];
    palette[1].rows[0][3] = f32::NAN;
    palette[2].rows[1][1] = f32::INFINITY;
    palette[3].rows[2][0] = f32::NEG_INFINITY;
    let j0: Vec<u16> = (0..n).map(|v| (v % 4) as u16).collect();
    let j1: Vec<u16> = (0..n).map(|v| ((v + 1) % 4) as u16).collect();
    let w0 = vec![1.0f32; n];
    let w1 = vec![0.0f32; n];
    let infl = Influences::new(&[&j0, &j1], &[&w0, &w1], 4, WeightSumPolicy::DEFAULT).unwrap();
    // assert_skins checks every backend against every other, bit for bit.
    let input = Inputs::all(n);
    let out = assert_skins(&palette, &infl, &input, full(n));
    let out_ref_y = |v: usize| input.pos[1][v];
    // Every vertex reaches a non-finite entry (joint 0 is always paired with joint 1
    // or 3), so every position has a non-finite component.
    for v in 0..n {
        let p: Vec<f32> = out.pos.iter().map(|pl| pl[PAD + v]).collect();
        assert!(p.iter().any(|f| !f.is_finite()), "vertex {v}: {p:?}");
        // A zero weight still takes part: vertex 4i is fully on the identity joint 0,
        // with weight 0 on joint 1 whose x translation is NaN, and 0·NaN is NaN.
        if v % 4 == 0 {
            assert!(p[0].is_nan(), "vertex {v}: {p:?}");
            assert_eq!(p[1].to_bits(), out_ref_y(v).to_bits(), "vertex {v}");
        }
    }
    // Tangent w is copied unchanged even so.
    let tw = &out.tan.as_ref().unwrap()[3];
    let want = Inputs::all(n).tan.unwrap()[3].clone();
    assert_eq!(bits(&tw[PAD..PAD + n]), bits(&want));
}

#[test]
fn non_finite_palette_without_reaching_it() {
    // Only joint 0 is used; a NaN palette entry elsewhere changes nothing.
    let n = N;
    let mut palette = [JointMatrix::IDENTITY; 3];
    palette[2].rows = [[f32::NAN; 4]; 3];
    let j = vec![0u8; n];
    let w = vec![Unorm16(65535); n];
    let infl = Influences::new(&[&j], &[&w], 3, WeightSumPolicy::DEFAULT).unwrap();
    let input = Inputs::all(n);
    let out = assert_skins(&palette, &infl, &input, full(n));
    for (o, i) in out.pos.iter().zip(&input.pos) {
        assert_eq!(bits(&o[PAD..PAD + n]), bits(i));
    }
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|f| f.to_bits()).collect()
}

// ---------------------------------------------------------------------------------
// Display
// ---------------------------------------------------------------------------------

#[test]
fn display_of_every_variant_mentions_its_numbers() {
    let cases: Vec<(Error, Vec<&str>)> = vec![
        (length(Stream::Positions, 1234, 567), vec!["1234", "567", "positions"]),
        (length(Stream::Joints { slot: 6 }, 11, 12), vec!["11", "12", "6"]),
        (Error::PlaneMismatch { axis: 'w', expected: 31, found: 29 }, vec!["w", "31", "29"]),
        (Error::MissingInput { stream: Stream::Tangents }, vec!["tangents"]),
        (Error::InfluenceCount { found: 9 }, vec!["9"]),
        (Error::SlotCountMismatch { joints: 3, weights: 5 }, vec!["3", "5"]),
        (
            Error::SizeOverflow { vertices: usize::MAX, influences: 7 },
            vec!["18446744073709551615", "7"],
        ),
        (
            Error::JointOutOfRange { vertex: 4321, slot: 6, joint: 777, joint_count: 55 },
            vec!["4321", "6", "777", "55"],
        ),
        (Error::PaletteTooShort { max_joint: 88, palette_len: 42 }, vec!["88", "42"]),
        (Error::WeightNotFinite { vertex: 913, slot: 2, value: f32::NAN }, vec!["913", "2", "NaN"]),
        (
            Error::WeightNotFinite { vertex: 914, slot: 3, value: f32::NEG_INFINITY },
            vec!["914", "3", "inf"],
        ),
        (Error::WeightNegative { vertex: 808, slot: 5, value: -0.125 }, vec!["808", "5", "-0.125"]),
        (Error::WeightSum { vertex: 6060, sum: 0.75 }, vec!["6060", "0.75"]),
        (Error::ZeroWeights { vertex: 7070 }, vec!["7070"]),
        (Error::ParentOrder { joint: 12, parent: 34 }, vec!["12", "34"]),
        (
            Error::ParentOutOfRange { joint: 21, parent: 430, joint_count: 99 },
            vec!["21", "430", "99"],
        ),
        (Error::TooManyJoints { count: 65537, max: 65536 }, vec!["65537", "65536"]),
        (Error::SingularBind { joint: 313 }, vec!["313"]),
        (Error::BackendUnavailable { backend: "neon" }, vec!["neon"]),
    ];
    for (e, needles) in &cases {
        let s = e.to_string();
        assert!(!s.trim().is_empty(), "{e:?}");
        for n in needles {
            assert!(s.contains(n), "{e:?} displays as {s:?}, which lacks {n:?}");
        }
        // Usable as a std error.
        let boxed: Box<dyn std::error::Error> = Box::new(*e);
        assert_eq!(boxed.to_string(), s);
    }
    // Each numbered variant's text differs from the others'.
    let mut texts: Vec<String> = cases.iter().map(|(e, _)| e.to_string()).collect();
    texts.sort();
    texts.dedup();
    assert_eq!(texts.len(), cases.len());
}

#[test]
fn display_of_every_stream() {
    let streams = [
        Stream::Positions,
        Stream::Normals,
        Stream::Tangents,
        Stream::OutPositions,
        Stream::OutNormals,
        Stream::OutTangents,
        Stream::Joints { slot: 7 },
        Stream::Weights { slot: 5 },
        Stream::InverseBinds,
        Stream::LocalTransforms,
        Stream::WorldTransforms,
        Stream::Palette,
        Stream::Pivots,
        Stream::Rotations,
        Stream::Interleaved,
    ];
    let texts: Vec<String> = streams.iter().map(|s| s.to_string()).collect();
    for (s, t) in streams.iter().zip(&texts) {
        assert!(!t.trim().is_empty(), "{s:?}");
    }
    assert!(texts[6].contains('7'));
    assert!(texts[7].contains('5'));
    let mut unique = texts.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), streams.len(), "{texts:?}");
    // A length error names its stream.
    for s in streams {
        let e = length(s, 1, 2);
        assert!(e.to_string().contains(&s.to_string()), "{e}");
    }
}

#[test]
fn dual_quats_from_non_rigid_matrices() {
    let rigid = JointMatrix::from(Affine3A::from_rotation_translation(
        glam::Quat::from_rotation_y(0.7),
        Vec3::new(1.0, 2.0, 3.0),
    ));
    let mut nan = rigid;
    nan.rows[2][1] = f32::NAN;
    let shear = Mat3A::from_cols(Vec3A::X, Vec3A::new(0.01, 1.0, 0.0), Vec3A::Z);
    let cases = [
        (JointMatrix::from(Affine3A::from_scale(Vec3::new(1.0, 1.001, 1.0))), false),
        (JointMatrix::from(Affine3A::from_scale(Vec3::new(1.0, -1.0, 1.0))), false),
        (JointMatrix::from(Affine3A::from_mat3(shear.into())), false),
        (nan, true),
    ];
    for (bad, is_nan) in cases {
        // The bad matrix is joint 2 of 3: the error names it and writes nothing.
        let matrices = [rigid, JointMatrix::IDENTITY, bad];
        let sentinel = DualQuat { real: [9.0; 4], dual: [9.0; 4] };
        let mut out = [sentinel; 3];
        match dual_quats_from_matrices(&matrices, &mut out) {
            Err(Error::NotRigid { joint: 2, deviation }) => {
                assert_eq!(deviation.is_nan(), is_nan, "{bad:?}: {deviation}");
                assert!(is_nan || deviation > RIGID_TOLERANCE, "{deviation}");
            }
            other => panic!("{bad:?}: {other:?}"),
        }
        assert_eq!(out, [sentinel; 3], "written on error");
    }
    // Too short an output: a length error naming the palette, nothing written.
    let mut out = [DualQuat::IDENTITY; 1];
    let e = dual_quats_from_matrices(&[rigid, rigid], &mut out).unwrap_err();
    assert_eq!(e, Error::LengthMismatch { stream: Stream::Palette, expected: 2, found: 1 });
}
