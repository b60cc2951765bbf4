//! The backends: one [`crate::lanes::Simd`] implementation per instruction set, each
//! exposing the same shape — a zero-sized token type with `new() -> Option<Self>`
//! (`None` when the CPU or target lacks the instruction set) and
//! `skin(self, job)` — so [`crate::dispatch`] treats them alike. The shape and the
//! [`Entry`] instances are written once, by [`token_entry!`]; [`select`] picks the
//! instance for a job.
//!
//! This is the only place in the crate where `unsafe` appears; every block says why it
//! holds. Each backend's `#[target_feature]` entry point is the one function the kernel
//! is inlined into for that instruction set.

/// Items only the SIMD backends use (the scalar backend's tail entry, the shared record
/// stores), allowed to be dead code in builds without any SIMD backend.
macro_rules! simd_only {
    ($($item:item)*) => {$(
        #[cfg_attr(
            not(any(
                target_arch = "x86_64",
                target_arch = "aarch64",
                all(target_arch = "wasm32", target_feature = "simd128"),
                feature = "nightly"
            )),
            expect(dead_code, reason = "only the SIMD backends use it")
        )]
        $item
    )*};
}
pub(crate) use simd_only;

pub(crate) mod scalar;

#[cfg(target_arch = "x86_64")]
pub(crate) mod x86_64;

#[cfg(target_arch = "aarch64")]
pub(crate) mod neon;

#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
pub(crate) mod simd128;

#[cfg(feature = "nightly")]
pub(crate) mod portable;

use crate::compact::GROUP;
use crate::job::Job;
use crate::kernel::{COMPACT_SLOTS, group_count};
use crate::palette::PaletteRef;
use crate::streams::{JointIndex, Weight};

/// A backend's monomorphised entry point: `call::<…, K, N, T, R>` runs the kernel for K
/// slots with normals (N) and tangents (T) fixed at compile time, writing planes or
/// (R) records ([`Job::records`]). Renormalisation is one predicted branch per block,
/// not a type parameter: it halves the instances compiled.
pub(crate) trait Entry: Copy {
    fn call<J: JointIndex, W: Weight, const K: usize, const N: bool, const T: bool, const R: bool>(
        self,
        job: &mut Job<'_, J, W>,
    );

    /// A compacted job of at most [`COMPACT_SLOTS`] slots ([`run_compact`](crate::kernel::run_compact)).
    fn call_compact<J: JointIndex, W: Weight, const N: bool, const T: bool, const R: bool>(
        self,
        job: &mut Job<'_, J, W>,
    );

    /// A DQS job, plain or compacted, any slot count ([`run_dq`](crate::kernel::run_dq)).
    fn call_dq<J: JointIndex, W: Weight, const N: bool, const T: bool, const R: bool>(
        self,
        job: &mut Job<'_, J, W>,
    );

    /// Weights of any type as `f32` into `out` ([`crate::kernel::dequantize`]), with
    /// this backend's lanes: what the staged path of `dispatch` converts quantised
    /// weights with before it runs the `f32` kernels.
    fn dequantize<W: Weight>(self, w: &[W], out: &mut [f32]);
}

/// A four-float register, as [`put_records`] stores it: whole, as one 8-byte half, or
/// one lane. Stores move bits only.
pub(crate) trait Quad: Copy {
    /// The four floats to `p..p + 16`.
    ///
    /// # Safety
    /// `p` is valid for writing 16 bytes (any alignment).
    unsafe fn put4(self, p: *mut u8);
    /// Lanes 0–1 (`HI` false) or 2–3 to `p..p + 8`.
    ///
    /// # Safety
    /// `p` is valid for writing 8 bytes (any alignment).
    unsafe fn put2<const HI: bool>(self, p: *mut u8);
    /// Lane `LANE` to `p..p + 4`.
    ///
    /// # Safety
    /// `p` is valid for writing 4 bytes (any alignment).
    unsafe fn put1<const LANE: usize>(self, p: *mut u8);
}

simd_only! {
/// [`crate::lanes::Simd::put_records`] for the SIMD backends, written once over 128-bit
/// chunks: `Q` chunks of four lanes per register (`chunk(v, q)` is lanes `4q..4q + 4` of
/// `v`), `transpose` the backend's in-lane 4×4 transpose and `unpack` its in-lane
/// interleave of two registers' low and high pairs (`unpacklo`/`unpackhi`, `zip1`/`zip2`).
/// Four columns at a time are transposed into whole 16-byte records, two into 8-byte
/// halves, a last one stored lane by lane: every store writes inside one record's first
/// `4·C` bytes. One bounds check per call; shuffles and stores move bits only.
#[inline(always)]
pub(crate) fn put_records<V: Copy, X: Quad, const C: usize, const Q: usize>(
    cols: &[V; C],
    dst: &mut [u8],
    stride: usize,
    transpose: impl Fn(V, V, V, V) -> [V; 4],
    unpack: impl Fn(V, V) -> (V, V),
    chunk: impl Fn(V, usize) -> X,
) {
    crate::lanes::check_records(4 * Q, C, dst.len(), stride);
    let p = dst.as_mut_ptr();
    // Record `k`, float `f`: inside `dst` for `k < 4·Q`, `f < C` (checked above).
    let at = |k: usize, f: usize| p.wrapping_add(k * stride + 4 * f);
    // Packed three-float records (`[Vec3]`, a positions-only buffer) with the next
    // vertex's record in `dst`: one 16-byte store per record, in vertex order, each
    // spilling into the next record's first float, which the next store (or the kernel's
    // next block) overwrites (`Simd::put_records`).
    if C == 3 && stride == 12 && dst.len() >= (4 * Q - 1) * stride + 16 {
        let r = transpose(cols[0], cols[1], cols[2], cols[2]);
        for q in 0..Q {
            for (i, &r) in r.iter().enumerate() {
                // SAFETY: 16 bytes from record `4q + i ≤ 4Q − 1`: inside `dst` (checked
                // just above).
                unsafe { chunk(r, q).put4(at(4 * q + i, 0)) };
            }
        }
        return;
    }
    let mut f = 0;
    while f + 4 <= C {
        let r = transpose(cols[f], cols[f + 1], cols[f + 2], cols[f + 3]);
        for q in 0..Q {
            for (i, &r) in r.iter().enumerate() {
                // SAFETY: 16 bytes at float `f ≤ C − 4` of record `4q + i < 4·Q`: inside
                // `dst` (`check_records`).
                unsafe { chunk(r, q).put4(at(4 * q + i, f)) };
            }
        }
        f += 4;
    }
    if C - f >= 2 {
        let (lo, hi) = unpack(cols[f], cols[f + 1]);
        for q in 0..Q {
            let (l, h) = (chunk(lo, q), chunk(hi, q));
            // SAFETY: 8 bytes at float `f ≤ C − 2` of records `4q..4q + 4`: inside `dst`.
            unsafe {
                l.put2::<false>(at(4 * q, f));
                l.put2::<true>(at(4 * q + 1, f));
                h.put2::<false>(at(4 * q + 2, f));
                h.put2::<true>(at(4 * q + 3, f));
            }
        }
        f += 2;
    }
    if C - f == 1 {
        for q in 0..Q {
            let c = chunk(cols[f], q);
            // SAFETY: 4 bytes at float `f = C − 1` of records `4q..4q + 4`: inside `dst`.
            unsafe {
                c.put1::<0>(at(4 * q, f));
                c.put1::<1>(at(4 * q + 1, f));
                c.put1::<2>(at(4 * q + 2, f));
                c.put1::<3>(at(4 * q + 3, f));
            }
        }
    }
}
}

/// Runs a job: a plain one through the instance for its slot count and streams (one
/// branch per call, none per block or vertex), a compacted one (`job.counts`) group by
/// group.
///
/// Compacted jobs are cut into groups of [`GROUP`] vertices from the first; a group is
/// blended with the largest count among its vertices. With at most [`COMPACT_SLOTS`]
/// slots one pass of [`run_compact`](crate::kernel::run_compact) switches count per group; with more, each stretch
/// of consecutive groups with the same count runs as one plain job with that many
/// slots. Either way every group starts on a multiple of [`GROUP`], a multiple of every
/// backend's block, so the slots each vertex blends are the same on every backend: the
/// bits are too.
///
/// A DQS job (a dual quaternion palette) runs through its one instance per stream set,
/// which reads the counts itself, group by group alike.
pub(crate) fn select<E: Entry, J: JointIndex, W: Weight>(e: E, job: &mut Job<'_, J, W>) {
    if let PaletteRef::DualQuats(_) = job.palette {
        return select_plain(e, job);
    }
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

/// Picks the monomorphised instance for a plain job's slot count and streams, or for a
/// DQS job (any slot count, compacted or not) its one instance for the streams.
fn select_plain<E: Entry, J: JointIndex, W: Weight>(e: E, job: &mut Job<'_, J, W>) {
    if job.nrm.is_none() && job.tan.is_some() {
        return tangents_as_normals(job, |job| select_plain(e, job));
    }
    // `streams!(call, K)`, `streams!(call_compact)` or `streams!(call_dq)`: the instance
    // for the job's streams
    // (positions; with normals; with normals and tangents).
    // With records output (`job.records`), the records instance of the same.
    macro_rules! streams {
        ($f:ident $(, $k:literal)?) => {
            match (job.nrm.is_some(), job.tan.is_some(), job.records.is_some()) {
                // Tangents without normals were made normals above.
                (false, _, false) => e.$f::<J, W, $($k,)? false, false, false>(job),
                (true, false, false) => e.$f::<J, W, $($k,)? true, false, false>(job),
                (true, true, false) => e.$f::<J, W, $($k,)? true, true, false>(job),
                (false, _, true) => e.$f::<J, W, $($k,)? false, false, true>(job),
                (true, false, true) => e.$f::<J, W, $($k,)? true, false, true>(job),
                (true, true, true) => e.$f::<J, W, $($k,)? true, true, true>(job),
            }
        };
    }
    if let PaletteRef::DualQuats(_) = job.palette {
        return streams!(call_dq);
    }
    match job.slots {
        // One slot keeps an instance of its own: inside the compacted instance, beside
        // the other slot counts' loops, it ran 0.89–0.95× (ARCHITECTURE.md).
        1 => streams!(call, 1),
        // Two and three slots: the compacted instance runs plain jobs too (one run of
        // `slots` slots), so each of those block loops is compiled once per backend.
        // Four slots, plain (glTF's `JOINTS_0`, the commonest plain job), have their own
        // instance too: 1.02–1.07× the compacted instance's loop for them.
        4 if job.counts.is_none() => streams!(call, 4),
        2..=COMPACT_SLOTS => streams!(call_compact),
        5 => streams!(call, 5),
        6 => streams!(call, 6),
        7 => streams!(call, 7),
        _ => streams!(call, 8),
    }
}

/// Runs a job with tangents but no normals through the normals instance: the contract
/// transforms tangent xyz exactly as it transforms normals (steps 4 and 5: the same sums,
/// the same renormalisation), so the tangent planes go in as normals, and w, which the
/// contract copies, is copied here (with records output, by the kernel: `Records::tw`).
/// The bits are the same, and no positions+tangents instance is compiled: a quarter of
/// every backend's kernel code (ARCHITECTURE.md, measured alternatives).
fn tangents_as_normals<'a, J: JointIndex, W: Weight>(
    job: &mut Job<'a, J, W>,
    run: impl FnOnce(&mut Job<'a, J, W>),
) {
    if let Some(rec) = &mut job.records {
        let Some([tx, ty, tz, tw]) = job.tan.take() else { return };
        rec.tw = tw;
        job.nrm = Some([tx, ty, tz]);
        run(job);
        job.nrm = None;
        if let Some(rec) = &mut job.records {
            rec.tw = &[];
        }
        return;
    }
    let (Some([tx, ty, tz, tw]), Some([ox, oy, oz, ow])) = (job.tan.take(), job.out_tan.take())
    else {
        return;
    };
    job.nrm = Some([tx, ty, tz]);
    job.out_nrm = Some([ox, oy, oz]);
    run(job);
    (job.nrm, job.out_nrm) = (None, None);
    for (o, &t) in ow.iter_mut().zip(tw) {
        *o = t;
    }
}

/// Writes a backend token's `skin` and its [`Entry`] instances: `entry` (one per slot
/// count and streams) and `entry_compact`, each inlining [`crate::kernel::run`] or
/// [`crate::kernel::run_compact`] for `$token`, with `$tail` running the partial last
/// block.
///
/// With `target_feature: "…"` the instances are `#[target_feature]` functions and
/// [`Entry`] calls them in `unsafe` blocks whose proof is the token (it exists only when
/// its `new` saw the feature); without, they are plain functions (the instruction set is
/// on for the whole build, or the backend needs none).
macro_rules! token_entry {
    ($token:ty, tail: $tail:expr, target_feature: $f:literal) => {
        impl $crate::backend::Entry for $token {
            #[inline]
            fn call<J: $crate::streams::JointIndex, W: $crate::streams::Weight, const K: usize, const N: bool, const T: bool, const R: bool>(
                self,
                job: &mut $crate::job::Job<'_, J, W>,
            ) {
                // SAFETY: a token exists only when its `new` saw the instruction set (its
                // field is private), so the CPU can run `entry`'s target features.
                unsafe { entry::<J, W, K, N, T, R>(self, job) }
            }

            #[inline]
            fn call_compact<J: $crate::streams::JointIndex, W: $crate::streams::Weight, const N: bool, const T: bool, const R: bool>(
                self,
                job: &mut $crate::job::Job<'_, J, W>,
            ) {
                // SAFETY: as for `call`.
                unsafe { entry_compact::<J, W, N, T, R>(self, job) }
            }

            #[inline]
            fn call_dq<J: $crate::streams::JointIndex, W: $crate::streams::Weight, const N: bool, const T: bool, const R: bool>(
                self,
                job: &mut $crate::job::Job<'_, J, W>,
            ) {
                // SAFETY: as for `call`.
                unsafe { entry_dq::<J, W, N, T, R>(self, job) }
            }

            #[inline]
            fn dequantize<W: $crate::streams::Weight>(self, w: &[W], out: &mut [f32]) {
                // SAFETY: as for `call`.
                unsafe { entry_dequantize::<W>(self, w, out) }
            }
        }
        $crate::backend::token_entry!(@instances $token, $tail, #[target_feature(enable = $f)]);
    };
    ($token:ty, tail: $tail:expr) => {
        impl $crate::backend::Entry for $token {
            #[inline]
            fn call<J: $crate::streams::JointIndex, W: $crate::streams::Weight, const K: usize, const N: bool, const T: bool, const R: bool>(
                self,
                job: &mut $crate::job::Job<'_, J, W>,
            ) {
                entry::<J, W, K, N, T, R>(self, job);
            }

            #[inline]
            fn call_compact<J: $crate::streams::JointIndex, W: $crate::streams::Weight, const N: bool, const T: bool, const R: bool>(
                self,
                job: &mut $crate::job::Job<'_, J, W>,
            ) {
                entry_compact::<J, W, N, T, R>(self, job);
            }

            #[inline]
            fn call_dq<J: $crate::streams::JointIndex, W: $crate::streams::Weight, const N: bool, const T: bool, const R: bool>(
                self,
                job: &mut $crate::job::Job<'_, J, W>,
            ) {
                entry_dq::<J, W, N, T, R>(self, job);
            }

            #[inline]
            fn dequantize<W: $crate::streams::Weight>(self, w: &[W], out: &mut [f32]) {
                entry_dequantize::<W>(self, w, out);
            }
        }
        $crate::backend::token_entry!(@instances $token, $tail);
    };
    (@instances $token:ty, $tail:expr $(, #[$attr:meta])?) => {
        impl $token {
            /// Runs the kernel.
            #[inline]
            pub(crate) fn skin<J: $crate::streams::JointIndex, W: $crate::streams::Weight>(self, job: &mut $crate::job::Job<'_, J, W>) {
                $crate::backend::select(self, job);
            }
        }

        /// The kernel instance for K slots and the streams N (normals), T (tangents).
        $(#[$attr])?
        fn entry<J: $crate::streams::JointIndex, W: $crate::streams::Weight, const K: usize, const N: bool, const T: bool, const R: bool>(
            s: $token,
            job: &mut $crate::job::Job<'_, J, W>,
        ) {
            $crate::kernel::run::<$token, J, W, K, N, T, R>(s, job, $tail);
        }

        /// The compacted-job instance ([`crate::kernel::run_compact`]).
        $(#[$attr])?
        fn entry_compact<J: $crate::streams::JointIndex, W: $crate::streams::Weight, const N: bool, const T: bool, const R: bool>(
            s: $token,
            job: &mut $crate::job::Job<'_, J, W>,
        ) {
            $crate::kernel::run_compact::<$token, J, W, N, T, R>(s, job, $tail);
        }

        /// The DQS instance ([`crate::kernel::run_dq`]).
        $(#[$attr])?
        fn entry_dq<J: $crate::streams::JointIndex, W: $crate::streams::Weight, const N: bool, const T: bool, const R: bool>(
            s: $token,
            job: &mut $crate::job::Job<'_, J, W>,
        ) {
            $crate::kernel::run_dq::<$token, J, W, N, T, R>(s, job, $tail);
        }

        /// Weights as `f32` with this backend's lanes ([`crate::kernel::dequantize`]).
        $(#[$attr])?
        fn entry_dequantize<W: $crate::streams::Weight>(s: $token, w: &[W], out: &mut [f32]) {
            $crate::kernel::dequantize::<$token, W>(s, w, out);
        }
    };
}
pub(crate) use token_entry;
