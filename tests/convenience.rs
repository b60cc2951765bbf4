//! The convenience layer against the planar kernel: glam values in and out
//! (`skin_aos`), interleaved GPU vertex buffers (`skin_vertex_buffer`), run-time-typed
//! influences (`AnyInfluences`, `AnyInfluenceBuffer::from_gltf`), the owned `Mesh`, and
//! the constructors that take owned planes. Every result is compared bit for bit with
//! `Backend::skin` on the same data in planes, on every backend this machine runs, at
//! sizes around the 256-vertex runs and every lane width's tail.

use glam::{Affine3A, Quat, Vec3, Vec3A, Vec4};
use skinning::*;

#[path = "support/rng.rs"]
mod rng;
use rng::Rng;

fn v3(r: &mut Rng) -> Vec3 {
    Vec3::new(r.range(-2.0, 2.0), r.range(-2.0, 2.0), r.range(-2.0, 2.0))
}

const SIZES: [usize; 10] = [0, 1, 7, 15, 17, 255, 256, 257, 513, 1000];

/// One random mesh: values, and the same data in planes.
struct Case {
    pos: Vec<Vec3>,
    nrm: Vec<Vec3>,
    tan: Vec<Vec4>,
    joints: Vec<[u8; 4]>,
    weights: Vec<[Unorm8; 4]>,
    palette: Vec<JointMatrix>,
}

fn case(n: usize, seed: u64) -> Case {
    let mut r = Rng(seed | 1);
    let joint_count = 20;
    let palette = (0..joint_count)
        .map(|_| {
            let q = Quat::from_scaled_axis(v3(&mut r));
            JointMatrix::from(Affine3A::from_rotation_translation(q, v3(&mut r) * 3.0))
        })
        .collect();
    let mut weights = Vec::new();
    let mut joints = Vec::new();
    for _ in 0..n {
        let a = (r.next() % 256) as u8;
        let b = (r.next() % (256 - u64::from(a))) as u8;
        weights.push([Unorm8(a), Unorm8(b), Unorm8(255 - a - b), Unorm8(0)]);
        joints.push(core::array::from_fn(|_| (r.next() % joint_count as u64) as u8));
    }
    Case {
        pos: (0..n).map(|_| v3(&mut r)).collect(),
        nrm: (0..n).map(|_| v3(&mut r).normalize_or(Vec3::Z)).collect(),
        tan: (0..n).map(|_| v3(&mut r).normalize_or(Vec3::X).extend(-1.0)).collect(),
        joints,
        weights,
        palette,
    }
}

impl Case {
    fn buffer(&self) -> InfluenceBuffer<u8, Unorm8> {
        let sets = [(&self.joints[..], &self.weights[..])];
        InfluenceBuffer::from_gltf(&sets, self.palette.len(), WeightSumPolicy::Unchecked).unwrap()
    }

    /// `Backend::skin` on planes: positions, normals, tangents and the box.
    fn planar(&self, b: Backend, infl: &Influences<'_, u8, Unorm8>, o: SkinOptions) -> Planar {
        planar_streams(self, b, &self.palette, infl, None, (true, true), o)
    }
}

struct Planar {
    pos: Vec<Vec3>,
    nrm: Vec<Vec3>,
    tan: Vec<[f32; 4]>,
    bounds: Aabb,
}

fn bits3(v: &[Vec3]) -> Vec<[u32; 3]> {
    v.iter().map(|v| v.to_array().map(f32::to_bits)).collect()
}

fn bits_box(b: Aabb) -> [u32; 6] {
    let [a, c] = [b.min.to_array(), b.max.to_array()];
    [a[0], a[1], a[2], c[0], c[1], c[2]].map(f32::to_bits)
}

#[test]
fn aos_values_match_planar_skinning_bit_for_bit() {
    for b in Backend::available() {
        for (i, &n) in SIZES.iter().enumerate() {
            let c = case(n, 11 + i as u64);
            let buf = c.buffer();
            let o = SkinOptions::default().with_renormalize(i % 2 == 0);
            let want = c.planar(b, &buf.view(), o);
            let (mut p, mut nr, mut t) =
                (vec![Vec3::NAN; n], vec![Vec3::NAN; n], vec![Vec4::NAN; n]);
            let mut bounds = Aabb::EMPTY;
            let input = AosInput::new(&c.pos).with_normals(&c.nrm).with_tangents(&c.tan);
            let mut output = AosOutput::new(&mut p)
                .with_normals(&mut nr)
                .with_tangents(&mut t)
                .with_bounds(&mut bounds);
            b.skin_aos(&c.palette, &buf.view(), &input, &mut output, o).unwrap();
            assert_eq!(bits3(&p), bits3(&want.pos), "{b} n={n} positions");
            assert_eq!(bits3(&nr), bits3(&want.nrm), "{b} n={n} normals");
            let tb: Vec<[u32; 4]> = t.iter().map(|v| v.to_array().map(f32::to_bits)).collect();
            let wb: Vec<[u32; 4]> = want.tan.iter().map(|v| v.map(f32::to_bits)).collect();
            assert_eq!(tb, wb, "{b} n={n} tangents");
            assert_eq!(bits_box(bounds), bits_box(want.bounds), "{b} n={n} box");

            // Arrays and Vec3A in, positions only: the same positions.
            let arrays: Vec<[f32; 3]> = c.pos.iter().map(|v| v.to_array()).collect();
            let mut out = vec![[0.0f32; 3]; n];
            skin_aos(
                &c.palette,
                &buf.view(),
                &AosInput::new(&arrays),
                &mut AosOutput::new(&mut out),
                o,
            )
            .unwrap();
            let got: Vec<Vec3> = out.iter().map(|&a| Vec3::from_array(a)).collect();
            assert_eq!(bits3(&got), bits3(&want.pos), "{b} n={n} arrays");
            let wide: Vec<Vec3A> = c.pos.iter().map(|&v| v.into()).collect();
            let mut out = vec![Vec3A::ZERO; n];
            b.skin_aos(
                &c.palette,
                &buf.view(),
                &AosInput::new(&wide),
                &mut AosOutput::new(&mut out),
                o,
            )
            .unwrap();
            let got: Vec<Vec3> = out.iter().map(|&a| a.into()).collect();
            assert_eq!(bits3(&got), bits3(&want.pos), "{b} n={n} Vec3A");
        }
    }
}

#[test]
fn vertex_buffer_holds_the_planar_bits_and_leaves_other_bytes() {
    // A 52-byte vertex: a 4-byte colour at 0, tangent at 4, position at 20, normal at 36,
    // 4 bytes of padding at 48.
    let layout = VertexLayout { stride: 52, position: 20, normal: Some(36), tangent: Some(4) };
    for b in Backend::available() {
        for (i, &n) in SIZES.iter().enumerate() {
            let c = case(n, 101 + i as u64);
            let buf = c.buffer();
            let want = c.planar(b, &buf.view(), SkinOptions::default());
            let (p, nr, t) = (
                Vec3Buffer::from_vec3(&c.pos),
                Vec3Buffer::from_vec3(&c.nrm),
                Vec4Buffer::from_vec4(&c.tan),
            );
            let input =
                SkinInput::new(p.planes()).with_normals(nr.planes()).with_tangents(t.planes());
            let mut bytes = vec![0xA5u8; n * layout.stride];
            let mut bounds = Aabb::EMPTY;
            let mut out = VertexBufferOutput::new(&mut bytes, layout).with_bounds(&mut bounds);
            b.skin_vertex_buffer(&c.palette, &buf.view(), &input, &mut out, SkinOptions::default())
                .unwrap();
            let f = |v: &[u8], at: usize| f32::from_ne_bytes(v[at..at + 4].try_into().unwrap());
            for (v, vertex) in bytes.chunks_exact(layout.stride).enumerate() {
                let got = |at: usize| [f(vertex, at), f(vertex, at + 4), f(vertex, at + 8)];
                assert_eq!(got(20).map(f32::to_bits), want.pos[v].to_array().map(f32::to_bits));
                assert_eq!(got(36).map(f32::to_bits), want.nrm[v].to_array().map(f32::to_bits));
                let tan = [f(vertex, 4), f(vertex, 8), f(vertex, 12), f(vertex, 16)];
                assert_eq!(tan.map(f32::to_bits), want.tan[v].map(f32::to_bits));
                assert_eq!(&vertex[..4], &[0xA5; 4], "{b} n={n}: colour bytes overwritten");
                assert_eq!(&vertex[48..], &[0xA5; 4], "{b} n={n}: padding overwritten");
            }
            assert_eq!(bits_box(bounds), bits_box(want.bounds), "{b} n={n} box");
        }
    }
}

#[test]
fn vertex_buffer_errors_name_the_problem_and_write_nothing() {
    let c = case(40, 7);
    let buf = c.buffer();
    let p = Vec3Buffer::from_vec3(&c.pos);
    let input = SkinInput::new(p.planes());
    let o = SkinOptions::default();
    let try_layout = |layout: VertexLayout, len: usize| {
        let mut bytes = vec![7u8; len];
        let r = skin_vertex_buffer(
            &c.palette,
            &buf.view(),
            &input,
            &mut VertexBufferOutput::new(&mut bytes, layout),
            o,
        );
        assert!(bytes.iter().all(|&b| b == 7), "written on error: {r:?}");
        r
    };
    let packed = VertexLayout::packed(false, false);
    assert_eq!(packed, VertexLayout { stride: 12, position: 0, normal: None, tangent: None });
    assert_eq!(VertexLayout::packed(true, true).stride, 40);
    assert_eq!(
        try_layout(VertexLayout { position: 4, ..packed }, 40 * 12),
        Err(Error::AttributeOutsideStride {
            stream: Stream::OutPositions,
            offset: 4,
            size: 12,
            stride: 12
        })
    );
    let overlap = VertexLayout { stride: 24, position: 0, normal: Some(8), tangent: None };
    assert_eq!(
        try_layout(overlap, 40 * 24),
        Err(Error::AttributesOverlap { first: Stream::OutPositions, second: Stream::OutNormals })
    );
    assert_eq!(
        try_layout(packed, 40 * 12 - 1),
        Err(Error::LengthMismatch { stream: Stream::VertexBuffer, expected: 480, found: 479 })
    );
    let with_normals = VertexLayout::packed(true, false);
    assert_eq!(
        try_layout(with_normals, 40 * 24),
        Err(Error::MissingInput { stream: Stream::Normals })
    );
    let huge = VertexLayout { stride: usize::MAX, position: 0, normal: None, tangent: None };
    assert!(matches!(try_layout(huge, 12), Err(Error::LengthMismatch { .. })));
    // The palette is checked last, and names the joint.
    let mut bytes = vec![7u8; 40 * 12];
    let r = skin_vertex_buffer(
        &c.palette[..2],
        &buf.view(),
        &input,
        &mut VertexBufferOutput::new(&mut bytes, packed),
        o,
    );
    assert!(matches!(r, Err(Error::PaletteTooShort { palette_len: 2, .. })), "{r:?}");
    assert!(bytes.iter().all(|&b| b == 7));
}

#[test]
fn aos_errors_write_nothing() {
    let c = case(30, 3);
    let buf = c.buffer();
    let mut out = vec![Vec3::NAN; 29];
    let r = skin_aos(
        &c.palette,
        &buf.view(),
        &AosInput::new(&c.pos),
        &mut AosOutput::new(&mut out),
        SkinOptions::default(),
    );
    assert_eq!(
        r,
        Err(Error::LengthMismatch { stream: Stream::OutPositions, expected: 30, found: 29 })
    );
    assert!(out.iter().all(|v| v.is_nan()));
    // Input normals are length-checked even when their output is off.
    let mut out = vec![Vec3::NAN; 30];
    let r = skin_aos(
        &c.palette,
        &buf.view(),
        &AosInput::new(&c.pos).with_normals(&c.nrm[..5]),
        &mut AosOutput::new(&mut out),
        SkinOptions::default(),
    );
    assert_eq!(r, Err(Error::LengthMismatch { stream: Stream::Normals, expected: 30, found: 5 }));
    let mut nrm = vec![Vec3::NAN; 30];
    let r = skin_aos(
        &c.palette,
        &buf.view(),
        &AosInput::new(&c.pos),
        &mut AosOutput::new(&mut out).with_normals(&mut nrm),
        SkinOptions::default(),
    );
    assert_eq!(r, Err(Error::MissingInput { stream: Stream::Normals }));
    assert!(out.iter().chain(&nrm).all(|v| v.is_nan()));
}

#[test]
fn any_influences_widen_mixed_sets_exactly() {
    let n = 300;
    let mut r = Rng(99);
    let j0: Vec<[u8; 4]> = (0..n).map(|_| core::array::from_fn(|_| (r.next() % 9) as u8)).collect();
    let j1: Vec<[u16; 4]> =
        (0..n).map(|_| core::array::from_fn(|_| (r.next() % 9) as u16)).collect();
    let w0: Vec<[Unorm16; 4]> =
        (0..n).map(|_| core::array::from_fn(|_| Unorm16((r.next() % 8000) as u16))).collect();
    let w1: Vec<[f32; 4]> = (0..n).map(|_| core::array::from_fn(|_| r.f() * 0.1)).collect();
    let sets =
        [(JointSet::U8(&j0), WeightSet::Unorm16(&w0)), (JointSet::U16(&j1), WeightSet::F32(&w1))];
    let any = AnyInfluenceBuffer::from_gltf(&sets, 9, WeightSumPolicy::Unchecked).unwrap();
    let view = any.view();
    assert_eq!(
        (view.joint_type(), view.weight_type(), view.slots(), view.len()),
        ("u16", "f32", 8, n)
    );
    assert!(matches!(any, AnyInfluenceBuffer::U16F32(_)));
    // By hand: u8 → u16 and u16n → the f32 the kernel dequantises it to.
    let wide_j: Vec<[u16; 4]> = j0.iter().map(|v| v.map(u16::from)).collect();
    let wide_w: Vec<[f32; 4]> = w0.iter().map(|v| v.map(Weight::to_f32)).collect();
    let typed = InfluenceBuffer::from_gltf(
        &[(&wide_j[..], &wide_w[..]), (&j1[..], &w1[..])],
        9,
        WeightSumPolicy::Unchecked,
    )
    .unwrap();
    assert_eq!(any, AnyInfluenceBuffer::from(typed.clone()));

    // One type per set keeps the type.
    let w8: Vec<[Unorm8; 4]> =
        (0..n).map(|_| [Unorm8(255), Unorm8(0), Unorm8(0), Unorm8(0)]).collect();
    let one = AnyInfluenceBuffer::from_gltf(
        &[(JointSet::U8(&j0), WeightSet::Unorm8(&w8))],
        9,
        WeightSumPolicy::DEFAULT,
    )
    .unwrap();
    assert_eq!((one.view().joint_type(), one.view().weight_type()), ("u8", "u8n"));

    // skin_any is skin.
    let palette: Vec<JointMatrix> = (0..9)
        .map(|i| JointMatrix::from(Affine3A::from_translation(Vec3::splat(i as f32 * 0.5))))
        .collect();
    let pos: Vec<Vec3> = (0..n).map(|_| v3(&mut r)).collect();
    let p = Vec3Buffer::from_vec3(&pos);
    for b in Backend::available() {
        let (mut o1, mut o2) = (Vec3Buffer::zeroed(n), Vec3Buffer::zeroed(n));
        let input = SkinInput::new(p.planes());
        b.skin(
            &palette,
            &typed.view(),
            &input,
            &mut SkinOutput::new(o1.planes_mut()),
            SkinOptions::default(),
        )
        .unwrap();
        b.skin_any(
            &palette,
            &any.view(),
            &input,
            &mut SkinOutput::new(o2.planes_mut()),
            SkinOptions::default(),
        )
        .unwrap();
        assert_eq!(bits3(&o1.to_vec3()), bits3(&o2.to_vec3()), "{b}");
    }
    // Errors as the typed constructor's.
    let short = &j0[..10];
    let e = AnyInfluenceBuffer::from_gltf(
        &[(JointSet::U8(short), WeightSet::Unorm8(&w8))],
        9,
        WeightSumPolicy::DEFAULT,
    );
    assert_eq!(
        e,
        Err(Error::LengthMismatch { stream: Stream::Weights { slot: 0 }, expected: 10, found: n })
    );
}

#[test]
fn mesh_skins_like_the_planar_call() {
    for (i, &n) in SIZES.iter().enumerate() {
        let c = case(n, 1000 + i as u64);
        let buf = c.buffer();
        let want = c.planar(Backend::detect(), &buf.view(), SkinOptions::default());
        let mesh = Mesh::new(&c.pos, buf.clone())
            .unwrap()
            .with_normals(&c.nrm)
            .unwrap()
            .with_tangents(&c.tan)
            .unwrap();
        assert_eq!((mesh.len(), mesh.is_empty()), (n, n == 0));
        let mut out = mesh.output();
        assert!(out.bounds().is_empty());
        mesh.skin(&c.palette, &mut out, SkinOptions::default()).unwrap();
        assert_eq!(bits3(&out.positions().to_vec3()), bits3(&want.pos), "n={n}");
        assert_eq!(bits3(&out.normals().unwrap().to_vec3()), bits3(&want.nrm), "n={n}");
        assert_eq!(out.tangents().unwrap().to_interleaved(), want.tan, "n={n}");
        assert_eq!(bits_box(out.bounds()), bits_box(want.bounds), "n={n}");
        // Too short a palette is the one error a frame can have.
        if n > 0 {
            let r = mesh.skin(&c.palette[..1], &mut out, SkinOptions::default());
            assert!(matches!(r, Err(Error::PaletteTooShort { .. })), "{r:?}");
        }
    }
    let c = case(10, 5);
    assert_eq!(
        Mesh::new(&c.pos[..9], c.buffer()).unwrap_err(),
        Error::LengthMismatch { stream: Stream::Positions, expected: 10, found: 9 }
    );
    let mesh = Mesh::new(&c.pos, c.buffer()).unwrap();
    assert_eq!(
        mesh.clone().with_normals(&c.nrm[..3]).unwrap_err(),
        Error::LengthMismatch { stream: Stream::Normals, expected: 10, found: 3 }
    );
    assert_eq!(
        mesh.with_tangents(&c.tan[..3]).unwrap_err(),
        Error::LengthMismatch { stream: Stream::Tangents, expected: 10, found: 3 }
    );
}

#[test]
fn owned_planes_need_no_collected_slices() {
    let joints: Vec<Vec<u16>> = vec![vec![0, 1, 2], vec![2, 0, 1]];
    let mut weights: Vec<Vec<f32>> = vec![vec![3.0, 1.0, 0.0], vec![1.0, 1.0, 0.0]];
    normalize_weights(&mut weights).unwrap();
    assert_eq!(weights, [vec![0.75, 0.5, 1.0], vec![0.25, 0.5, 0.0]]);
    let a = Influences::from_planes(&joints, &weights, 3, WeightSumPolicy::DEFAULT).unwrap();
    let b = Influences::new(
        &[&joints[0], &joints[1]],
        &[&weights[0], &weights[1]],
        3,
        WeightSumPolicy::DEFAULT,
    )
    .unwrap();
    assert_eq!((a.len(), a.slots(), a.max_joint()), (b.len(), b.slots(), b.max_joint()));
    assert_eq!(a.joint_planes(), b.joint_planes());
    assert_eq!(a.weight_planes(), b.weight_planes());
    // Arrays of arrays too, and the same errors as `new`.
    let arrays = [[0u8, 1], [1, 0]];
    let w = [[0.5f32, 0.5], [0.5, 0.5]];
    assert!(Influences::from_planes(&arrays, &w, 2, WeightSumPolicy::DEFAULT).is_ok());
    assert_eq!(
        Influences::from_planes(&arrays, &w, 1, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::JointOutOfRange { vertex: 0, slot: 1, joint: 1, joint_count: 1 }
    );
    assert_eq!(
        Influences::from_planes(&arrays[..1], &w, 2, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::SlotCountMismatch { joints: 1, weights: 2 }
    );
    let none: [[u8; 2]; 0] = [];
    assert_eq!(
        Influences::<u8, f32>::from_planes(&none, &[[0.0f32; 2]; 0], 2, WeightSumPolicy::DEFAULT)
            .unwrap_err(),
        Error::InfluenceCount { found: 0 }
    );
    let mut q = [[Unorm8(1), Unorm8(1)], [Unorm8(2), Unorm8(0)]];
    normalize_weights(&mut q).unwrap();
    assert_eq!(q[0][0].0 as u32 + q[1][0].0 as u32, 255);
}

#[test]
fn backend_names_parse_and_unknown_names_are_kept() {
    for b in Backend::ALL {
        assert_eq!(b.name().parse::<Backend>(), Ok(b));
    }
    let e = "avx1024".parse::<Backend>().unwrap_err();
    assert_eq!((e.name(), e.is_truncated()), ("avx1024", false));
    assert!(e.to_string().starts_with("unknown backend `avx1024`; known: scalar, sse2"), "{e}");
    let long = "é".repeat(40);
    let e = long.parse::<Backend>().unwrap_err();
    assert!(
        e.is_truncated() && long.starts_with(e.name()) && e.name().len() <= ParseBackendError::KEPT
    );
    assert_eq!("AVX2".parse::<Backend>().unwrap_err().name(), "AVX2");
}

/// Planar `skin` (or `skin_compact`) with the streams `(normals, tangents)` asks for:
/// positions, normals, tangents (empty when off) and the box.
fn planar_streams<P: PaletteEntry, J: JointIndex, W: Weight>(
    c: &Case,
    b: Backend,
    palette: &[P],
    infl: &Influences<'_, J, W>,
    compact: Option<&CompactInfluences<'_, J, W>>,
    (normals, tangents): (bool, bool),
    o: SkinOptions,
) -> Planar {
    let (p, n, t) = (
        Vec3Buffer::from_vec3(&c.pos),
        Vec3Buffer::from_vec3(&c.nrm),
        Vec4Buffer::from_vec4(&c.tan),
    );
    let len = c.pos.len();
    let (mut op, mut on, mut ot) =
        (Vec3Buffer::zeroed(len), Vec3Buffer::zeroed(len), Vec4Buffer::zeroed(len));
    let mut bounds = Aabb::EMPTY;
    let input = SkinInput::new(p.planes()).with_normals(n.planes()).with_tangents(t.planes());
    let mut output = SkinOutput::new(op.planes_mut()).with_bounds(&mut bounds);
    if normals {
        output = output.with_normals(on.planes_mut());
    }
    if tangents {
        output = output.with_tangents(ot.planes_mut());
    }
    match compact {
        Some(k) => b.skin_compact(palette, k, &input, &mut output, o).unwrap(),
        None => b.skin(palette, infl, &input, &mut output, o).unwrap(),
    }
    Planar {
        pos: op.to_vec3(),
        nrm: if normals { on.to_vec3() } else { Vec::new() },
        tan: if tangents { ot.to_interleaved() } else { Vec::new() },
        bounds,
    }
}

/// Vertex buffers against planar `skin`, for every stream set (tangents without normals
/// included: that job runs through the normals instance), both methods, plain and
/// compacted influences, the box on and off, and every tail: the same bits, and only
/// the layout's bytes written.
#[test]
fn vertex_buffer_matches_planar_for_every_stream_set_method_and_compaction() {
    for b in Backend::available() {
        for (i, &n) in SIZES.iter().enumerate() {
            let c = case(n, 301 + i as u64);
            let buf = c.buffer();
            let compact = CompactBuffer::new(&buf.view());
            let mut dq = vec![DualQuat::IDENTITY; c.palette.len()];
            dual_quats_from_matrices(&c.palette, &mut dq).unwrap();
            for streams in [(false, false), (true, false), (false, true), (true, true)] {
                // Attributes in an unusual order with gaps: tangent, gap, normal, position.
                let layout = VertexLayout {
                    stride: 60,
                    position: 44,
                    normal: streams.0.then_some(28),
                    tangent: streams.1.then_some(4),
                };
                for (case_no, compacted) in [false, true].into_iter().enumerate() {
                    let o = SkinOptions::default().with_renormalize((i + case_no) % 2 == 0);
                    let k = compacted.then(|| compact.view());
                    for dqs in [false, true] {
                        let want = if dqs {
                            planar_streams(&c, b, &dq, &buf.view(), k.as_ref(), streams, o)
                        } else {
                            planar_streams(&c, b, &c.palette, &buf.view(), k.as_ref(), streams, o)
                        };
                        let p = Vec3Buffer::from_vec3(&c.pos);
                        let (nr, t) =
                            (Vec3Buffer::from_vec3(&c.nrm), Vec4Buffer::from_vec4(&c.tan));
                        let input = SkinInput::new(p.planes())
                            .with_normals(nr.planes())
                            .with_tangents(t.planes());
                        let mut bytes = vec![0x5Au8; n * layout.stride];
                        let mut bounds = Aabb::EMPTY;
                        let boxed = n % 2 == 0;
                        let mut out = VertexBufferOutput::new(&mut bytes, layout);
                        if boxed {
                            out = out.with_bounds(&mut bounds);
                        }
                        let r = match (dqs, &k) {
                            (false, None) => {
                                b.skin_vertex_buffer(&c.palette, &buf.view(), &input, &mut out, o)
                            }
                            (false, Some(k)) => {
                                b.skin_vertex_buffer(&c.palette, k, &input, &mut out, o)
                            }
                            (true, None) => {
                                b.skin_vertex_buffer(&dq, &buf.view(), &input, &mut out, o)
                            }
                            (true, Some(k)) => b.skin_vertex_buffer(&dq, k, &input, &mut out, o),
                        };
                        r.unwrap();
                        let what = format!(
                            "{b} n={n} streams={streams:?} compacted={compacted} dqs={dqs}"
                        );
                        let f = |v: &[u8], at: usize| {
                            f32::from_ne_bytes(v[at..at + 4].try_into().unwrap())
                        };
                        let mut written = vec![false; layout.stride];
                        written[44..56].fill(true);
                        if streams.0 {
                            written[28..40].fill(true);
                        }
                        if streams.1 {
                            written[4..20].fill(true);
                        }
                        for (v, vertex) in bytes.chunks_exact(layout.stride).enumerate() {
                            let got3 = |at: usize| {
                                [f(vertex, at), f(vertex, at + 4), f(vertex, at + 8)]
                                    .map(f32::to_bits)
                            };
                            assert_eq!(
                                got3(44),
                                want.pos[v].to_array().map(f32::to_bits),
                                "{what} v={v} position"
                            );
                            if streams.0 {
                                assert_eq!(
                                    got3(28),
                                    want.nrm[v].to_array().map(f32::to_bits),
                                    "{what} v={v} normal"
                                );
                            }
                            if streams.1 {
                                let tan =
                                    [f(vertex, 4), f(vertex, 8), f(vertex, 12), f(vertex, 16)];
                                assert_eq!(
                                    tan.map(f32::to_bits),
                                    want.tan[v].map(f32::to_bits),
                                    "{what} v={v} tangent"
                                );
                            }
                            for (at, &w) in written.iter().enumerate() {
                                if !w {
                                    assert_eq!(vertex[at], 0x5A, "{what} v={v}: byte {at} written");
                                }
                            }
                        }
                        if boxed {
                            assert_eq!(bits_box(bounds), bits_box(want.bounds), "{what} box");
                        }
                    }
                }
            }
        }
    }
}

/// Planar `skin` of `c` with influences of any type: every stream, the box.
fn planar_any<J: JointIndex, W: Weight>(
    c: &Case,
    b: Backend,
    infl: &Influences<'_, J, W>,
) -> Planar {
    planar_streams(c, b, &c.palette, infl, None, (true, true), SkinOptions::default())
}

/// Every arrangement of the skinned attributes within a vertex: each order of the
/// present ones, packed against each other (written as one record run by the kernel) or
/// with gaps, with or without leading and trailing bytes. On every backend, for the
/// kernel's own types (`u16` joints, `f32` weights: one kernel call) and quantised ones
/// (staged in pieces), at sizes around every lane width: the planar call's bits, the
/// planar box, and no other byte written.
#[test]
fn vertex_buffer_every_attribute_arrangement_matches_planar() {
    // (attribute, size): 0 position, 1 normal, 2 tangent.
    let sets: [&[usize]; 4] = [&[0], &[0, 1], &[0, 2], &[0, 1, 2]];
    let size = |a: usize| if a == 2 { 16 } else { 12 };
    for b in Backend::available() {
        for (i, &n) in [0usize, 1, 3, 15, 16, 17, 33, 100].iter().enumerate() {
            let c = case(n, 701 + i as u64);
            let quantised = c.buffer();
            let j16: Vec<[u16; 4]> = c.joints.iter().map(|j| j.map(u16::from)).collect();
            let w32: Vec<[f32; 4]> = c.weights.iter().map(|w| w.map(|w| w.to_f32())).collect();
            let native = InfluenceBuffer::from_interleaved(
                &j16,
                &w32,
                c.palette.len(),
                WeightSumPolicy::Unchecked,
            )
            .unwrap();
            let wants = [planar_any(&c, b, &quantised.view()), planar_any(&c, b, &native.view())];
            let (p, nr, t) = (
                Vec3Buffer::from_vec3(&c.pos),
                Vec3Buffer::from_vec3(&c.nrm),
                Vec4Buffer::from_vec4(&c.tan),
            );
            let input =
                SkinInput::new(p.planes()).with_normals(nr.planes()).with_tangents(t.planes());
            for set in sets {
                let mut orders = Vec::new();
                permutations(set, &mut Vec::new(), &mut orders);
                for order in &orders {
                    for (lead, gap, trail) in
                        [(0, 0, 0), (0, 4, 0), (8, 0, 4), (4, 8, 8), (1, 0, 3), (3, 2, 1)]
                    {
                        let mut offsets = [None; 3];
                        let mut at = lead;
                        for &a in order {
                            offsets[a] = Some(at);
                            at += size(a) + gap;
                        }
                        let stride = at - gap + trail;
                        let layout = VertexLayout {
                            stride,
                            position: offsets[0].unwrap(),
                            normal: offsets[1],
                            tangent: offsets[2],
                        };
                        for (typed, want) in wants.iter().enumerate() {
                            let mut bytes = vec![0xC3u8; n * stride];
                            let mut bounds = Aabb::EMPTY;
                            let mut out = VertexBufferOutput::new(&mut bytes, layout)
                                .with_bounds(&mut bounds);
                            let o = SkinOptions::default();
                            if typed == 0 {
                                b.skin_vertex_buffer(
                                    &c.palette,
                                    &quantised.view(),
                                    &input,
                                    &mut out,
                                    o,
                                )
                            } else {
                                b.skin_vertex_buffer(
                                    &c.palette,
                                    &native.view(),
                                    &input,
                                    &mut out,
                                    o,
                                )
                            }
                            .unwrap();
                            let what = format!("{b} n={n} {layout:?} native={typed}");
                            let f = |v: &[u8], at: usize| {
                                f32::from_ne_bytes(v[at..at + 4].try_into().unwrap()).to_bits()
                            };
                            let mut written = vec![false; stride];
                            for (a, o) in offsets.iter().enumerate() {
                                if let Some(o) = o {
                                    written[*o..o + size(a)].fill(true);
                                }
                            }
                            for (v, vertex) in bytes.chunks_exact(stride).enumerate() {
                                let read = |o: usize, k: usize| -> Vec<u32> {
                                    (0..k).map(|e| f(vertex, o + 4 * e)).collect()
                                };
                                let bits = |x: &[f32]| -> Vec<u32> {
                                    x.iter().map(|x| x.to_bits()).collect()
                                };
                                assert_eq!(
                                    read(layout.position, 3),
                                    bits(&want.pos[v].to_array()),
                                    "{what} v={v} position"
                                );
                                if let Some(o) = layout.normal {
                                    assert_eq!(
                                        read(o, 3),
                                        bits(&want.nrm[v].to_array()),
                                        "{what} v={v} normal"
                                    );
                                }
                                if let Some(o) = layout.tangent {
                                    assert_eq!(
                                        read(o, 4),
                                        bits(&want.tan[v]),
                                        "{what} v={v} tangent"
                                    );
                                }
                                for (at, &w) in written.iter().enumerate() {
                                    if !w {
                                        assert_eq!(
                                            vertex[at], 0xC3,
                                            "{what} v={v}: byte {at} written"
                                        );
                                    }
                                }
                            }
                            assert_eq!(bits_box(bounds), bits_box(want.bounds), "{what} box");
                        }
                    }
                }
            }

            // glam values out, Vec3A (staged through the stack) and Vec3 (in place), with
            // every stream: the planar bits.
            let want = &wants[1];
            let wide: Vec<Vec3A> = c.pos.iter().map(|&v| v.into()).collect();
            let wide_n: Vec<Vec3A> = c.nrm.iter().map(|&v| v.into()).collect();
            let (mut p, mut nr, mut t) =
                (vec![Vec3A::NAN; n], vec![Vec3A::NAN; n], vec![Vec4::NAN; n]);
            let mut bounds = Aabb::EMPTY;
            let input_a = AosInput::new(&wide).with_normals(&wide_n).with_tangents(&c.tan);
            let mut out = AosOutput::new(&mut p)
                .with_normals(&mut nr)
                .with_tangents(&mut t)
                .with_bounds(&mut bounds);
            b.skin_aos(&c.palette, &native.view(), &input_a, &mut out, SkinOptions::default())
                .unwrap();
            let narrow = |v: &[Vec3A]| -> Vec<Vec3> { v.iter().map(|&v| v.into()).collect() };
            assert_eq!(bits3(&narrow(&p)), bits3(&want.pos), "{b} n={n} Vec3A positions");
            assert_eq!(bits3(&narrow(&nr)), bits3(&want.nrm), "{b} n={n} Vec3A normals");
            let tb: Vec<[u32; 4]> = t.iter().map(|v| v.to_array().map(f32::to_bits)).collect();
            let wb: Vec<[u32; 4]> = want.tan.iter().map(|v| v.map(f32::to_bits)).collect();
            assert_eq!(tb, wb, "{b} n={n} Vec3A tangents");
            assert_eq!(bits_box(bounds), bits_box(want.bounds), "{b} n={n} Vec3A box");
        }
    }
}

/// Every ordering of `items`, appended to `out`.
fn permutations(items: &[usize], prefix: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
    if items.is_empty() {
        out.push(prefix.clone());
        return;
    }
    for i in 0..items.len() {
        let mut rest = items.to_vec();
        let x = rest.remove(i);
        prefix.push(x);
        permutations(&rest, prefix, out);
        prefix.pop();
    }
}
