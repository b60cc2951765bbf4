//! The bit-exact suites. First the scalar backend against an independent model of the
//! arithmetic contract (`tests/support/model.rs`, written from the documentation, not
//! from the kernel), then every other backend against scalar, over random inputs that
//! reach every lane width and tail length, all six joint/weight type pairs, joints
//! across the whole `u8` and `u16` range (palettes up to 65,536 entries), an offset of
//! its own for every input, influence and output plane, 1–8 slots, every stream
//! combination, renormalisation on and off, and values from denormal to 1e30.
//!
//! One generic body ([`check`]), expanded once per backend. A backend this machine
//! cannot run is reported as skipped on stderr, never silently passed. `PROPTEST_CASES`
//! sets the case count (CI raises it to 10,000).

use glam::Vec3;
use proptest::prelude::*;
use skinning::*;

#[path = "support/model.rs"]
mod model;

/// Written into every output plane before a call: an element a backend forgot to write
/// keeps it. No output has these bits: the suites draw no NaN input, so every NaN the
/// arithmetic makes has the default payload (and the non-finite palette cases use
/// `f32::NAN`), never this one.
const SENTINEL: f32 = f32::from_bits(0x7fc0_1234);
/// Sentinel elements after each output plane's end, to catch a write past it.
const SLACK: usize = 3;

/// How the palette is made.
#[derive(Clone, Debug)]
enum Palette {
    /// Every entry drawn by proptest (small palettes).
    Drawn(Vec<[f32; 12]>),
    /// `len` entries (up to 65,536) from a generator seeded with `seed`, with the same
    /// value classes as [`value`]: too many to draw one by one (and to print).
    Seeded { len: usize, seed: u64 },
}

/// Raw material for one call; the typed inputs are derived from it.
#[derive(Clone, Debug)]
struct Case {
    n: usize,
    slots: usize,
    /// Joint type (0: `u8`, 1: `u16`) and weight type (0: `f32`, 1: `Unorm8`,
    /// 2: `Unorm16`): the six pairs of [`outputs`].
    types: (u8, u8),
    palette: Palette,
    /// Slot-major, `n` per slot, every one below the palette's length.
    joints: Vec<u16>,
    weights: Vec<u32>,
    /// The ten input planes' values, `n` each: positions xyz, normals xyz, tangents xyzw.
    values: Vec<f32>,
    /// Where each input plane starts in its buffer (the elements before are NaN).
    in_offsets: [usize; 10],
    /// Where each output plane starts in its buffer.
    out_offsets: [usize; 10],
    /// Where each joint plane (0..8) and weight plane (8..16) starts in its buffer.
    influence_offsets: [usize; 16],
    normals: bool,
    tangents: bool,
    renormalize: bool,
    /// Slot 0's weights all exactly one (as normalised one-slot vertices are), except at
    /// this vertex (none when it is `n` or beyond): reaches the one-slot kernel's
    /// unit-weight blocks and, around the exception, the ordinary ones beside them.
    unit_slot0: Option<usize>,
    /// Whether the whole call asks for the box of its positions.
    bounds: bool,
    /// Two cut points (each taken modulo `n + 1`): the call is also skinned as the
    /// three pieces between them, through sub-range views, each with a box of its own.
    cuts: [usize; 2],
    /// Dual quaternion skinning: the palette is each entry's first eight values as a
    /// [`DualQuat`] (any values: the contract holds for every input, unit or not).
    dqs: bool,
}

/// A float of one of the [`value`] classes, from integers: `class` picks the class,
/// `r` the value within it. Used where proptest's float sampler is too slow (under
/// miri, and for the entries of big palettes).
fn value_from(class: u8, r: u32) -> f32 {
    // A float in [0, 1) from the top 24 bits, then a signed one in [-1, 1).
    let unit = (r >> 8) as f32 / (1u32 << 24) as f32;
    let signed = 2.0 * unit - 1.0;
    match class % 12 {
        0..=3 => 10.0 * signed,
        4 => 1e-30 * signed,
        5 => f32::from_bits(1 + r % 0x007f_ffff),
        6 => -f32::from_bits(1 + r % 0x007f_ffff),
        7 => 1e30 * signed,
        8 => 0.0,
        9 => -0.0,
        10 => (r % 2000) as f32 - 1000.0,
        _ => 1e6 * signed,
    }
}

/// A float from one of several classes: ordinary, tiny, denormal, huge, signed zeros,
/// integers; never NaN or infinite (those are tested on their own below).
#[cfg(not(miri))]
fn value() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -10.0f32..10.0,
        1 => -1e-30f32..1e-30,
        1 => (1u32..0x0080_0000).prop_map(f32::from_bits),
        1 => (1u32..0x0080_0000).prop_map(|b| -f32::from_bits(b)),
        1 => -1e30f32..1e30,
        1 => Just(0.0f32),
        1 => Just(-0.0f32),
        1 => (-1000i32..1000).prop_map(|i| i as f32),
        1 => -1e6f32..1e6,
    ]
}

/// The same classes under miri, drawn from integers: proptest's float-range sampler
/// costs seconds per value when interpreted, and a case holds hundreds of values.
#[cfg(miri)]
fn value() -> impl Strategy<Value = f32> {
    (0u8..12, any::<u32>()).prop_map(|(class, r)| value_from(class, r))
}

/// Vertex counts: 0…49 (every tail around lane widths 1, 4, 8 and 16) and random large
/// ones; slots 1…8; plane offsets 0…16 (every misalignment of a 64-byte vector).
/// Under miri, which interprets every operation, only 0…3·8+1 vertices (every AVX2 and
/// SSE2 tail, more than one full block of each) and offsets 0…8.
#[cfg(not(miri))]
fn shape() -> impl Strategy<Value = (usize, usize, usize)> {
    (prop_oneof![3 => 0usize..=49, 1 => 50usize..400], 1usize..=8, Just(17))
}

#[cfg(miri)]
fn shape() -> impl Strategy<Value = (usize, usize, usize)> {
    (0usize..=25, 1usize..=8, Just(9))
}

/// The palette length and the strategy of one joint. Most cases draw a small palette
/// (1…69 entries, every one drawn); 8 in 50 a medium one (70…256 entries for `u8`
/// joints, so they reach 255; 70…1,024 for `u16`, past 255); 1 in 50 a big one (256
/// for `u8`; for `u16` 65,536 half the time, else 256…65,536), with joints mostly in
/// the top 300 entries. Under miri only small ones (1…8 entries).
#[cfg(not(miri))]
fn palette_len(u16_joints: bool) -> impl Strategy<Value = (usize, bool)> {
    let medium = if u16_joints { 70usize..=1024 } else { 70usize..=256 };
    let big = if u16_joints {
        prop_oneof![Just(65_536usize), 256usize..=65_536].boxed()
    } else {
        Just(256usize).boxed()
    };
    prop_oneof![
        41 => (1usize..70).prop_map(|l| (l, false)),
        8 => medium.prop_map(|l| (l, true)),
        1 => big.prop_map(|l| (l, true)),
    ]
}

#[cfg(miri)]
fn palette_len(_u16_joints: bool) -> impl Strategy<Value = (usize, bool)> {
    (1usize..9).prop_map(|l| (l, false))
}

fn joint(len: usize) -> impl Strategy<Value = u16> {
    let top = len.saturating_sub(300);
    prop_oneof![1 => 0..len, 3 => top..len].prop_map(|j| j as u16)
}

fn case() -> impl Strategy<Value = Case> {
    ((0u8..2, 0u8..3), shape())
        .prop_flat_map(|(types, (n, slots, max_offset))| {
            (Just((types, n, slots, max_offset)), palette_len(types.0 == 1))
        })
        .prop_flat_map(|((types, n, slots, max_offset), (len, seeded))| {
            let total = n * slots;
            let palette = if seeded {
                any::<u64>().prop_map(move |seed| Palette::Seeded { len, seed }).boxed()
            } else {
                proptest::collection::vec(proptest::array::uniform12(value()), len)
                    .prop_map(Palette::Drawn)
                    .boxed()
            };
            (
                Just((types, n, slots)),
                palette,
                proptest::collection::vec(joint(len), total),
                proptest::collection::vec(any::<u32>(), total),
                proptest::collection::vec(value(), 10 * n),
                (
                    proptest::array::uniform10(0..max_offset),
                    proptest::array::uniform10(0..max_offset),
                    proptest::array::uniform16(0..max_offset),
                ),
                (any::<(bool, bool, bool)>(), proptest::option::of(0..n + 8)),
                (any::<bool>(), proptest::array::uniform2(any::<usize>())),
            )
        })
        .prop_map(|((types, n, slots), palette, joints, weights, values, offsets, flags, more)| {
            Case {
                n,
                slots,
                types,
                palette,
                joints,
                weights,
                values,
                in_offsets: offsets.0,
                out_offsets: offsets.1,
                influence_offsets: offsets.2,
                normals: flags.0.0,
                tangents: flags.0.1,
                renormalize: flags.0.2,
                unit_slot0: flags.1,
                bounds: more.0,
                cuts: more.1,
                dqs: false,
            }
        })
}

/// [`case`] for dual quaternion skinning.
fn dq_case() -> impl Strategy<Value = Case> {
    case().prop_map(|c| Case { dqs: true, ..c })
}

/// splitmix64: a small, fast generator for the entries of seeded palettes.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

fn palette(p: &Palette) -> Vec<JointMatrix> {
    let rows = |e: [f32; 12]| JointMatrix::from_rows(bytemuck::cast(e));
    match p {
        Palette::Drawn(entries) => entries.iter().map(|&e| rows(e)).collect(),
        Palette::Seeded { len, seed } => {
            let mut s = *seed;
            (0..*len)
                .map(|_| {
                    rows(core::array::from_fn(|_| {
                        let r = splitmix(&mut s);
                        value_from((r >> 32) as u8, r as u32)
                    }))
                })
                .collect()
        }
    }
}

/// A joint type of the suite.
trait TestJoint: JointIndex + model::ModelJoint {
    /// Stands before a plane's start: out of range of any palette but the biggest.
    const FILLER: Self;
    fn from_u16(j: u16) -> Self;
}
impl TestJoint for u8 {
    const FILLER: Self = u8::MAX;
    fn from_u16(j: u16) -> Self {
        u8::try_from(j).expect("u8 cases draw joints below 256")
    }
}
impl TestJoint for u16 {
    const FILLER: Self = u16::MAX;
    fn from_u16(j: u16) -> Self {
        j
    }
}

/// A weight type of the suite.
trait TestWeight: Weight + model::ModelWeight {
    /// Stands before a plane's start.
    const FILLER: Self;
    /// Exactly one: `1.0`, or `MAX` for the quantised types.
    const ONE: Self;
    fn from_raw(r: u32) -> Self;
}
impl TestWeight for f32 {
    const FILLER: Self = f32::NAN;
    const ONE: Self = 1.0;
    fn from_raw(r: u32) -> Self {
        // Non-negative and finite: a mix of ordinary weights and extreme ones.
        let v = f32::from_bits(r & 0x7fff_ffff);
        if v.is_finite() { if r & 1 == 0 { v % 1.0 } else { v } } else { 0.5 }
    }
}
impl TestWeight for Unorm8 {
    const FILLER: Self = Unorm8(u8::MAX);
    const ONE: Self = Unorm8(u8::MAX);
    fn from_raw(r: u32) -> Self {
        Unorm8(r as u8)
    }
}
impl TestWeight for Unorm16 {
    const FILLER: Self = Unorm16(u16::MAX);
    const ONE: Self = Unorm16(u16::MAX);
    fn from_raw(r: u32) -> Self {
        Unorm16(r as u16)
    }
}

/// `items` after `offset` copies of `filler`: a plane that starts `offset` elements
/// into its buffer.
fn at<T: Copy>(offset: usize, filler: T, items: impl Iterator<Item = T>) -> Vec<T> {
    core::iter::repeat_n(filler, offset).chain(items).collect()
}

/// The typed inputs of one case, each plane in a buffer of its own at its own offset.
struct Inputs<J, W> {
    palette: Vec<JointMatrix>,
    /// The same entries' first eight values as dual quaternions (DQS cases).
    dq_palette: Vec<DualQuat>,
    joints: Vec<Vec<J>>,
    weights: Vec<Vec<W>>,
    planes: Vec<Vec<f32>>,
}

impl<J: TestJoint, W: TestWeight> Inputs<J, W> {
    fn new(c: &Case) -> Self {
        let n = c.n;
        let slot = |k: usize| k * n..(k + 1) * n;
        let off = &c.influence_offsets;
        let matrices = palette(&c.palette);
        let dq_palette = matrices
            .iter()
            .map(|m| {
                let e = m.to_array();
                DualQuat { real: [e[0], e[1], e[2], e[3]], dual: [e[4], e[5], e[6], e[7]] }
            })
            .collect();
        Self {
            palette: matrices,
            dq_palette,
            joints: (0..c.slots)
                .map(|k| at(off[k], J::FILLER, c.joints[slot(k)].iter().map(|&j| J::from_u16(j))))
                .collect(),
            weights: (0..c.slots)
                .map(|k| {
                    let raw =
                        c.weights[slot(k)].iter().enumerate().map(|(v, &w)| match c.unit_slot0 {
                            Some(except) if k == 0 && v != except => W::ONE,
                            _ => W::from_raw(w),
                        });
                    at(off[8 + k], W::FILLER, raw)
                })
                .collect(),
            planes: (0..10)
                .map(|i| at(c.in_offsets[i], f32::NAN, c.values[slot(i)].iter().copied()))
                .collect(),
        }
    }

    fn joint_planes(&self, c: &Case) -> Vec<&[J]> {
        self.joints.iter().enumerate().map(|(k, p)| &p[c.influence_offsets[k]..]).collect()
    }

    fn weight_planes(&self, c: &Case) -> Vec<&[W]> {
        self.weights.iter().enumerate().map(|(k, p)| &p[c.influence_offsets[8 + k]..]).collect()
    }

    fn plane(&self, c: &Case, i: usize) -> &[f32] {
        &self.planes[i][c.in_offsets[i]..]
    }

    /// Whether plane `i` (of the ten) is skinned in this case.
    fn on(c: &Case, i: usize) -> bool {
        i < 3 || (c.normals && i < 6) || (c.tangents && i >= 6)
    }

    /// What the contract model says plane `i` holds (`None` where not skinned).
    fn model(&self, c: &Case) -> [Option<Vec<f32>>; 10] {
        let p = |i| self.plane(c, i);
        let input = model::Vertices {
            positions: [p(0), p(1), p(2)],
            normals: c.normals.then(|| [p(3), p(4), p(5)]),
            tangents: c.tangents.then(|| [p(6), p(7), p(8), p(9)]),
        };
        let (jp, wp) = (self.joint_planes(c), self.weight_planes(c));
        if c.dqs {
            model::skin_dq(&self.dq_palette, &jp, &wp, &input, c.renormalize).into_planes()
        } else {
            model::skin(&self.palette, &jp, &wp, &input, c.renormalize).into_planes()
        }
    }

    /// Skins with `backend` into sentinel-filled buffers, each output plane at its own
    /// offset with [`SLACK`] elements after it; returns the ten buffers (`None` where
    /// not skinned) and the box when asked for. With `cuts` (ascending vertex indices),
    /// skins the pieces between them instead, one call each through sub-range views,
    /// each with its own box, and returns the merged box.
    fn run(&self, backend: Backend, c: &Case, cuts: &[usize]) -> Skinned {
        let (jp, wp) = (self.joint_planes(c), self.weight_planes(c));
        let len = self.palette.len();
        let infl = Influences::new(&jp, &wp, len, WeightSumPolicy::Unchecked).unwrap();
        let p = |i| self.plane(c, i);
        let mut input = SkinInput::new(Vec3Planes::new(p(0), p(1), p(2)).unwrap());
        if c.normals {
            input = input.with_normals(Vec3Planes::new(p(3), p(4), p(5)).unwrap());
        }
        if c.tangents {
            input = input.with_tangents(Vec4Planes::new(p(6), p(7), p(8), p(9)).unwrap());
        }
        let mut out: [Vec<f32>; 10] =
            core::array::from_fn(|i| vec![SENTINEL; c.out_offsets[i] + c.n + SLACK]);
        let bounds;
        {
            let mut k = 0;
            let [o0, o1, o2, o3, o4, o5, o6, o7, o8, o9] = out.each_mut().map(|v| {
                k += 1;
                &mut v[c.out_offsets[k - 1]..][..c.n]
            });
            let mut output = SkinOutput::new(Vec3PlanesMut::new(o0, o1, o2).unwrap());
            if c.normals {
                output = output.with_normals(Vec3PlanesMut::new(o3, o4, o5).unwrap());
            }
            if c.tangents {
                output = output.with_tangents(Vec4PlanesMut::new(o6, o7, o8, o9).unwrap());
            }
            let opts = SkinOptions::default().with_renormalize(c.renormalize);
            if cuts.is_empty() {
                let mut b = Aabb::EMPTY;
                if c.bounds {
                    output = output.with_bounds(&mut b);
                }
                if c.dqs {
                    backend.skin(&self.dq_palette, &infl, &input, &mut output, opts).unwrap();
                } else {
                    backend.skin(&self.palette, &infl, &input, &mut output, opts).unwrap();
                }
                bounds = c.bounds.then_some(b);
            } else {
                let mut merged = Aabb::EMPTY;
                let mut rest = output;
                let mut from = 0;
                for &to in cuts.iter().chain([&c.n]) {
                    let (piece, tail) = rest.split_at(to - from).unwrap();
                    let mut b = Aabb { min: Vec3::NAN, max: Vec3::NAN };
                    let mut piece = piece.with_bounds(&mut b);
                    let (pi, pin) = (infl.slice(from..to).unwrap(), input.slice(from..to).unwrap());
                    if c.dqs {
                        backend.skin(&self.dq_palette, &pi, &pin, &mut piece, opts).unwrap();
                    } else {
                        backend.skin(&self.palette, &pi, &pin, &mut piece, opts).unwrap();
                    }
                    merged = merged.merge(b);
                    (rest, from) = (tail, to);
                }
                bounds = Some(merged);
            }
        }
        let mut i = 0;
        let planes = out.map(|v| {
            i += 1;
            Self::on(c, i - 1).then_some(v)
        });
        (planes, bounds)
    }
}

impl<J: TestJoint, W: TestWeight> Inputs<J, W> {
    /// Skins the case into an interleaved vertex buffer whose layout the case's output
    /// offsets pick (the attributes' order, gaps between them, bytes before and after),
    /// and into `[f32; 3]`/`[f32; 4]` slices, and checks both against `got` (the planar
    /// call's planes) and its box.
    fn check_records(
        &self,
        backend: Backend,
        c: &Case,
        got: &[Option<Vec<f32>>; 10],
        bounds: Option<Aabb>,
    ) -> Result<(), TestCaseError> {
        let (jp, wp) = (self.joint_planes(c), self.weight_planes(c));
        let infl =
            Influences::new(&jp, &wp, self.palette.len(), WeightSumPolicy::Unchecked).unwrap();
        let p = |i| self.plane(c, i);
        let mut input = SkinInput::new(Vec3Planes::new(p(0), p(1), p(2)).unwrap());
        let mut attrs = vec![(0usize, 12usize)];
        if c.normals {
            input = input.with_normals(Vec3Planes::new(p(3), p(4), p(5)).unwrap());
            attrs.push((1, 12));
        }
        if c.tangents {
            input = input.with_tangents(Vec4Planes::new(p(6), p(7), p(8), p(9)).unwrap());
            attrs.push((2, 16));
        }
        let o = c.out_offsets;
        // One of the orders of the attributes, and 0–8 bytes before the first and 0–4
        // after each (any alignment: records may start at any byte).
        let mut order = attrs.clone();
        let mut pick = o[0];
        for i in (1..order.len()).rev() {
            order.swap(i, pick % (i + 1));
            pick /= i + 1;
        }
        let mut offsets = [None; 3];
        let mut at = o[1] % 9;
        for (i, &(a, size)) in order.iter().enumerate() {
            offsets[a] = Some(at);
            at += size + o[2 + i] % 5;
        }
        let stride = at + o[5] % 5;
        let layout = VertexLayout {
            stride,
            position: offsets[0].unwrap(),
            normal: offsets[1],
            tangent: offsets[2],
        };
        let opts = SkinOptions::default().with_renormalize(c.renormalize);
        let mut bytes = vec![0xA5u8; c.n * stride];
        let mut b = Aabb::EMPTY;
        let mut out = VertexBufferOutput::new(&mut bytes, layout);
        if c.bounds {
            out = out.with_bounds(&mut b);
        }
        if c.dqs {
            backend.skin_vertex_buffer(&self.dq_palette, &infl, &input, &mut out, opts).unwrap();
        } else {
            backend.skin_vertex_buffer(&self.palette, &infl, &input, &mut out, opts).unwrap();
        }
        if let Some(want) = bounds {
            prop_assert_eq!(box_bits(&b), box_bits(&want), "{}: vertex buffer box", backend);
        }
        let mut covered = vec![false; stride];
        for &(a, size) in &attrs {
            let off = offsets[a].unwrap();
            covered[off..off + size].fill(true);
        }
        for (v, rec) in bytes.chunks_exact(stride.max(1)).enumerate() {
            for &(a, size) in &attrs {
                let off = offsets[a].unwrap();
                for e in 0..size / 4 {
                    let plane = [0, 3, 6][a] + e;
                    let at = off + 4 * e;
                    let x = f32::from_ne_bytes(rec[at..at + 4].try_into().unwrap());
                    let w = got[plane].as_ref().unwrap()[v];
                    let equal = if plane == 9 { w.to_bits() == x.to_bits() } else { same(w, x) };
                    prop_assert!(
                        equal,
                        "{backend}: {layout:?}: vertex {v}, plane {plane}: {w:e} vs {x:e}"
                    );
                }
            }
            for (i, &cov) in covered.iter().enumerate() {
                prop_assert!(
                    cov || rec[i] == 0xA5,
                    "{backend}: {layout:?}: vertex {v}: byte {i} written"
                );
            }
        }
        // Value slices: one buffer per attribute.
        let rows = |i: usize, k: usize| -> Vec<[f32; 4]> {
            (0..c.n)
                .map(|v| core::array::from_fn(|e| if e < k { p(i + e)[v] } else { 0.0 }))
                .collect()
        };
        let three =
            |r: Vec<[f32; 4]>| -> Vec<[f32; 3]> { r.iter().map(|a| [a[0], a[1], a[2]]).collect() };
        let (pos, nrm, tan) = (three(rows(0, 3)), three(rows(3, 3)), rows(6, 4));
        let (mut op, mut on, mut ot) =
            (vec![[0.0f32; 3]; c.n], vec![[0.0f32; 3]; c.n], vec![[0.0f32; 4]; c.n]);
        let ai = AosInput {
            positions: &pos[..],
            normals: c.normals.then_some(&nrm[..]),
            tangents: c.tangents.then_some(&tan[..]),
        };
        let mut b = Aabb::EMPTY;
        let mut ao = AosOutput {
            positions: &mut op[..],
            normals: c.normals.then_some(&mut on[..]),
            tangents: c.tangents.then_some(&mut ot[..]),
            bounds: c.bounds.then_some(&mut b),
        };
        if c.dqs {
            backend.skin_aos(&self.dq_palette, &infl, &ai, &mut ao, opts).unwrap();
        } else {
            backend.skin_aos(&self.palette, &infl, &ai, &mut ao, opts).unwrap();
        }
        if let Some(want) = bounds {
            prop_assert_eq!(box_bits(&b), box_bits(&want), "{}: values box", backend);
        }
        let flat: [&[f32]; 3] = [op.as_flattened(), on.as_flattened(), ot.as_flattened()];
        for &(a, size) in &attrs {
            let k = size / 4;
            for (i, &x) in flat[a].iter().enumerate() {
                let plane = [0, 3, 6][a] + i % k;
                let w = got[plane].as_ref().unwrap()[i / k];
                let equal = if plane == 9 { w.to_bits() == x.to_bits() } else { same(w, x) };
                prop_assert!(
                    equal,
                    "{backend}: values: vertex {}, plane {plane}: {w:e} vs {x:e}",
                    i / k
                );
            }
        }
        Ok(())
    }
}

/// A call's ten output buffers (`None` where not skinned) and its box, if asked for.
type Skinned = ([Option<Vec<f32>>; 10], Option<Aabb>);

/// The box the crate documents for these positions, computed here from the output:
/// per axis the least and greatest value that is not NaN (`+∞`/`−∞` when there is
/// none), a zero bound as `+0.0`; as bits.
fn expected_box(planes: &[Option<Vec<f32>>; 10]) -> [[u32; 3]; 2] {
    let axis = |p: &Option<Vec<f32>>, least: bool| {
        let values = p.as_ref().expect("positions are always skinned").iter().copied();
        let v = values.filter(|v| !v.is_nan()).fold(
            if least { f32::INFINITY } else { f32::NEG_INFINITY },
            |m, v| {
                if (least && v < m) || (!least && v > m) { v } else { m }
            },
        );
        if v == 0.0 { 0.0f32.to_bits() } else { v.to_bits() }
    };
    [
        core::array::from_fn(|i| axis(&planes[i], true)),
        core::array::from_fn(|i| axis(&planes[i], false)),
    ]
}

fn box_bits(b: &Aabb) -> [[u32; 3]; 2] {
    [b.min.to_array().map(f32::to_bits), b.max.to_array().map(f32::to_bits)]
}

/// Bitwise equality, with every NaN equal to every NaN.
fn same(a: f32, b: f32) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// The `n` values of each skinned output plane, after checking that the elements
/// around them still hold the sentinel.
fn written(
    who: Backend,
    c: &Case,
    out: [Option<Vec<f32>>; 10],
) -> Result<[Option<Vec<f32>>; 10], TestCaseError> {
    let mut planes: [Option<Vec<f32>>; 10] = Default::default();
    for (i, buf) in out.into_iter().enumerate() {
        let Some(buf) = buf else { continue };
        let off = c.out_offsets[i];
        for (j, v) in buf[..off].iter().chain(&buf[off + c.n..]).enumerate() {
            let at = if j < off { j } else { j + c.n };
            prop_assert!(
                v.to_bits() == SENTINEL.to_bits(),
                "{who}: plane {i}: element {at} outside {off}..{} written: {v:e}",
                off + c.n
            );
        }
        let values = &buf[off..off + c.n];
        if let Some(v) = values.iter().position(|v| v.to_bits() == SENTINEL.to_bits()) {
            prop_assert!(false, "{who}: plane {i}: vertex {v} not written");
        }
        planes[i] = Some(values.to_vec());
    }
    Ok(planes)
}

/// The one body of every suite: `backend` against its reference, bit for bit. The
/// reference of the scalar backend is the contract model; of every other backend,
/// the scalar backend.
fn check(backend: Backend, c: &Case) -> Result<(), TestCaseError> {
    match c.types {
        (0, 0) => check_typed::<u8, f32>(backend, c),
        (0, 1) => check_typed::<u8, Unorm8>(backend, c),
        (0, _) => check_typed::<u8, Unorm16>(backend, c),
        (_, 0) => check_typed::<u16, f32>(backend, c),
        (_, 1) => check_typed::<u16, Unorm8>(backend, c),
        (_, _) => check_typed::<u16, Unorm16>(backend, c),
    }
}

fn check_typed<J: TestJoint, W: TestWeight>(
    backend: Backend,
    c: &Case,
) -> Result<(), TestCaseError> {
    let inputs = Inputs::<J, W>::new(c);
    let (reference, want) = if backend == Backend::Scalar {
        let (jp, wp) = (inputs.joint_planes(c), inputs.weight_planes(c));
        let len = inputs.palette.len();
        let expected = model::influences_error(&jp, &wp, len, WeightSumPolicy::Unchecked);
        prop_assert!(expected.is_none(), "the model rejects the case: {expected:?}");
        ("contract model", inputs.model(c))
    } else {
        let (planes, _) = inputs.run(Backend::Scalar, c, &[]);
        ("scalar", written(Backend::Scalar, c, planes)?)
    };
    let (planes, bounds) = inputs.run(backend, c, &[]);
    let got = written(backend, c, planes)?;
    // The box, when asked for, is exactly that of the positions written.
    prop_assert_eq!(bounds.is_some(), c.bounds);
    if let Some(b) = &bounds {
        prop_assert_eq!(box_bits(b), expected_box(&got), "{}: box {:?}", backend, b);
    }
    // The same call as three pieces through sub-range views: the same bits (a vertex
    // may move between a block and the tail, so NaN payloads may differ: `same`), and
    // the merged box is the box of the whole, bit for bit.
    let mut cuts = c.cuts.map(|k| k % (c.n + 1));
    cuts.sort_unstable();
    let (planes, merged) = inputs.run(backend, c, &cuts);
    let pieces = written(backend, c, planes)?;
    for (plane, (w, g)) in got.iter().zip(&pieces).enumerate() {
        let (Some(w), Some(g)) = (w, g) else { continue };
        for (i, (&a, &b)) in w.iter().zip(g).enumerate() {
            let equal = if plane == 9 { a.to_bits() == b.to_bits() } else { same(a, b) };
            prop_assert!(
                equal,
                "{backend}: cut at {cuts:?}: plane {plane}, vertex {i}: {a:e} vs {b:e}"
            );
        }
    }
    let merged = merged.expect("pieces always ask for boxes");
    prop_assert_eq!(box_bits(&merged), expected_box(&got), "{}: cut at {:?}", backend, cuts);
    // The same call into a vertex buffer and into value slices (the kernel writes
    // records from its registers): the planar bits, the planar box, no other byte.
    inputs.check_records(backend, c, &got, bounds)?;
    for (plane, (w, g)) in want.iter().zip(&got).enumerate() {
        prop_assert_eq!(w.is_some(), g.is_some(), "plane {} skinned on one side only", plane);
        let (Some(w), Some(g)) = (w, g) else { continue };
        for (i, (&a, &b)) in w.iter().zip(g).enumerate() {
            // Tangent w is copied: the very bits, NaN payload included.
            let equal = if plane == 9 { a.to_bits() == b.to_bits() } else { same(a, b) };
            prop_assert!(
                equal,
                "{backend}: plane {plane}, vertex {i}: {reference} {a:e} ({:#x}) vs {b:e} ({:#x})",
                a.to_bits(),
                b.to_bits()
            );
        }
    }
    Ok(())
}

/// Palettes with NaN, ±inf, signed zeros and huge entries, reached with zero and
/// non-zero weights, for `backend` against its reference (see [`check`]).
fn check_non_finite_palettes(backend: Backend, dqs: bool) {
    let specials = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -0.0, 1e38];
    for (s, &v) in specials.iter().enumerate() {
        let mut entries = vec![[0.5f32; 12]; 3];
        entries[1][s % 12] = v;
        entries[2][(s * 5) % 12] = -v;
        // Under miri (interpreted) two sizes: both have full SSE2 and AVX2 blocks and a
        // tail.
        let sizes: &[usize] = if cfg!(miri) { &[5, 17] } else { &[1, 5, 17, 33] };
        for &n in sizes {
            for types in [(1, (s % 3) as u8), (0, ((s + 1) % 3) as u8)] {
                let c = Case {
                    n,
                    slots: 3,
                    types,
                    palette: Palette::Drawn(entries.clone()),
                    joints: (0..3 * n).map(|i| (i % 3) as u16).collect(),
                    weights: (0..3 * n as u32).map(|i| (i * 977) % 3).collect(),
                    values: (0..10 * n).map(|i| i as f32 * 0.25 - 3.0).collect(),
                    in_offsets: core::array::from_fn(|i| i % 3),
                    out_offsets: core::array::from_fn(|i| (i + s) % 5),
                    influence_offsets: core::array::from_fn(|i| i % 2),
                    normals: true,
                    tangents: true,
                    renormalize: s % 2 == 0,
                    unit_slot0: None,
                    bounds: true,
                    cuts: [n / 2, n / 3 + 1],
                    dqs,
                };
                if let Err(e) = check(backend, &c) {
                    panic!("special {v}, n = {n}, types {types:?}, dqs {dqs}: {e}");
                }
            }
        }
    }
}

/// The proptest configuration, with `PROPTEST_CASES` read here: proptest ignores its
/// environment variables on wasm32 (`contextualize_config` is a no-op there). Failure
/// persistence is off (the failing case is printed; integration tests have no source
/// file proptest could find to place a regressions file beside).
fn config() -> ProptestConfig {
    let mut c = ProptestConfig { failure_persistence: None, ..ProptestConfig::default() };
    if let Some(n) = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()) {
        c.cases = n;
    }
    c
}

/// The scalar backend, the reference of every other backend, against the model.
mod scalar {
    use super::*;

    #[test]
    fn matches_contract_model() {
        proptest!(config(), |(c in case())| {
            check(Backend::Scalar, &c)?;
        });
    }

    #[test]
    fn non_finite_palette_entries_match_contract_model() {
        check_non_finite_palettes(Backend::Scalar, false);
        check_non_finite_palettes(Backend::Scalar, true);
    }

    #[test]
    fn dqs_matches_contract_model() {
        proptest!(config(), |(c in dq_case())| {
            check(Backend::Scalar, &c)?;
        });
    }
}

macro_rules! backend_tests {
    ($($name:ident => $backend:expr),* $(,)?) => {$(
        mod $name {
            use super::*;

            fn available() -> bool {
                let b: Backend = $backend;
                if !b.is_available() {
                    eprintln!("SKIPPED: backend {b} is not available on this machine");
                }
                b.is_available()
            }

            #[test]
            fn bit_identical_to_scalar() {
                // Checked before any case is generated: a missing backend costs nothing.
                if !available() {
                    return;
                }
                proptest!(config(), |(c in case())| {
                    check($backend, &c)?;
                });
            }

            #[test]
            fn dqs_bit_identical_to_scalar() {
                if !available() {
                    return;
                }
                proptest!(config(), |(c in dq_case())| {
                    check($backend, &c)?;
                });
            }

            #[test]
            fn non_finite_palette_entries_agree() {
                if available() {
                    check_non_finite_palettes($backend, false);
                }
            }

            #[test]
            fn dqs_non_finite_palette_entries_agree() {
                if available() {
                    check_non_finite_palettes($backend, true);
                }
            }
        }
    )*};
}

backend_tests! {
    sse2 => Backend::Sse2,
    avx2 => Backend::Avx2,
    avx512 => Backend::Avx512,
    neon => Backend::Neon,
    simd128 => Backend::Simd128,
    portable => Backend::Portable,
}

#[test]
fn detected_backend_is_available_and_lists_itself() {
    let d = Backend::detect();
    assert!(d.is_available());
    assert!(Backend::available().any(|b| b == d));
    assert!(Backend::Scalar.is_available());
    for b in Backend::ALL {
        assert!(!b.is_available() || b.is_compiled(), "{b}");
    }
}
