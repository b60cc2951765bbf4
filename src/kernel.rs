//! Linear blend skinning, written once over [`Simd`] lanes.
//!
//! # Algorithm
//! ```text
//! for each block of L vertices (L = S::LANES):
//!     for each vertex i of the block:            // per vertex, matrix in registers
//!         M_i = w_0 · K[j_0]  +  w_1 · K[j_1]  + … + w_{K-1} · K[j_{K-1}]
//!     C = transpose(M_0 … M_{L-1})                // 12 lane vectors, one per element
//!     x' = ((C0·x + C1·y) + C2·z) + C3            // and y', z' from C4..C7, C8..C11
//!     n' = (C0·nx + C1·ny) + C2·nz                // normals, tangents: 3×3 part only
//!     optionally n' = n' / sqrt(n'·n')
//! ```
//! Blending the matrices first and transforming once costs `12·K` multiply-adds per
//! vertex plus one transform per stream, against `12·K` per stream when each influence
//! transforms the vertex: the gap grows with every stream switched on.
//!
//! Blending happens with the matrices in registers (one 3×4 load and one broadcast
//! weight per influence) and only the blended matrices are transposed, once per block.
//! A backend may interleave the vertices' blends slot by slot instead of vertex by
//! vertex ([`Simd::blend`]): each vertex's sum keeps its slot order, so its bits.
//! Gathering each of the 12 elements for L vertices instead costs 12 gathers per
//! influence; see ARCHITECTURE.md for the measured alternatives.
//!
//! # The contract
//! The arithmetic this module implements, and every backend therefore follows, is stated
//! once, in [`crate::contract`].
//!
//! Outputs: planes, or with records output ([`crate::job::Records`]: vertex buffers,
//! glam values) the same results stored by each block as whole vertex records from its
//! registers ([`Simd::put_records`], `emit`): the records instance of each kernel
//! (`R`), so the planar instances keep their code. The box of a records job is tracked
//! per lane from the positions in registers, block by block, instead of by a pass over
//! output planes: the same vertices in the same lane order, so the same box.
//!
//! Tails: the last `n mod LANES` vertices run through the one-lane (scalar) instance of
//! this same kernel for the same slot count and streams. That is the contract's
//! arithmetic in the contract's order, so the tail's bits are the block's bits (the
//! property suites run every vertex count 0–49 on every backend). A SIMD instance then
//! holds one copy of the block body instead of two (a padded stack block was the other
//! copy), which cut the library's release build by 31 % (ARCHITECTURE.md, measured
//! alternatives).
//!
//! This module is safe code: it never uses `unsafe`. Palette entries are read through
//! [`Gather`]: the portable default indexes the palette with a bounds check per
//! influence; backends that load unchecked (`Simd::UNCHECKED_GATHER`) range-check each
//! slot's block once instead, or the whole block once (`Simd::ONE_RANGE_CHECK`; joint
//! ranges were validated up front, so no check ever fails).

use crate::bounds::Aabb;
use crate::compact::GROUP;
use crate::job::{Columns, Job, Records, Segment};
use crate::lanes::{Gather, MAX_LANES, Simd};
use crate::palette::{DualQuat, JointMatrix, PaletteRef};
use crate::streams::{JointIndex, MAX_INFLUENCES, Weight};

/// The most slots a compacted job may have to run in one kernel call that switches slot
/// count per group ([`run_compact`]): glTF's four. Such an instance holds one block loop
/// per count, so allowing eight would double every backend's code for the rare meshes
/// with `JOINTS_1`; those run stretch by stretch instead ([`crate::backend::select`]).
pub(crate) const COMPACT_SLOTS: usize = 4;

/// The slot count of the group of [`GROUP`] vertices starting at `at` (of `n`): the
/// largest of its vertices' counts, clamped to `1..=slots` (validated counts already
/// are; the clamp keeps the dispatch total).
#[inline(always)]
pub(crate) fn group_count(counts: &[u8], at: usize, n: usize, slots: usize) -> usize {
    // A whole group as a fixed-size array: its maximum compiles to a vector reduction.
    let max = match counts.get(at..).and_then(|c| c.first_chunk::<GROUP>()) {
        Some(g) if at + GROUP <= n => g.iter().fold(1, |m, &c| m.max(c)),
        _ => counts.get(at..n).unwrap_or_default().iter().fold(1, |m, &c| m.max(c)),
    };
    usize::from(max).min(slots)
}

/// One block's planes: inputs to read and outputs to write, `S::LANES` long from `at`.
struct Io<'s, 'a> {
    pos: [&'s [f32]; 3],
    nrm: [&'s [f32]; 3],
    tan: [&'s [f32]; 4],
    out_pos: [&'s mut [f32]; 3],
    out_nrm: [&'s mut [f32]; 3],
    out_tan: [&'s mut [f32]; 4],
    /// With records output: the job's records and the block's first vertex.
    rec: Option<(&'s mut Rec<'a>, usize)>,
}

/// A job's records as the block loop writes them ([`crate::job::Records`]), and with the
/// box on, its per-lane accumulators: the minima of x, y, z, then the maxima, updated
/// block by block from the positions in registers (the planar path scans its output
/// planes instead; the lanes see the same vertices in the same order, so the same box).
struct Rec<'s> {
    out: Records<'s>,
    acc: Option<[[f32; MAX_LANES]; 6]>,
}

/// Every plane of a job re-sliced to exactly its length `n` (validated lengths, so this
/// never fails); slot planes past the job's slot count and absent streams are empty.
struct Planes<'s, J, W> {
    joints: [&'s [J]; MAX_INFLUENCES],
    weights: [&'s [W]; MAX_INFLUENCES],
    pos: [&'s [f32]; 3],
    nrm: [&'s [f32]; 3],
    tan: [&'s [f32]; 4],
    out_pos: [&'s mut [f32]; 3],
    out_nrm: [&'s mut [f32]; 3],
    out_tan: [&'s mut [f32]; 4],
    rec: Option<Rec<'s>>,
}

impl<'s, J, W> Planes<'s, J, W> {
    /// With records output (`R`) the output planes stay empty and the records are cut to
    /// `n` vertices instead.
    #[inline(always)]
    fn new<const R: bool>(job: &'s mut Job<'_, J, W>, opt: Opt) -> Self {
        let n = job.len;
        let slots = job.slots;
        let mut joints: [&[J]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
        let mut weights: [&[W]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
        for k in 0..slots.min(MAX_INFLUENCES) {
            joints[k] = &job.joints[k][..n];
            weights[k] = &job.weights[k][..n];
        }
        let (out_pos, out_nrm, out_tan, rec) = if R {
            let rec = job.records.as_mut().map(|r| Rec {
                out: r.range(0, n),
                acc: opt.bounds.then(|| {
                    let (lo, hi) = ([f32::INFINITY; MAX_LANES], [f32::NEG_INFINITY; MAX_LANES]);
                    [lo, lo, lo, hi, hi, hi]
                }),
            });
            (
                [&mut [][..], &mut [], &mut []],
                [&mut [][..], &mut [], &mut []],
                [&mut [][..], &mut [], &mut [], &mut []],
                rec,
            )
        } else {
            let [opx, opy, opz] = job.out_pos.each_mut().map(|p| &mut p[..n]);
            let out_nrm: [&mut [f32]; 3] = match &mut job.out_nrm {
                Some([a, b, c]) => [&mut a[..n], &mut b[..n], &mut c[..n]],
                None => [&mut [], &mut [], &mut []],
            };
            let out_tan: [&mut [f32]; 4] = match &mut job.out_tan {
                Some([a, b, c, d]) => [&mut a[..n], &mut b[..n], &mut c[..n], &mut d[..n]],
                None => [&mut [], &mut [], &mut [], &mut []],
            };
            ([opx, opy, opz], out_nrm, out_tan, None)
        };
        Planes {
            joints,
            weights,
            pos: job.pos.map(|p| &p[..n]),
            nrm: job.nrm.map_or([&[][..]; 3], |p| p.map(|p| &p[..n])),
            tan: job.tan.map_or([&[][..]; 4], |p| p.map(|p| &p[..n])),
            out_pos,
            out_nrm,
            out_tan,
            rec,
        }
    }

    /// The box of the records' lanes, when the box is on (records output only).
    #[inline(always)]
    fn records_box(&self, lanes: usize) -> Option<Aabb> {
        let acc = self.rec.as_ref()?.acc.as_ref()?;
        Some(reduce_lanes(acc, lanes))
    }
}

/// The whole kernel: full blocks in place, then the partial block through `tail`.
#[inline(always)]
pub(crate) fn run<
    S: Simd,
    J: JointIndex,
    W: Weight,
    const K: usize,
    const N: bool,
    const T: bool,
    const R: bool,
>(
    s: S,
    job: &mut Job<'_, J, W>,
    tail: impl FnOnce(&mut Job<'_, J, W>),
) {
    let n = job.len;
    let full = n - n % S::LANES;
    // An LBS palette, matched once: `select` never sends a DQS job here. (Taken as
    // `matrices()`, the empty slice of the other variant was a select that LLVM sank
    // into the block loop on wasm32, where V8 ran it at every vertex.)
    let PaletteRef::Matrices(palette) = job.palette else { return };
    let opt = Opt::of(job);
    let mut boxed = Boxed::new(s, opt, R);
    let mut p = Planes::new::<R>(job, opt);
    scanned(
        s,
        &mut boxed,
        &mut p,
        0,
        full,
        #[inline(always)]
        |p, at, stop| lbs_blocks::<S, J, W, K, N, T, R>(s, palette, p, at, stop, opt),
    );
    let rb = p.records_box(S::LANES);
    job.merge_bounds(rb);
    finish(s, job, &boxed, full, None, tail);
}

/// The runs of full blocks `at..end`, each followed by the box pass over it
/// ([`Boxed::stop`] cuts the runs; one run when the box is off).
#[inline(always)]
fn scanned<S: Simd, J, W>(
    s: S,
    boxed: &mut Boxed<S>,
    p: &mut Planes<'_, J, W>,
    mut at: usize,
    end: usize,
    mut blocks: impl FnMut(&mut Planes<'_, J, W>, usize, usize),
) {
    while at < end {
        let stop = boxed.stop(at, end);
        blocks(p, at, stop);
        boxed.scan(s, p, at, stop);
        at = stop;
    }
}

/// After the full blocks: the box of the lanes into the job's, then the last partial
/// block (from `full`) through `tail`, as a plain job with `slots` slots when given
/// (a compacted job's last group count). `tail` is the one-lane backend for every SIMD
/// backend (it computes the same bits, by the contract), nothing for the one-lane
/// backend itself (it has no partial block).
#[inline(always)]
fn finish<S: Simd, J: JointIndex, W: Weight>(
    s: S,
    job: &mut Job<'_, J, W>,
    boxed: &Boxed<S>,
    full: usize,
    slots: Option<usize>,
    tail: impl FnOnce(&mut Job<'_, J, W>),
) {
    job.merge_bounds(boxed.reduce(s));
    if full < job.len {
        let mut rest = job.suffix(full);
        if let Some(k) = slots {
            rest.slots = k;
        }
        tail(&mut rest);
        let b = rest.bounds;
        job.merge_bounds(b);
    }
}

/// A compacted job of at most [`COMPACT_SLOTS`] slots in one pass: each group of
/// [`GROUP`] vertices runs its full blocks with the group's largest count (one branch
/// and one block-loop set-up per stretch of consecutive groups with one count), and the
/// partial last block goes to `tail` as a plain job with its group's count. The same
/// groups as [`select`]'s stretches, so the same slots per vertex and the same bits.
#[inline(always)]
pub(crate) fn run_compact<
    S: Simd,
    J: JointIndex,
    W: Weight,
    const N: bool,
    const T: bool,
    const R: bool,
>(
    s: S,
    job: &mut Job<'_, J, W>,
    tail: impl FnOnce(&mut Job<'_, J, W>),
) {
    let n = job.len;
    let full = n - n % S::LANES;
    // Matched once, as in `run`.
    let PaletteRef::Matrices(palette) = job.palette else { return };
    let (opt, slots) = (Opt::of(job), job.slots);
    let counts = job.counts.take();
    let count = Count { counts, n, slots };
    let mut boxed = Boxed::new(s, opt, R);
    {
        let p = &mut Planes::new::<R>(job, opt);
        let (mut at, mut c) = (0, count.at(0));
        while at < full {
            // A plain job is one run; a compacted one a run per stretch of consecutive
            // groups with one count (one set-up of the block loop per stretch).
            let mut end = at;
            let next = loop {
                end = if counts.is_some() { (end + GROUP).min(full) } else { full };
                let next = if end < full { count.at(end) } else { c };
                if end == full || next != c {
                    break next;
                }
            };
            scanned(
                s,
                &mut boxed,
                p,
                at,
                end,
                #[inline(always)]
                |p, at, stop| match c {
                    1 => lbs_blocks::<S, J, W, 1, N, T, R>(s, palette, p, at, stop, opt),
                    2 => lbs_blocks::<S, J, W, 2, N, T, R>(s, palette, p, at, stop, opt),
                    3 => lbs_blocks::<S, J, W, 3, N, T, R>(s, palette, p, at, stop, opt),
                    _ => {
                        lbs_blocks::<S, J, W, COMPACT_SLOTS, N, T, R>(s, palette, p, at, stop, opt)
                    }
                },
            );
            (at, c) = (end, next);
        }
        let rb = p.records_box(S::LANES);
        job.merge_bounds(rb);
    }
    finish(s, job, &boxed, full, (full < n).then(|| count.at(full)), tail);
}

/// A DQS job, plain or compacted, in one pass: the slot count is a run-time value per
/// block (the job's, or the block's group's largest count), not a type parameter. A
/// DQS slot is a transpose and a dozen lane operations, so a loop over slots costs
/// little, and one instance per stream set serves every slot count: a sixth of LBS's
/// instances (ARCHITECTURE.md). The partial last block goes to `tail` as a plain job
/// with its group's count, as in [`run_compact`].
#[inline(always)]
pub(crate) fn run_dq<
    S: Simd,
    J: JointIndex,
    W: Weight,
    const N: bool,
    const T: bool,
    const R: bool,
>(
    s: S,
    job: &mut Job<'_, J, W>,
    tail: impl FnOnce(&mut Job<'_, J, W>),
) {
    let n = job.len;
    let full = n - n % S::LANES;
    // Matched once, as in `run` (`select` sends only DQS jobs here).
    let PaletteRef::DualQuats(palette) = job.palette else { return };
    let (opt, slots) = (Opt::of(job), job.slots);
    let counts = job.counts.take();
    let count = Count { counts, n, slots };
    let mut boxed = Boxed::new(s, opt, R);
    let mut p = Planes::new::<R>(job, opt);
    scanned(
        s,
        &mut boxed,
        &mut p,
        0,
        full,
        #[inline(always)]
        |p, at, stop| dq_blocks::<S, J, W, N, T, R>(s, palette, p, at, stop, opt, count),
    );
    let rb = p.records_box(S::LANES);
    job.merge_bounds(rb);
    finish(s, job, &boxed, full, (full < n).then(|| count.at(full)), tail);
}

/// The slot count to blend at a vertex: the job's, or for compacted influences the
/// largest count of the vertex's [`GROUP`] (clamped to the job's slots).
#[derive(Clone, Copy)]
struct Count<'c> {
    counts: Option<&'c [u8]>,
    n: usize,
    slots: usize,
}

impl Count<'_> {
    #[inline(always)]
    fn at(self, v: usize) -> usize {
        match self.counts {
            Some(c) => group_count(c, v - v % GROUP, self.n, self.slots),
            None => self.slots,
        }
    }
}

/// The full blocks `at..end` (`end − at` a multiple of `S::LANES`) with `K` slots.
#[inline(always)]
fn lbs_blocks<
    S: Simd,
    J: JointIndex,
    W: Weight,
    const K: usize,
    const N: bool,
    const T: bool,
    const R: bool,
>(
    s: S,
    palette: &[JointMatrix],
    p: &mut Planes<'_, J, W>,
    at: usize,
    end: usize,
    opt: Opt,
) {
    // Each plane re-sliced to `end`: the loop condition then proves every block's range
    // in bounds, and the per-block checks go.
    let (pj, pw) = (p.joints, p.weights);
    let joints: [&[J]; K] = core::array::from_fn(|k| &pj[k][..end]);
    let weights: [&[W]; K] = core::array::from_fn(|k| &pw[k][..end]);
    #[cfg(target_arch = "wasm32")]
    if K > 1 {
        return wasm_slot_loop::<S, J, W, K, N, T, R>(
            s, palette, p, &joints, &weights, at, end, opt,
        );
    }
    // Every closure the block loop runs is `#[inline(always)]`: a closure is a function
    // of its own, compiled without the entry point's target features unless inlined
    // into it, and then every lane operation in it would be an out-of-line call.
    blocks::<S, J, W, N, T, R>(
        p,
        at,
        end,
        #[inline(always)]
        |r, io| {
            let j: [&[J]; K] = core::array::from_fn(|k| &joints[k][r.clone()]);
            let w: [&[W]; K] = core::array::from_fn(|k| &weights[k][r.clone()]);
            if let Some(c) = lbs_blend::<S, J, W, K>(s, palette, &j, &w) {
                transform::<S, N, T, R>(s, &c, io, opt);
            }
        },
    );
}

/// wasm32's blocks with `K > 1` (scalar and simd128): each vertex's slots after the
/// first in a loop whose trip count and plane pointers the optimiser cannot see (the
/// joint and weight plane arrays behind `black_box`, read from the stack per slot), so
/// one slot's palette entry is live at a time and no plane pointer is an induction
/// variable. Unrolled, LLVM loads all `K` palette entries of a vertex before the first
/// multiply and keeps `2·K` plane pointers as induction variables, and V8 spills both
/// (a `black_box(K)` trip count alone was still unrolled, with early exits); the range
/// check of [`Gather`] is an indexed load here, which V8 does better than a block-wide
/// maximum (ARCHITECTURE.md, measured alternatives). Two slots are written out (a loop
/// of one trip measured no faster). The same slots in the same order, the same
/// operations per vertex: the contract's bits.
#[cfg(target_arch = "wasm32")]
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn wasm_slot_loop<
    S: Simd,
    J: JointIndex,
    W: Weight,
    const K: usize,
    const N: bool,
    const T: bool,
    const R: bool,
>(
    s: S,
    palette: &[JointMatrix],
    p: &mut Planes<'_, J, W>,
    joints: &[&[J]],
    weights: &[&[W]],
    at: usize,
    end: usize,
    opt: Opt,
) {
    if S::LANES == 4 {
        // simd128: each slot's joints and weights of the block sliced once per block
        // into arrays of four (one range check per slot and block), those references
        // behind `black_box` so the slot loop stays a loop, and the vertex loop indexing
        // them with constant lanes: a joint load and a weight broadcast per slot and
        // vertex, no plane length to load and compare (the per-vertex form below spent
        // about 17 integer instructions per slot and vertex in V8's code, this one 9).
        #[inline(always)]
        fn slot4<S: Simd, J: JointIndex, W: Weight>(
            s: S,
            palette: &[JointMatrix],
            j: J,
            w: W,
        ) -> S::M {
            s.mat_scale(s.mat_load(&palette[j.index()]), w.to_f32())
        }
        type Slot<'b, J, W> = (&'b [J; 4], &'b [W; 4]);
        blocks::<S, J, W, N, T, R>(
            p,
            at,
            end,
            #[inline(always)]
            |r, io| {
                // Slot `k`'s block as arrays of four (`None` never happens: every plane
                // holds `end` values and the block lies below `end`).
                let of = |k: usize| -> Option<Slot<'_, J, W>> {
                    let j = joints.get(k)?.get(r.clone())?.try_into().ok()?;
                    let w = weights.get(k)?.get(r.clone())?.try_into().ok()?;
                    Some((j, w))
                };
                let Some(first) = of(0) else { return };
                let mut sl = [first; K];
                for (k, d) in sl.iter_mut().enumerate().skip(1) {
                    let Some(e) = of(k) else { return };
                    *d = e;
                }
                let sl: &[Slot<'_, J, W>] = core::hint::black_box(&sl[..]);
                let c = s.transpose(
                    #[inline(always)]
                    |i| {
                        // `i < 4` for the optimiser: no bounds check on the arrays of four.
                        let i = i & 3;
                        let (j0, w0) = sl[0];
                        let mut acc = slot4(s, palette, j0[i], w0[i]);
                        for &(j, w) in &sl[1..] {
                            acc = s.mat_add(acc, slot4(s, palette, j[i], w[i]));
                        }
                        acc
                    },
                );
                transform::<S, N, T, R>(s, &c, io, opt);
            },
        );
        return;
    }
    let (joints, weights) = core::hint::black_box((joints, weights));
    #[inline(always)]
    fn slot<S: Simd, J: JointIndex, W: Weight>(
        s: S,
        palette: &[JointMatrix],
        j: &[J],
        w: &[W],
        v: usize,
    ) -> S::M {
        // One weight: `to_f32` is the contract's step 1 (`weight_lanes` vectorises it).
        s.mat_scale(s.mat_load(&palette[j[v].index()]), w[v].to_f32())
    }
    blocks::<S, J, W, N, T, R>(
        p,
        at,
        end,
        #[inline(always)]
        |r, io| {
            let c = s.transpose(
                #[inline(always)]
                |i| {
                    let v = r.start + i;
                    let mut acc = slot(s, palette, joints[0], weights[0], v);
                    if K == 2 {
                        acc = s.mat_add(acc, slot(s, palette, joints[1], weights[1], v));
                    } else {
                        for (j, w) in joints[1..].iter().zip(&weights[1..]) {
                            acc = s.mat_add(acc, slot(s, palette, j, w, v));
                        }
                    }
                    acc
                },
            );
            transform::<S, N, T, R>(s, &c, io, opt);
        },
    );
}

/// The full blocks `at..end` of a DQS job, each blending the slot count `slots(at)`
/// (every block lies inside one [`GROUP`], so a compacted job's count is its group's).
#[inline(always)]
fn dq_blocks<S: Simd, J: JointIndex, W: Weight, const N: bool, const T: bool, const R: bool>(
    s: S,
    palette: &[DualQuat],
    p: &mut Planes<'_, J, W>,
    at: usize,
    end: usize,
    opt: Opt,
    count: Count<'_>,
) {
    let (pj, pw) = (p.joints, p.weights);
    let joints: [&[J]; MAX_INFLUENCES] = pj.map(|q| q.get(..end).unwrap_or_default());
    let weights: [&[W]; MAX_INFLUENCES] = pw.map(|q| q.get(..end).unwrap_or_default());
    blocks::<S, J, W, N, T, R>(
        p,
        at,
        end,
        #[inline(always)]
        |r, io| {
            let k = count.at(r.start);
            if let Some(c) = dq_blend::<S, J, W>(s, palette, &joints, &weights, k, r) {
                transform::<S, N, T, R>(s, &c, io, opt);
            }
        },
    );
}

/// A block loop's input planes re-sliced to `end` (the streams the instance reads; the
/// others empty): the loop condition then proves every block's range in bounds. A macro
/// shared by [`blocks`] and [`record_blocks`], not a helper function: as a function it
/// changed the planar instances' code (AVX-512 P+N 0.96–0.97×, ARCHITECTURE.md).
macro_rules! inputs_to {
    ($p:expr, $end:expr) => {
        (
            $p.pos.map(|q| &q[..$end]),
            if N { $p.nrm.map(|q| &q[..$end]) } else { [&[][..]; 3] },
            if T { $p.tan.map(|q| &q[..$end]) } else { [&[][..]; 4] },
        )
    };
}

/// Block `r`'s slices of the planes of [`inputs_to!`] (a macro for the same reason).
macro_rules! block_of {
    ($input:expr, $r:expr) => {{
        let ([px, py, pz], [nx, ny, nz], [tx, ty, tz, tw]) = $input;
        let r = $r;
        (
            [&px[r.clone()], &py[r.clone()], &pz[r.clone()]],
            if N { [&nx[r.clone()], &ny[r.clone()], &nz[r.clone()]] } else { [&[][..]; 3] },
            if T {
                [&tx[r.clone()], &ty[r.clone()], &tz[r.clone()], &tw[r.clone()]]
            } else {
                [&[][..]; 4]
            },
        )
    }};
}

/// Runs `body` on every full block `at..end` (`end − at` a multiple of `S::LANES`) with
/// the block's range and its input and output planes.
#[inline(always)]
fn blocks<S: Simd, J, W, const N: bool, const T: bool, const R: bool>(
    p: &mut Planes<'_, J, W>,
    mut at: usize,
    end: usize,
    mut body: impl FnMut(core::ops::Range<usize>, &mut Io<'_, '_>),
) {
    if R {
        return record_blocks::<S, J, W, N, T>(p, at, end, body);
    }
    // Each plane re-sliced to `end`: the loop condition then proves every block's range
    // in bounds, and the per-block checks go.
    let l = S::LANES;
    let input = inputs_to!(p, end);
    let [opx, opy, opz] = p.out_pos.each_mut().map(|q| &mut q[..end]);
    let [onx, ony, onz]: [&mut [f32]; 3] =
        if N { p.out_nrm.each_mut().map(|q| &mut q[..end]) } else { [&mut [], &mut [], &mut []] };
    let [otx, oty, otz, otw]: [&mut [f32]; 4] = if T {
        p.out_tan.each_mut().map(|q| &mut q[..end])
    } else {
        [&mut [], &mut [], &mut [], &mut []]
    };
    while at + l <= end {
        let r = at..at + l;
        let (pos, nrm, tan) = block_of!(input, r.clone());
        let mut io = Io {
            pos,
            nrm,
            tan,
            out_pos: [&mut opx[r.clone()], &mut opy[r.clone()], &mut opz[r.clone()]],
            out_nrm: if N {
                [&mut onx[r.clone()], &mut ony[r.clone()], &mut onz[r.clone()]]
            } else {
                [&mut [], &mut [], &mut []]
            },
            out_tan: if T {
                [&mut otx[r.clone()], &mut oty[r.clone()], &mut otz[r.clone()], &mut otw[r.clone()]]
            } else {
                [&mut [], &mut [], &mut [], &mut []]
            },
            rec: None,
        };
        body(r, &mut io);
        at += l;
    }
}

/// [`blocks`] for records output: the same inputs, and each block's records instead of
/// output planes.
#[inline(always)]
fn record_blocks<S: Simd, J, W, const N: bool, const T: bool>(
    p: &mut Planes<'_, J, W>,
    mut at: usize,
    end: usize,
    mut body: impl FnMut(core::ops::Range<usize>, &mut Io<'_, '_>),
) {
    let l = S::LANES;
    let input = inputs_to!(p, end);
    let Some(rec) = &mut p.rec else { return };
    while at + l <= end {
        let r = at..at + l;
        let (pos, nrm, tan) = block_of!(input, r.clone());
        let mut io = Io {
            pos,
            nrm,
            tan,
            out_pos: [&mut [], &mut [], &mut []],
            out_nrm: [&mut [], &mut [], &mut []],
            out_tan: [&mut [], &mut [], &mut [], &mut []],
            rec: Some((&mut *rec, at)),
        };
        body(r, &mut io);
        at += l;
    }
}

/// What a block does besides blending: renormalise, track the box (one predicted
/// branch per block each, not type parameters: that would double the instances).
#[derive(Clone, Copy)]
pub(crate) struct Opt {
    renormalize: bool,
    bounds: bool,
}

impl Opt {
    fn of<J, W>(job: &Job<'_, J, W>) -> Opt {
        Opt { renormalize: job.renormalize, bounds: job.bounds.is_some() }
    }
}

/// The box of a kernel run, when asked for. The blocks then run in runs of [`SCAN`]
/// vertices, each followed by a min/max pass over the positions it has just written
/// (still in L1), per lane; the lanes are reduced once per run. Tracking the box inside
/// the block loop kept six accumulators live across it, which spilled them every block
/// even with the box off (ARCHITECTURE.md, measured alternatives).
struct Boxed<S: Simd> {
    on: bool,
    /// Per lane: the minima of x, y, z, then the maxima.
    acc: [S::F; 6],
}

/// Vertices per box pass: 3 KiB of positions, a multiple of every backend's block.
const SCAN: usize = 256;

impl<S: Simd> Boxed<S> {
    #[inline(always)]
    fn new(s: S, opt: Opt, records: bool) -> Self {
        let (lo, hi) =
            (s.load(&[f32::INFINITY; MAX_LANES]), s.load(&[f32::NEG_INFINITY; MAX_LANES]));
        // Records output keeps its box in its own accumulators (`Rec`): nothing to scan.
        Boxed { on: opt.bounds && !records, acc: [lo, lo, lo, hi, hi, hi] }
    }

    /// Where the run of blocks from `at` (towards `end`) stops.
    #[inline(always)]
    fn stop(&self, at: usize, end: usize) -> usize {
        if self.on { at + SCAN.min(end - at) } else { end }
    }

    /// The positions of the full blocks `from..to`, into the lanes' box.
    #[inline(always)]
    fn scan<J, W>(&mut self, s: S, p: &Planes<'_, J, W>, from: usize, to: usize) {
        if !self.on {
            return;
        }
        let l = S::LANES;
        let [x, y, z] = p.out_pos.each_ref().map(|q| q.get(from..to).unwrap_or_default());
        // The accumulators as locals for the pass: kept in `self` they made a chain
        // through memory (a store and a reloaded store per accumulator and block).
        let [mut x0, mut y0, mut z0, mut x1, mut y1, mut z1] = self.acc;
        for ((x, y), z) in x.chunks_exact(l).zip(y.chunks_exact(l)).zip(z.chunks_exact(l)) {
            let (x, y, z) = (s.load(x), s.load(y), s.load(z));
            (x0, y0, z0) = (s.min(x, x0), s.min(y, y0), s.min(z, z0));
            (x1, y1, z1) = (s.max(x, x1), s.max(y, y1), s.max(z, z1));
        }
        self.acc = [x0, y0, z0, x1, y1, z1];
    }

    /// The box of the lanes (lane order, the kernel's `lesser`/`greater` rule).
    #[inline(always)]
    fn reduce(&self, s: S) -> Option<Aabb> {
        if !self.on {
            return None;
        }
        let lanes = self.acc.map(|v| {
            let mut a = [0.0f32; MAX_LANES];
            s.store(v, &mut a);
            a
        });
        Some(reduce_lanes(&lanes, S::LANES))
    }
}

/// The box of the first `l` lanes of per-lane accumulators (minima of x, y, z, then
/// maxima), merged in lane order by the kernel's `lesser`/`greater` rule.
fn reduce_lanes(lanes: &[[f32; MAX_LANES]; 6], l: usize) -> Aabb {
    let mut b = Aabb::EMPTY;
    // Lane `i` of six arrays.
    #[allow(clippy::needless_range_loop)]
    for i in 0..l {
        let (lo, hi) = ([0, 1, 2].map(|r| lanes[r][i]), [3, 4, 5].map(|r| lanes[r][i]));
        b = b.raw_merge(Aabb { min: lo.into(), max: hi.into() });
    }
    b
}

/// Weights of any type as `f32` (step 1 of the contract) into `out` (as long as `w`),
/// for the staged path of `dispatch`: `WeightRepr::dequantize`, which gives the
/// contract's bits without a division, compiled here with the backend's instruction set
/// (`S` only selects the instance: the loop vectorises to the entry point's width).
#[inline(always)]
pub(crate) fn dequantize<S: Simd, W: Weight>(_s: S, w: &[W], out: &mut [f32]) {
    W::dequantize(w, out);
}

/// A block's weights of one slot as `f32` lanes (step 1 of the contract).
#[inline(always)]
fn weight_lanes<S: Simd, W: Weight>(s: S, w: &[W]) -> S::Wts {
    let l = S::LANES;
    let mut d = S::Wts::default();
    if W::QUANTUM_MAX == 0 {
        for (d, w) in d.as_mut().iter_mut().zip(&w[..l]) {
            *d = w.to_f32();
        }
    } else {
        // `q as f32 / MAX` as one vector conversion and one vector division per
        // slot (LLVM left `to_f32` per lane as scalar `cvtsi2ss` + `divss`).
        let mut q = [0i32; MAX_LANES];
        for (q, w) in q.iter_mut().zip(&w[..l]) {
            *q = w.quantum();
        }
        let max = s.load(&[W::QUANTUM_MAX as f32; MAX_LANES]);
        s.store(s.div(s.convert_i32(&q), max), d.as_mut());
    }
    d
}

/// One block of `S::LANES` vertices, LBS: blend each vertex's matrix, transpose.
/// `None` only for an empty palette (validation rules it out).
#[inline(always)]
fn lbs_blend<S: Simd, J: JointIndex, W: Weight, const K: usize>(
    s: S,
    palette: &[JointMatrix],
    joints: &[&[J]; K],
    weights: &[&[W]; K],
) -> Option<[S::F; 12]> {
    // The block's joints, range-checked once per slot (see `Gather`), and its weights
    // as `f32` in a stack array (one vectorisable conversion per slot).
    let g = Gather::<S, J, K>::new(palette, joints)?;
    let mut wb = [S::Wts::default(); K];
    for (d, w) in wb.iter_mut().zip(weights) {
        *d = weight_lanes::<S, W>(s, w);
    }
    // One slot whose weights are all exactly 1 (every normalised one-slot vertex):
    // `1·x == x` for every float, so skipping the scale gives the contract's bits.
    Some(if K == 1 && wb[0].as_ref().iter().all(|&w| w == 1.0) {
        s.transpose(
            #[inline(always)]
            |i| s.gather(&g, 0, i),
        )
    } else {
        s.blend(&g, &wb)
    })
}

/// One block of `S::LANES` vertices, DQS (the DQS contract, steps 2 and 3): each slot's
/// dual quaternions transposed into lanes, blended with antipodality against slot 0,
/// then turned into the rigid matrix of each lane. `None` only for an empty palette.
#[inline(always)]
fn dq_blend<S: Simd, J: JointIndex, W: Weight>(
    s: S,
    palette: &[DualQuat],
    joints: &[&[J]; MAX_INFLUENCES],
    weights: &[&[W]; MAX_INFLUENCES],
    slots: usize,
    r: core::ops::Range<usize>,
) -> Option<[S::F; 12]> {
    let (q0, w0) = dq_slot::<S, J, W>(s, palette, joints[0], weights[0], r.clone())?;
    let mut b = q0;
    for c in &mut b {
        *c = s.mul(w0, *c);
    }
    for k in 1..slots.min(MAX_INFLUENCES) {
        let (q, w) = dq_slot::<S, J, W>(s, palette, joints[k], weights[k], r.clone())?;
        // Antipodality: `d < 0` as `−d > 0` (NaN: not flipped).
        let d = s.add(
            s.add(s.add(s.mul(q0[0], q[0]), s.mul(q0[1], q[1])), s.mul(q0[2], q[2])),
            s.mul(q0[3], q[3]),
        );
        let w = s.select_positive(s.neg(d), s.neg(w), w);
        for (b, q) in b.iter_mut().zip(q) {
            *b = s.add(*b, s.mul(w, q));
        }
    }
    Some(dq_matrix(s, b))
}

/// Slot `k`'s dual quaternions for the block `r`, transposed, and its weights as lanes.
#[inline(always)]
fn dq_slot<S: Simd, J: JointIndex, W: Weight>(
    s: S,
    palette: &[DualQuat],
    joints: &[J],
    weights: &[W],
    r: core::ops::Range<usize>,
) -> Option<([S::F; 8], S::F)> {
    let g = Gather::<S, J, 1, DualQuat>::new(palette, &[&joints[r.clone()]])?;
    let w = weight_lanes::<S, W>(s, &weights[r]);
    Some((s.dq_transpose(&g), s.load(w.as_ref())))
}

/// Step 3 of the DQS contract over lanes: the blended dual quaternion to the rows of
/// its rigid matrix, exactly as [`crate::dual_quat`]'s scalar `blended_rows`.
#[inline(always)]
fn dq_matrix<S: Simd>(s: S, b: [S::F; 8]) -> [S::F; 12] {
    let [x, y, z, w, dx, dy, dz, dw] = b;
    let (xx, yy, zz, ww) = (s.mul(x, x), s.mul(y, y), s.mul(z, z), s.mul(w, w));
    let n = s.add(s.add(s.add(xx, yy), zz), ww);
    let f = s.div(s.splat(2.0), n);
    let (xy, xz, yz) = (s.mul(x, y), s.mul(x, z), s.mul(y, z));
    let (wx, wy, wz) = (s.mul(w, x), s.mul(w, y), s.mul(w, z));
    let one = s.splat(1.0);
    let t0 = translation(s, f, [w, dx, dw, x], [y, dz, z, dy]);
    let t1 = translation(s, f, [w, dy, dw, y], [z, dx, x, dz]);
    let t2 = translation(s, f, [w, dz, dw, z], [x, dy, y, dx]);
    [
        s.sub(one, s.mul(f, s.add(yy, zz))),
        s.mul(f, s.sub(xy, wz)),
        s.mul(f, s.add(xz, wy)),
        t0,
        s.mul(f, s.add(xy, wz)),
        s.sub(one, s.mul(f, s.add(xx, zz))),
        s.mul(f, s.sub(yz, wx)),
        t1,
        s.mul(f, s.sub(xz, wy)),
        s.mul(f, s.add(yz, wx)),
        s.sub(one, s.mul(f, s.add(xx, yy))),
        t2,
    ]
}

/// One translation component of step 3: `f·((a·b − c·d) + (e·g − h·i))` for
/// `[a, b, c, d]` and `[e, g, h, i]`. (A function, not a closure: see `lbs_blocks`.)
#[inline(always)]
fn translation<S: Simd>(s: S, f: S::F, p: [S::F; 4], q: [S::F; 4]) -> S::F {
    let u = s.sub(s.mul(p[0], p[1]), s.mul(p[2], p[3]));
    let v = s.sub(s.mul(q[0], q[1]), s.mul(q[2], q[3]));
    s.mul(f, s.add(u, v))
}

/// A block's blended matrices `c` (12 lane vectors, row-major `[K | t]`) applied to its
/// positions, normals and tangents (steps 3–6 of the contract; the same for both
/// methods).
#[inline(always)]
fn transform<S: Simd, const N: bool, const T: bool, const R: bool>(
    s: S,
    c: &[S::F; 12],
    io: &mut Io<'_, '_>,
    opt: Opt,
) {
    if R {
        return transform_records::<S, N, T>(s, c, io, opt);
    }
    let (x, y, z) = (s.load(io.pos[0]), s.load(io.pos[1]), s.load(io.pos[2]));
    for r in 0..3 {
        s.store(position(s, c, r, [x, y, z]), io.out_pos[r]);
    }
    if N {
        let v = [s.load(io.nrm[0]), s.load(io.nrm[1]), s.load(io.nrm[2])];
        let out = linear(s, c, v, opt.renormalize);
        for (o, d) in out.into_iter().zip(io.out_nrm.iter_mut()) {
            s.store(o, d);
        }
    }
    if T {
        let v = [s.load(io.tan[0]), s.load(io.tan[1]), s.load(io.tan[2])];
        let out = linear(s, c, v, opt.renormalize);
        for (o, d) in out.into_iter().zip(io.out_tan.iter_mut()) {
            s.store(o, d);
        }
        let tw = s.load(io.tan[3]);
        s.store(tw, io.out_tan[3]);
    }
}

/// [`transform`] for records output: the same arithmetic on the same values, the
/// results written as the job's records ([`emit`]) instead of to planes.
#[inline(always)]
fn transform_records<S: Simd, const N: bool, const T: bool>(
    s: S,
    c: &[S::F; 12],
    io: &mut Io<'_, '_>,
    opt: Opt,
) {
    let (x, y, z) = (s.load(io.pos[0]), s.load(io.pos[1]), s.load(io.pos[2]));
    let mut pos = [x; 3];
    for (r, o) in pos.iter_mut().enumerate() {
        *o = position(s, c, r, [x, y, z]);
    }
    let nrm = if N {
        let v = [s.load(io.nrm[0]), s.load(io.nrm[1]), s.load(io.nrm[2])];
        linear(s, c, v, opt.renormalize)
    } else {
        [x; 3]
    };
    let tan = if T {
        let v = [s.load(io.tan[0]), s.load(io.tan[1]), s.load(io.tan[2])];
        let [a, b, d] = linear(s, c, v, opt.renormalize);
        [a, b, d, s.load(io.tan[3])]
    } else {
        [x; 4]
    };
    if let Some((rec, at)) = &mut io.rec {
        emit::<S, N, T>(s, rec, *at, pos, nrm, tan);
    }
}

/// A block's results as records: each segment's columns through [`Simd::put_records`]
/// at the block's first vertex `at`, and with the box on, the positions into the lanes'
/// accumulators. With tangents running as normals (`tw` set, [`crate::backend::select`])
/// the tangent columns are the normal path's and the copied w.
#[inline(always)]
fn emit<S: Simd, const N: bool, const T: bool>(
    s: S,
    rec: &mut Rec<'_>,
    at: usize,
    p: [S::F; 3],
    n: [S::F; 3],
    t: [S::F; 4],
) {
    let l = S::LANES;
    if let Some(acc) = &mut rec.acc {
        for (r, &v) in p.iter().enumerate() {
            let lo = s.min(v, s.load(&acc[r]));
            s.store(lo, &mut acc[r]);
            let hi = s.max(v, s.load(&acc[3 + r]));
            s.store(hi, &mut acc[3 + r]);
        }
    }
    let t = if !T && N && !rec.out.tw.is_empty() {
        [n[0], n[1], n[2], s.load(&rec.out.tw[at..at + l])]
    } else {
        t
    };
    // One segment per leading attribute (`Records::segments`), one by one, each arm
    // compiled once: in a loop over the segments LLVM hoisted every arm's shuffles out of
    // it (they do not depend on the segment) and spilled them all. `N`/`T` guard the
    // arms whose columns the instance computes (validation never asks for others).
    let tangents = N || T;
    let [by_pos, by_nrm, by_tan] = rec.out.segments;
    if let Some((seg, d, stride)) = segment(rec, by_pos, at) {
        match seg {
            Columns::Pos => s.put_records(&p, d, stride),
            Columns::PosNrm if N => s.put_records(&[p[0], p[1], p[2], n[0], n[1], n[2]], d, stride),
            Columns::PosTan if tangents => {
                s.put_records(&[p[0], p[1], p[2], t[0], t[1], t[2], t[3]], d, stride)
            }
            Columns::PosNrmTan if N && T => s.put_records(
                &[p[0], p[1], p[2], n[0], n[1], n[2], t[0], t[1], t[2], t[3]],
                d,
                stride,
            ),
            _ => {}
        }
    }
    if N && let Some((seg, d, stride)) = segment(rec, by_nrm, at) {
        match seg {
            Columns::Nrm => s.put_records(&n, d, stride),
            Columns::NrmTan if T => {
                s.put_records(&[n[0], n[1], n[2], t[0], t[1], t[2], t[3]], d, stride)
            }
            _ => {}
        }
    }
    if tangents && let Some((Columns::Tan, d, stride)) = segment(rec, by_tan, at) {
        s.put_records(&t, d, stride);
    }
}

/// A segment's columns, and its bytes from the block at `at` on with their stride.
#[inline(always)]
fn segment<'r>(
    rec: &'r mut Rec<'_>,
    seg: Option<Segment>,
    at: usize,
) -> Option<(Columns, &'r mut [u8], usize)> {
    let seg = seg?;
    let stride = *rec.out.strides.get(seg.buf)?;
    let d = rec.out.bufs.get_mut(seg.buf)?.get_mut(at * stride + seg.offset..)?;
    Some((seg.columns, d, stride))
}

/// Row `r` of the blended matrix applied to a position (step 3 of the contract).
#[inline(always)]
fn position<S: Simd>(s: S, c: &[S::F; 12], r: usize, [x, y, z]: [S::F; 3]) -> S::F {
    let row = &c[4 * r..4 * r + 4];
    s.add(s.add(s.add(s.mul(row[0], x), s.mul(row[1], y)), s.mul(row[2], z)), row[3])
}

/// The 3×3 part applied to a direction, then the optional renormalisation.
#[inline(always)]
fn linear<S: Simd>(s: S, c: &[S::F; 12], v: [S::F; 3], renormalize: bool) -> [S::F; 3] {
    let [x, y, z] = v;
    let mut out = [x; 3];
    for (r, o) in out.iter_mut().enumerate() {
        let row = &c[4 * r..4 * r + 3];
        *o = s.add(s.add(s.mul(row[0], x), s.mul(row[1], y)), s.mul(row[2], z));
    }
    if renormalize {
        let [a, b, d] = out;
        let sq = s.add(s.add(s.mul(a, a), s.mul(b, b)), s.mul(d, d));
        let len = s.sqrt(sq);
        out = [
            s.select_positive(sq, s.div(a, len), a),
            s.select_positive(sq, s.div(b, len), b),
            s.select_positive(sq, s.div(d, len), d),
        ];
    }
    out
}
