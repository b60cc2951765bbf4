//! Wall-time benchmarks of the skinning kernel: every backend this machine can run,
//! side by side with the naive per-vertex glam loop a Rust user would write.
//!
//! `cargo bench --bench kernel` runs them; `-- --quick` gives a smoke run.
//! Inputs are fixed-seed: 64 joints with random rigid motions, normalised random
//! weights. Every benchmark first checks its output against the scalar backend.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::{Affine3A, Mat4, Quat, Vec3};
use skinning::*;
use std::hint::black_box;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn f(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
}

struct Data {
    n: usize,
    slots: usize,
    pos: Vec3Buffer,
    nrm: Vec3Buffer,
    joints: Vec<u16>,
    weights: Vec<f32>,
    palette: Vec<JointMatrix>,
    aos_pos: Vec<Vec3>,
    aos_nrm: Vec<Vec3>,
}

fn data(n: usize, slots: usize, bones: usize) -> Data {
    let mut r = Rng(0x9e37_79b9_7f4a_7c15);
    let mut v = || Vec3::new(r.f() * 2.0 - 1.0, r.f() * 2.0 - 1.0, r.f() * 2.0 - 1.0);
    let aos_pos: Vec<Vec3> = (0..n).map(|_| v()).collect();
    let aos_nrm: Vec<Vec3> = (0..n).map(|_| v().normalize_or(Vec3::Y)).collect();
    let palette = (0..bones)
        .map(|_| {
            let q = Quat::from_scaled_axis(v() * 3.0);
            JointMatrix::from(Affine3A::from_rotation_translation(q, v() * 10.0))
        })
        .collect();
    let mut r = Rng(12345);
    let mut joints = vec![0u16; n * slots];
    let mut weights = vec![0f32; n * slots];
    for i in 0..n {
        let ws: Vec<f32> = (0..slots).map(|_| r.f() + 0.05).collect();
        let s: f32 = ws.iter().sum();
        for k in 0..slots {
            joints[k * n + i] = (r.next() % bones as u64) as u16;
            weights[k * n + i] = ws[k] / s;
        }
    }
    Data {
        n,
        slots,
        pos: Vec3Buffer::from_vec3(&aos_pos),
        nrm: Vec3Buffer::from_vec3(&aos_nrm),
        joints,
        weights,
        palette,
        aos_pos,
        aos_nrm,
    }
}

fn naive_glam(d: &Data, mats: &[Mat4], jw: &[(u16, f32)], out_p: &mut [Vec3], out_n: &mut [Vec3]) {
    for v in 0..d.n {
        let mut m = Mat4::ZERO;
        for &(j, w) in &jw[v * d.slots..(v + 1) * d.slots] {
            m += mats[j as usize] * w;
        }
        out_p[v] = m.transform_point3(d.aos_pos[v]);
        out_n[v] = m.transform_vector3(d.aos_nrm[v]);
    }
}

fn kernel(c: &mut Criterion) {
    for (n, slots) in [(10_000usize, 4usize), (10_000, 1), (10_000, 8)] {
        let d = data(n, slots, 64);
        let jp: Vec<&[u16]> = d.joints.chunks(n).collect();
        let wp: Vec<&[f32]> = d.weights.chunks(n).collect();
        let infl = Influences::new(&jp, &wp, 64, WeightSumPolicy::DEFAULT).unwrap();
        let input = SkinInput::new(d.pos.planes().unwrap()).with_normals(d.nrm.planes().unwrap());
        let mut g = c.benchmark_group(format!("skin_p+n_k{slots}"));
        g.throughput(Throughput::Elements(n as u64));
        let mut reference = (Vec3Buffer::zeroed(n), Vec3Buffer::zeroed(n));
        {
            let mut o = SkinOutput::new(reference.0.planes_mut().unwrap())
                .with_normals(reference.1.planes_mut().unwrap());
            Backend::Scalar
                .skin(&d.palette, &infl, &input, &mut o, SkinOptions::default())
                .unwrap();
        }
        for b in Backend::available() {
            let (mut p, mut nn) = (Vec3Buffer::zeroed(n), Vec3Buffer::zeroed(n));
            {
                let mut o =
                    SkinOutput::new(p.planes_mut().unwrap()).with_normals(nn.planes_mut().unwrap());
                b.skin(&d.palette, &infl, &input, &mut o, SkinOptions::default()).unwrap();
            }
            assert_eq!((&p, &nn), (&reference.0, &reference.1), "{b} disagrees with scalar");
            g.bench_function(BenchmarkId::new(b.name(), n), |bench| {
                let mut o =
                    SkinOutput::new(p.planes_mut().unwrap()).with_normals(nn.planes_mut().unwrap());
                bench.iter(|| {
                    b.skin(black_box(&d.palette), &infl, &input, &mut o, SkinOptions::default())
                        .unwrap()
                })
            });
        }
        let mats: Vec<Mat4> = d.palette.iter().map(|&k| Mat4::from(k)).collect();
        let jw: Vec<(u16, f32)> = (0..n)
            .flat_map(|v| (0..slots).map(move |k| (v, k)))
            .map(|(v, k)| (d.joints[k * n + v], d.weights[k * n + v]))
            .collect();
        let (mut op, mut on) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
        naive_glam(&d, &mats, &jw, &mut op, &mut on);
        for (v, p) in op.iter().enumerate() {
            let want = Vec3::new(reference.0.x[v], reference.0.y[v], reference.0.z[v]);
            assert!((*p - want).length() < 1e-3, "naive_glam disagrees at vertex {v}");
        }
        g.bench_function(BenchmarkId::new("naive_glam", n), |bench| {
            bench.iter(|| naive_glam(black_box(&d), &mats, &jw, &mut op, &mut on))
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = kernel
}
criterion_main!(benches);
