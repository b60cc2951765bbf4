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
//! Blending happens per vertex with the matrix in registers (one 3×4 load and one
//! broadcast weight per influence) and only the blended matrices are transposed, once
//! per block. Gathering each of the 12 elements for L vertices instead costs 12 gathers
//! per influence; see ARCHITECTURE.md for the measured alternatives.
//!
//! # The arithmetic contract
//! Every backend computes exactly this, in binary32 with round-to-nearest-even, one
//! rounding per operation, no fused multiply-add, IEEE `sqrt` and division:
//!
//! 1. **Weights.** `f32` weights as given; quantised ones `q as f32 / 255.0` or
//!    `q as f32 / 65535.0` (one correctly rounded division).
//! 2. **Blend**, for each of the 12 matrix elements `e` (row-major `[K | t]`):
//!    `m_e = w_0·K[j_0]_e`, then for `k = 1 … K−1` in slot order
//!    `m_e = m_e + w_k·K[j_k]_e`. Every slot takes part, zero weights included (so a
//!    non-finite palette entry reached with weight 0 still yields NaN, on every
//!    backend alike). With one slot, a block whose weights are all exactly 1 (every
//!    normalised one-slot vertex) skips the multiply: `1·x` is `x` for every float, so
//!    the bits are these (only a NaN's payload could differ, which the contract leaves
//!    open, below).
//! 3. **Positions**: `p'_r = ((m_r0·x + m_r1·y) + m_r2·z) + m_r3` for rows `r = 0, 1, 2`.
//! 4. **Normals and tangent xyz**: `n'_r = (m_r0·nx + m_r1·ny) + m_r2·nz`.
//! 5. **Renormalisation** (if asked): `s = (n'_0·n'_0 + n'_1·n'_1) + n'_2·n'_2`; if
//!    `s > 0`, `n'' = n' / sqrt(s)` per component, else `n'` unchanged (zero stays zero,
//!    NaN stays NaN).
//! 6. **Tangent w** is copied bit for bit.
//!
//! NaN results are NaN on every backend, but which NaN (sign and payload) is not part of
//! the contract, and it differs between backends on one CPU (scalar `0xffc00000`, AVX2
//! `0x7fc00000` for the same vertex on x86): invalid operations give the target's default
//! NaN, and which operand's payload propagates depends on operand order, which vectorised
//! code does not preserve. With validated influences a
//! NaN can only come from a non-finite palette entry.
//!
//! Tails: the last `n mod LANES` vertices run through the one-lane (scalar) instance of
//! this same kernel for the same slot count and streams. That is the contract's
//! arithmetic in the contract's order, so the tail's bits are the block's bits (the
//! property suites run every vertex count 0–49 on every backend). A SIMD instance then
//! holds one copy of the block body instead of two (a padded stack block was the other
//! copy), which cut the library's release build by 31 % (ARCHITECTURE.md, measured
//! alternatives).
//!
//! This module is safe code: it never uses `unsafe`, and it indexes the palette with
//! bounds-checked indexing (joint ranges were validated up front, so the checks never
//! fail; they cost one predicted branch per influence).

use crate::bounds::Aabb;
use crate::compact::GROUP;
use crate::lanes::{Gather, MAX_LANES, Simd};
use crate::palette::JointMatrix;
use crate::streams::{JointIndex, MAX_INFLUENCES, Weight};

/// Everything one skinning call needs, already validated: all planes have length `len`,
/// every joint is below `palette.len()`, `joints.len() == weights.len()` is in 1..=8.
pub(crate) struct Job<'a, J, W> {
    pub palette: &'a [JointMatrix],
    pub joints: [&'a [J]; MAX_INFLUENCES],
    pub weights: [&'a [W]; MAX_INFLUENCES],
    pub slots: usize,
    /// Per-vertex slot counts of compacted influences (`len` entries in `1..=slots`):
    /// see [`select`]. `None`: every vertex blends all `slots`.
    pub counts: Option<&'a [u8]>,
    pub len: usize,
    pub renormalize: bool,
    /// Input planes: x, y, z of positions; normals (empty when off); tangents x, y, z, w.
    pub pos: [&'a [f32]; 3],
    pub nrm: Option<[&'a [f32]; 3]>,
    pub tan: Option<[&'a [f32]; 4]>,
    pub out_pos: [&'a mut [f32]; 3],
    pub out_nrm: Option<[&'a mut [f32]; 3]>,
    pub out_tan: Option<[&'a mut [f32]; 4]>,
    /// The box of the positions written so far, when asked for (`None`: not computed).
    /// Every run merges the box of its vertices into it (see [`crate::bounds`]).
    pub bounds: Option<Aabb>,
}

impl<'a, J: JointIndex, W: Weight> Job<'a, J, W> {
    /// The same job seen with joint type `J2` and weight type `W2`, if those are the
    /// types it has (`None` otherwise). Lets the generic entry points hand a job to a
    /// non-generic function for its concrete types.
    pub(crate) fn retype<J2: JointIndex, W2: Weight>(&mut self) -> Option<Job<'_, J2, W2>> {
        use core::any::TypeId;
        if TypeId::of::<J>() != TypeId::of::<J2>() || TypeId::of::<W>() != TypeId::of::<W2>() {
            return None;
        }
        // Same types, so each cast is the identity and cannot fail.
        let mut joints: [&[J2]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
        let mut weights: [&[W2]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
        for (d, s) in joints.iter_mut().zip(self.joints) {
            *d = bytemuck::try_cast_slice(s).ok()?;
        }
        for (d, s) in weights.iter_mut().zip(self.weights) {
            *d = bytemuck::try_cast_slice(s).ok()?;
        }
        let [a, b, c] = &mut self.out_pos;
        Some(Job {
            palette: self.palette,
            joints,
            weights,
            slots: self.slots,
            counts: self.counts,
            len: self.len,
            renormalize: self.renormalize,
            pos: self.pos,
            nrm: self.nrm,
            tan: self.tan,
            out_pos: [a, b, c],
            out_nrm: self.out_nrm.as_mut().map(|[a, b, c]| [&mut **a, &mut **b, &mut **c]),
            out_tan: self
                .out_tan
                .as_mut()
                .map(|[a, b, c, d]| [&mut **a, &mut **b, &mut **c, &mut **d]),
            bounds: self.bounds,
        })
    }
}

impl<'a, J: JointIndex, W: Weight> Job<'a, J, W> {
    /// The same job for vertices `from..len` only (`from ≤ len`).
    pub(crate) fn suffix(&mut self, from: usize) -> Job<'_, J, W> {
        let len = self.len;
        self.range(from, len)
    }

    /// The same job for vertices `from..to` only (`from ≤ to ≤ len`), with an empty box
    /// of its own when boxes are on (merge it back with [`Job::merge_bounds`]).
    pub(crate) fn range(&mut self, from: usize, to: usize) -> Job<'_, J, W> {
        // Slot planes past `slots` and absent streams are empty: they stay empty.
        fn cut<T>(from: usize, to: usize) -> impl Fn(&[T]) -> &[T] {
            move |p| if p.is_empty() { p } else { &p[from..to] }
        }
        let [a, b, c] = &mut self.out_pos;
        Job {
            palette: self.palette,
            joints: self.joints.map(cut(from, to)),
            weights: self.weights.map(cut(from, to)),
            slots: self.slots,
            counts: self.counts.map(cut(from, to)),
            len: to - from,
            renormalize: self.renormalize,
            pos: self.pos.map(cut(from, to)),
            nrm: self.nrm.map(|p| p.map(cut(from, to))),
            tan: self.tan.map(|p| p.map(cut(from, to))),
            out_pos: [&mut a[from..to], &mut b[from..to], &mut c[from..to]],
            out_nrm: self
                .out_nrm
                .as_mut()
                .map(|[a, b, c]| [&mut a[from..to], &mut b[from..to], &mut c[from..to]]),
            out_tan: self.out_tan.as_mut().map(|[a, b, c, d]| {
                [&mut a[from..to], &mut b[from..to], &mut c[from..to], &mut d[from..to]]
            }),
            bounds: self.bounds.map(|_| Aabb::EMPTY),
        }
    }

    /// The job cut in two at vertex `mid` (`mid ≤ len`): the pieces own disjoint parts
    /// of the outputs, so they can run at once on two threads. Each gets an empty box
    /// of its own when boxes are on. Compacted pieces count groups from their own first
    /// vertex: callers cut them on multiples of [`GROUP`].
    #[cfg_attr(not(feature = "rayon"), allow(dead_code))]
    pub(crate) fn split_at(self, mid: usize) -> (Job<'a, J, W>, Job<'a, J, W>) {
        // Slot planes past `slots` are empty and stay empty on both sides.
        fn cut<T, const P: usize>(p: [&[T]; P], mid: usize) -> ([&[T]; P], [&[T]; P]) {
            let h = p.map(|p| if p.is_empty() { (p, p) } else { p.split_at(mid) });
            (h.map(|x| x.0), h.map(|x| x.1))
        }
        fn cut_mut<'s, const P: usize>(
            p: [&'s mut [f32]; P],
            mid: usize,
        ) -> ([&'s mut [f32]; P], [&'s mut [f32]; P]) {
            let mut second: [&'s mut [f32]; P] = core::array::from_fn(|_| Default::default());
            let mut i = 0;
            let first = p.map(|q| {
                let (a, b) = q.split_at_mut(mid);
                second[i] = b;
                i += 1;
                a
            });
            (first, second)
        }
        fn pair<T>(o: Option<(T, T)>) -> (Option<T>, Option<T>) {
            o.map_or((None, None), |(a, b)| (Some(a), Some(b)))
        }
        let (j0, j1) = cut(self.joints, mid);
        let (w0, w1) = cut(self.weights, mid);
        let (c0, c1) = pair(self.counts.map(|c| c.split_at(mid)));
        let (p0, p1) = cut(self.pos, mid);
        let (n0, n1) = pair(self.nrm.map(|p| cut(p, mid)));
        let (t0, t1) = pair(self.tan.map(|p| cut(p, mid)));
        let (op0, op1) = cut_mut(self.out_pos, mid);
        let (on0, on1) = pair(self.out_nrm.map(|p| cut_mut(p, mid)));
        let (ot0, ot1) = pair(self.out_tan.map(|p| cut_mut(p, mid)));
        let (palette, slots, renormalize) = (self.palette, self.slots, self.renormalize);
        let bounds = self.bounds.map(|_| Aabb::EMPTY);
        let first = Job {
            palette,
            joints: j0,
            weights: w0,
            slots,
            counts: c0,
            len: mid,
            renormalize,
            pos: p0,
            nrm: n0,
            tan: t0,
            out_pos: op0,
            out_nrm: on0,
            out_tan: ot0,
            bounds,
        };
        let second = Job {
            palette,
            joints: j1,
            weights: w1,
            slots,
            counts: c1,
            len: self.len - mid,
            renormalize,
            pos: p1,
            nrm: n1,
            tan: t1,
            out_pos: op1,
            out_nrm: on1,
            out_tan: ot1,
            bounds,
        };
        (first, second)
    }

    /// Merges a box into this job's (nothing when boxes are off).
    pub(crate) fn merge_bounds(&mut self, b: Option<Aabb>) {
        if let (Some(a), Some(b)) = (&mut self.bounds, b) {
            *a = a.raw_merge(b);
        }
    }
}

/// A backend's monomorphised entry point: `call::<…, K, N, T>` runs the kernel for K
/// slots with normals (N) and tangents (T) fixed at compile time. Renormalisation is one
/// predicted branch per block, not a type parameter: it halves the instances compiled.
pub(crate) trait Entry: Copy {
    fn call<J: JointIndex, W: Weight, const K: usize, const N: bool, const T: bool>(
        self,
        job: &mut Job<'_, J, W>,
    );

    /// A compacted job of at most [`COMPACT_SLOTS`] slots ([`run_compact`]).
    fn call_compact<J: JointIndex, W: Weight, const N: bool, const T: bool>(
        self,
        job: &mut Job<'_, J, W>,
    );
}

/// The most slots a compacted job may have to run in one kernel call that switches slot
/// count per group ([`run_compact`]): glTF's four. Such an instance holds one block loop
/// per count, so allowing eight would double every backend's code for the rare meshes
/// with `JOINTS_1`; those run stretch by stretch instead ([`select`]).
pub(crate) const COMPACT_SLOTS: usize = 4;

/// Runs a job: a plain one through the instance for its slot count and streams (one
/// branch per call, none per block or vertex), a compacted one (`job.counts`) group by
/// group.
///
/// Compacted jobs are cut into groups of [`GROUP`] vertices from the first; a group is
/// blended with the largest count among its vertices. With at most [`COMPACT_SLOTS`]
/// slots one pass of [`run_compact`] switches count per group; with more, each stretch
/// of consecutive groups with the same count runs as one plain job with that many
/// slots. Either way every group starts on a multiple of [`GROUP`], a multiple of every
/// backend's block, so the slots each vertex blends are the same on every backend: the
/// bits are too.
pub(crate) fn select<E: Entry, J: JointIndex, W: Weight>(e: E, job: &mut Job<'_, J, W>) {
    // Up to `COMPACT_SLOTS`, `select_plain` reaches `run_compact`, which reads the counts.
    let counts = match job.counts {
        Some(c) if job.slots > COMPACT_SLOTS => c,
        _ => return select_plain(e, job),
    };
    job.counts = None;
    let (n, slots) = (job.len, job.slots);
    let count = |at: usize| group_count(counts, at, n, slots);
    let mut at = 0;
    let mut k = if n > 0 { count(0) } else { 0 };
    while at < n {
        let mut end = (at + GROUP).min(n);
        let mut next = k;
        while end < n {
            next = count(end);
            if next != k {
                break;
            }
            end = (end + GROUP).min(n);
        }
        let mut run = job.range(at, end);
        run.slots = k;
        select_plain(e, &mut run);
        let b = run.bounds;
        job.merge_bounds(b);
        (at, k) = (end, next);
    }
}

/// The slot count of the group of [`GROUP`] vertices starting at `at` (of `n`): the
/// largest of its vertices' counts, clamped to `1..=slots` (validated counts already
/// are; the clamp keeps the dispatch total).
#[inline(always)]
fn group_count(counts: &[u8], at: usize, n: usize, slots: usize) -> usize {
    // A whole group as a fixed-size array: its maximum compiles to a vector reduction.
    let max = match counts.get(at..).and_then(|c| c.first_chunk::<GROUP>()) {
        Some(g) if at + GROUP <= n => g.iter().fold(1, |m, &c| m.max(c)),
        _ => counts.get(at..n).unwrap_or_default().iter().fold(1, |m, &c| m.max(c)),
    };
    usize::from(max).min(slots)
}

/// Picks the monomorphised instance for a plain job's slot count and streams.
fn select_plain<E: Entry, J: JointIndex, W: Weight>(e: E, job: &mut Job<'_, J, W>) {
    // `streams!(call, K)` or `streams!(call_compact)`: the instance for the job's streams.
    macro_rules! streams {
        ($f:ident $(, $k:literal)?) => {
            match (job.nrm.is_some(), job.tan.is_some()) {
                (false, false) => e.$f::<J, W, $($k,)? false, false>(job),
                (true, false) => e.$f::<J, W, $($k,)? true, false>(job),
                (false, true) => e.$f::<J, W, $($k,)? false, true>(job),
                (true, true) => e.$f::<J, W, $($k,)? true, true>(job),
            }
        };
    }
    match job.slots {
        // One slot keeps an instance of its own: inside the compacted instance, beside
        // the other slot counts' loops, it ran 0.89–0.95× (ARCHITECTURE.md).
        1 => streams!(call, 1),
        // Two to four slots: the compacted instance runs plain jobs too (one run of
        // `slots` slots), so each of those block loops is compiled once per backend.
        2..=COMPACT_SLOTS => streams!(call_compact),
        5 => streams!(call, 5),
        6 => streams!(call, 6),
        7 => streams!(call, 7),
        _ => streams!(call, 8),
    }
}

/// One block's planes: inputs to read and outputs to write, `S::LANES` long from `at`.
struct Io<'s, 'a> {
    pos: [&'s [f32]; 3],
    nrm: [&'s [f32]; 3],
    tan: [&'s [f32]; 4],
    out_pos: [&'s mut [f32]; 3],
    out_nrm: [&'s mut [f32]; 3],
    out_tan: [&'s mut [f32]; 4],
    _a: core::marker::PhantomData<&'a ()>,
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
}

impl<'s, J, W> Planes<'s, J, W> {
    #[inline(always)]
    fn new(job: &'s mut Job<'_, J, W>) -> Self {
        let n = job.len;
        let slots = job.slots;
        let mut joints: [&[J]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
        let mut weights: [&[W]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
        for k in 0..slots.min(MAX_INFLUENCES) {
            joints[k] = &job.joints[k][..n];
            weights[k] = &job.weights[k][..n];
        }
        let [opx, opy, opz] = job.out_pos.each_mut().map(|p| &mut p[..n]);
        let out_nrm: [&mut [f32]; 3] = match &mut job.out_nrm {
            Some([a, b, c]) => [&mut a[..n], &mut b[..n], &mut c[..n]],
            None => [&mut [], &mut [], &mut []],
        };
        let out_tan: [&mut [f32]; 4] = match &mut job.out_tan {
            Some([a, b, c, d]) => [&mut a[..n], &mut b[..n], &mut c[..n], &mut d[..n]],
            None => [&mut [], &mut [], &mut [], &mut []],
        };
        Planes {
            joints,
            weights,
            pos: job.pos.map(|p| &p[..n]),
            nrm: job.nrm.map_or([&[][..]; 3], |p| p.map(|p| &p[..n])),
            tan: job.tan.map_or([&[][..]; 4], |p| p.map(|p| &p[..n])),
            out_pos: [opx, opy, opz],
            out_nrm,
            out_tan,
        }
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
>(
    s: S,
    job: &mut Job<'_, J, W>,
    tail: impl FnOnce(&mut Job<'_, J, W>),
) {
    let n = job.len;
    let full = n - n % S::LANES;
    let (palette, opt) = (job.palette, Opt::of(job));
    let mut boxed = Boxed::new(s, opt);
    {
        let p = &mut Planes::new(job);
        let mut at = 0;
        while at < full {
            let stop = boxed.stop(at, full);
            blocks::<S, J, W, K, N, T>(s, palette, p, at, stop, opt);
            boxed.scan(s, p, at, stop);
            at = stop;
        }
    }
    job.merge_bounds(boxed.reduce(s));
    // The last partial block runs through `tail`: the one-lane backend for every SIMD
    // backend (it computes the same bits, by the contract), nothing for the one-lane
    // backend itself (it has no partial block).
    if full < n {
        let mut rest = job.suffix(full);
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
pub(crate) fn run_compact<S: Simd, J: JointIndex, W: Weight, const N: bool, const T: bool>(
    s: S,
    job: &mut Job<'_, J, W>,
    tail: impl FnOnce(&mut Job<'_, J, W>),
) {
    let n = job.len;
    let full = n - n % S::LANES;
    let (palette, opt, slots) = (job.palette, Opt::of(job), job.slots);
    let counts = job.counts.take();
    let count = |at: usize| counts.map_or(slots, |c| group_count(c, at, n, slots));
    let mut boxed = Boxed::new(s, opt);
    {
        let p = &mut Planes::new(job);
        let (mut at, mut c) = (0, count(0));
        while at < full {
            // A plain job is one run; a compacted one a run per stretch of consecutive
            // groups with one count (one set-up of the block loop per stretch).
            let mut end = at;
            let next = loop {
                end = if counts.is_some() { (end + GROUP).min(full) } else { full };
                let next = if end < full { count(end) } else { c };
                if end == full || next != c {
                    break next;
                }
            };
            while at < end {
                let stop = boxed.stop(at, end);
                match c {
                    1 => blocks::<S, J, W, 1, N, T>(s, palette, p, at, stop, opt),
                    2 => blocks::<S, J, W, 2, N, T>(s, palette, p, at, stop, opt),
                    3 => blocks::<S, J, W, 3, N, T>(s, palette, p, at, stop, opt),
                    _ => blocks::<S, J, W, COMPACT_SLOTS, N, T>(s, palette, p, at, stop, opt),
                }
                boxed.scan(s, p, at, stop);
                at = stop;
            }
            c = next;
        }
    }
    job.merge_bounds(boxed.reduce(s));
    if full < n {
        let k = count(full - full % GROUP);
        let mut rest = job.suffix(full);
        rest.slots = k;
        tail(&mut rest);
        let b = rest.bounds;
        job.merge_bounds(b);
    }
}

/// The full blocks `at..end` (`end − at` a multiple of `S::LANES`) with `K` slots.
#[inline(always)]
fn blocks<S: Simd, J: JointIndex, W: Weight, const K: usize, const N: bool, const T: bool>(
    s: S,
    palette: &[JointMatrix],
    p: &mut Planes<'_, J, W>,
    mut at: usize,
    end: usize,
    opt: Opt,
) {
    // Each plane re-sliced to `end`: the loop condition then proves every block's range
    // in bounds, and the per-block checks go.
    let l = S::LANES;
    let joints: [&[J]; K] = core::array::from_fn(|k| &p.joints[k][..end]);
    let weights: [&[W]; K] = core::array::from_fn(|k| &p.weights[k][..end]);
    let [px, py, pz] = p.pos.map(|q| &q[..end]);
    let [nx, ny, nz] = if N { p.nrm.map(|q| &q[..end]) } else { [&[][..]; 3] };
    let [tx, ty, tz, tw] = if T { p.tan.map(|q| &q[..end]) } else { [&[][..]; 4] };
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
        let mut io = Io {
            pos: [&px[r.clone()], &py[r.clone()], &pz[r.clone()]],
            nrm: if N { [&nx[r.clone()], &ny[r.clone()], &nz[r.clone()]] } else { [&[]; 3] },
            tan: if T {
                [&tx[r.clone()], &ty[r.clone()], &tz[r.clone()], &tw[r.clone()]]
            } else {
                [&[]; 4]
            },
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
            _a: core::marker::PhantomData,
        };
        let j: [&[J]; K] = core::array::from_fn(|k| &joints[k][r.clone()]);
        let w: [&[W]; K] = core::array::from_fn(|k| &weights[k][r.clone()]);
        block::<S, J, W, K, N, T>(s, palette, &j, &w, &mut io, opt);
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
    fn new(s: S, opt: Opt) -> Self {
        let (lo, hi) =
            (s.load(&[f32::INFINITY; MAX_LANES]), s.load(&[f32::NEG_INFINITY; MAX_LANES]));
        Boxed { on: opt.bounds, acc: [lo, lo, lo, hi, hi, hi] }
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
        let planes = p.out_pos.each_ref().map(|q| &q[..to]);
        let mut at = from;
        while at + l <= to {
            for (r, q) in planes.iter().enumerate() {
                let v = s.load(&q[at..at + l]);
                self.acc[r] = s.min(v, self.acc[r]);
                self.acc[3 + r] = s.max(v, self.acc[3 + r]);
            }
            at += l;
        }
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
        let mut b = Aabb::EMPTY;
        // Lane `i` of six arrays.
        #[allow(clippy::needless_range_loop)]
        for i in 0..S::LANES {
            let (lo, hi) = ([0, 1, 2].map(|r| lanes[r][i]), [3, 4, 5].map(|r| lanes[r][i]));
            b = b.raw_merge(Aabb { min: lo.into(), max: hi.into() });
        }
        Some(b)
    }
}

/// One block of `S::LANES` vertices: blend, transpose, transform.
#[inline(always)]
fn block<S: Simd, J: JointIndex, W: Weight, const K: usize, const N: bool, const T: bool>(
    s: S,
    palette: &[JointMatrix],
    joints: &[&[J]; K],
    weights: &[&[W]; K],
    io: &mut Io<'_, '_>,
    opt: Opt,
) {
    // The block's joints, range-checked once per slot (see `Gather`), and its weights
    // as `f32` in a stack array (one vectorisable conversion per slot).
    let l = S::LANES;
    let Some(g) = Gather::<S, J, K>::new(palette, joints) else { return };
    let mut wb = [S::Wts::default(); K];
    for (d, w) in wb.iter_mut().zip(weights) {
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
    }
    // One slot whose weights are all exactly 1 (every normalised one-slot vertex):
    // `1·x == x` for every float, so skipping the scale gives the contract's bits.
    let c = if K == 1 && wb[0].as_ref().iter().all(|&w| w == 1.0) {
        s.transpose(
            #[inline(always)]
            |i| s.gather(&g, 0, i),
        )
    } else {
        s.transpose(
            #[inline(always)]
            |i| {
                let mut acc = s.mat_scale(s.gather(&g, 0, i), wb[0].as_ref()[i]);
                // Slot order is the contract's summation order; `k` indexes two arrays.
                #[allow(clippy::needless_range_loop)]
                for k in 1..K {
                    acc = s.mat_add(acc, s.mat_scale(s.gather(&g, k, i), wb[k].as_ref()[i]));
                }
                acc
            },
        )
    };

    let (x, y, z) = (s.load(io.pos[0]), s.load(io.pos[1]), s.load(io.pos[2]));
    for r in 0..3 {
        let row = &c[4 * r..4 * r + 4];
        let v = s.add(s.add(s.add(s.mul(row[0], x), s.mul(row[1], y)), s.mul(row[2], z)), row[3]);
        s.store(v, io.out_pos[r]);
    }
    if N {
        let v = [s.load(io.nrm[0]), s.load(io.nrm[1]), s.load(io.nrm[2])];
        let out = linear(s, &c, v, opt.renormalize);
        for (o, d) in out.into_iter().zip(io.out_nrm.iter_mut()) {
            s.store(o, d);
        }
    }
    if T {
        let v = [s.load(io.tan[0]), s.load(io.tan[1]), s.load(io.tan[2])];
        let out = linear(s, &c, v, opt.renormalize);
        for (o, d) in out.into_iter().zip(io.out_tan.iter_mut()) {
            s.store(o, d);
        }
        let tw = s.load(io.tan[3]);
        s.store(tw, io.out_tan[3]);
    }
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
