//! The public skinning entry points: input validation, the [`Backend`] enum, and the
//! choice of backend (detected once at run time with `std` on x86_64, fixed at compile
//! time elsewhere).

use crate::backend::Entry;
#[cfg(target_arch = "aarch64")]
use crate::backend::neon;
#[cfg(feature = "nightly")]
use crate::backend::portable;
use crate::backend::scalar::Scalar;
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
use crate::backend::simd128;
#[cfg(target_arch = "x86_64")]
use crate::backend::x86_64;
use crate::bounds::Aabb;
use crate::compact::{CompactInfluences, GROUP};
use crate::error::{Error, Stream, check_len};
use crate::job::{Job, Records};
use crate::palette::{PaletteEntry, PaletteRef};
use crate::streams::{
    AnyInfluences, Influences, InfluencesVisitor, JointIndex, MAX_INFLUENCES, Vec3Planes,
    Vec3PlanesMut, Vec4Planes, Vec4PlanesMut, Weight,
};

/// The vertex streams to skin. Positions are always read; normals and tangents only
/// when the matching output stream is given (their lengths are checked either way).
#[derive(Clone, Copy, Debug)]
pub struct SkinInput<'a> {
    /// Bind-pose positions.
    pub positions: Vec3Planes<'a>,
    /// Bind-pose normals, if any.
    pub normals: Option<Vec3Planes<'a>>,
    /// Bind-pose tangents (xyz and handedness w), if any.
    pub tangents: Option<Vec4Planes<'a>>,
}

impl<'a> SkinInput<'a> {
    /// Vertices `range` of every stream, in O(1) (see [`Vec3Planes::slice`]).
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `range` is not within every stream.
    pub fn slice(&self, range: core::ops::Range<usize>) -> Result<Self, Error> {
        Ok(Self {
            positions: self.positions.slice(range.clone())?,
            normals: self.normals.map(|n| n.slice(range.clone())).transpose()?,
            tangents: self.tangents.map(|t| t.slice(range)).transpose()?,
        })
    }

    /// Positions only.
    pub fn new(positions: Vec3Planes<'a>) -> Self {
        Self { positions, normals: None, tangents: None }
    }

    /// Adds normals.
    pub fn with_normals(mut self, normals: Vec3Planes<'a>) -> Self {
        self.normals = Some(normals);
        self
    }

    /// Adds tangents.
    pub fn with_tangents(mut self, tangents: Vec4Planes<'a>) -> Self {
        self.tangents = Some(tangents);
        self
    }
}

/// Where skinned streams go. A stream is skinned exactly when its output is given here;
/// leaving normals or tangents out switches them off (and makes the call faster).
#[derive(Debug)]
pub struct SkinOutput<'a> {
    /// Skinned positions.
    pub positions: Vec3PlanesMut<'a>,
    /// Skinned normals (needs input normals).
    pub normals: Option<Vec3PlanesMut<'a>>,
    /// Skinned tangents (needs input tangents; w is copied unchanged).
    pub tangents: Option<Vec4PlanesMut<'a>>,
    /// Where to write the box of the skinned positions, if wanted
    /// ([`SkinOutput::with_bounds`]).
    pub bounds: Option<&'a mut Aabb>,
}

impl<'a> SkinOutput<'a> {
    /// The vertices before `mid` and from `mid` on of every stream, as two outputs that
    /// can be written independently (a job system's pieces), in O(1). Neither piece
    /// asks for a box: give each its own with [`SkinOutput::with_bounds`] and
    /// [merge](Aabb::merge) them.
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `mid` is past the end of a stream.
    pub fn split_at(self, mid: usize) -> Result<(Self, Self), Error> {
        let (p0, p1) = self.positions.split_at(mid)?;
        let (n0, n1) = match self.normals.map(|n| n.split_at(mid)).transpose()? {
            Some((a, b)) => (Some(a), Some(b)),
            None => (None, None),
        };
        let (t0, t1) = match self.tangents.map(|t| t.split_at(mid)).transpose()? {
            Some((a, b)) => (Some(a), Some(b)),
            None => (None, None),
        };
        Ok((
            Self { positions: p0, normals: n0, tangents: t0, bounds: None },
            Self { positions: p1, normals: n1, tangents: t1, bounds: None },
        ))
    }

    /// Positions only.
    pub fn new(positions: Vec3PlanesMut<'a>) -> Self {
        Self { positions, normals: None, tangents: None, bounds: None }
    }

    /// Adds normals.
    pub fn with_normals(mut self, normals: Vec3PlanesMut<'a>) -> Self {
        self.normals = Some(normals);
        self
    }

    /// Adds tangents.
    pub fn with_tangents(mut self, tangents: Vec4PlanesMut<'a>) -> Self {
        self.tangents = Some(tangents);
        self
    }

    /// Asks for the axis-aligned box of the skinned positions: a successful call sets
    /// `*bounds` to the box of the positions it wrote (an error leaves it untouched).
    /// The kernel tracks it in the registers it stores from, so there is no second pass
    /// over the output; the policy (NaN skipped, zeros `+0.0`, empty box) is in
    /// [`crate::bounds`]. Boxes of the pieces of a split job [merge](Aabb::merge) into
    /// the box of the whole.
    pub fn with_bounds(mut self, bounds: &'a mut Aabb) -> Self {
        self.bounds = Some(bounds);
        self
    }
}

/// Per-call options: `SkinOptions::default()`, then the `with_*` setters. Non-exhaustive,
/// so options can be added without breaking callers.
///
/// ```
/// let o = skinning::SkinOptions::default().with_renormalize(true);
/// assert!(o.renormalize);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct SkinOptions {
    /// Rescale skinned normals and tangent xyz to unit length (step 5 of the arithmetic
    /// contract). Off by default: blended rotations shorten normals slightly, and most
    /// renderers normalise per pixel anyway.
    pub renormalize: bool,
}

impl SkinOptions {
    /// Sets [`renormalize`](Self::renormalize).
    pub const fn with_renormalize(mut self, on: bool) -> Self {
        self.renormalize = on;
        self
    }
}

/// A skinning backend: one instruction set the kernel is compiled for.
///
/// Every variant exists on every target so code can name it; [`Backend::is_available`]
/// tells whether it can run here. All backends produce bit-identical results (see the
/// arithmetic contract in the crate docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Backend {
    /// One vertex at a time, portable Rust. The reference.
    Scalar,
    /// x86_64 SSE2, 4 lanes.
    Sse2,
    /// x86_64 AVX2, 8 lanes.
    Avx2,
    /// x86_64 AVX-512 (the `avx512f` subset only: detected and used), 16 lanes.
    Avx512,
    /// aarch64 NEON, 4 lanes.
    Neon,
    /// wasm32 simd128, 4 lanes.
    Simd128,
    /// `core::simd` (nightly, `nightly` feature), 8 lanes.
    Portable,
}

impl Backend {
    /// Every backend: scalar, then the x86_64 ones narrowest to widest, NEON, simd128
    /// and portable. Not an order of preference across targets ([`Backend::detect`]
    /// makes the choice).
    pub const ALL: [Backend; 7] = [
        Backend::Scalar,
        Backend::Sse2,
        Backend::Avx2,
        Backend::Avx512,
        Backend::Neon,
        Backend::Simd128,
        Backend::Portable,
    ];

    /// A short lower-case name (`"avx2"`).
    pub const fn name(self) -> &'static str {
        match self {
            Backend::Scalar => "scalar",
            Backend::Sse2 => "sse2",
            Backend::Avx2 => "avx2",
            Backend::Avx512 => "avx512",
            Backend::Neon => "neon",
            Backend::Simd128 => "simd128",
            Backend::Portable => "portable",
        }
    }

    /// Vertices per block (the lane count).
    pub const fn lanes(self) -> usize {
        match self {
            Backend::Scalar => 1,
            Backend::Sse2 | Backend::Neon | Backend::Simd128 => 4,
            Backend::Avx2 | Backend::Portable => 8,
            Backend::Avx512 => 16,
        }
    }

    /// Whether this backend is compiled into this build for this target.
    pub fn is_compiled(self) -> bool {
        is_compiled(self)
    }

    /// Whether this backend can run here: compiled in, and (on x86_64) the CPU has the
    /// instruction set. Without `std`, x86_64 knows only compile-time target features.
    pub fn is_available(self) -> bool {
        is_available(self)
    }

    /// The backend [`skin`] uses: the fastest available one. With `std` on x86_64 it is
    /// detected once and cached; elsewhere it is fixed at compile time.
    pub fn detect() -> Backend {
        detect()
    }

    /// The backends that can run here, in the order of [`Backend::ALL`]: on x86_64 the
    /// widest (fastest) native one last, before `Portable` when the `nightly` feature
    /// compiles it in.
    pub fn available() -> impl Iterator<Item = Backend> {
        Self::ALL.into_iter().filter(|b| b.is_available())
    }

    /// Skins with this backend; [`Error::BackendUnavailable`] if it cannot run here.
    /// Otherwise exactly [`skin`].
    ///
    /// # Errors
    /// As [`skin`], plus [`Error::BackendUnavailable`]. On error nothing is written.
    pub fn skin<P: PaletteEntry, J: JointIndex, W: Weight>(
        self,
        palette: &[P],
        influences: &Influences<'_, J, W>,
        input: &SkinInput<'_>,
        output: &mut SkinOutput<'_>,
        options: SkinOptions,
    ) -> Result<(), Error> {
        let palette = PaletteRef::of(palette);
        self.skin_counted(palette, influences, None, input, output, options, run_one)
    }

    /// Skins compacted influences with this backend; [`Error::BackendUnavailable`] if it
    /// cannot run here. Otherwise exactly [`skin_compact`].
    ///
    /// # Errors
    /// As [`skin_compact`], plus [`Error::BackendUnavailable`]. On error nothing is
    /// written.
    pub fn skin_compact<P: PaletteEntry, J: JointIndex, W: Weight>(
        self,
        palette: &[P],
        influences: &CompactInfluences<'_, J, W>,
        input: &SkinInput<'_>,
        output: &mut SkinOutput<'_>,
        options: SkinOptions,
    ) -> Result<(), Error> {
        let (plain, counts) = (influences.influences(), Some(influences.counts()));
        let palette = PaletteRef::of(palette);
        self.skin_counted(palette, plain, counts, input, output, options, run_one)
    }

    /// [`Backend::skin`] for influences whose types are chosen at run time: one match
    /// on the type pair, then exactly [`Backend::skin`].
    ///
    /// # Errors
    /// As [`Backend::skin`].
    pub fn skin_any<P: PaletteEntry>(
        self,
        palette: &[P],
        influences: &AnyInfluences<'_>,
        input: &SkinInput<'_>,
        output: &mut SkinOutput<'_>,
        options: SkinOptions,
    ) -> Result<(), Error> {
        struct Call<'c, 'i, 'o, P> {
            backend: Backend,
            palette: &'c [P],
            input: &'c SkinInput<'i>,
            output: &'c mut SkinOutput<'o>,
            options: SkinOptions,
        }
        impl<P: PaletteEntry> InfluencesVisitor for Call<'_, '_, '_, P> {
            type Output = Result<(), Error>;
            fn visit<J: JointIndex, W: Weight>(self, i: &Influences<'_, J, W>) -> Self::Output {
                self.backend.skin(self.palette, i, self.input, self.output, self.options)
            }
        }
        influences.visit(Call { backend: self, palette, input, output, options })
    }

    /// Every skinning entry point: validate, run the job with its per-vertex counts
    /// (`None` for plain influences) through `runner` (one call, or the parallel split),
    /// then write the box it returns if one was asked for.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn skin_counted<J: JointIndex, W: Weight>(
        self,
        palette: PaletteRef<'_>,
        influences: &Influences<'_, J, W>,
        counts: Option<&[u8]>,
        input: &SkinInput<'_>,
        output: &mut SkinOutput<'_>,
        options: SkinOptions,
        runner: impl FnOnce(Token, Job<'_, J, W>) -> Option<Aabb>,
    ) -> Result<(), Error> {
        let token = self.token()?;
        run_validated(token, palette, influences, counts, input, output, options, runner)
    }
}

impl core::str::FromStr for Backend {
    type Err = ParseBackendError;

    /// Parses a [`Backend::name`] (`"avx2"`), exactly (lower case).
    ///
    /// # Errors
    /// [`ParseBackendError`], which keeps the name it was given.
    fn from_str(s: &str) -> Result<Self, ParseBackendError> {
        Backend::ALL.into_iter().find(|b| b.name() == s).ok_or_else(|| ParseBackendError::new(s))
    }
}

/// A backend name that [`Backend::from_str`](core::str::FromStr) does not know. It keeps
/// the name (its first [`ParseBackendError::KEPT`] bytes, cut on a character boundary)
/// without allocating, so it works without `alloc`.
///
/// ```
/// let e = "avx3".parse::<skinning::Backend>().unwrap_err();
/// assert_eq!(e.name(), "avx3");
/// assert!(e.to_string().starts_with("unknown backend `avx3`"));
/// ```
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct ParseBackendError {
    bytes: [u8; ParseBackendError::KEPT],
    len: u8,
    truncated: bool,
}

impl ParseBackendError {
    /// How many bytes of the name are kept.
    pub const KEPT: usize = 32;

    fn new(name: &str) -> Self {
        let mut len = name.len().min(Self::KEPT);
        while !name.is_char_boundary(len) {
            len -= 1;
        }
        let mut bytes = [0; Self::KEPT];
        bytes[..len].copy_from_slice(&name.as_bytes()[..len]);
        Self { bytes, len: len as u8, truncated: len < name.len() }
    }

    /// The name that was given (cut to [`ParseBackendError::KEPT`] bytes).
    pub fn name(&self) -> &str {
        core::str::from_utf8(&self.bytes[..usize::from(self.len)]).unwrap_or_default()
    }

    /// Whether [`name`](Self::name) is shorter than the name that was given.
    pub fn is_truncated(&self) -> bool {
        self.truncated
    }
}

impl core::fmt::Debug for ParseBackendError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("ParseBackendError")
            .field("name", &self.name())
            .field("truncated", &self.truncated)
            .finish()
    }
}

impl core::fmt::Display for ParseBackendError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let more = if self.truncated { "…" } else { "" };
        write!(f, "unknown backend `{}{more}`; known:", self.name())?;
        for (i, b) in Backend::ALL.into_iter().enumerate() {
            write!(f, "{}{}", if i == 0 { " " } else { ", " }, b.name())?;
        }
        Ok(())
    }
}

impl core::error::Error for ParseBackendError {}

impl core::fmt::Display for Backend {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// Skins every vertex with the fastest backend available (see [`Backend::detect`]):
/// linear blend skinning `x = Σ_k w_k · K[j_k] · X` with a [`JointMatrix`](crate::JointMatrix)
/// palette, dual quaternion skinning with a [`DualQuat`](crate::DualQuat) palette (the
/// palette's element type picks the method; [`crate::contract`] states both).
///
/// Checks, in O(1): every given input and output stream has `influences.len()`
/// vertices (input normals and tangents too when their output is off), each requested
/// output stream has its input, and the palette covers [`Influences::max_joint`]. No
/// allocation; nothing is written on error.
///
/// # Errors
/// In the order checked: [`Error::BackendUnavailable`] (only from [`Backend::skin`] and
/// the other per-backend calls, before any input is looked at); [`Error::LengthMismatch`]
/// naming the stream, for positions, output positions, input normals and input
/// tangents; then for normals, then tangents, [`Error::MissingInput`] (the output given
/// without its input) and [`Error::LengthMismatch`] for the output; last
/// [`Error::PaletteTooShort`].
///
/// # Example
/// ```
/// use glam::{Affine3A, Vec3};
/// use skinning::*;
/// // Two joints: joint 1 moved up by 1.
/// let palette = [JointMatrix::IDENTITY, JointMatrix::from(Affine3A::from_translation(Vec3::Y))];
/// // Three vertices; the middle one is half on each joint.
/// let (x, y, z) = ([0.0, 1.0, 2.0], [0.0; 3], [0.0; 3]);
/// let joints = [[0u8, 0, 1]];
/// let w0 = [1.0f32, 0.5, 1.0];
/// let j1 = [0u8, 1, 1];
/// let w1 = [0.0f32, 0.5, 0.0];
/// let infl = Influences::new(&[&joints[0], &j1], &[&w0, &w1], 2, WeightSumPolicy::DEFAULT)?;
/// let (mut ox, mut oy, mut oz) = ([0.0; 3], [0.0; 3], [0.0; 3]);
/// skin(
///     &palette,
///     &infl,
///     &SkinInput::new(Vec3Planes::new(&x, &y, &z)?),
///     &mut SkinOutput::new(Vec3PlanesMut::new(&mut ox, &mut oy, &mut oz)?),
///     SkinOptions::default(),
/// )?;
/// assert_eq!(oy, [0.0, 0.5, 1.0]);
/// # Ok::<(), skinning::Error>(())
/// ```
pub fn skin<P: PaletteEntry, J: JointIndex, W: Weight>(
    palette: &[P],
    influences: &Influences<'_, J, W>,
    input: &SkinInput<'_>,
    output: &mut SkinOutput<'_>,
    options: SkinOptions,
) -> Result<(), Error> {
    Backend::detect().skin(palette, influences, input, output, options)
}

/// [`skin`] for influences whose joint and weight types are chosen at run time
/// ([`AnyInfluences`], e.g. from [`crate::AnyInfluenceBuffer::from_gltf`]): the type
/// pair is matched once per call, then the call is exactly [`skin`].
///
/// # Errors
/// As [`skin`].
pub fn skin_any<P: PaletteEntry>(
    palette: &[P],
    influences: &AnyInfluences<'_>,
    input: &SkinInput<'_>,
    output: &mut SkinOutput<'_>,
    options: SkinOptions,
) -> Result<(), Error> {
    Backend::detect().skin_any(palette, influences, input, output, options)
}

/// [`skin`] for compacted influences ([`crate::compact`]): each group of
/// [`GROUP`](crate::compact::GROUP) vertices blends only as many slots as its largest
/// count, with the fastest backend available.
///
/// The result equals (`==` on every `f32`) what [`skin`] gives on the uncompacted
/// influences for every vertex whose dropped weights were zero and whose palette
/// entries are finite, and is bit-identical across backends; the module documentation
/// of [`crate::compact`] says where the bits can differ from [`skin`]'s.
///
/// # Errors
/// As [`skin`]. Nothing is written on error.
///
/// # Example
/// ```
/// use skinning::*;
/// let palette = [JointMatrix::IDENTITY; 3];
/// // Two slots; the first vertex uses only slot 1.
/// let (j0, w0) = ([0u8, 1], [0.0f32, 0.25]);
/// let (j1, w1) = ([2u8, 2], [1.0f32, 0.75]);
/// let infl = Influences::new(&[&j0, &j1], &[&w0, &w1], 3, WeightSumPolicy::DEFAULT)?;
/// let compact = CompactBuffer::new(&infl);
/// assert_eq!(compact.counts(), [1, 2]);
/// let (x, y, z) = ([1.0f32, 2.0], [0.0f32; 2], [0.0f32; 2]);
/// let (mut ox, mut oy, mut oz) = ([0.0f32; 2], [0.0f32; 2], [0.0f32; 2]);
/// skin_compact(
///     &palette,
///     &compact.view(),
///     &SkinInput::new(Vec3Planes::new(&x, &y, &z)?),
///     &mut SkinOutput::new(Vec3PlanesMut::new(&mut ox, &mut oy, &mut oz)?),
///     SkinOptions::default(),
/// )?;
/// assert_eq!(ox, x);
/// # Ok::<(), skinning::Error>(())
/// ```
pub fn skin_compact<P: PaletteEntry, J: JointIndex, W: Weight>(
    palette: &[P],
    influences: &CompactInfluences<'_, J, W>,
    input: &SkinInput<'_>,
    output: &mut SkinOutput<'_>,
    options: SkinOptions,
) -> Result<(), Error> {
    Backend::detect().skin_compact(palette, influences, input, output, options)
}

/// Validates a call and bundles it into a [`Job`]. Every check happens here, before
/// any output is touched.
pub(crate) fn job<'a, J: JointIndex, W: Weight>(
    palette: PaletteRef<'a>,
    influences: &Influences<'a, J, W>,
    input: &SkinInput<'a>,
    output: &'a mut SkinOutput<'_>,
    options: SkinOptions,
) -> Result<Job<'a, J, W>, Error> {
    job_to(palette, influences, input, Dest::Planes(output), options)
}

/// Where a [`Job`] writes: output planes, or records (interleaved vertices, whose
/// buffers the caller has checked) with the streams they hold and whether a box is
/// wanted.
pub(crate) enum Dest<'a, 'o> {
    Planes(&'a mut SkinOutput<'o>),
    Records { records: Records<'a>, normals: bool, tangents: bool, bounds: bool },
}

/// [`job`] for either destination.
pub(crate) fn job_to<'a, J: JointIndex, W: Weight>(
    palette: PaletteRef<'a>,
    influences: &Influences<'a, J, W>,
    input: &SkinInput<'a>,
    dest: Dest<'a, '_>,
    options: SkinOptions,
) -> Result<Job<'a, J, W>, Error> {
    let n = influences.len();
    check_len(Stream::Positions, n, input.positions.len())?;
    if let Dest::Planes(o) = &dest {
        check_len(Stream::OutPositions, n, o.positions.len())?;
    }
    // A given input stream is checked even when its output is off: a wrong length is a
    // bug in the caller's data either way.
    if let Some(i) = &input.normals {
        check_len(Stream::Normals, n, i.len())?;
    }
    if let Some(i) = &input.tangents {
        check_len(Stream::Tangents, n, i.len())?;
    }
    let (out_n, out_t) = match &dest {
        Dest::Planes(o) => {
            (o.normals.as_ref().map(|o| o.len()), o.tangents.as_ref().map(|o| o.len()))
        }
        Dest::Records { normals, tangents, .. } => (normals.then_some(n), tangents.then_some(n)),
    };
    let nrm = match (out_n, &input.normals) {
        (None, _) => None,
        (Some(_), None) => return Err(Error::MissingInput { stream: Stream::Normals }),
        (Some(len), Some(i)) => {
            check_len(Stream::OutNormals, n, len)?;
            Some(i.planes())
        }
    };
    let tan = match (out_t, &input.tangents) {
        (None, _) => None,
        (Some(_), None) => return Err(Error::MissingInput { stream: Stream::Tangents }),
        (Some(len), Some(i)) => {
            check_len(Stream::OutTangents, n, len)?;
            let [x, y, z] = i.xyz().planes();
            Some([x, y, z, i.w()])
        }
    };
    if let Some(max_joint) = influences.max_joint()
        && max_joint as usize >= palette.len()
    {
        return Err(Error::PaletteTooShort { max_joint, palette_len: palette.len() });
    }
    let mut joints: [&[J]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
    let mut weights: [&[W]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
    joints[..influences.slots()].copy_from_slice(influences.joint_planes());
    weights[..influences.slots()].copy_from_slice(influences.weight_planes());
    let (out_pos, out_nrm, out_tan, bounds, records) = match dest {
        Dest::Planes(SkinOutput { positions, normals, tangents, bounds }) => (
            positions.planes_mut(),
            normals.as_mut().map(|o| o.planes_mut()),
            tangents.as_mut().map(|o| o.planes_mut()),
            bounds.is_some(),
            None,
        ),
        Dest::Records { records, bounds, .. } => {
            ([&mut [][..], &mut [], &mut []], None, None, bounds, Some(records))
        }
    };
    Ok(Job {
        palette,
        joints,
        weights,
        slots: influences.slots(),
        counts: None,
        len: n,
        renormalize: options.renormalize,
        pos: input.positions.planes(),
        nrm,
        tan,
        out_pos,
        out_nrm,
        out_tan,
        bounds: bounds.then_some(Aabb::EMPTY),
        records,
    })
}

/// Validates a call for a backend already found available, runs it through `runner`
/// and writes the box it returns if one was asked for.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_validated<J: JointIndex, W: Weight>(
    token: Token,
    palette: PaletteRef<'_>,
    influences: &Influences<'_, J, W>,
    counts: Option<&[u8]>,
    input: &SkinInput<'_>,
    output: &mut SkinOutput<'_>,
    options: SkinOptions,
    runner: impl FnOnce(Token, Job<'_, J, W>) -> Option<Aabb>,
) -> Result<(), Error> {
    let mut job = job(palette, influences, input, output, options)?;
    job.counts = counts;
    let bounds = runner(token, job);
    if let (Some(out), Some(b)) = (&mut output.bounds, bounds) {
        **out = b.canonical();
    }
    Ok(())
}

fn is_compiled(b: Backend) -> bool {
    match b {
        Backend::Scalar => true,
        Backend::Sse2 | Backend::Avx2 | Backend::Avx512 => cfg!(target_arch = "x86_64"),
        Backend::Neon => cfg!(target_arch = "aarch64"),
        Backend::Simd128 => cfg!(all(target_arch = "wasm32", target_feature = "simd128")),
        Backend::Portable => cfg!(feature = "nightly"),
    }
}

fn is_available(b: Backend) -> bool {
    b.token().is_ok()
}

/// A backend found available: its proof token, so running it detects nothing again
/// (the check happens once per call, in [`Backend::skin_counted`]).
#[derive(Clone, Copy, Debug)]
pub(crate) enum Token {
    Scalar,
    #[cfg(target_arch = "x86_64")]
    Sse2(x86_64::Sse2),
    #[cfg(target_arch = "x86_64")]
    Avx2(x86_64::Avx2),
    #[cfg(target_arch = "x86_64")]
    Avx512(x86_64::Avx512),
    #[cfg(target_arch = "aarch64")]
    Neon(neon::Neon),
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    Simd128(simd128::Simd128),
    #[cfg(feature = "nightly")]
    Portable(portable::Portable),
}

impl Backend {
    /// The backend's token, or [`Error::BackendUnavailable`] if it cannot run here.
    pub(crate) fn token(self) -> Result<Token, Error> {
        let token = match self {
            Backend::Scalar => Some(Token::Scalar),
            #[cfg(target_arch = "x86_64")]
            Backend::Sse2 => x86_64::Sse2::new().map(Token::Sse2),
            #[cfg(target_arch = "x86_64")]
            Backend::Avx2 => x86_64::Avx2::new().map(Token::Avx2),
            #[cfg(target_arch = "x86_64")]
            Backend::Avx512 => x86_64::Avx512::new().map(Token::Avx512),
            #[cfg(target_arch = "aarch64")]
            Backend::Neon => neon::Neon::new().map(Token::Neon),
            #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
            Backend::Simd128 => simd128::Simd128::new().map(Token::Simd128),
            #[cfg(feature = "nightly")]
            Backend::Portable => portable::Portable::new().map(Token::Portable),
            #[allow(unreachable_patterns)]
            _ => None,
        };
        token.ok_or(Error::BackendUnavailable { backend: self.name() })
    }
}

/// The preferred backend, computed without caching.
fn detect_uncached() -> Backend {
    // Fastest first; the portable backend is opt-in only (never preferred over the
    // native one it compiles down to).
    const ORDER: [Backend; 5] =
        [Backend::Avx512, Backend::Avx2, Backend::Sse2, Backend::Neon, Backend::Simd128];
    for b in ORDER {
        if is_available(b) {
            return b;
        }
    }
    Backend::Scalar
}

/// With `std` on x86_64 the CPU is asked once and the answer kept in an atomic: one
/// relaxed load per call afterwards. Elsewhere the answer is a compile-time constant.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
fn detect() -> Backend {
    use core::sync::atomic::{AtomicU8, Ordering};
    static CACHE: AtomicU8 = AtomicU8::new(u8::MAX);
    let c = CACHE.load(Ordering::Relaxed);
    if let Some(&b) = Backend::ALL.get(usize::from(c)) {
        return b;
    }
    let b = detect_uncached();
    let i = Backend::ALL.iter().position(|&x| x == b).unwrap_or(0);
    CACHE.store(i as u8, Ordering::Relaxed);
    b
}

#[cfg(not(all(feature = "std", target_arch = "x86_64")))]
fn detect() -> Backend {
    detect_uncached()
}

/// One job on the calling thread; its box.
pub(crate) fn run_one<J: JointIndex, W: Weight>(t: Token, mut job: Job<'_, J, W>) -> Option<Aabb> {
    if job.len > 0 {
        run(t, &mut job);
    }
    job.bounds
}

/// Runs a backend on a job of any joint and weight type through the kernels of one
/// type pair, `u16` joints and `f32` weights ([`native`]): such a job directly, any
/// other in pieces of `STAGE / slots` vertices whose joints are widened and weights
/// dequantised into stack arrays first ([`staged`]).
///
/// One type pair instead of six is a sixth of the kernel instances (the library's
/// release build went from 77 to 15 s, ARCHITECTURE.md's "Monomorphisation"), and none
/// of them is compiled outside this crate: the public entry points are generic, but
/// what they instantiate in a caller's crate is this function and the staging loop, not
/// the kernels.
fn run<J: JointIndex, W: Weight>(t: Token, job: &mut Job<'_, J, W>) {
    if let Some(mut job16) = job.retype::<u16, f32>() {
        native(t, &mut job16);
        let bounds = job16.bounds;
        job.bounds = bounds;
    } else {
        staged(t, job);
    }
}

/// The one non-generic instance: every backend's kernels are compiled here, once.
#[inline(never)]
fn native(t: Token, job: &mut Job<'_, u16, f32>) {
    run_concrete(t, job);
}

/// Slot values staged at once for the types other than `u16` + `f32`: with the padding
/// ([`PAD`]) 16.5 KiB of stack (7.3 KiB on 32-bit targets). A piece holds
/// `STAGE / slots` vertices (rounded down to a multiple of [`GROUP`]), so at every slot
/// count the pieces are long enough that the kernel call each costs is noise beside
/// its vertices.
const STAGE: usize = if cfg!(target_pointer_width = "64") { 2048 } else { 512 };

/// Elements between consecutive staged planes beyond a piece (176 bytes of joints, 352
/// of weights): planes a power of two apart would share their offset within a 4 KiB page,
/// and a load from one would wait on stores to another (ARCHITECTURE.md, "Memory layout
/// sensitivity").
const PAD: usize = 88;

/// A job of `u8` joints or quantised weights, in pieces: each piece's joints widened to
/// `u16` and its weights dequantised to `f32` (`q / MAX`, the contract's step 1,
/// correctly rounded: the bits the kernel would compute) into stack arrays, then run
/// through [`native`]. Every vertex is independent of the others, and the pieces start
/// on multiples of [`GROUP`], so the pieces give the whole job's bits.
fn staged<J: JointIndex, W: Weight>(t: Token, job: &mut Job<'_, J, W>) {
    let mut joints = [0u16; STAGE + MAX_INFLUENCES * PAD];
    let mut weights = [0.0f32; STAGE + MAX_INFLUENCES * PAD];
    let (n, slots) = (job.len, job.slots.clamp(1, MAX_INFLUENCES));
    // At least one group: STAGE / 8 is 64 (32-bit) or 256 vertices.
    let piece = (STAGE / slots / GROUP * GROUP).max(GROUP);
    let stride = piece + PAD;
    let mut at = 0;
    while at < n {
        let end = n.min(at + piece);
        let m = end - at;
        let mut part = job.range(at, end);
        let plane = |k: usize| k * stride..k * stride + m;
        // A side already of the kernel's type (`u16` joints, `f32` weights) is passed
        // through; only the other is converted.
        let jp = match cast_planes::<J, u16>(part.joints) {
            Some(p) => p,
            None => {
                for (d, s) in joints.chunks_exact_mut(stride).zip(part.joints).take(slots) {
                    for (d, j) in d.iter_mut().zip(s) {
                        // `u8` and `u16` indices: every one fits.
                        *d = j.index() as u16;
                    }
                }
                core::array::from_fn(|k| if k < slots { &joints[plane(k)] } else { &[] })
            }
        };
        let wp = match cast_planes::<W, f32>(part.weights) {
            Some(p) => p,
            None => {
                for (d, s) in weights.chunks_exact_mut(stride).zip(part.weights).take(slots) {
                    dequantize(t, s, &mut d[..m]);
                }
                core::array::from_fn(|k| if k < slots { &weights[plane(k)] } else { &[] })
            }
        };
        let mut job16 = part.with_slot_planes(jp, wp);
        native(t, &mut job16);
        let bounds = job16.bounds;
        job.merge_bounds(bounds);
        at = end;
    }
}

/// Slot planes of type `S` seen as planes of type `T`, if that is the type they have
/// (`None` otherwise): the identity cast, which cannot fail then.
fn cast_planes<S: bytemuck::Pod, T: bytemuck::Pod>(
    p: [&[S]; MAX_INFLUENCES],
) -> Option<[&[T]; MAX_INFLUENCES]> {
    use core::any::TypeId;
    if TypeId::of::<S>() != TypeId::of::<T>() {
        return None;
    }
    let mut out: [&[T]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
    for (d, s) in out.iter_mut().zip(p) {
        *d = bytemuck::try_cast_slice(s).ok()?;
    }
    Some(out)
}

/// Weights as `f32` into `out` with the backend's lanes.
fn dequantize<W: Weight>(t: Token, w: &[W], out: &mut [f32]) {
    match t {
        Token::Scalar => Scalar.dequantize(w, out),
        #[cfg(target_arch = "x86_64")]
        Token::Sse2(t) => t.dequantize(w, out),
        #[cfg(target_arch = "x86_64")]
        Token::Avx2(t) => t.dequantize(w, out),
        #[cfg(target_arch = "x86_64")]
        Token::Avx512(t) => t.dequantize(w, out),
        #[cfg(target_arch = "aarch64")]
        Token::Neon(t) => t.dequantize(w, out),
        #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
        Token::Simd128(t) => t.dequantize(w, out),
        #[cfg(feature = "nightly")]
        Token::Portable(t) => t.dequantize(w, out),
    }
}

/// Runs a backend through its token.
fn run_concrete<J: JointIndex, W: Weight>(t: Token, job: &mut Job<'_, J, W>) {
    match t {
        Token::Scalar => Scalar.skin(job),
        #[cfg(target_arch = "x86_64")]
        Token::Sse2(t) => t.skin(job),
        #[cfg(target_arch = "x86_64")]
        Token::Avx2(t) => t.skin(job),
        #[cfg(target_arch = "x86_64")]
        Token::Avx512(t) => t.skin(job),
        #[cfg(target_arch = "aarch64")]
        Token::Neon(t) => t.skin(job),
        #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
        Token::Simd128(t) => t.skin(job),
        #[cfg(feature = "nightly")]
        Token::Portable(t) => t.skin(job),
    }
}

impl<'a, J: JointIndex, W: Weight> Job<'a, J, W> {
    /// The same job seen with joint type `J2` and weight type `W2`, if those are the
    /// types it has (`None` otherwise). Lets the generic entry points hand a job to a
    /// non-generic function for its concrete types.
    pub(crate) fn retype<J2: JointIndex, W2: Weight>(&mut self) -> Option<Job<'_, J2, W2>> {
        let (joints, weights) = (cast_planes(self.joints)?, cast_planes(self.weights)?);
        Some(self.with_slot_planes(joints, weights))
    }

    /// The same job (streams, palette, options, counts, box) with other joint and weight
    /// planes, of the same length and slot count.
    pub(crate) fn with_slot_planes<'s, J2: JointIndex, W2: Weight>(
        &'s mut self,
        joints: [&'s [J2]; MAX_INFLUENCES],
        weights: [&'s [W2]; MAX_INFLUENCES],
    ) -> Job<'s, J2, W2> {
        let [a, b, c] = &mut self.out_pos;
        let len = self.len;
        Job {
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
            records: self.records.as_mut().map(|r| r.range(0, len)),
        }
    }
}
