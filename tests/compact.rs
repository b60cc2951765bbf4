//! Compaction (`skinning::compact`): the counts and slot order it produces, the result
//! contract of `skin_compact` against `skin` on the uncompacted influences (every
//! backend, every joint and weight type, quantised zeros from rounding), bit-identity
//! across backends, reordering by count, and every error of the bad-input table.

use proptest::prelude::*;
use skinning::*;

/// As `tests/backends.rs`: proptest ignores its environment variables on wasm32.
fn config() -> ProptestConfig {
    let mut c = ProptestConfig { failure_persistence: None, ..ProptestConfig::default() };
    if let Some(n) = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()) {
        c.cases = n;
    }
    c
}

#[derive(Clone, Debug)]
struct Case {
    n: usize,
    slots: usize,
    joints: usize,
    /// Per vertex and slot: (joint draw, weight draw).
    infl: Vec<(u16, f32)>,
    /// Random finite palette entries (12 per joint), seeds for the vertex streams.
    palette: Vec<f32>,
    verts: Vec<f32>,
    normals: bool,
    tangents: bool,
    renormalize: bool,
}

/// A weight: exactly zero (30 %), tiny (20 %, which rounds to zero when quantised),
/// or anything in [0, 1).
fn weight() -> impl Strategy<Value = f32> {
    prop_oneof![3 => Just(0.0f32), 2 => 0.0f32..1e-4, 5 => 0.0f32..1.0]
}

fn case() -> impl Strategy<Value = Case> {
    (0usize..70, 1usize..=8, 1usize..300, any::<(bool, bool, bool)>()).prop_flat_map(
        |(n, slots, joints, (normals, tangents, renormalize))| {
            (
                proptest::collection::vec((any::<u16>(), weight()), n * slots),
                proptest::collection::vec(-4.0f32..4.0, joints * 12),
                proptest::collection::vec(-10.0f32..10.0, n * 7),
            )
                .prop_map(move |(infl, palette, verts)| Case {
                    n,
                    slots,
                    joints,
                    infl,
                    palette,
                    verts,
                    normals,
                    tangents,
                    renormalize,
                })
        },
    )
}

trait J: JointIndex {
    fn from(j: u16, joints: usize) -> Self;
}
impl J for u8 {
    fn from(j: u16, joints: usize) -> Self {
        (usize::from(j) % joints.min(256)) as u8
    }
}
impl J for u16 {
    fn from(j: u16, joints: usize) -> Self {
        (usize::from(j) % joints) as u16
    }
}
trait W: Weight {
    fn from(w: f32) -> Self;
}
impl W for f32 {
    fn from(w: f32) -> Self {
        w
    }
}
impl W for Unorm8 {
    fn from(w: f32) -> Self {
        Unorm8((w * 255.0).round() as u8)
    }
}
impl W for Unorm16 {
    fn from(w: f32) -> Self {
        Unorm16((w * 65535.0).round() as u16)
    }
}

struct Mesh<Jt, Wt> {
    joints: Vec<Vec<Jt>>,
    weights: Vec<Vec<Wt>>,
    palette: Vec<JointMatrix>,
    planes: Vec<Vec<f32>>,
}

impl<Jt: J, Wt: W> Mesh<Jt, Wt> {
    fn new(c: &Case) -> Self {
        let joints = (0..c.slots)
            .map(|k| (0..c.n).map(|v| Jt::from(c.infl[v * c.slots + k].0, c.joints)).collect())
            .collect();
        let weights = (0..c.slots)
            .map(|k| (0..c.n).map(|v| Wt::from(c.infl[v * c.slots + k].1)).collect())
            .collect();
        let palette = c
            .palette
            .chunks_exact(12)
            .map(|m| {
                JointMatrix::from_rows([0, 1, 2].map(|r| m[4 * r..4 * r + 4].try_into().unwrap()))
            })
            .collect();
        let planes = (0..7).map(|p| (0..c.n).map(|v| c.verts[v * 7 + p]).collect()).collect();
        Self { joints, weights, palette, planes }
    }

    fn influences(&self, c: &Case) -> Influences<'_, Jt, Wt> {
        let j: Vec<&[Jt]> = self.joints.iter().map(|p| &p[..]).collect();
        let w: Vec<&[Wt]> = self.weights.iter().map(|p| &p[..]).collect();
        Influences::new(&j, &w, c.joints, WeightSumPolicy::Unchecked).unwrap()
    }
}

/// Ten output planes (position xyz, normal xyz, tangent xyzw), `None` where off.
type Out = Vec<Option<Vec<f32>>>;

/// Skins `planes` (seven input planes: position, normal, tangent xyz; tangent w is
/// plane 3 again) with `f`, which gets the input and output.
fn skin_with(
    c: &Case,
    planes: &[Vec<f32>],
    f: impl FnOnce(&SkinInput<'_>, &mut SkinOutput<'_>, SkinOptions) -> Result<(), Error>,
) -> Out {
    let n = c.n;
    let p = |i: usize| &planes[i][..];
    let mut out: Vec<Vec<f32>> = vec![vec![f32::from_bits(0x7fc0_1234); n]; 10];
    let mut input = SkinInput::new(Vec3Planes::new(p(0), p(1), p(2)).unwrap());
    if c.normals {
        input = input.with_normals(Vec3Planes::new(p(3), p(4), p(5)).unwrap());
    }
    if c.tangents {
        input = input.with_tangents(Vec4Planes::new(p(4), p(5), p(6), p(3)).unwrap());
    }
    {
        let [px, py, pz, nx, ny, nz, tx, ty, tz, tw] = &mut out[..] else { unreachable!() };
        let mut output = SkinOutput::new(Vec3PlanesMut::new(px, py, pz).unwrap());
        if c.normals {
            output = output.with_normals(Vec3PlanesMut::new(nx, ny, nz).unwrap());
        }
        if c.tangents {
            output = output.with_tangents(Vec4PlanesMut::new(tx, ty, tz, tw).unwrap());
        }
        f(&input, &mut output, SkinOptions::default().with_renormalize(c.renormalize)).unwrap();
    }
    out.into_iter()
        .enumerate()
        .map(|(i, p)| {
            let on = i < 3 || (i < 6 && c.normals) || (i >= 6 && c.tangents);
            on.then_some(p)
        })
        .collect()
}

fn bits(o: &Out) -> Vec<Option<Vec<u32>>> {
    o.iter().map(|p| p.as_ref().map(|p| p.iter().map(|v| v.to_bits()).collect())).collect()
}

fn check<Jt: J, Wt: W>(c: &Case) -> Result<(), TestCaseError> {
    let mesh = Mesh::<Jt, Wt>::new(c);
    let infl = mesh.influences(c);
    let compact = CompactBuffer::new(&infl);
    let view = compact.view();

    // The counts and the slot order: the non-zero slots, in order, then zero padding.
    for v in 0..c.n {
        let kept: Vec<(usize, f32)> = (0..c.slots)
            .filter_map(|k| {
                let (j, w) = infl.get(v, k).unwrap();
                (w.to_f32() != 0.0).then(|| (j.index(), w.to_f32()))
            })
            .collect();
        let count = usize::from(view.counts()[v]);
        prop_assert_eq!(count, kept.len().max(1), "vertex {}", v);
        for k in 0..c.slots {
            let (j, w) = view.influences().get(v, k).unwrap();
            if k < kept.len() {
                prop_assert_eq!((j.index(), w.to_f32()), kept[k]);
            } else {
                prop_assert_eq!(w.to_f32(), 0.0);
            }
        }
    }

    let plain = skin_with(c, &mesh.planes, |i, o, opt| {
        Backend::Scalar.skin(&mesh.palette, &infl, i, o, opt)
    });
    let reference = skin_with(c, &mesh.planes, |i, o, opt| {
        Backend::Scalar.skin_compact(&mesh.palette, &view, i, o, opt)
    });
    // The result contract: `==` on every value (finite palette, dropped weights zero).
    prop_assert_eq!(&reference, &plain);

    for b in Backend::available() {
        let got =
            skin_with(c, &mesh.planes, |i, o, opt| b.skin_compact(&mesh.palette, &view, i, o, opt));
        prop_assert_eq!(bits(&got), bits(&reference), "backend {}", b);
    }

    // Reordered by count: the same values, once put back in the original order.
    let order = VertexOrder::by_count(view.counts()).unwrap();
    let sorted = compact.reordered(&order).unwrap();
    prop_assert!(sorted.counts().windows(2).all(|w| w[0] <= w[1]));
    for cnt in 1..=8 {
        let r = order.count_range(cnt).unwrap();
        prop_assert!(sorted.counts()[r].iter().all(|&x| usize::from(x) == cnt));
    }
    let planes: Vec<Vec<f32>> = mesh.planes.iter().map(|p| order.apply(p).unwrap()).collect();
    let sview = sorted.view();
    let reordered_ref = skin_with(c, &planes, |i, o, opt| {
        Backend::Scalar.skin_compact(&mesh.palette, &sview, i, o, opt)
    });
    for b in Backend::available() {
        let got =
            skin_with(c, &planes, |i, o, opt| b.skin_compact(&mesh.palette, &sview, i, o, opt));
        prop_assert_eq!(bits(&got), bits(&reordered_ref), "backend {} (reordered)", b);
    }
    let restored: Out = reordered_ref
        .iter()
        .map(|p| {
            p.as_ref().map(|p| {
                let mut d = vec![0.0; p.len()];
                order.restore_into(p, &mut d).unwrap();
                d
            })
        })
        .collect();
    prop_assert_eq!(&restored, &plain);
    Ok(())
}

#[test]
fn compacted_skinning_matches_plain_and_every_backend() {
    proptest!(config(), |(c in case())| {
        check::<u8, f32>(&c)?;
        check::<u8, Unorm8>(&c)?;
        check::<u8, Unorm16>(&c)?;
        check::<u16, f32>(&c)?;
        check::<u16, Unorm8>(&c)?;
        check::<u16, Unorm16>(&c)?;
    });
}

/// Groups are 16 vertices from the first, whatever the backend's block: a count-4 vertex
/// in the second group makes all of that group (and only it) blend four slots, which the
/// histogram of blended influences shows.
#[test]
fn groups_take_their_largest_count() {
    let n = 40;
    let slots = 4;
    let mut w: Vec<Vec<f32>> = vec![vec![0.0; n]; slots];
    let j: Vec<Vec<u8>> = vec![vec![0; n]; slots];
    w[0].fill(1.0);
    for plane in &mut w {
        plane[20] = 0.25;
    }
    let jp: Vec<&[u8]> = j.iter().map(|p| &p[..]).collect();
    let wp: Vec<&[f32]> = w.iter().map(|p| &p[..]).collect();
    let infl = Influences::new(&jp, &wp, 1, WeightSumPolicy::DEFAULT).unwrap();
    let compact = CompactBuffer::new(&infl);
    let view = compact.view();
    let mut h = [0usize; 9];
    h[1] = 39;
    h[4] = 1;
    assert_eq!(view.histogram(), h);
    assert_eq!(view.blended_influences(), 16 + 16 * 4 + 8);
}

fn two_slot_mesh() -> (Vec<u8>, Vec<u8>, Vec<f32>, Vec<f32>) {
    (vec![0, 1, 2], vec![1, 2, 0], vec![1.0, 0.0, 0.5], vec![0.0, 1.0, 0.5])
}

#[test]
fn compact_influences_new_rejects_bad_counts() {
    let (j0, j1, w0, w1) = two_slot_mesh();
    let infl = Influences::new(&[&j0, &j1], &[&w0, &w1], 3, WeightSumPolicy::DEFAULT).unwrap();
    assert_eq!(
        CompactInfluences::new(infl, &[1, 1]).unwrap_err(),
        Error::LengthMismatch { stream: Stream::Counts, expected: 3, found: 2 }
    );
    assert_eq!(
        CompactInfluences::new(infl, &[1, 0, 2]).unwrap_err(),
        Error::CountOutOfRange { vertex: 1, count: 0, slots: 2 }
    );
    assert_eq!(
        CompactInfluences::new(infl, &[2, 2, 3]).unwrap_err(),
        Error::CountOutOfRange { vertex: 2, count: 3, slots: 2 }
    );
    // Vertex 2 has a non-zero weight in slot 1, so count 1 would drop it.
    assert_eq!(
        CompactInfluences::new(infl, &[1, 2, 1]).unwrap_err(),
        Error::WeightBeyondCount { vertex: 2, slot: 1, count: 1 }
    );
    // Vertex 1's non-zero weight is in slot 1: these planes are not compacted.
    assert_eq!(
        CompactInfluences::new(infl, &[1, 1, 2]).unwrap_err(),
        Error::WeightBeyondCount { vertex: 1, slot: 1, count: 1 }
    );
    let ok = CompactInfluences::new(infl, &[1, 2, 2]).unwrap();
    assert_eq!(ok.counts(), [1, 2, 2]);
}

#[test]
fn compact_into_checks_its_planes_and_writes_nothing_on_error() {
    let (j0, j1, w0, w1) = two_slot_mesh();
    let infl = Influences::new(&[&j0, &j1], &[&w0, &w1], 3, WeightSumPolicy::DEFAULT).unwrap();
    let (mut a, mut b) = ([9u8; 3], [9u8; 3]);
    let (mut x, mut y) = ([9.0f32; 3], [9.0f32; 2]);
    let mut counts = [9u8; 3];
    {
        let mut jp: [&mut [u8]; 2] = [&mut a, &mut b];
        let mut wp: [&mut [f32]; 2] = [&mut x, &mut y];
        assert_eq!(
            compact_into(&infl, &mut jp, &mut wp, &mut counts).unwrap_err(),
            Error::LengthMismatch { stream: Stream::Weights { slot: 1 }, expected: 3, found: 2 }
        );
    }
    assert_eq!((a, b, x, counts), ([9; 3], [9; 3], [9.0; 3], [9; 3]));
    {
        let mut jp: [&mut [u8]; 1] = [&mut a];
        let mut wp: [&mut [f32]; 1] = [&mut x];
        assert_eq!(
            compact_into(&infl, &mut jp, &mut wp, &mut counts).unwrap_err(),
            Error::SlotCountMismatch { joints: 1, weights: 1 }
        );
    }
    let mut short = [9u8; 2];
    let mut y3 = [9.0f32; 3];
    {
        let mut jp: [&mut [u8]; 2] = [&mut a, &mut b];
        let mut wp: [&mut [f32]; 2] = [&mut x, &mut y3];
        assert_eq!(
            compact_into(&infl, &mut jp, &mut wp, &mut short).unwrap_err(),
            Error::LengthMismatch { stream: Stream::Counts, expected: 3, found: 2 }
        );
    }
    assert_eq!((a, x, y3), ([9; 3], [9.0; 3], [9.0; 3]));
    let mut jp: [&mut [u8]; 2] = [&mut a, &mut b];
    let mut wp: [&mut [f32]; 2] = [&mut x, &mut y3];
    let view = compact_into(&infl, &mut jp, &mut wp, &mut counts).unwrap();
    assert_eq!(view.counts(), [1, 1, 2]);
    // Vertex 1 kept slot 1 (joint 2, weight 1) in front, padded with its own joint.
    assert_eq!(view.influences().get(1, 0), Some((2, 1.0)));
    assert_eq!(view.influences().get(1, 1), Some((2, 0.0)));
}

#[test]
fn vertex_order_rejects_what_is_not_a_permutation() {
    assert_eq!(
        VertexOrder::from_new_to_old(vec![0, 3, 1]).unwrap_err(),
        Error::NotAPermutation { position: 1, index: 3, len: 3 }
    );
    assert_eq!(
        VertexOrder::from_new_to_old(vec![2, 0, 2]).unwrap_err(),
        Error::NotAPermutation { position: 2, index: 2, len: 3 }
    );
    let order = VertexOrder::from_new_to_old(vec![2, 0, 1]).unwrap();
    assert_eq!(order.old_to_new(), [1, 2, 0]);
    assert_eq!(order.count_range(1), None);
    assert_eq!(
        VertexOrder::by_count(&[1, 9, 2]).unwrap_err(),
        Error::CountOutOfRange { vertex: 1, count: 9, slots: 8 }
    );
    assert_eq!(
        VertexOrder::by_count(&[2, 0]).unwrap_err(),
        Error::CountOutOfRange { vertex: 1, count: 0, slots: 8 }
    );
}

#[test]
fn vertex_order_checks_lengths_and_indices_and_writes_nothing_on_error() {
    let order = VertexOrder::by_count(&[2, 1, 2, 1]).unwrap();
    assert_eq!(order.new_to_old(), [1, 3, 0, 2]);
    assert_eq!(order.count_range(1), Some(0..2));
    assert_eq!(order.count_range(2), Some(2..4));
    assert_eq!(order.apply(&[10, 11, 12, 13]).unwrap(), [11, 13, 10, 12]);
    let vd =
        |expected, found| Error::LengthMismatch { stream: Stream::VertexData, expected, found };
    assert_eq!(order.apply(&[1, 2, 3]).unwrap_err(), vd(4, 3));
    let mut dst = [0; 3];
    assert_eq!(order.apply_into(&[1, 2, 3, 4], &mut dst).unwrap_err(), vd(4, 3));
    assert_eq!(order.restore_into(&[1, 2, 3, 4], &mut dst).unwrap_err(), vd(4, 3));
    assert_eq!(dst, [0; 3]);
    let mut back = [0; 4];
    order.restore_into(&[11, 13, 10, 12], &mut back).unwrap();
    assert_eq!(back, [10, 11, 12, 13]);

    let mut tri = [0u32, 1, 2, 2, 3, 4];
    assert_eq!(
        order.remap_indices_u32(&mut tri).unwrap_err(),
        Error::IndexOutOfRange { position: 5, index: 4, vertices: 4 }
    );
    assert_eq!(tri, [0, 1, 2, 2, 3, 4]);
    let mut tri = [0u32, 1, 2, 2, 3, 0];
    order.remap_indices_u32(&mut tri).unwrap();
    assert_eq!(tri, [2, 0, 3, 3, 1, 2]);
    let mut tri16 = [3u16, 7];
    assert_eq!(
        order.remap_indices_u16(&mut tri16).unwrap_err(),
        Error::IndexOutOfRange { position: 1, index: 7, vertices: 4 }
    );
    assert_eq!(tri16, [3, 7]);
    let mut tri16 = [3u16, 0];
    order.remap_indices_u16(&mut tri16).unwrap();
    assert_eq!(tri16, [1, 2]);

    // A 16-bit index whose vertex moves past 65,535.
    let mut counts = vec![1u8; 70_000];
    counts[0] = 2;
    let big = VertexOrder::by_count(&counts).unwrap();
    let mut idx = [1u16, 0];
    assert_eq!(
        big.remap_indices_u16(&mut idx).unwrap_err(),
        Error::IndexOutOfRange { position: 1, index: 69_999, vertices: 65_536 }
    );
    assert_eq!(idx, [1, 0]);

    let (j0, j1, w0, w1) = two_slot_mesh();
    let infl = Influences::new(&[&j0, &j1], &[&w0, &w1], 3, WeightSumPolicy::DEFAULT).unwrap();
    assert_eq!(
        CompactBuffer::new(&infl).reordered(&order).unwrap_err(),
        Error::LengthMismatch { stream: Stream::Permutation, expected: 3, found: 4 }
    );
}

/// `skin_compact` validates like `skin`, and writes nothing on error.
#[test]
fn skin_compact_errors_leave_output_untouched() {
    let (j0, j1, w0, w1) = two_slot_mesh();
    let infl = Influences::new(&[&j0, &j1], &[&w0, &w1], 3, WeightSumPolicy::DEFAULT).unwrap();
    let compact = CompactBuffer::new(&infl);
    let (x, y, z) = ([1.0f32; 3], [2.0f32; 3], [3.0f32; 3]);
    let (mut ox, mut oy) = ([7.0f32; 3], [7.0f32; 3]);
    let short = [JointMatrix::IDENTITY; 2];
    let input = SkinInput::new(Vec3Planes::new(&x, &y, &z).unwrap());
    let two = SkinInput::new(Vec3Planes::new(&x[..2], &y[..2], &z[..2]).unwrap());
    let mut oz3 = [7.0f32; 3];
    let mut out = SkinOutput::new(Vec3PlanesMut::new(&mut ox, &mut oy, &mut oz3).unwrap());
    assert_eq!(
        skin_compact(&short, &compact.view(), &input, &mut out, SkinOptions::default())
            .unwrap_err(),
        Error::PaletteTooShort { max_joint: 2, palette_len: 2 }
    );
    let palette = [JointMatrix::IDENTITY; 3];
    assert_eq!(
        skin_compact(&palette, &compact.view(), &two, &mut out, SkinOptions::default())
            .unwrap_err(),
        Error::LengthMismatch { stream: Stream::Positions, expected: 3, found: 2 }
    );
    let _ = out;
    assert_eq!((ox, oy, oz3), ([7.0; 3], [7.0; 3], [7.0; 3]));
}
