//! The kernel's results, checked against independent computations: an f64 reference,
//! the naive per-vertex glam loop, exact rigid transforms, and invariants.

use glam::{Affine3A, DMat4, DVec4, Mat4, Quat, Vec3, Vec4};
use skinning::*;

#[path = "support/rng.rs"]
mod rng;
use rng::Rng;

struct Mesh {
    n: usize,
    pos: Vec3Buffer,
    nrm: Vec3Buffer,
    tan: Vec4Buffer,
    joints: Vec<u16>,
    weights: Vec<f32>,
    palette: Vec<JointMatrix>,
}

fn mesh(n: usize, slots: usize, joints: usize, seed: u64) -> Mesh {
    let mut r = Rng(seed);
    let v = |r: &mut Rng| Vec3::new(r.range(-2.0, 2.0), r.range(-2.0, 2.0), r.range(-2.0, 2.0));
    let pos: Vec<Vec3> = (0..n).map(|_| v(&mut r)).collect();
    let nrm: Vec<Vec3> = (0..n).map(|_| v(&mut r).normalize_or(Vec3::Z)).collect();
    let tan: Vec<[f32; 4]> = (0..n)
        .map(|_| {
            let t = v(&mut r).normalize_or(Vec3::X);
            [t.x, t.y, t.z, if r.f() < 0.5 { -1.0 } else { 1.0 }]
        })
        .collect();
    let mut jp = vec![0u16; n * slots];
    let mut wp = vec![0f32; n * slots];
    for i in 0..n {
        let mut ws: Vec<f32> = (0..slots).map(|_| r.f() + 0.01).collect();
        let s: f32 = ws.iter().sum();
        ws.iter_mut().for_each(|w| *w /= s);
        for k in 0..slots {
            jp[k * n + i] = (r.next() % joints as u64) as u16;
            wp[k * n + i] = ws[k];
        }
    }
    let palette = (0..joints)
        .map(|_| {
            let q = Quat::from_scaled_axis(v(&mut r));
            let s = Vec3::new(r.range(0.5, 1.5), r.range(0.5, 1.5), r.range(0.5, 1.5));
            JointMatrix::from(Affine3A::from_scale_rotation_translation(s, q, v(&mut r) * 5.0))
        })
        .collect();
    Mesh {
        n,
        pos: Vec3Buffer::from_vec3(&pos),
        nrm: Vec3Buffer::from_vec3(&nrm),
        tan: Vec4Buffer::from_interleaved(&tan),
        joints: jp,
        weights: wp,
        palette,
    }
}

impl Mesh {
    fn influences(&self) -> Influences<'_, u16, f32> {
        let jp: Vec<&[u16]> = self.joints.chunks(self.n).collect();
        assert_eq!(jp.len() * self.n, self.weights.len());
        let wp: Vec<&[f32]> = self.weights.chunks(self.n).collect();
        Influences::new(&jp, &wp, self.palette.len(), WeightSumPolicy::DEFAULT).unwrap()
    }

    fn skin(&self, backend: Backend, renormalize: bool) -> (Vec3Buffer, Vec3Buffer, Vec4Buffer) {
        let (mut p, mut nn, mut t) =
            (Vec3Buffer::zeroed(self.n), Vec3Buffer::zeroed(self.n), Vec4Buffer::zeroed(self.n));
        let input = SkinInput::new(self.pos.planes())
            .with_normals(self.nrm.planes())
            .with_tangents(self.tan.planes());
        let mut output = SkinOutput::new(p.planes_mut())
            .with_normals(nn.planes_mut())
            .with_tangents(t.planes_mut());
        backend
            .skin(
                &self.palette,
                &self.influences(),
                &input,
                &mut output,
                SkinOptions::default().with_renormalize(renormalize),
            )
            .unwrap();
        (p, nn, t)
    }

    fn influence(&self, v: usize, k: usize) -> (usize, f32) {
        (self.joints[k * self.n + v] as usize, self.weights[k * self.n + v])
    }
}

#[test]
fn matches_f64_reference() {
    for slots in 1..=8 {
        let m = mesh(257, slots, 40, 7 + slots as u64);
        let (p, _, _) = m.skin(Backend::Scalar, false);
        let mut worst = 0.0f64;
        for v in 0..m.n {
            let mut acc = DMat4::ZERO;
            for k in 0..slots {
                let (j, w) = m.influence(v, k);
                acc += Mat4::from(m.palette[j]).as_dmat4() * f64::from(w);
            }
            let x = m.pos.planes().get(v).unwrap().as_dvec3().extend(1.0);
            let want = acc * x;
            let got = DVec4::new(p.x()[v].into(), p.y()[v].into(), p.z()[v].into(), 1.0);
            // Relative to the magnitude of the terms summed, the f32 pipeline's error
            // stays within a few units of f32 epsilon per operation.
            let scale: f64 =
                1.0 + (0..slots).map(|k| 12.0 * f64::from(m.influence(v, k).1)).sum::<f64>();
            worst = worst.max(((want - got).abs().max_element()) / scale);
        }
        assert!(worst < 4e-6, "K = {slots}: relative error {worst:e}");
    }
}

#[test]
fn matches_naive_glam_loop() {
    // What a user would write: Σ w·Mat4 per vertex, then transform.
    let m = mesh(1000, 4, 64, 99);
    let (p, nn, _) = m.skin(Backend::detect(), false);
    for v in 0..m.n {
        let mut acc = Mat4::ZERO;
        for k in 0..4 {
            let (j, w) = m.influence(v, k);
            acc += Mat4::from(m.palette[j]) * w;
        }
        let x = acc.transform_point3(m.pos.planes().get(v).unwrap());
        let n = acc.transform_vector3(m.nrm.planes().get(v).unwrap());
        let tol = 1e-5 * (1.0 + x.abs().max_element());
        assert!(
            (x - Vec3::new(p.x()[v], p.y()[v], p.z()[v])).abs().max_element() < tol,
            "vertex {v}"
        );
        let tol = 1e-5 * (1.0 + n.abs().max_element());
        assert!(
            (n - Vec3::new(nn.x()[v], nn.y()[v], nn.z()[v])).abs().max_element() < tol,
            "vertex {v}"
        );
    }
}

#[test]
fn rigid_vertices_are_exactly_k_times_x() {
    let m = mesh(100, 1, 10, 3);
    let mut m1 = m;
    m1.weights.iter_mut().for_each(|w| *w = 1.0);
    for b in Backend::available() {
        let (p, n, _) = m1.skin(b, false);
        for v in 0..m1.n {
            let (j, _) = m1.influence(v, 0);
            let k = m1.palette[j];
            let x = k.transform_point(m1.pos.planes().get(v).unwrap().into());
            assert_eq!([p.x()[v], p.y()[v], p.z()[v]], x.to_array(), "{b}, vertex {v}");
            let d = k.transform_vector(m1.nrm.planes().get(v).unwrap().into());
            assert_eq!([n.x()[v], n.y()[v], n.z()[v]], d.to_array(), "{b}, vertex {v}");
        }
    }
}

#[test]
fn identity_palette_keeps_rest_pose() {
    let mut m = mesh(333, 4, 20, 5);
    m.palette.iter_mut().for_each(|k| *k = JointMatrix::IDENTITY);
    for b in Backend::available() {
        let (p, n, t) = m.skin(b, false);
        for v in 0..m.n {
            let x = m.pos.planes().get(v).unwrap();
            let got = Vec3::new(p.x()[v], p.y()[v], p.z()[v]);
            // Weights sum to 1 within f32 rounding, so the rest pose moves by at most a
            // few ulps of |x|.
            assert!((got - x).abs().max_element() <= 4.0 * f32::EPSILON * x.abs().max_element());
            let nv = m.nrm.planes().get(v).unwrap();
            assert!((Vec3::new(n.x()[v], n.y()[v], n.z()[v]) - nv).abs().max_element() < 1e-6);
            assert_eq!(t.w()[v].to_bits(), m.tan.w()[v].to_bits(), "tangent w copied");
        }
    }
}

#[test]
fn renormalized_normals_are_unit() {
    let m = mesh(500, 4, 30, 11);
    for b in Backend::available() {
        let (_, n, t) = m.skin(b, true);
        for v in 0..m.n {
            let l = Vec3::new(n.x()[v], n.y()[v], n.z()[v]).length();
            assert!((l - 1.0).abs() < 1e-6, "{b}: |n| = {l}");
            let l = Vec4::new(t.x()[v], t.y()[v], t.z()[v], 0.0).length();
            assert!((l - 1.0).abs() < 1e-6, "{b}: |t| = {l}");
            assert!(t.w()[v] == 1.0 || t.w()[v] == -1.0);
        }
    }
}

#[test]
fn zero_normals_stay_zero_when_renormalized() {
    let n = 19;
    let zeros = vec![0.0f32; n];
    let ones = vec![1.0f32; n];
    let joints = vec![0u8; n];
    let infl = Influences::new(&[&joints], &[&ones], 1, WeightSumPolicy::DEFAULT).unwrap();
    for b in Backend::available() {
        let mut out = Vec3Buffer::zeroed(n);
        let mut on = Vec3Buffer::zeroed(n);
        on.planes_mut().planes_mut()[0].fill(7.0);
        let input = SkinInput::new(Vec3Planes::new(&ones, &ones, &ones).unwrap())
            .with_normals(Vec3Planes::new(&zeros, &zeros, &zeros).unwrap());
        let mut output = SkinOutput::new(out.planes_mut()).with_normals(on.planes_mut());
        b.skin(
            &[JointMatrix::IDENTITY],
            &infl,
            &input,
            &mut output,
            SkinOptions::default().with_renormalize(true),
        )
        .unwrap();
        assert!(on.x().iter().chain(on.y()).chain(on.z()).all(|&v| v == 0.0), "{b}");
        assert_eq!(out.x(), &ones[..]);
    }
}

#[test]
fn switched_off_streams_are_not_written() {
    let m = mesh(40, 2, 5, 1);
    let mut p = Vec3Buffer::zeroed(m.n);
    let input = SkinInput::new(m.pos.planes()).with_normals(m.nrm.planes());
    let mut output = SkinOutput::new(p.planes_mut());
    skin(&m.palette, &m.influences(), &input, &mut output, SkinOptions::default()).unwrap();
    let (full, _, _) = m.skin(Backend::Scalar, false);
    assert_eq!(p, full);
}

#[test]
fn empty_input_is_valid_and_writes_nothing() {
    let e: [f32; 0] = [];
    let j: [u8; 0] = [];
    let infl = Influences::new(&[&j], &[&e], 0, WeightSumPolicy::DEFAULT).unwrap();
    let (mut a, mut b, mut c) = ([0f32; 0], [0f32; 0], [0f32; 0]);
    let input = SkinInput::new(Vec3Planes::new(&e, &e, &e).unwrap());
    let mut output = SkinOutput::new(Vec3PlanesMut::new(&mut a, &mut b, &mut c).unwrap());
    for be in Backend::available() {
        assert_eq!(
            be.skin(&[] as &[JointMatrix], &infl, &input, &mut output, SkinOptions::default()),
            Ok(())
        );
    }
}

#[test]
fn quantized_weights_match_their_dequantized_f32() {
    let n = 77;
    let mut r = Rng(42);
    let mut q: Vec<Vec<Unorm16>> =
        (0..3).map(|_| (0..n).map(|_| Unorm16(r.next() as u16)).collect()).collect();
    let mut planes: Vec<&mut [Unorm16]> = q.iter_mut().map(|p| p.as_mut_slice()).collect();
    normalize_weights(&mut planes).unwrap();
    let f: Vec<Vec<f32>> =
        q.iter().map(|p| p.iter().map(|w| w.0 as f32 / 65535.0).collect()).collect();
    let joints: Vec<Vec<u8>> =
        (0..3).map(|_| (0..n).map(|_| (r.next() % 4) as u8).collect()).collect();
    let m = mesh(n, 1, 4, 8);
    let jp: Vec<&[u8]> = joints.iter().map(|p| p.as_slice()).collect();
    let qp: Vec<&[Unorm16]> = q.iter().map(|p| p.as_slice()).collect();
    let fp: Vec<&[f32]> = f.iter().map(|p| p.as_slice()).collect();
    let iq = Influences::new(&jp, &qp, 4, WeightSumPolicy::DEFAULT).unwrap();
    let iff = Influences::new(&jp, &fp, 4, WeightSumPolicy::DEFAULT).unwrap();
    let mut a = Vec3Buffer::zeroed(n);
    let mut b = Vec3Buffer::zeroed(n);
    let input = SkinInput::new(m.pos.planes());
    skin(&m.palette, &iq, &input, &mut SkinOutput::new(a.planes_mut()), SkinOptions::default())
        .unwrap();
    skin(&m.palette, &iff, &input, &mut SkinOutput::new(b.planes_mut()), SkinOptions::default())
        .unwrap();
    assert_eq!(a, b);
}
