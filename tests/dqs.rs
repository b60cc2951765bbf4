//! Dual quaternion skinning checked against independent computations: an f64 reference
//! written from Kavan et al. 2007 (not from the crate's contract), exact rigid motions,
//! the rest pose, the candy-wrapper twist against LBS, and the entry points that take
//! a DQS palette like an LBS one (compacted, parallel, values, vertex buffers).

use glam::{Affine3A, DQuat, DVec3, Quat, Vec3};
use skinning::*;

#[path = "support/rng.rs"]
mod rng;
use rng::Rng;

/// A mesh of `n` vertices in [-2, 2]³ with `slots` random influences (weights summing
/// to one) over `joints` random rigid motions (rotation up to ~3.5 rad, translation up
/// to 10).
struct Scene {
    n: usize,
    pos: Vec3Buffer,
    nrm: Vec3Buffer,
    joints: Vec<u16>,
    weights: Vec<f32>,
    matrices: Vec<JointMatrix>,
    dq: Vec<DualQuat>,
}

fn scene(n: usize, slots: usize, joints: usize, seed: u64) -> Scene {
    let mut r = Rng(seed);
    let v = |r: &mut Rng| Vec3::new(r.range(-2.0, 2.0), r.range(-2.0, 2.0), r.range(-2.0, 2.0));
    let pos: Vec<Vec3> = (0..n).map(|_| v(&mut r)).collect();
    let nrm: Vec<Vec3> = (0..n).map(|_| v(&mut r).normalize_or(Vec3::Z)).collect();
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
    let matrices: Vec<JointMatrix> = (0..joints)
        .map(|_| {
            let q = Quat::from_scaled_axis(v(&mut r) * 1.0);
            JointMatrix::from(Affine3A::from_rotation_translation(q, v(&mut r) * 5.0))
        })
        .collect();
    let mut dq = vec![DualQuat::IDENTITY; joints];
    dual_quats_from_matrices(&matrices, &mut dq).unwrap();
    Scene {
        n,
        pos: Vec3Buffer::from_vec3(&pos),
        nrm: Vec3Buffer::from_vec3(&nrm),
        joints: jp,
        weights: wp,
        matrices,
        dq,
    }
}

impl Scene {
    fn influences(&self) -> Influences<'_, u16, f32> {
        let jp: Vec<&[u16]> = self.joints.chunks(self.n).collect();
        let wp: Vec<&[f32]> = self.weights.chunks(self.n).collect();
        Influences::new(&jp, &wp, self.dq.len(), WeightSumPolicy::DEFAULT).unwrap()
    }

    fn slots(&self) -> usize {
        self.joints.len() / self.n
    }

    /// Positions and normals skinned with `palette` on `backend`.
    fn skin<P: PaletteEntry>(&self, backend: Backend, palette: &[P]) -> (Vec3Buffer, Vec3Buffer) {
        let (mut p, mut q) = (Vec3Buffer::zeroed(self.n), Vec3Buffer::zeroed(self.n));
        let input = SkinInput::new(self.pos.planes()).with_normals(self.nrm.planes());
        let mut output = SkinOutput::new(p.planes_mut()).with_normals(q.planes_mut());
        let o = SkinOptions::default();
        backend.skin(palette, &self.influences(), &input, &mut output, o).unwrap();
        (p, q)
    }
}

fn at(b: &Vec3Buffer, v: usize) -> Vec3 {
    Vec3::new(b.x()[v], b.y()[v], b.z()[v])
}

/// Kavan et al. 2007, section 4 ("Dual quaternion linear blending", DLB), in f64:
/// `b̂ = Σ w_i q̂_i` with each `q̂_i` negated when its real part has a negative dot
/// product with the first's, `ĉ = b̂ / ‖b₀‖`, then (their equation for a unit dual
/// quaternion `c₀ + ε c_ε`, `c₀ = (w₀, r₀)`, `c_ε = (w_ε, r_ε)`):
/// `v' = v + 2 r₀ × (r₀ × v + w₀ v) + 2 (w₀ r_ε − w_ε r₀ + r₀ × r_ε)`, and the normal
/// rotated by `c₀` alone.
fn reference(
    palette: &[DualQuat],
    influences: &[(usize, f32)],
    v: DVec3,
    n: DVec3,
) -> (DVec3, DVec3) {
    let q = |j: usize| {
        let e = &palette[j];
        let d = |a: [f32; 4]| DQuat::from_xyzw(a[0].into(), a[1].into(), a[2].into(), a[3].into());
        (d(e.real), d(e.dual))
    };
    let (first, _) = q(influences[0].0);
    let (mut b0, mut be) =
        (DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0), DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0));
    for &(j, w) in influences {
        let (r, d) = q(j);
        let w = if first.dot(r) < 0.0 { -f64::from(w) } else { f64::from(w) };
        b0 += r * w;
        be += d * w;
    }
    let len = b0.length();
    let (c0, ce) = (b0 / len, be / len);
    let (w0, r0) = (c0.w, DVec3::new(c0.x, c0.y, c0.z));
    let (we, re) = (ce.w, DVec3::new(ce.x, ce.y, ce.z));
    let p = v + 2.0 * r0.cross(r0.cross(v) + w0 * v) + 2.0 * (w0 * re - we * r0 + r0.cross(re));
    let m = n + 2.0 * r0.cross(r0.cross(n) + w0 * n);
    (p, m)
}

#[test]
fn matches_the_papers_f64_reference_on_every_backend() {
    for slots in [1, 2, 3, 4, 5, 8] {
        let s = scene(203, slots, 32, 11 + slots as u64);
        for backend in Backend::available() {
            let (p, q) = s.skin(backend, &s.dq);
            let mut worst = [0.0f64; 2];
            for v in 0..s.n {
                let infl: Vec<(usize, f32)> = (0..slots)
                    .map(|k| (usize::from(s.joints[k * s.n + v]), s.weights[k * s.n + v]))
                    .collect();
                let (want_p, want_n) =
                    reference(&s.dq, &infl, at(&s.pos, v).as_dvec3(), at(&s.nrm, v).as_dvec3());
                // Positions reach |2| + 5·|t|: relative to that scale. Normals are unit.
                let ep = (at(&p, v).as_dvec3() - want_p).length() / (1.0 + want_p.length());
                let en = (at(&q, v).as_dvec3() - want_n).length();
                worst = [worst[0].max(ep), worst[1].max(en)];
            }
            assert!(worst[0] < 2e-6, "{backend}, K = {slots}: position error {:e}", worst[0]);
            assert!(worst[1] < 2e-6, "{backend}, K = {slots}: normal error {:e}", worst[1]);
        }
    }
}

#[test]
fn one_influence_is_the_rigid_transform() {
    let s = scene(300, 1, 50, 5);
    for backend in Backend::available() {
        let (p, q) = s.skin(backend, &s.dq);
        let (lp, lq) = s.skin(backend, &s.matrices);
        for v in 0..s.n {
            // The same joint's matrix applied by LBS (one slot of weight 1: the matrix).
            let (a, b) = (at(&p, v), at(&lp, v));
            let rel = (a - b).length() / b.length().max(1.0);
            assert!(rel <= 1e-6, "{backend}, vertex {v}: {a} vs {b} (relative {rel:e})");
            let (a, b) = (at(&q, v), at(&lq, v));
            assert!((a - b).length() <= 1e-6, "{backend}, normal {v}: {a} vs {b}");
        }
    }
}

#[test]
fn identity_motion_returns_the_rest_pose() {
    let s = scene(101, 4, 8, 3);
    let identity = vec![DualQuat::IDENTITY; s.dq.len()];
    for backend in Backend::available() {
        let (p, q) = s.skin(backend, &identity);
        for v in 0..s.n {
            assert_eq!(at(&p, v), at(&s.pos, v), "{backend}, vertex {v}");
            assert_eq!(at(&q, v), at(&s.nrm, v), "{backend}, normal {v}");
        }
    }
}

/// The radius of each ring of a cylinder along x (radius 0.5, x in [0, 2]) twisted
/// 180° about its axis between joint 0 (x = 0, still) and joint 1 (the twist), the
/// weight of joint 1 rising smoothly from 0 at x = 0.5 to 1 at x = 1.5: per ring, the
/// least and greatest distance of its skinned vertices from the x axis.
fn twisted_rings<P: PaletteEntry>(palette: &[P]) -> Vec<(f32, f32, f32)> {
    const RINGS: usize = 21;
    const AROUND: usize = 24;
    let (mut x, mut y, mut z, mut w1) = (vec![], vec![], vec![], vec![]);
    for ring in 0..RINGS {
        let px = 2.0 * ring as f32 / (RINGS - 1) as f32;
        let t = ((px - 0.5) / 1.0).clamp(0.0, 1.0);
        for k in 0..AROUND {
            let a = core::f32::consts::TAU * k as f32 / AROUND as f32;
            x.push(px);
            y.push(0.5 * a.cos());
            z.push(0.5 * a.sin());
            w1.push(t * t * (3.0 - 2.0 * t));
        }
    }
    let n = x.len();
    let w0: Vec<f32> = w1.iter().map(|w| 1.0 - w).collect();
    let (j0, j1) = (vec![0u8; n], vec![1u8; n]);
    let infl = Influences::new(&[&j0, &j1], &[&w0, &w1], 2, WeightSumPolicy::DEFAULT).unwrap();
    let (mut ox, mut oy, mut oz) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    skin(
        palette,
        &infl,
        &SkinInput::new(Vec3Planes::new(&x, &y, &z).unwrap()),
        &mut SkinOutput::new(Vec3PlanesMut::new(&mut ox, &mut oy, &mut oz).unwrap()),
        SkinOptions::default(),
    )
    .unwrap();
    (0..RINGS)
        .map(|ring| {
            let r = |v: usize| (oy[v] * oy[v] + oz[v] * oz[v]).sqrt();
            let vs = ring * AROUND..(ring + 1) * AROUND;
            let lo = vs.clone().map(r).fold(f32::INFINITY, f32::min);
            let hi = vs.map(r).fold(0.0, f32::max);
            (x[ring * AROUND], lo, hi)
        })
        .collect()
}

#[test]
fn candy_wrapper_dqs_keeps_the_radius_lbs_collapses_it() {
    let twist = Affine3A::from_quat(Quat::from_rotation_x(core::f32::consts::PI));
    let matrices = [JointMatrix::IDENTITY, JointMatrix::from(twist)];
    let mut dq = [DualQuat::IDENTITY; 2];
    dual_quats_from_matrices(&matrices, &mut dq).unwrap();
    let dqs = twisted_rings(&dq);
    let lbs = twisted_rings(&matrices);
    let (dqs_lo, dqs_hi) =
        dqs.iter().fold((f32::INFINITY, 0.0f32), |(l, h), r| (l.min(r.1), h.max(r.2)));
    let lbs_lo = lbs.iter().fold(f32::INFINITY, |l, r| l.min(r.1));
    let mid = &lbs[lbs.len() / 2];
    eprintln!(
        "candy wrapper (radius 0.5, 180° twist): DQS ring radii {dqs_lo:.6}..{dqs_hi:.6}; \
         LBS smallest ring radius {lbs_lo:.6} (ring at x = {}: {:.6})",
        mid.0, mid.1
    );
    // DQS: every ring keeps its radius within 1 %.
    assert!(dqs_lo >= 0.495 && dqs_hi <= 0.505, "DQS radii {dqs_lo}..{dqs_hi}");
    // LBS: the middle ring (weights ½, ½ of identity and a half turn) collapses onto the
    // axis: the blended matrix's yz block is (I + R(π))/2 = 0.
    assert!(lbs_lo < 0.005, "LBS smallest radius {lbs_lo}");
    assert!((mid.0 - 1.0).abs() < 1e-6 && mid.2 < 0.005, "LBS middle ring {mid:?}");
}

#[test]
fn every_entry_point_takes_a_dq_palette() {
    let s = scene(1000, 4, 16, 21);
    let (want, want_n) = s.skin(Backend::Scalar, &s.dq);
    // The detected backend, through the free function.
    let (mut p, mut q) = (Vec3Buffer::zeroed(s.n), Vec3Buffer::zeroed(s.n));
    let input = SkinInput::new(s.pos.planes()).with_normals(s.nrm.planes());
    let mut b = Aabb::EMPTY;
    let mut output =
        SkinOutput::new(p.planes_mut()).with_normals(q.planes_mut()).with_bounds(&mut b);
    skin(&s.dq, &s.influences(), &input, &mut output, SkinOptions::default()).unwrap();
    assert!(p == want && q == want_n);
    let xs = want.x().iter().fold(f32::INFINITY, |m, &v| m.min(v));
    assert_eq!(b.min.x, xs);

    // Compacted: `==` to the plain call (dropped weights are zero here: none).
    let infl = s.influences();
    let compact = CompactBuffer::new(&infl);
    let (mut p, mut q) = (Vec3Buffer::zeroed(s.n), Vec3Buffer::zeroed(s.n));
    let mut output = SkinOutput::new(p.planes_mut()).with_normals(q.planes_mut());
    skin_compact(&s.dq, &compact.view(), &input, &mut output, SkinOptions::default()).unwrap();
    assert!(p == want && q == want_n);

    // On every core, bit for bit.
    let (mut p, mut q) = (Vec3Buffer::zeroed(s.n), Vec3Buffer::zeroed(s.n));
    let mut output = SkinOutput::new(p.planes_mut()).with_normals(q.planes_mut());
    par_skin(&s.dq, &infl, &input, &mut output, SkinOptions::default(), Some(64)).unwrap();
    assert!(p.x() == want.x() && p.y() == want.y() && q.z() == want_n.z());

    // glam values in and out.
    let rest: Vec<Vec3> = (0..s.n).map(|v| at(&s.pos, v)).collect();
    let mut posed = vec![Vec3::ZERO; s.n];
    skin_aos(
        &s.dq,
        &infl,
        &AosInput::new(&rest),
        &mut AosOutput::new(&mut posed),
        SkinOptions::default(),
    )
    .unwrap();
    assert!((0..s.n).all(
        |v| posed[v].to_array().map(f32::to_bits) == at(&want, v).to_array().map(f32::to_bits)
    ));

    // The owned mesh.
    let buffer = InfluenceBuffer::from_planes(
        s.joints.clone(),
        s.weights.clone(),
        PlaneLayout { slots: s.slots(), vertices: s.n },
        s.dq.len(),
        WeightSumPolicy::DEFAULT,
    )
    .unwrap();
    let mesh = skinning::Mesh::new(&rest, buffer).unwrap();
    let mut out = mesh.output();
    mesh.skin(&s.dq, &mut out, SkinOptions::default()).unwrap();
    assert!(out.positions().x() == want.x());
}

#[test]
fn a_short_dq_palette_is_an_error() {
    let s = scene(10, 2, 16, 1);
    let (mut p, mut q) = (Vec3Buffer::zeroed(s.n), Vec3Buffer::zeroed(s.n));
    let input = SkinInput::new(s.pos.planes()).with_normals(s.nrm.planes());
    let mut output = SkinOutput::new(p.planes_mut()).with_normals(q.planes_mut());
    let e = skin(&s.dq[..3], &s.influences(), &input, &mut output, SkinOptions::default());
    assert!(matches!(e, Err(Error::PaletteTooShort { palette_len: 3, .. })), "{e:?}");
    assert!(p.x().iter().all(|&v| v == 0.0));
}
