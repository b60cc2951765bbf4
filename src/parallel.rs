//! Skinning on every core (feature `rayon`): one call split into chunks on the rayon
//! pool, and a batch of calls (a crowd) split over meshes and chunks.
//!
//! Validation happens once, before any thread starts, with exactly the checks and
//! errors of [`Backend::skin`]; on error nothing is written. The chunks are views of
//! the caller's planes (no copy, no allocation per chunk beyond rayon's own), and every
//! chunk but the last is a multiple of [`GROUP`] vertices, so every piece runs whole
//! blocks and compacted influences keep their groups: the output is **bit-identical**
//! to one [`Backend::skin`] call, and a requested box ([`SkinOutput::with_bounds`]) is
//! the merged box of the chunks, bit-identical too.
//!
//! Engines with a job system of their own do the same split by hand with the O(1)
//! sub-range views ([`Influences::slice`], [`SkinInput::slice`],
//! [`SkinOutput::split_at`]); see the README.

use crate::bounds::Aabb;
use crate::compact::{CompactInfluences, GROUP};
use crate::dispatch::{Backend, SkinInput, SkinOptions, SkinOutput, Token, job, run_one};
use crate::error::Error;
use crate::job::Job;
use crate::palette::{JointMatrix, PaletteEntry, PaletteRef};
use crate::streams::{Influences, JointIndex, Weight};

/// Vertices per chunk when the caller gives none: large enough that rayon's cost per
/// task (a few microseconds) is under 1 % of a chunk's work at K = 4, small enough to
/// balance two to sixteen cores at 100k vertices (BENCHMARKS.md, threads).
pub const DEFAULT_CHUNK: usize = 16 * 1024;

/// One call of a batch ([`Backend::par_skin_batch`]): a mesh with its palette
/// (matrices for LBS, [`DualQuat`](crate::DualQuat)s for DQS).
#[derive(Debug)]
pub struct SkinCall<'a, J, W, P = JointMatrix> {
    /// The mesh's palette.
    pub palette: &'a [P],
    /// The mesh's influences.
    pub influences: Influences<'a, J, W>,
    /// The mesh's bind-pose streams.
    pub input: SkinInput<'a>,
    /// Where the mesh's skinned streams go (and its box, if asked for).
    pub output: SkinOutput<'a>,
}

/// A batch call that failed validation: which call, and why. Nothing was written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatchError {
    /// The index of the failing call in the batch (the first one that fails).
    pub call: usize,
    /// What is wrong with it.
    pub error: Error,
}

impl core::fmt::Display for BatchError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "call {} of the batch: {}", self.call, self.error)
    }
}

impl std::error::Error for BatchError {}

impl Backend {
    /// [`Backend::skin`] on the rayon pool: the mesh is cut into chunks of `chunk`
    /// vertices (rounded up to a multiple of [`GROUP`]; `None` is [`DEFAULT_CHUNK`]) and
    /// the chunks run in parallel. A mesh of fewer than two chunks runs on the calling
    /// thread. Bit-identical to [`Backend::skin`], errors as it.
    ///
    /// # Errors
    /// As [`Backend::skin`].
    pub fn par_skin<P: PaletteEntry, J: JointIndex, W: Weight>(
        self,
        palette: &[P],
        influences: &Influences<'_, J, W>,
        input: &SkinInput<'_>,
        output: &mut SkinOutput<'_>,
        options: SkinOptions,
        chunk: Option<usize>,
    ) -> Result<(), Error> {
        let split = |b, job: Job<'_, J, W>| par_run(b, job, chunk_size(chunk));
        let palette = PaletteRef::of(palette);
        self.skin_counted(palette, influences, None, input, output, options, split)
    }

    /// [`Backend::skin_compact`] on the rayon pool, as [`Backend::par_skin`].
    ///
    /// # Errors
    /// As [`Backend::skin_compact`].
    pub fn par_skin_compact<P: PaletteEntry, J: JointIndex, W: Weight>(
        self,
        palette: &[P],
        influences: &CompactInfluences<'_, J, W>,
        input: &SkinInput<'_>,
        output: &mut SkinOutput<'_>,
        options: SkinOptions,
        chunk: Option<usize>,
    ) -> Result<(), Error> {
        let (plain, counts) = (influences.influences(), Some(influences.counts()));
        let split = |b, job: Job<'_, J, W>| par_run(b, job, chunk_size(chunk));
        let palette = PaletteRef::of(palette);
        self.skin_counted(palette, plain, counts, input, output, options, split)
    }

    /// Many meshes (a crowd) on the rayon pool, in parallel over meshes and over the
    /// chunks of each. Every call is validated before any thread starts; each result is
    /// bit-identical to its own [`Backend::skin`] call.
    ///
    /// # Errors
    /// [`BatchError`] naming the first call that fails [`Backend::skin`]'s checks (or
    /// [`Error::BackendUnavailable`] as call 0); nothing is written then.
    pub fn par_skin_batch<P: PaletteEntry, J: JointIndex, W: Weight>(
        self,
        calls: &mut [SkinCall<'_, J, W, P>],
        options: SkinOptions,
        chunk: Option<usize>,
    ) -> Result<(), BatchError> {
        use rayon::prelude::*;
        let token = self.token().map_err(|error| BatchError { call: 0, error })?;
        let chunk = chunk_size(chunk);
        let mut jobs = std::vec::Vec::with_capacity(calls.len());
        for (i, c) in calls.iter_mut().enumerate() {
            let j = job(PaletteRef::of(c.palette), &c.influences, &c.input, &mut c.output, options)
                .map_err(|error| BatchError { call: i, error })?;
            jobs.push(j);
        }
        let boxes: std::vec::Vec<Option<Aabb>> =
            jobs.into_par_iter().map(|j| par_run(token, j, chunk)).collect();
        for (c, b) in calls.iter_mut().zip(boxes) {
            if let (Some(out), Some(b)) = (&mut c.output.bounds, b) {
                **out = b.canonical();
            }
        }
        Ok(())
    }
}

/// The chunk size used: the caller's (at least 1) rounded up to a multiple of [`GROUP`].
fn chunk_size(chunk: Option<usize>) -> usize {
    chunk.unwrap_or(DEFAULT_CHUNK).max(1).div_ceil(GROUP).saturating_mul(GROUP)
}

/// Runs `job` in chunks of `chunk` vertices (a multiple of [`GROUP`]), halving it with
/// `rayon::join` until a piece is one chunk; returns the merged box.
fn par_run<J: JointIndex, W: Weight>(t: Token, job: Job<'_, J, W>, chunk: usize) -> Option<Aabb> {
    let chunks = job.len.div_ceil(chunk);
    if chunks < 2 {
        return run_one(t, job);
    }
    // Cut on a chunk boundary near the middle: every piece starts on a multiple of
    // `chunk`, hence of `GROUP`.
    let (left, right) = job.split_at(chunks / 2 * chunk);
    let (l, r) = rayon::join(|| par_run(t, left, chunk), || par_run(t, right, chunk));
    match (l, r) {
        (Some(l), Some(r)) => Some(l.raw_merge(r)),
        _ => None,
    }
}

/// [`Backend::par_skin`] with the fastest backend available ([`Backend::detect`]).
///
/// # Errors
/// As [`crate::skin`].
pub fn par_skin<P: PaletteEntry, J: JointIndex, W: Weight>(
    palette: &[P],
    influences: &Influences<'_, J, W>,
    input: &SkinInput<'_>,
    output: &mut SkinOutput<'_>,
    options: SkinOptions,
    chunk: Option<usize>,
) -> Result<(), Error> {
    Backend::detect().par_skin(palette, influences, input, output, options, chunk)
}
