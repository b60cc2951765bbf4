//! Wall-time benchmarks (criterion): the skinning matrix and the palette.
//!
//! - `skin/{p,pn,pnt}/k{1,2,4,8}`: every backend this machine runs, `naive_glam` (the
//!   per-vertex glam loop) and `bandwidth` (the same bytes copied, no arithmetic), at
//!   1k, 10k, 100k and 1M vertices; u16 joints, f32 weights. Built through
//!   `benches/ozz-rs.sh` (nightly, `--cfg skinning_ozz_rs`), also `ozz_rs`
//!   (ozz-animation-rs's `SkinningJob`) in the P and P+N groups.
//! - `skin_q/pn/k{1,2,4,8}`: the quantised case, u8 joints and normalised u16 weights.
//! - `dqs/{p,pn}/k{1,4,8}`: dual quaternion skinning on every backend, beside the
//!   detected backend's LBS and `naive_glam DQS` (the per-vertex glam `Quat` loop), at
//!   10k and 1M vertices.
//! - `palette/{64,256}`: C_i = C_parent·L_i and K_i = C_i·B_i⁻¹, the crate's
//!   `Skeleton::compute_palette` against a naive glam `Mat4` loop, and
//!   `dual_quats_from_matrices` (the per-frame conversion DQS adds).
//!
//! Throughput is in vertices (joints for the palette), so criterion prints elements/s.
//! Every benchmark checks its output against the scalar backend before it is timed.
//!
//! ```text
//! cargo bench --bench kernel                              # everything, a few minutes
//! cargo bench --bench kernel -- --quick 'skin/pn/k4/.*/10000$'   # smoke subset (CI)
//! benches/ozz-rs.sh bench --bench kernel -- 'skin/pn?/.*/ozz_rs'  # ozz_rs (nightly)
//! ```

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::{Affine3A, Mat4, Quat};
use skinning::skeleton::Skeleton;
use skinning::{Backend, DualQuat, JointIndex, JointMatrix, Weight};

mod common;
use common::{Engine, Outputs, Rng, Scene, Streams};

const SIZES: [usize; 4] = [1_000, 10_000, 100_000, 1_000_000];
const SLOTS: [usize; 4] = [1, 2, 4, 8];
const BONES: usize = 64;

fn group<J: JointIndex, W: Weight>(
    c: &mut Criterion,
    name: &str,
    streams: Streams,
    engines: &[Engine],
    scene: impl Fn(usize) -> Scene<J, W>,
) {
    group_at(c, name, streams, engines, &SIZES, scene);
}

fn group_at<J: JointIndex, W: Weight>(
    c: &mut Criterion,
    name: &str,
    streams: Streams,
    engines: &[Engine],
    sizes: &[usize],
    scene: impl Fn(usize) -> Scene<J, W>,
) {
    let mut g = c.benchmark_group(name);
    for &n in sizes {
        let s = scene(n);
        let mut out = Outputs::new(n);
        g.throughput(Throughput::Elements(n as u64));
        for &e in engines {
            let mut checked = false;
            g.bench_function(BenchmarkId::new(e.name(), n), |b| {
                if !checked {
                    s.check(e, streams);
                    checked = true;
                }
                b.iter(|| s.run(e, streams, black_box(&mut out)))
            });
        }
    }
    g.finish();
}

fn skin(c: &mut Criterion) {
    let engines = Engine::all();
    for streams in Streams::ALL {
        let engines: Vec<Engine> =
            engines.iter().copied().filter(|e| e.supports(streams)).collect();
        for k in SLOTS {
            let name = format!("skin/{}/k{k}", streams.name());
            group(c, &name, streams, &engines, |n| common::scene(n, k, BONES));
        }
    }
    // The quantised case has no glam or ozz twin (their users convert to f32 first).
    let engines: Vec<Engine> = engines.into_iter().filter(|&e| e.takes_quantised()).collect();
    for k in SLOTS {
        let name = format!("skin_q/pn/k{k}");
        group(c, &name, Streams::Pn, &engines, |n| common::scene_quantised(n, k, BONES));
    }
}

fn dqs(c: &mut Criterion) {
    let mut engines: Vec<Engine> = Backend::available().map(Engine::Dqs).collect();
    engines.extend([Engine::Crate(Backend::detect()), Engine::NaiveGlamDqs]);
    for streams in [Streams::P, Streams::Pn] {
        for k in [1, 4, 8] {
            let name = format!("dqs/{}/k{k}", streams.name());
            let scene = |n| common::scene(n, k, BONES);
            group_at(c, &name, streams, &engines, &[10_000, 1_000_000], scene);
        }
    }
}

/// A random hierarchy (every parent precedes its child), locals and inverse binds.
fn hierarchy(joints: usize) -> (Vec<Option<u16>>, Vec<Affine3A>, Vec<Affine3A>) {
    let mut r = Rng(7);
    let parents = (0..joints)
        .map(|i| if i == 0 { None } else { Some((r.next() % i as u64) as u16) })
        .collect();
    let affine =
        |r: &mut Rng| Affine3A::from_rotation_translation(Quat::from_scaled_axis(r.v()), r.v());
    let locals = (0..joints).map(|_| affine(&mut r)).collect();
    let inverse_binds = (0..joints).map(|_| affine(&mut r)).collect();
    (parents, locals, inverse_binds)
}

/// The naive palette: `Mat4` world transforms, then world · inverse bind.
fn naive_palette(
    parents: &[Option<u16>],
    locals: &[Mat4],
    inverse_binds: &[Mat4],
    world: &mut [Mat4],
    palette: &mut [Mat4],
) {
    for i in 0..parents.len() {
        world[i] = match parents[i] {
            None => locals[i],
            Some(p) => world[usize::from(p)] * locals[i],
        };
        palette[i] = world[i] * inverse_binds[i];
    }
}

fn palette(c: &mut Criterion) {
    let mut g = c.benchmark_group("palette");
    for joints in [64usize, 256] {
        let (parents, locals, inverse_binds) = hierarchy(joints);
        let skeleton = Skeleton::new(&parents, &inverse_binds).expect("valid hierarchy");
        let mut world = vec![Affine3A::IDENTITY; joints];
        let mut pal = vec![JointMatrix::IDENTITY; joints];
        let locals4: Vec<Mat4> = locals.iter().map(|&a| Mat4::from(a)).collect();
        let binds4: Vec<Mat4> = inverse_binds.iter().map(|&a| Mat4::from(a)).collect();
        let (mut world4, mut pal4) = (vec![Mat4::IDENTITY; joints], vec![Mat4::IDENTITY; joints]);
        skeleton.compute_palette(&locals, Affine3A::IDENTITY, &mut world, &mut pal).unwrap();
        naive_palette(&parents, &locals4, &binds4, &mut world4, &mut pal4);
        for (i, (a, b)) in pal.iter().zip(&pal4).enumerate() {
            assert!(Mat4::from(*a).abs_diff_eq(*b, 1e-3), "palette entry {i} differs");
        }
        g.throughput(Throughput::Elements(joints as u64));
        g.bench_function(BenchmarkId::new("skinning", joints), |b| {
            b.iter(|| {
                skeleton
                    .compute_palette(black_box(&locals), Affine3A::IDENTITY, &mut world, &mut pal)
                    .unwrap()
            })
        });
        g.bench_function(BenchmarkId::new("naive_glam", joints), |b| {
            b.iter(|| naive_palette(&parents, black_box(&locals4), &binds4, &mut world4, &mut pal4))
        });
        let mut dq = vec![DualQuat::IDENTITY; joints];
        g.bench_function(BenchmarkId::new("dual_quats_from_matrices", joints), |b| {
            b.iter(|| skinning::dual_quats_from_matrices(black_box(&pal), &mut dq).unwrap())
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(200))
        .measurement_time(Duration::from_millis(500))
        .without_plots();
    targets = skin, dqs, palette
}
criterion_main!(benches);
