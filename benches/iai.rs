//! Instruction counts (iai-callgrind): one skinning call of 10,000 vertices per
//! benchmark, for the backends valgrind can run (it hides AVX-512 from CPUID, so the
//! AVX-512 path is measured by wall time only). Deterministic on a noisy machine, so
//! these are the numbers to watch for regressions; instructions per vertex are the
//! reported `Instructions` divided by 10,000.
//!
//! ```text
//! cargo install iai-callgrind-runner --version 0.16.1 --locked   # once
//! cargo bench --bench iai
//! ```

// iai-callgrind's macros generate public items without docs.
#![allow(missing_docs)]

use std::hint::black_box;

use iai_callgrind::{library_benchmark, library_benchmark_group, main};
use skinning::Backend;

mod common;
use common::{Outputs, Scene, Streams};

/// Vertices per call.
const N: usize = 10_000;

/// A prepared call: inputs, outputs and which streams are on (built outside the count).
struct Case {
    scene: Scene<u16, f32>,
    out: Outputs,
    streams: Streams,
}

fn case(slots: usize, streams: Streams) -> Case {
    Case { scene: common::scene(N, slots, 64), out: Outputs::new(N), streams }
}

fn run(b: Backend, mut c: Case) -> Case {
    c.scene.skin(b, c.streams, black_box(&mut c.out));
    c
}

#[library_benchmark]
#[bench::k1_p(args = (1, Streams::P), setup = case)]
#[bench::k1_pn(args = (1, Streams::Pn), setup = case)]
#[bench::k4_p(args = (4, Streams::P), setup = case)]
#[bench::k4_pn(args = (4, Streams::Pn), setup = case)]
#[bench::k8_p(args = (8, Streams::P), setup = case)]
#[bench::k8_pn(args = (8, Streams::Pn), setup = case)]
fn scalar(c: Case) -> Case {
    run(Backend::Scalar, c)
}

#[library_benchmark]
#[bench::k1_p(args = (1, Streams::P), setup = case)]
#[bench::k1_pn(args = (1, Streams::Pn), setup = case)]
#[bench::k4_p(args = (4, Streams::P), setup = case)]
#[bench::k4_pn(args = (4, Streams::Pn), setup = case)]
#[bench::k8_p(args = (8, Streams::P), setup = case)]
#[bench::k8_pn(args = (8, Streams::Pn), setup = case)]
fn sse2(c: Case) -> Case {
    run(Backend::Sse2, c)
}

#[library_benchmark]
#[bench::k1_p(args = (1, Streams::P), setup = case)]
#[bench::k1_pn(args = (1, Streams::Pn), setup = case)]
#[bench::k4_p(args = (4, Streams::P), setup = case)]
#[bench::k4_pn(args = (4, Streams::Pn), setup = case)]
#[bench::k8_p(args = (8, Streams::P), setup = case)]
#[bench::k8_pn(args = (8, Streams::Pn), setup = case)]
fn avx2(c: Case) -> Case {
    run(Backend::Avx2, c)
}

library_benchmark_group!(name = skin; benchmarks = scalar, sse2, avx2);
main!(library_benchmark_groups = skin);
