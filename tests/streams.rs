//! Stream conversions and influence validation, asserted value by value: interleaved ⇄
//! planar round trips, plane-major slot layouts, glTF influence sets, the weight-sum
//! policy at its exact boundaries, and weight normalisation (property-tested).

use glam::{Vec3, Vec4};
use proptest::prelude::*;
use skinning::*;

/// A quiet NaN with a payload no computation produces: an element still holding these
/// bits was not written.
const SENTINEL: f32 = f32::from_bits(0x7fc0_dead);

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|f| f.to_bits()).collect()
}

fn bits3(v: &[[f32; 3]]) -> Vec<[u32; 3]> {
    v.iter().map(|a| a.map(f32::to_bits)).collect()
}

fn bits4(v: &[[f32; 4]]) -> Vec<[u32; 4]> {
    v.iter().map(|a| a.map(f32::to_bits)).collect()
}

/// Triples with values that a careless conversion would change: signed zero, a
/// denormal, NaN with a payload, infinities, extremes.
fn triples() -> Vec<[f32; 3]> {
    vec![
        [1.0, 2.0, 3.0],
        [-0.0, 0.0, f32::from_bits(1)],
        [f32::from_bits(0x7fc0_1234), f32::INFINITY, f32::NEG_INFINITY],
        [f32::MAX, f32::MIN, f32::MIN_POSITIVE],
        [0.1, -0.2, 0.3],
    ]
}

fn quads() -> Vec<[f32; 4]> {
    triples().iter().enumerate().map(|(i, t)| [t[0], t[1], t[2], -(i as f32) - 0.5]).collect()
}

// ---------------------------------------------------------------------------------
// Vec3Buffer / Vec4Buffer
// ---------------------------------------------------------------------------------

#[test]
fn vec3_buffer_from_interleaved_splits_planes_and_round_trips() {
    let src = triples();
    let b = Vec3Buffer::from_interleaved(&src);
    assert_eq!(b.len(), 5);
    assert!(!b.is_empty());
    assert_eq!(bits(b.x()), bits(&src.iter().map(|v| v[0]).collect::<Vec<_>>()));
    assert_eq!(bits(b.y()), bits(&src.iter().map(|v| v[1]).collect::<Vec<_>>()));
    assert_eq!(bits(b.z()), bits(&src.iter().map(|v| v[2]).collect::<Vec<_>>()));
    assert_eq!(bits3(&b.to_interleaved()), bits3(&src));
    // The views see the same planes.
    let p = b.planes();
    assert_eq!(p.len(), 5);
    let [x, y, z] = p.planes();
    assert_eq!((bits(x), bits(y), bits(z)), (bits(b.x()), bits(b.y()), bits(b.z())));
    assert_eq!(p.get(0), Some(Vec3::new(1.0, 2.0, 3.0)));
    assert_eq!(p.get(5), None);
}

#[test]
fn vec3_buffer_from_vec3_round_trips() {
    let src: Vec<Vec3> = triples().into_iter().map(Vec3::from_array).collect();
    let b = Vec3Buffer::from_vec3(&src);
    let c = Vec3Buffer::from_interleaved(&triples());
    assert_eq!((bits(b.x()), bits(b.y()), bits(b.z())), (bits(c.x()), bits(c.y()), bits(c.z())));
    let back = b.to_vec3();
    assert_eq!(back.len(), src.len());
    for (a, s) in back.iter().zip(&src) {
        assert_eq!(a.to_array().map(f32::to_bits), s.to_array().map(f32::to_bits));
    }
    assert_eq!(bits3(&b.to_interleaved()), bits3(&triples()));
}

#[test]
fn vec4_buffer_from_interleaved_round_trips() {
    let src = quads();
    let b = Vec4Buffer::from_interleaved(&src);
    assert_eq!(b.len(), 5);
    assert_eq!(
        bits(b.w()),
        vec![
            (-0.5f32).to_bits(),
            (-1.5f32).to_bits(),
            (-2.5f32).to_bits(),
            (-3.5f32).to_bits(),
            (-4.5f32).to_bits()
        ]
    );
    assert_eq!(bits(b.x()), bits(&src.iter().map(|v| v[0]).collect::<Vec<_>>()));
    assert_eq!(bits(b.y()), bits(&src.iter().map(|v| v[1]).collect::<Vec<_>>()));
    assert_eq!(bits(b.z()), bits(&src.iter().map(|v| v[2]).collect::<Vec<_>>()));
    assert_eq!(bits4(&b.to_interleaved()), bits4(&src));
    let p = b.planes();
    assert_eq!(p.len(), 5);
    assert_eq!(bits(p.w()), bits(b.w()));
    assert_eq!(p.get(0), Some(Vec4::new(1.0, 2.0, 3.0, -0.5)));
    assert_eq!(p.get(5), None);
}

#[test]
fn buffers_zeroed_and_empty() {
    let b = Vec3Buffer::zeroed(3);
    assert_eq!(
        (b.x().to_vec(), b.y().to_vec(), b.z().to_vec()),
        (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3])
    );
    assert_eq!(b.to_interleaved(), vec![[0.0; 3]; 3]);
    let t = Vec4Buffer::zeroed(2);
    assert_eq!(t.to_interleaved(), vec![[0.0; 4]; 2]);
    let e = Vec3Buffer::from_interleaved(&[]);
    assert_eq!(e.len(), 0);
    assert!(e.is_empty() && e.to_interleaved().is_empty());
    assert_eq!(e, Vec3Buffer::default());
    let e4 = Vec4Buffer::from_interleaved(&[]);
    assert!(e4.is_empty() && e4.to_interleaved().is_empty());
    assert_eq!(e4, Vec4Buffer::default());
}

/// Byte offset of a plane's start within a 4 KiB page.
fn page_offset(p: &[f32]) -> usize {
    p.as_ptr() as usize % 4096
}

#[test]
fn large_buffers_stagger_their_planes_modulo_4_kib() {
    // Sizes where separate page-aligned allocations would put every plane at the same
    // 4 KiB offset: the buffers' planes must start at least a cache line apart there.
    for n in [1024, 4096, 10_000, 100_000] {
        let b = Vec3Buffer::zeroed(n);
        let t = Vec4Buffer::zeroed(n);
        let mut offsets: Vec<usize> = b.planes().planes().iter().map(|p| page_offset(p)).collect();
        let [tx, ty, tz] = t.planes().xyz().planes();
        let t_offsets = [tx, ty, tz, t.w()].map(page_offset);
        for set in [&offsets[..], &t_offsets[..]] {
            for (i, a) in set.iter().enumerate() {
                for c in &set[i + 1..] {
                    let d = a.abs_diff(*c).min(4096 - a.abs_diff(*c));
                    assert!(d >= 64, "n = {n}: planes {set:?} closer than a cache line");
                }
            }
        }
        // Every plane holds exactly n floats, zeroed, inside the one allocation.
        assert!(b.planes().planes().iter().all(|p| p.len() == n && p.iter().all(|&f| f == 0.0)));
        offsets.clear();
    }
    // Small buffers are packed: no page of padding for a handful of vertices.
    let small = Vec3Buffer::from_interleaved(&triples());
    let [x, y, z] = small.planes().planes();
    let gap = |a: &[f32], b: &[f32]| b.as_ptr() as usize - a.as_ptr() as usize;
    assert!(gap(x, y) <= 64 && gap(y, z) <= 64);
}

#[test]
fn buffer_writes_land_in_the_right_plane() {
    let mut b = Vec3Buffer::zeroed(2000);
    {
        let mut v = b.planes_mut();
        let [x, y, z] = v.planes_mut();
        x.fill(1.0);
        y.fill(2.0);
        z.fill(3.0);
    }
    assert!(b.x().iter().all(|&f| f == 1.0));
    assert!(b.y().iter().all(|&f| f == 2.0));
    assert!(b.z().iter().all(|&f| f == 3.0));
    assert_eq!(b.get(1999), Some(Vec3::new(1.0, 2.0, 3.0)));
    assert_eq!(b.clone(), b);
    let mut t = Vec4Buffer::zeroed(1500);
    t.planes_mut().planes_mut()[3].fill(-1.0);
    assert!(t.w().iter().all(|&f| f == -1.0) && t.z().iter().all(|&f| f == 0.0));
}

// ---------------------------------------------------------------------------------
// Planes views: interleave / deinterleave
// ---------------------------------------------------------------------------------

#[test]
fn vec3_planes_deinterleave_then_interleave_round_trips() {
    let src = triples();
    let (mut x, mut y, mut z) = ([SENTINEL; 5], [SENTINEL; 5], [SENTINEL; 5]);
    {
        let mut m = Vec3PlanesMut::new(&mut x, &mut y, &mut z).unwrap();
        assert_eq!(m.len(), 5);
        m.deinterleave_from(&src).unwrap();
        let mut back = [[SENTINEL; 3]; 5];
        m.as_planes().interleave_into(&mut back).unwrap();
        assert_eq!(bits3(&back), bits3(&src));
    }
    assert_eq!(bits(&x), bits(&src.iter().map(|v| v[0]).collect::<Vec<_>>()));
    assert_eq!(bits(&y), bits(&src.iter().map(|v| v[1]).collect::<Vec<_>>()));
    assert_eq!(bits(&z), bits(&src.iter().map(|v| v[2]).collect::<Vec<_>>()));
    let p = Vec3Planes::new(&x, &y, &z).unwrap();
    let mut back = vec![[SENTINEL; 3]; 5];
    p.interleave_into(&mut back).unwrap();
    assert_eq!(bits3(&back), bits3(&src));
}

#[test]
fn vec3_planes_deinterleave_from_vec3_round_trips() {
    let src: Vec<Vec3> = triples().into_iter().map(Vec3::from_array).collect();
    let (mut x, mut y, mut z) = ([SENTINEL; 5], [SENTINEL; 5], [SENTINEL; 5]);
    let mut m = Vec3PlanesMut::new(&mut x, &mut y, &mut z).unwrap();
    m.deinterleave_from_vec3(&src).unwrap();
    let mut back = [[SENTINEL; 3]; 5];
    m.reborrow().as_planes().interleave_into(&mut back).unwrap();
    assert_eq!(bits3(&back), bits3(&triples()));
}

#[test]
fn vec4_planes_deinterleave_then_interleave_round_trips() {
    let src = quads();
    let (mut x, mut y, mut z, mut w) = ([SENTINEL; 5], [SENTINEL; 5], [SENTINEL; 5], [SENTINEL; 5]);
    {
        let mut m = Vec4PlanesMut::new(&mut x, &mut y, &mut z, &mut w).unwrap();
        assert_eq!(m.len(), 5);
        m.deinterleave_from(&src).unwrap();
        let mut back = [[SENTINEL; 4]; 5];
        m.reborrow().as_planes().interleave_into(&mut back).unwrap();
        assert_eq!(bits4(&back), bits4(&src));
    }
    for (c, plane) in [&x, &y, &z, &w].into_iter().enumerate() {
        assert_eq!(bits(plane), bits(&src.iter().map(|v| v[c]).collect::<Vec<_>>()), "plane {c}");
    }
    let p = Vec4Planes::new(&x, &y, &z, &w).unwrap();
    let mut back = vec![[SENTINEL; 4]; 5];
    p.interleave_into(&mut back).unwrap();
    assert_eq!(bits4(&back), bits4(&src));
}

#[test]
fn deinterleave_from_wrong_length_writes_nothing() {
    let src = triples();
    for len in [0usize, 4, 6] {
        let (mut x, mut y, mut z) = (vec![SENTINEL; len], vec![SENTINEL; len], vec![SENTINEL; len]);
        let mut m = Vec3PlanesMut::new(&mut x, &mut y, &mut z).unwrap();
        let want = Error::LengthMismatch { stream: Stream::Interleaved, expected: len, found: 5 };
        assert_eq!(m.deinterleave_from(&src), Err(want));
        let v: Vec<Vec3> = src.iter().map(|&a| Vec3::from_array(a)).collect();
        assert_eq!(m.deinterleave_from_vec3(&v), Err(want));
        for p in [&x, &y, &z] {
            assert!(p.iter().all(|f| f.to_bits() == SENTINEL.to_bits()));
        }

        let q = quads();
        let mut w = vec![SENTINEL; len];
        let (mut x, mut y, mut z) = (vec![SENTINEL; len], vec![SENTINEL; len], vec![SENTINEL; len]);
        let mut m = Vec4PlanesMut::new(&mut x, &mut y, &mut z, &mut w).unwrap();
        assert_eq!(m.deinterleave_from(&q), Err(want));
        for p in [&x, &y, &z, &w] {
            assert!(p.iter().all(|f| f.to_bits() == SENTINEL.to_bits()));
        }
    }
}

#[test]
fn interleave_into_wrong_length_writes_nothing() {
    let (x, y, z, w) = ([1.0f32, 2.0, 3.0], [4.0f32, 5.0, 6.0], [7.0f32, 8.0, 9.0], [1.0f32; 3]);
    let p3 = Vec3Planes::new(&x, &y, &z).unwrap();
    let p4 = Vec4Planes::new(&x, &y, &z, &w).unwrap();
    for len in [0usize, 2, 4] {
        let want = Error::LengthMismatch { stream: Stream::Interleaved, expected: 3, found: len };
        let mut d3 = vec![[SENTINEL; 3]; len];
        assert_eq!(p3.interleave_into(&mut d3), Err(want));
        assert!(d3.iter().flatten().all(|f| f.to_bits() == SENTINEL.to_bits()));
        let mut d4 = vec![[SENTINEL; 4]; len];
        assert_eq!(p4.interleave_into(&mut d4), Err(want));
        assert!(d4.iter().flatten().all(|f| f.to_bits() == SENTINEL.to_bits()));
    }
    let mut ok = [[0.0; 3]; 3];
    p3.interleave_into(&mut ok).unwrap();
    assert_eq!(ok, [[1.0, 4.0, 7.0], [2.0, 5.0, 8.0], [3.0, 6.0, 9.0]]);
}

#[test]
fn empty_streams_convert_to_empty() {
    let e = Vec3Planes::EMPTY;
    assert_eq!(e.len(), 0);
    assert!(e.is_empty());
    e.interleave_into(&mut []).unwrap();
    let mut m = Vec3PlanesMut::new(&mut [], &mut [], &mut []).unwrap();
    assert!(m.is_empty());
    m.deinterleave_from(&[]).unwrap();
    m.deinterleave_from_vec3(&[]).unwrap();
    let mut m4 = Vec4PlanesMut::new(&mut [], &mut [], &mut [], &mut []).unwrap();
    assert!(m4.is_empty());
    m4.deinterleave_from(&[]).unwrap();
    assert!(Vec4Planes::new(&[], &[], &[], &[]).unwrap().is_empty());
}

// ---------------------------------------------------------------------------------
// PlaneMismatch
// ---------------------------------------------------------------------------------

#[test]
fn plane_mismatch_names_the_axis() {
    let a3 = [0.0f32; 3];
    let a2 = [0.0f32; 2];
    let a4 = [0.0f32; 4];
    let pm = |axis, expected, found| Error::PlaneMismatch { axis, expected, found };

    assert_eq!(Vec3Planes::new(&a3, &a2, &a3).unwrap_err(), pm('y', 3, 2));
    assert_eq!(Vec3Planes::new(&a3, &a3, &a4).unwrap_err(), pm('z', 3, 4));
    // y is checked before z; the x plane is the reference.
    assert_eq!(Vec3Planes::new(&a3, &a4, &a2).unwrap_err(), pm('y', 3, 4));
    assert_eq!(Vec3Planes::new(&a2, &a3, &a3).unwrap_err(), pm('y', 2, 3));

    assert_eq!(Vec4Planes::new(&a3, &a2, &a3, &a3).unwrap_err(), pm('y', 3, 2));
    assert_eq!(Vec4Planes::new(&a3, &a3, &a2, &a3).unwrap_err(), pm('z', 3, 2));
    assert_eq!(Vec4Planes::new(&a3, &a3, &a3, &a4).unwrap_err(), pm('w', 3, 4));
    assert_eq!(Vec4Planes::new(&a3, &a3, &a3, &[]).unwrap_err(), pm('w', 3, 0));
    assert_eq!(Vec4Planes::new(&[], &a3, &a3, &a3).unwrap_err(), pm('y', 0, 3));

    let (mut x, mut y, mut z, mut w) = ([0.0f32; 3], [0.0f32; 2], [0.0f32; 3], [0.0f32; 4]);
    assert_eq!(Vec3PlanesMut::new(&mut x, &mut y, &mut z).unwrap_err(), pm('y', 3, 2));
    assert_eq!(Vec3PlanesMut::new(&mut x, &mut z, &mut w).unwrap_err(), pm('z', 3, 4));
    assert_eq!(Vec4PlanesMut::new(&mut x, &mut y, &mut z, &mut w).unwrap_err(), pm('y', 3, 2));
    let (mut x2, mut y2) = ([0.0f32; 3], [0.0f32; 3]);
    assert_eq!(Vec4PlanesMut::new(&mut x, &mut x2, &mut y2, &mut w).unwrap_err(), pm('w', 3, 4));
    assert_eq!(Vec4PlanesMut::new(&mut x, &mut x2, &mut y, &mut z).unwrap_err(), pm('z', 3, 2));
}

// ---------------------------------------------------------------------------------
// deinterleave_slots
// ---------------------------------------------------------------------------------

#[test]
fn deinterleave_slots_n1_is_a_copy() {
    let src = [[7u16], [8], [9]];
    let mut out = [0u16; 3];
    deinterleave_slots(&src, &mut out).unwrap();
    assert_eq!(out, [7, 8, 9]);
}

#[test]
fn deinterleave_slots_n4_is_plane_major() {
    let src: Vec<[u8; 4]> =
        (0..5u8).map(|v| [10 * v, 10 * v + 1, 10 * v + 2, 10 * v + 3]).collect();
    let mut out = vec![0u8; 20];
    deinterleave_slots(&src, &mut out).unwrap();
    assert_eq!(out, [0, 10, 20, 30, 40, 1, 11, 21, 31, 41, 2, 12, 22, 32, 42, 3, 13, 23, 33, 43]);
    for (k, plane) in out.chunks(5).enumerate() {
        for (v, &j) in plane.iter().enumerate() {
            assert_eq!(j, src[v][k]);
        }
    }
}

#[test]
fn deinterleave_slots_n8_is_plane_major() {
    let src: Vec<[f32; 8]> =
        (0..3).map(|v| core::array::from_fn(|k| (100 * v + k) as f32)).collect();
    let mut out = vec![0.0f32; 24];
    deinterleave_slots(&src, &mut out).unwrap();
    let want: Vec<f32> = (0..8).flat_map(|k| (0..3).map(move |v| (100 * v + k) as f32)).collect();
    assert_eq!(out, want);
    assert_eq!(&out[..6], &[0.0, 100.0, 200.0, 1.0, 101.0, 201.0]);
    assert_eq!(&out[21..], &[7.0, 107.0, 207.0]);
}

#[test]
fn deinterleave_slots_wrong_out_length_writes_nothing() {
    let src = [[1u16, 2, 3, 4], [5, 6, 7, 8]];
    for len in [0usize, 7, 9, 16] {
        let mut out = vec![0xdeadu16; len];
        assert_eq!(
            deinterleave_slots(&src, &mut out),
            Err(Error::LengthMismatch { stream: Stream::Interleaved, expected: 8, found: len })
        );
        assert!(out.iter().all(|&v| v == 0xdead));
    }
    // No vertices: only an empty output fits.
    let none: [[u8; 4]; 0] = [];
    deinterleave_slots(&none, &mut []).unwrap();
    let mut out = [9u8; 2];
    assert_eq!(
        deinterleave_slots(&none, &mut out),
        Err(Error::LengthMismatch { stream: Stream::Interleaved, expected: 0, found: 2 })
    );
    assert_eq!(out, [9, 9]);
}

// ---------------------------------------------------------------------------------
// InfluenceBuffer
// ---------------------------------------------------------------------------------

/// The view's planes as vectors.
fn view_planes<J: JointIndex, W: Weight>(b: &InfluenceBuffer<J, W>) -> (Vec<Vec<J>>, Vec<Vec<W>>) {
    let v = b.view();
    assert_eq!(v.len(), b.len());
    assert_eq!(v.slots(), b.slots());
    (
        v.joint_planes().iter().map(|p| p.to_vec()).collect(),
        v.weight_planes().iter().map(|p| p.to_vec()).collect(),
    )
}

#[test]
fn from_gltf_one_set_u8_joints_f32_weights() {
    let joints = [[0u8, 1, 2, 3], [4, 5, 6, 7], [9, 0, 0, 0]];
    let weights = [[0.25f32, 0.25, 0.25, 0.25], [0.5, 0.5, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]];
    let b =
        InfluenceBuffer::from_gltf(&[(&joints, &weights)], 10, WeightSumPolicy::DEFAULT).unwrap();
    assert_eq!((b.len(), b.slots(), b.is_empty()), (3, 4, false));
    let (jp, wp) = view_planes(&b);
    assert_eq!(jp, vec![vec![0, 4, 9], vec![1, 5, 0], vec![2, 6, 0], vec![3, 7, 0]]);
    assert_eq!(
        wp,
        vec![
            vec![0.25, 0.5, 1.0],
            vec![0.25, 0.5, 0.0],
            vec![0.25, 0.0, 0.0],
            vec![0.25, 0.0, 0.0]
        ]
    );
    assert_eq!(b.joints(), &[0, 4, 9, 1, 5, 0, 2, 6, 0, 3, 7, 0]);
    assert_eq!(b.view().max_joint(), Some(9));
    assert_eq!(b.view().get(2, 0), Some((9, 1.0)));
    assert_eq!(b.view().get(3, 0), None);
    assert_eq!(b.view().get(0, 4), None);
}

#[test]
fn from_gltf_raw_u8_weights_through_bytemuck() {
    // Raw accessor bytes: JOINTS_0 as UNSIGNED_SHORT, WEIGHTS_0 as normalized UNSIGNED_BYTE.
    let joints: [[u16; 4]; 3] = [[300, 2, 0, 0], [1, 2, 3, 4], [65535, 0, 0, 0]];
    let raw: [[u8; 4]; 3] = [[255, 0, 0, 0], [128, 127, 0, 0], [64, 64, 64, 63]];
    let weights: &[[Unorm8; 4]] = bytemuck::cast_slice(&raw);
    let b =
        InfluenceBuffer::from_gltf(&[(&joints, weights)], 65536, WeightSumPolicy::DEFAULT).unwrap();
    let (jp, wp) = view_planes(&b);
    assert_eq!(jp, vec![vec![300, 1, 65535], vec![2, 2, 0], vec![0, 3, 0], vec![0, 4, 0]]);
    let u = |v: [u8; 3]| v.map(Unorm8).to_vec();
    assert_eq!(wp, vec![u([255, 128, 64]), u([0, 127, 64]), u([0, 0, 64]), u([0, 0, 63])]);
    assert_eq!(b.view().max_joint(), Some(65535));
    // The raw bytes, plane-major.
    let flat: &[u8] = bytemuck::cast_slice(b.weights());
    assert_eq!(flat, &[255, 128, 64, 0, 127, 64, 0, 0, 64, 0, 0, 63]);
}

#[test]
fn from_gltf_two_sets_fill_slots_4_to_7() {
    let j0 = [[0u16, 1, 2, 3], [10, 11, 12, 13]];
    let j1 = [[4u16, 5, 6, 7], [14, 15, 16, 17]];
    let w0 = [
        [Unorm16(10000), Unorm16(10000), Unorm16(10000), Unorm16(10000)],
        [Unorm16(65535), Unorm16(0), Unorm16(0), Unorm16(0)],
    ];
    let w1 = [[Unorm16(16384), Unorm16(5000), Unorm16(4000), Unorm16(151)], [Unorm16(0); 4]];
    let b = InfluenceBuffer::from_gltf(&[(&j0, &w0), (&j1, &w1)], 18, WeightSumPolicy::DEFAULT)
        .unwrap();
    assert_eq!((b.len(), b.slots()), (2, 8));
    let (jp, wp) = view_planes(&b);
    let want_j: Vec<Vec<u16>> = (0..8u16).map(|k| vec![k, 10 + k]).collect::<Vec<_>>();
    assert_eq!(jp, want_j);
    let q = |a: u16, b: u16| vec![Unorm16(a), Unorm16(b)];
    assert_eq!(
        wp,
        vec![
            q(10000, 65535),
            q(10000, 0),
            q(10000, 0),
            q(10000, 0),
            q(16384, 0),
            q(5000, 0),
            q(4000, 0),
            q(151, 0)
        ]
    );
    assert_eq!(b.view().max_joint(), Some(17));
    // JOINTS_1 of the first vertex is slot 4..8.
    for k in 4..8 {
        assert_eq!(b.view().get(0, k).unwrap().0, j1[0][k - 4]);
    }
}

#[test]
fn from_gltf_two_sets_u8_joints_unorm8_weights() {
    let j0 = [[1u8, 2, 3, 4]];
    let j1 = [[5u8, 6, 7, 8]];
    let raw0 = [[100u8, 50, 25, 25]];
    let raw1 = [[20u8, 15, 10, 10]];
    let w0: &[[Unorm8; 4]] = bytemuck::cast_slice(&raw0);
    let w1: &[[Unorm8; 4]] = bytemuck::cast_slice(&raw1);
    let b =
        InfluenceBuffer::from_gltf(&[(&j0, w0), (&j1, w1)], 9, WeightSumPolicy::DEFAULT).unwrap();
    let (jp, wp) = view_planes(&b);
    assert_eq!(jp, (1..=8u8).map(|j| vec![j]).collect::<Vec<_>>());
    assert_eq!(
        wp,
        [100u8, 50, 25, 25, 20, 15, 10, 10].iter().map(|&q| vec![Unorm8(q)]).collect::<Vec<_>>()
    );
}

#[test]
fn from_gltf_errors() {
    let j = [[0u8; 4]; 2];
    let w = [[1.0f32, 0.0, 0.0, 0.0]; 2];
    let none: &[skinning::streams::GltfSet<'_, u8, f32>] = &[];
    assert_eq!(
        InfluenceBuffer::from_gltf(none, 1, WeightSumPolicy::DEFAULT),
        Err(Error::InfluenceCount { found: 0 })
    );
    assert_eq!(
        InfluenceBuffer::from_gltf(&[(&j, &w), (&j, &w), (&j, &w)], 1, WeightSumPolicy::DEFAULT),
        Err(Error::InfluenceCount { found: 12 })
    );
    let w1 = [[1.0f32, 0.0, 0.0, 0.0]; 1];
    assert_eq!(
        InfluenceBuffer::from_gltf(&[(&j, &w1)], 1, WeightSumPolicy::DEFAULT),
        Err(Error::LengthMismatch { stream: Stream::Weights { slot: 0 }, expected: 2, found: 1 })
    );
    let j3 = [[0u8; 4]; 3];
    assert_eq!(
        InfluenceBuffer::from_gltf(&[(&j, &w), (&j3, &w)], 1, WeightSumPolicy::DEFAULT),
        Err(Error::LengthMismatch { stream: Stream::Joints { slot: 4 }, expected: 2, found: 3 })
    );
    assert_eq!(
        InfluenceBuffer::from_gltf(&[(&j, &w), (&j, &w1)], 1, WeightSumPolicy::DEFAULT),
        Err(Error::LengthMismatch { stream: Stream::Weights { slot: 4 }, expected: 2, found: 1 })
    );
    // Validation runs on the converted planes: slot 5 (JOINTS_1[1]) out of range.
    let jbad = [[0u8; 4], [0, 3, 0, 0]];
    assert_eq!(
        InfluenceBuffer::from_gltf(&[(&j, &w), (&jbad, &w)], 3, WeightSumPolicy::Unchecked),
        Err(Error::JointOutOfRange { vertex: 1, slot: 5, joint: 3, joint_count: 3 })
    );
}

fn check_from_interleaved<const N: usize>() {
    let n = 11;
    let joints: Vec<[u16; N]> =
        (0..n).map(|v| core::array::from_fn(|k| (v * 8 + k) as u16)).collect();
    // Weights summing to one exactly: slot 0 takes what the others leave.
    let weights: Vec<[f32; N]> = (0..n)
        .map(|v| {
            let mut w: [f32; N] =
                core::array::from_fn(|k| if k == 0 { 0.0 } else { 0.0625 * ((v + k) % 2) as f32 });
            w[0] = 1.0 - w[1..].iter().sum::<f32>();
            w
        })
        .collect();
    let b = InfluenceBuffer::from_interleaved(&joints, &weights, 8 * n, WeightSumPolicy::DEFAULT)
        .unwrap();
    assert_eq!((b.len(), b.slots()), (n, N));
    let (jp, wp) = view_planes(&b);
    for k in 0..N {
        let jk: Vec<u16> = joints.iter().map(|j| j[k]).collect();
        let wk: Vec<f32> = weights.iter().map(|w| w[k]).collect();
        assert_eq!(jp[k], jk, "N = {N}, joints slot {k}");
        assert_eq!(bits(&wp[k]), bits(&wk), "N = {N}, weights slot {k}");
    }
    assert_eq!(b.view().max_joint(), Some(((n - 1) * 8 + N - 1) as u32));
    // The same data through from_planes.
    let jflat: Vec<u16> = jp.concat();
    let wflat: Vec<f32> = wp.concat();
    let c = InfluenceBuffer::from_planes(
        jflat,
        wflat,
        PlaneLayout { slots: N, vertices: n },
        8 * n,
        WeightSumPolicy::DEFAULT,
    )
    .unwrap();
    assert_eq!(c, b);
}

#[test]
fn from_interleaved_matches_planes_for_every_slot_count() {
    check_from_interleaved::<1>();
    check_from_interleaved::<2>();
    check_from_interleaved::<3>();
    check_from_interleaved::<4>();
    check_from_interleaved::<5>();
    check_from_interleaved::<6>();
    check_from_interleaved::<7>();
    check_from_interleaved::<8>();
}

#[test]
fn from_interleaved_errors() {
    let j0: [[u8; 0]; 2] = [[], []];
    let w0: [[f32; 0]; 2] = [[], []];
    assert_eq!(
        InfluenceBuffer::from_interleaved(&j0, &w0, 1, WeightSumPolicy::Unchecked),
        Err(Error::InfluenceCount { found: 0 })
    );
    let j9 = [[0u8; 9]; 2];
    let w9 = [[0.0f32; 9]; 2];
    assert_eq!(
        InfluenceBuffer::from_interleaved(&j9, &w9, 1, WeightSumPolicy::Unchecked),
        Err(Error::InfluenceCount { found: 9 })
    );
    let j = [[0u8; 2]; 3];
    let w = [[0.5f32; 2]; 2];
    assert_eq!(
        InfluenceBuffer::from_interleaved(&j, &w, 1, WeightSumPolicy::Unchecked),
        Err(Error::LengthMismatch { stream: Stream::Weights { slot: 0 }, expected: 3, found: 2 })
    );
    let w = [[0.5f32, 0.25]; 3];
    assert_eq!(
        InfluenceBuffer::from_interleaved(&j, &w, 1, WeightSumPolicy::DEFAULT),
        Err(Error::WeightSum { vertex: 0, sum: 0.75 })
    );
}

#[test]
fn from_planes_length_errors() {
    let p = WeightSumPolicy::Unchecked;
    assert_eq!(
        InfluenceBuffer::<u8, f32>::from_planes(
            vec![0; 5],
            vec![1.0; 6],
            PlaneLayout { slots: 2, vertices: 3 },
            1,
            p
        ),
        Err(Error::LengthMismatch { stream: Stream::Joints { slot: 0 }, expected: 6, found: 5 })
    );
    assert_eq!(
        InfluenceBuffer::<u8, f32>::from_planes(
            vec![0; 6],
            vec![1.0; 7],
            PlaneLayout { slots: 2, vertices: 3 },
            1,
            p
        ),
        Err(Error::LengthMismatch { stream: Stream::Weights { slot: 0 }, expected: 6, found: 7 })
    );
    assert_eq!(
        InfluenceBuffer::<u8, f32>::from_planes(
            vec![],
            vec![],
            PlaneLayout { slots: 0, vertices: 3 },
            1,
            p
        ),
        Err(Error::InfluenceCount { found: 0 })
    );
    assert_eq!(
        InfluenceBuffer::<u8, f32>::from_planes(
            vec![0; 27],
            vec![0.0; 27],
            PlaneLayout { slots: 9, vertices: 3 },
            1,
            p
        ),
        Err(Error::InfluenceCount { found: 9 })
    );
    // No vertices: any slot count, empty planes, no maximum joint.
    let e = InfluenceBuffer::<u8, f32>::from_planes(
        vec![],
        vec![],
        PlaneLayout { slots: 8, vertices: 0 },
        0,
        WeightSumPolicy::DEFAULT,
    )
    .unwrap();
    assert!(e.is_empty());
    assert_eq!((e.view().len(), e.view().slots(), e.view().max_joint()), (0, 8, None));
}

// ---------------------------------------------------------------------------------
// Weight-sum policy
// ---------------------------------------------------------------------------------

fn one_slot(w: f32, policy: WeightSumPolicy) -> Result<(), Error> {
    // Vertex 0 is fine, vertex 1 carries the weight under test.
    let j = [0u8, 0];
    let ws = [1.0, w];
    Influences::new(&[&j], &[&ws], 1, policy).map(|_| ())
}

#[test]
fn weight_sum_tolerance_boundaries_are_exact() {
    let p = WeightSumPolicy::DEFAULT;
    assert_eq!(p, WeightSumPolicy::NearOne { tolerance: SUM_TOLERANCE });
    assert_eq!(WeightSumPolicy::default(), p);
    // The largest sum above one that is accepted, and the next float.
    let hi = 1.0 + SUM_TOLERANCE;
    assert!((hi - 1.0).abs() <= SUM_TOLERANCE);
    assert_eq!(one_slot(hi, p), Ok(()));
    assert_eq!(one_slot(hi.next_up(), p), Err(Error::WeightSum { vertex: 1, sum: hi.next_up() }));
    // The same below one.
    let lo = 1.0 - SUM_TOLERANCE;
    assert!((lo - 1.0).abs() <= SUM_TOLERANCE);
    assert_eq!(one_slot(lo, p), Ok(()));
    assert_eq!(
        one_slot(lo.next_down(), p),
        Err(Error::WeightSum { vertex: 1, sum: lo.next_down() })
    );
    // Plain decimals either side.
    for ok in [1.0019f32, 0.9981, 1.0, 1.0f32.next_up(), 1.0f32.next_down()] {
        assert_eq!(one_slot(ok, p), Ok(()), "{ok}");
    }
    for bad in [1.0021f32, 0.9979, 0.5, 2.0, f32::MAX] {
        assert_eq!(one_slot(bad, p), Err(Error::WeightSum { vertex: 1, sum: bad }), "{bad}");
    }
    // Unchecked accepts any finite non-negative sum.
    for any in [0.0f32, 0.5, 2.0, f32::MAX] {
        assert_eq!(one_slot(any, WeightSumPolicy::Unchecked), Ok(()));
    }
}

#[test]
fn weight_sum_is_the_f32_sum_in_slot_order() {
    let j = [0u8];
    let (a, b) = ([0.5f32], [0.25f32]);
    let policy = WeightSumPolicy::DEFAULT;
    let c = [0.2525f32];
    let sum = (0.5f32 + 0.25) + 0.2525;
    assert_eq!(
        Influences::new(&[&j, &j, &j], &[&a, &b, &c], 1, policy).unwrap_err(),
        Error::WeightSum { vertex: 0, sum }
    );
    let c = [0.2475f32];
    let sum = (0.5f32 + 0.25) + 0.2475;
    assert_eq!(
        Influences::new(&[&j, &j, &j], &[&a, &b, &c], 1, policy).unwrap_err(),
        Error::WeightSum { vertex: 0, sum }
    );
    for ok in [0.2519f32, 0.2481] {
        let c = [ok];
        assert!(Influences::new(&[&j, &j, &j], &[&a, &b, &c], 1, policy).is_ok(), "{ok}");
    }
    let c = [0.2525f32];
    let loose = WeightSumPolicy::NearOne { tolerance: 0.01 };
    assert!(Influences::new(&[&j, &j, &j], &[&a, &b, &c], 1, loose).is_ok());
}

#[test]
fn custom_tolerances() {
    let exact = WeightSumPolicy::NearOne { tolerance: 0.0 };
    assert_eq!(one_slot(1.0, exact), Ok(()));
    assert_eq!(
        one_slot(1.0f32.next_up(), exact),
        Err(Error::WeightSum { vertex: 1, sum: 1.0f32.next_up() })
    );
    // A NaN tolerance rejects rather than accepts (every vertex, the first reported).
    let nan = WeightSumPolicy::NearOne { tolerance: f32::NAN };
    assert_eq!(one_slot(1.0, nan), Err(Error::WeightSum { vertex: 0, sum: 1.0 }));
    // An infinite tolerance accepts every finite sum but still rejects all-zero vertices.
    let inf = WeightSumPolicy::NearOne { tolerance: f32::INFINITY };
    assert_eq!(one_slot(f32::MAX, inf), Ok(()));
    assert_eq!(one_slot(0.0, inf), Err(Error::ZeroWeights { vertex: 1 }));
}

#[test]
fn zero_weights_rejected_under_near_one_accepted_unchecked() {
    let j = [0u16, 1, 2];
    let w0 = [1.0f32, 0.0, 0.5];
    let w1 = [0.0f32, 0.0, 0.5];
    assert_eq!(
        Influences::new(&[&j, &j], &[&w0, &w1], 3, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::ZeroWeights { vertex: 1 }
    );
    // Signed zeros are zeros.
    let w1n = [0.0f32, -0.0, 0.5];
    let w0n = [1.0f32, -0.0, 0.5];
    assert_eq!(
        Influences::new(&[&j, &j], &[&w0n, &w1n], 3, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::ZeroWeights { vertex: 1 }
    );
    let infl = Influences::new(&[&j, &j], &[&w0, &w1], 3, WeightSumPolicy::Unchecked).unwrap();
    assert_eq!((infl.len(), infl.slots(), infl.max_joint()), (3, 2, Some(2)));
    // Quantised zeros too.
    let q0 = [Unorm8(255), Unorm8(0), Unorm8(255)];
    assert_eq!(
        Influences::new(&[&j], &[&q0], 3, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::ZeroWeights { vertex: 1 }
    );
    assert!(Influences::new(&[&j], &[&q0], 3, WeightSumPolicy::Unchecked).is_ok());
}

#[test]
fn u8_vertex_summing_to_254_is_rejected_then_normalized() {
    let j = [0u8, 1];
    let mut w0 = [Unorm8(255), Unorm8(200)];
    let mut w1 = [Unorm8(0), Unorm8(54)];
    let sum = 200.0f32 / 255.0 + 54.0 / 255.0;
    assert_eq!(
        Influences::new(&[&j, &j], &[&w0, &w1], 2, WeightSumPolicy::DEFAULT).unwrap_err(),
        Error::WeightSum { vertex: 1, sum }
    );
    normalize_weights(&mut [&mut w0[..], &mut w1[..]]).unwrap();
    // 200·255/254 = 200.79, 54·255/254 = 54.21: the missing unit goes to the larger
    // remainder (slot 0).
    assert_eq!((w0, w1), ([Unorm8(255), Unorm8(201)], [Unorm8(0), Unorm8(54)]));
    assert!(Influences::new(&[&j, &j], &[&w0, &w1], 2, WeightSumPolicy::DEFAULT).is_ok());

    // The same through the owned buffer.
    let mut b = InfluenceBuffer::from_interleaved(
        &[[0u8, 0], [0, 1]],
        &[[Unorm8(255), Unorm8(0)], [Unorm8(200), Unorm8(54)]],
        2,
        WeightSumPolicy::Unchecked,
    )
    .unwrap();
    assert_eq!(
        InfluenceBuffer::from_planes(
            b.joints().to_vec(),
            b.weights().to_vec(),
            PlaneLayout { slots: 2, vertices: 2 },
            2,
            WeightSumPolicy::DEFAULT
        ),
        Err(Error::WeightSum { vertex: 1, sum })
    );
    b.normalize();
    assert_eq!(b.weights(), &[Unorm8(255), Unorm8(201), Unorm8(0), Unorm8(54)]);
    assert!(
        InfluenceBuffer::from_planes(
            b.joints().to_vec(),
            b.weights().to_vec(),
            PlaneLayout { slots: 2, vertices: 2 },
            2,
            WeightSumPolicy::DEFAULT
        )
        .is_ok()
    );
}

#[test]
fn u16_normalization_examples() {
    let mut a = [Unorm16(1), Unorm16(1), Unorm16(1)];
    let mut planes: Vec<&mut [Unorm16]> = a.chunks_mut(1).collect();
    normalize_weights(&mut planes).unwrap();
    assert_eq!(a, [Unorm16(21845); 3]);
    let mut z = [[Unorm16(0)], [Unorm16(0)]];
    let [z0, z1] = &mut z;
    normalize_weights(&mut [&mut z0[..], &mut z1[..]]).unwrap();
    assert_eq!(z, [[Unorm16(65535)], [Unorm16(0)]]);
    // Already normalised data is left alone.
    let mut n = [[Unorm16(65000)], [Unorm16(535)]];
    let [n0, n1] = &mut n;
    normalize_weights(&mut [&mut n0[..], &mut n1[..]]).unwrap();
    assert_eq!(n, [[Unorm16(65000)], [Unorm16(535)]]);
}

#[test]
fn f32_normalization_examples() {
    let mut a = [1.0f32, 0.0, 0.0];
    let mut b = [3.0f32, 0.0, 0.0];
    normalize_weights(&mut [&mut a[..], &mut b[..]]).unwrap();
    assert_eq!((a, b), ([0.25, 1.0, 1.0], [0.75, 0.0, 0.0]));
    // An overflowing sum still normalises.
    let mut h = [f32::MAX];
    let mut g = [f32::MAX];
    normalize_weights(&mut [&mut h[..], &mut g[..]]).unwrap();
    assert_eq!((h, g), ([0.5], [0.5]));
    // Signed zeros: an all-zero vertex.
    let mut s = [-0.0f32];
    let mut t = [0.0f32];
    normalize_weights(&mut [&mut s[..], &mut t[..]]).unwrap();
    assert_eq!((s[0].to_bits(), t[0].to_bits()), (1.0f32.to_bits(), 0.0f32.to_bits()));
    // Empty planes.
    normalize_weights::<f32>(&mut [&mut [], &mut []]).unwrap();
}

#[test]
fn influence_buffer_normalize_on_empty_and_f32() {
    let mut e = InfluenceBuffer::<u8, f32>::from_planes(
        vec![],
        vec![],
        PlaneLayout { slots: 4, vertices: 0 },
        0,
        WeightSumPolicy::DEFAULT,
    )
    .unwrap();
    e.normalize();
    assert!(e.weights().is_empty());
    let mut b = InfluenceBuffer::from_interleaved(
        &[[0u8, 1], [1, 0], [1, 1]],
        &[[2.0f32, 2.0], [0.0, 0.0], [0.0, 0.1]],
        2,
        WeightSumPolicy::Unchecked,
    )
    .unwrap();
    b.normalize();
    assert_eq!(b.weights(), &[0.5, 1.0, 0.0, 0.5, 0.0, 1.0]);
    assert!(
        Influences::new(
            b.view().joint_planes(),
            b.view().weight_planes(),
            2,
            WeightSumPolicy::DEFAULT
        )
        .is_ok()
    );
}

// ---------------------------------------------------------------------------------
// Normalisation properties
// ---------------------------------------------------------------------------------

/// Slot-major planes of `slots × n` quantised weights; about one vertex in five is all
/// zero, others have some zero slots.
fn quantized(max: u32) -> impl Strategy<Value = (usize, Vec<Vec<u32>>)> {
    (1usize..=8, 0usize..40).prop_flat_map(move |(slots, n)| {
        let vertex = prop_oneof![
            1 => Just(vec![0u32; slots]),
            4 => proptest::collection::vec(
                prop_oneof![2 => Just(0u32), 1 => Just(max), 6 => 0..=max, 2 => 0u32..4],
                slots
            ),
        ];
        (Just(slots), proptest::collection::vec(vertex, n))
    })
}

/// Normalises per-vertex quantised weights via the plane API; returns them per vertex.
fn normalize_q<W: Weight + PartialEq>(
    slots: usize,
    verts: &[Vec<u32>],
    to: fn(u32) -> W,
    from: fn(W) -> u32,
) -> Vec<Vec<u32>> {
    let n = verts.len();
    let mut flat: Vec<W> = (0..slots).flat_map(|k| verts.iter().map(move |v| to(v[k]))).collect();
    {
        let mut planes: Vec<&mut [W]> = if n == 0 {
            (0..slots).map(|_| &mut [][..]).collect()
        } else {
            flat.chunks_mut(n).collect()
        };
        normalize_weights(&mut planes).unwrap();
    }
    (0..n).map(|v| (0..slots).map(|k| from(flat[k * n + v])).collect()).collect()
}

fn check_quantized(max: u32, slots: usize, before: &[Vec<u32>], after: &[Vec<u32>]) {
    for (v, (b, a)) in before.iter().zip(after).enumerate() {
        assert_eq!(a.iter().sum::<u32>(), max, "vertex {v}: {b:?} -> {a:?}");
        let sum: u64 = b.iter().map(|&w| u64::from(w)).sum();
        if sum == 0 {
            // Rigid on slot 0.
            let mut want = vec![0; slots];
            want[0] = max;
            assert_eq!(a, &want, "vertex {v}");
            continue;
        }
        for k in 0..slots {
            // Each weight is its exact share rounded down or up by one unit; zeros stay
            // zero.
            let exact = u64::from(b[k]) * u64::from(max);
            let floor = exact / sum;
            let got = u64::from(a[k]);
            assert!(
                got == floor || (got == floor + 1 && exact % sum != 0),
                "vertex {v} slot {k}: {b:?} -> {a:?}"
            );
            if b[k] == 0 {
                assert_eq!(a[k], 0);
            }
        }
        // Order is preserved.
        for i in 0..slots {
            for j in 0..slots {
                if b[i] > b[j] {
                    assert!(a[i] >= a[j], "vertex {v}: {b:?} -> {a:?}");
                }
            }
        }
    }
}

proptest! {
    #[test]
    fn unorm8_normalization_sums_to_255((slots, verts) in quantized(255)) {
        let after = normalize_q(slots, &verts, |q| Unorm8(q as u8), |w| u32::from(w.0));
        check_quantized(255, slots, &verts, &after);
        // Normalised data passes the default policy, and normalising again changes nothing.
        let again = normalize_q(slots, &after, |q| Unorm8(q as u8), |w| u32::from(w.0));
        prop_assert_eq!(&again, &after);
        let n = after.len();
        let w: Vec<Unorm8> = (0..slots).flat_map(|k| after.iter().map(move |v| Unorm8(v[k] as u8))).collect();
        let j = vec![0u8; slots * n];
        let layout = PlaneLayout { slots, vertices: n };
        prop_assert!(InfluenceBuffer::from_planes(j, w, layout, 1, WeightSumPolicy::DEFAULT).is_ok());
    }

    #[test]
    fn unorm16_normalization_sums_to_65535((slots, verts) in quantized(65535)) {
        let after = normalize_q(slots, &verts, |q| Unorm16(q as u16), |w| u32::from(w.0));
        check_quantized(65535, slots, &verts, &after);
        let again = normalize_q(slots, &after, |q| Unorm16(q as u16), |w| u32::from(w.0));
        prop_assert_eq!(&again, &after);
    }

    #[test]
    fn influence_buffer_normalize_u8_matches_and_validates((slots, verts) in quantized(255)) {
        let n = verts.len();
        let j = vec![0u16; slots * n];
        let w: Vec<Unorm8> = (0..slots).flat_map(|k| verts.iter().map(move |v| Unorm8(v[k] as u8))).collect();
        let mut b = InfluenceBuffer::from_planes(j, w, PlaneLayout { slots, vertices: n }, 1, WeightSumPolicy::Unchecked).unwrap();
        b.normalize();
        let want = normalize_q(slots, &verts, |q| Unorm8(q as u8), |w| u32::from(w.0));
        for (v, wv) in want.iter().enumerate() {
            for (k, &w) in wv.iter().enumerate() {
                prop_assert_eq!(u32::from(b.weights()[k * n + v].0), w);
            }
        }
        let v = b.view();
        prop_assert!(Influences::new(v.joint_planes(), v.weight_planes(), 1, WeightSumPolicy::DEFAULT).is_ok());
    }

    #[test]
    fn f32_normalization_sums_to_one(
        (slots, verts) in (1usize..=8, 0usize..40).prop_flat_map(|(slots, n)| {
            let w = prop_oneof![
                3 => Just(0.0f32),
                1 => Just(-0.0f32),
                6 => 0.0f32..1.0,
                2 => 0.0f32..1e6,
                1 => 1e30f32..f32::MAX,
                1 => (1u32..0x0080_0000).prop_map(f32::from_bits),
                1 => Just(f32::MAX),
            ];
            (Just(slots), proptest::collection::vec(proptest::collection::vec(w, slots), n))
        })
    ) {
        let n = verts.len();
        let mut flat: Vec<f32> = (0..slots).flat_map(|k| verts.iter().map(move |v| v[k])).collect();
        {
            let mut planes: Vec<&mut [f32]> =
                if n == 0 { (0..slots).map(|_| &mut [][..]).collect() } else { flat.chunks_mut(n).collect() };
            normalize_weights(&mut planes).unwrap();
        }
        for v in 0..n {
            let a: Vec<f32> = (0..slots).map(|k| flat[k * n + v]).collect();
            if verts[v].iter().all(|&w| w == 0.0) {
                let mut want = vec![0.0f32; slots];
                want[0] = 1.0;
                prop_assert_eq!(bits(&a), bits(&want), "vertex {}: {:?}", v, &verts[v]);
                continue;
            }
            let sum = a.iter().fold(0.0f32, |s, &w| s + w);
            prop_assert!((sum - 1.0).abs() <= 1e-6, "vertex {}: {:?} -> {:?} sums to {}", v, &verts[v], a, sum);
            for (k, &w) in a.iter().enumerate() {
                prop_assert!(w.is_finite() && w >= 0.0, "vertex {} slot {}: {}", v, k, w);
            }
        }
        let j = vec![0u8; slots * n];
        let layout = PlaneLayout { slots, vertices: n };
        prop_assert!(InfluenceBuffer::from_planes(j, flat, layout, 1, WeightSumPolicy::DEFAULT).is_ok());
    }

    #[test]
    fn max_joint_is_the_true_maximum(
        (slots, joints) in (1usize..=8, 0usize..30).prop_flat_map(|(slots, n)| {
            (Just(slots), proptest::collection::vec(proptest::collection::vec(any::<u16>(), n), slots))
        })
    ) {
        let n = joints[0].len();
        let weights: Vec<Vec<f32>> = (0..slots).map(|k| vec![if k == 0 { 1.0 } else { 0.0 }; n]).collect();
        let jp: Vec<&[u16]> = joints.iter().map(|p| &p[..]).collect();
        let wp: Vec<&[f32]> = weights.iter().map(|p| &p[..]).collect();
        let infl = Influences::new(&jp, &wp, 65536, WeightSumPolicy::DEFAULT).unwrap();
        // Every slot counts, zero weights included (the kernel reads them all).
        let want = joints.iter().flatten().map(|&j| u32::from(j)).max();
        prop_assert_eq!(infl.max_joint(), want);
        prop_assert_eq!(infl.max_joint().is_none(), n == 0);
        let b = InfluenceBuffer::from_planes(joints.concat(), weights.concat(), PlaneLayout { slots, vertices: n }, 65536, WeightSumPolicy::DEFAULT).unwrap();
        prop_assert_eq!(b.view().max_joint(), want);
    }
}

#[test]
fn max_joint_examples() {
    let j0 = [0u8, 3, 1];
    let j1 = [7u8, 0, 2];
    let w0 = [1.0f32, 1.0, 1.0];
    let w1 = [0.0f32, 0.0, 0.0];
    // Joint 7 only ever has weight zero; it is still the maximum.
    let infl = Influences::new(&[&j0, &j1], &[&w0, &w1], 8, WeightSumPolicy::DEFAULT).unwrap();
    assert_eq!(infl.max_joint(), Some(7));
    let one =
        Influences::new(&[&[0u8][..]], &[&[1.0f32][..]], 1, WeightSumPolicy::DEFAULT).unwrap();
    assert_eq!(one.max_joint(), Some(0));
    let empty = Influences::<u16, f32>::new(&[&[]], &[&[]], 0, WeightSumPolicy::DEFAULT).unwrap();
    assert_eq!((empty.len(), empty.is_empty(), empty.max_joint()), (0, true, None));
    let u16max = Influences::new(
        &[&[65535u16][..]],
        &[&[Unorm16(65535)][..]],
        65536,
        WeightSumPolicy::DEFAULT,
    )
    .unwrap();
    assert_eq!(u16max.max_joint(), Some(65535));
}

/// `InfluenceBuffer::view` is O(1) (it reuses what construction recorded): it must still
/// describe exactly what a fresh validation of the same planes would, before and after
/// `normalize`.
#[test]
fn influence_buffer_view_matches_a_fresh_validation() {
    let joints: Vec<u8> = vec![3, 0, 7, 1, 2, 5];
    let weights =
        vec![Unorm16(40_000), Unorm16(9), Unorm16(0), Unorm16(20_000), Unorm16(1), Unorm16(0)];
    let mut buf = InfluenceBuffer::from_planes(
        joints,
        weights,
        PlaneLayout { slots: 2, vertices: 3 },
        8,
        WeightSumPolicy::Unchecked,
    )
    .unwrap();
    for round in 0..2 {
        let view = buf.view();
        let jp: Vec<&[u8]> = buf.joints().chunks(3).collect();
        let wp: Vec<&[Unorm16]> = buf.weights().chunks(3).collect();
        let fresh = Influences::new(&jp, &wp, 8, WeightSumPolicy::Unchecked).unwrap();
        assert_eq!(view.max_joint(), Some(7), "round {round}");
        assert_eq!(view.max_joint(), fresh.max_joint(), "round {round}");
        assert_eq!((view.len(), view.slots()), (fresh.len(), fresh.slots()), "round {round}");
        for v in 0..3 {
            for k in 0..2 {
                assert_eq!(view.get(v, k), fresh.get(v, k), "round {round}, vertex {v}, slot {k}");
            }
        }
        buf.normalize();
    }
    // After normalisation every vertex sums to exactly 65535.
    let w = buf.weights();
    for v in 0..3 {
        assert_eq!(u32::from(w[v].0) + u32::from(w[3 + v].0), 65535, "vertex {v}");
    }
}

/// Step 1 of the arithmetic contract: a quantised weight is `q / 255` or `q / 65535`,
/// one correctly rounded division, for every value either type can hold. (Any cheaper
/// formula for `Weight::to_f32` must pass this; `q·2^−b + q·c` does, a single multiply
/// by `1/MAX` does not, see ARCHITECTURE.md's measured alternatives.)
#[test]
fn dequantisation_equals_the_division() {
    for q in 0..=u8::MAX {
        let want = f32::from(q) / 255.0;
        let got = Unorm8(q).to_f32();
        assert_eq!(got.to_bits(), want.to_bits(), "Unorm8({q}): {got:e} vs {want:e}");
    }
    for q in 0..=u16::MAX {
        let want = f32::from(q) / 65535.0;
        let got = Unorm16(q).to_f32();
        assert_eq!(got.to_bits(), want.to_bits(), "Unorm16({q}): {got:e} vs {want:e}");
    }
    assert_eq!(Unorm8(255).to_f32(), 1.0);
    assert_eq!(Unorm16(65535).to_f32(), 1.0);
}
