//! Skinning calls (LBS and DQS, whole meshes and sub-ranges), the vertex stream structs,
//! bounds, and the backend query and forcing.

use core::ffi::{CStr, c_char};

use skinning::glam::Vec3;
use skinning::{
    Aabb, AnyInfluences, Backend, DualQuat, JointMatrix, PaletteEntry, SkinInput, SkinOptions,
    SkinOutput, Vec3Planes, Vec3PlanesMut, Vec4Planes, Vec4PlanesMut,
};

use crate::influences::skinning_influences;
use crate::raw::{Outputs, check, slice, slice_mut};
use crate::status::*;

/// A skinning backend, one of the `SKINNING_BACKEND_*` constants: an instruction set
/// the kernel is compiled for. All backends give bit-identical results.
pub type skinning_backend = i32;
/// The fastest backend available (`skinning_backend_detect`).
pub const SKINNING_BACKEND_AUTO: i32 = 0;
/// One vertex at a time, portable: the reference.
pub const SKINNING_BACKEND_SCALAR: i32 = 1;
/// x86_64 SSE2, 4 lanes.
pub const SKINNING_BACKEND_SSE2: i32 = 2;
/// x86_64 AVX2, 8 lanes.
pub const SKINNING_BACKEND_AVX2: i32 = 3;
/// x86_64 AVX-512F, 16 lanes.
pub const SKINNING_BACKEND_AVX512: i32 = 4;
/// aarch64 NEON, 4 lanes.
pub const SKINNING_BACKEND_NEON: i32 = 5;
/// wasm32 simd128, 4 lanes.
pub const SKINNING_BACKEND_SIMD128: i32 = 6;
/// `core::simd` (a nightly build of the crate only), 8 lanes.
pub const SKINNING_BACKEND_PORTABLE: i32 = 7;

/// Flags of a skinning call: `SKINNING_FLAG_*` constants or-ed together (0 for none).
pub type skinning_flags = u32;
/// Rescale skinned normals and tangent xyz to unit length.
pub const SKINNING_FLAG_RENORMALIZE: u32 = 1;

/// One LBS palette entry, the kernel's layout: the skinning matrix `K = C·B⁻¹` as three
/// rows `[K_r0, K_r1, K_r2, t_r]` (x' = row · (x, y, z, 1)), then the affine bottom row;
/// 64 bytes (one cache line), 64-byte aligned: allocate palettes with
/// `aligned_alloc(64, …)` or declare them with this type.
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct skinning_joint_matrix {
    /// Row r is `[K_r0, K_r1, K_r2, t_r]`.
    pub rows: [[f32; 4]; 3],
    /// `0 0 0 1` when the library writes it; never used (it makes an entry one cache
    /// line, so no palette load splits two).
    pub bottom: [f32; 4],
}

/// One DQS palette entry, the kernel's layout: the rotation quaternion `real` and
/// `dual = ½ (t, 0) · real`, each `[x, y, z, w]`; 32 bytes, 16-byte aligned.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct skinning_dual_quat {
    /// The rotation quaternion `[x, y, z, w]`.
    pub real: [f32; 4],
    /// `½ (t, 0) · real`, `[x, y, z, w]`.
    pub dual: [f32; 4],
}

const _: () = assert!(size_of::<skinning_joint_matrix>() == size_of::<JointMatrix>());
const _: () = assert!(align_of::<skinning_joint_matrix>() == align_of::<JointMatrix>());
const _: () = assert!(size_of::<skinning_dual_quat>() == size_of::<DualQuat>());
const _: () = assert!(align_of::<skinning_dual_quat>() == align_of::<DualQuat>());

/// The C palette element of each crate palette element.
pub(crate) trait CPalette: bytemuck::Pod {
    type Rust: PaletteEntry;
}
impl CPalette for skinning_joint_matrix {
    type Rust = JointMatrix;
}
impl CPalette for skinning_dual_quat {
    type Rust = DualQuat;
}

/// An axis-aligned box of skinned positions: `min` and `max` corners. The empty box is
/// `min = +∞`, `max = −∞` (`skinning_aabb_empty`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct skinning_aabb {
    /// The smallest x, y and z.
    pub min: [f32; 3],
    /// The largest x, y and z.
    pub max: [f32; 3],
}

impl From<Aabb> for skinning_aabb {
    fn from(b: Aabb) -> Self {
        Self { min: b.min.to_array(), max: b.max.to_array() }
    }
}

impl From<skinning_aabb> for Aabb {
    fn from(b: skinning_aabb) -> Self {
        Aabb { min: Vec3::from_array(b.min), max: Vec3::from_array(b.max) }
    }
}

/// Three `float` planes of `len` elements each (x, y, z), read.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct skinning_vec3_planes {
    /// x of every vertex.
    pub x: *const f32,
    /// y of every vertex.
    pub y: *const f32,
    /// z of every vertex.
    pub z: *const f32,
    /// Elements in each plane.
    pub len: usize,
}

/// Four `float` planes of `len` elements each (x, y, z and the tangent handedness w),
/// read.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct skinning_vec4_planes {
    /// x of every vertex.
    pub x: *const f32,
    /// y of every vertex.
    pub y: *const f32,
    /// z of every vertex.
    pub z: *const f32,
    /// w of every vertex.
    pub w: *const f32,
    /// Elements in each plane.
    pub len: usize,
}

/// Three `float` planes of `len` elements each, written.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct skinning_vec3_planes_mut {
    /// x of every vertex.
    pub x: *mut f32,
    /// y of every vertex.
    pub y: *mut f32,
    /// z of every vertex.
    pub z: *mut f32,
    /// Elements in each plane.
    pub len: usize,
}

/// Four `float` planes of `len` elements each, written (w is copied from the input).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct skinning_vec4_planes_mut {
    /// x of every vertex.
    pub x: *mut f32,
    /// y of every vertex.
    pub y: *mut f32,
    /// z of every vertex.
    pub z: *mut f32,
    /// w of every vertex.
    pub w: *mut f32,
    /// Elements in each plane.
    pub len: usize,
}

/// The bind-pose streams of a mesh. Positions are required; a normal or tangent stream
/// whose pointers are all NULL is absent. Input normals and tangents are read only
/// when their output is given, but their lengths are checked whenever they are present.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct skinning_input {
    /// Bind-pose positions.
    pub positions: skinning_vec3_planes,
    /// Bind-pose normals (all NULL: none).
    pub normals: skinning_vec3_planes,
    /// Bind-pose tangents, xyz and handedness w (all NULL: none).
    pub tangents: skinning_vec4_planes,
}

/// Where skinned streams go. A stream is skinned exactly when its output is given (its
/// pointers not all NULL), so leaving normals or tangents out switches them off. None
/// may overlap another output or any input.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct skinning_output {
    /// Skinned positions.
    pub positions: skinning_vec3_planes_mut,
    /// Skinned normals (all NULL: off; needs input normals).
    pub normals: skinning_vec3_planes_mut,
    /// Skinned tangents, w copied (all NULL: off; needs input tangents).
    pub tangents: skinning_vec4_planes_mut,
    /// If not NULL, a successful call sets `*bounds` to the box of the positions it
    /// wrote (NaN components skipped, zero bounds `+0.0`, `skinning_aabb_empty()` when
    /// there are none). Untouched on error.
    pub bounds: *mut skinning_aabb,
}

/// The names of a stream's planes, for error details.
struct Names {
    stream: skinning_stream,
    planes: [&'static CStr; 4],
}

const IN_POSITIONS: Names = Names {
    stream: SKINNING_STREAM_POSITIONS,
    planes: [c"input.positions.x", c"input.positions.y", c"input.positions.z", c""],
};
const IN_NORMALS: Names = Names {
    stream: SKINNING_STREAM_NORMALS,
    planes: [c"input.normals.x", c"input.normals.y", c"input.normals.z", c""],
};
const IN_TANGENTS: Names = Names {
    stream: SKINNING_STREAM_TANGENTS,
    planes: [c"input.tangents.x", c"input.tangents.y", c"input.tangents.z", c"input.tangents.w"],
};
const OUT_POSITIONS: Names = Names {
    stream: SKINNING_STREAM_OUT_POSITIONS,
    planes: [c"output.positions.x", c"output.positions.y", c"output.positions.z", c""],
};
const OUT_NORMALS: Names = Names {
    stream: SKINNING_STREAM_OUT_NORMALS,
    planes: [c"output.normals.x", c"output.normals.y", c"output.normals.z", c""],
};
const OUT_TANGENTS: Names = Names {
    stream: SKINNING_STREAM_OUT_TANGENTS,
    planes: [
        c"output.tangents.x",
        c"output.tangents.y",
        c"output.tangents.z",
        c"output.tangents.w",
    ],
};

/// A stream as pointers, a length and names: what the checks and the slicing need.
struct Raw<T, const N: usize> {
    planes: [*const T; N],
    len: usize,
    names: &'static Names,
}

impl<T, const N: usize> Raw<T, N> {
    /// Whether an optional stream is given: unless all its pointers are NULL.
    fn given(&self) -> bool {
        self.planes.iter().any(|p| !p.is_null())
    }

    /// Checks each plane's pointer for `len` elements.
    fn check(&self) -> Result<(), Fault> {
        for (p, name) in self.planes.iter().zip(self.names.planes) {
            check(*p, self.len, name)?;
        }
        Ok(())
    }

    /// Records the planes as outputs (after [`Raw::check`]).
    fn add_to(&self, outputs: &mut Outputs) -> Result<(), Fault> {
        for (p, name) in self.planes.iter().zip(self.names.planes) {
            outputs.add(*p, self.len, name)?;
        }
        Ok(())
    }

    /// Checks the planes, inputs, against the outputs (after [`Raw::check`]).
    fn check_against(&self, outputs: &Outputs) -> Result<(), Fault> {
        for (p, name) in self.planes.iter().zip(self.names.planes) {
            outputs.check(*p, self.len, name)?;
        }
        Ok(())
    }

    /// The stream's planes and length, cut to `range` if there is one: a stream too
    /// short for the range is `RangeOutOfBounds`, naming it.
    fn cut(
        &self,
        range: Option<&core::ops::Range<usize>>,
    ) -> Result<([*const T; N], usize), Failure> {
        let Some(range) = range else { return Ok((self.planes, self.len)) };
        if range.end > self.len {
            let (start, end, len) = (range.start, range.end, self.len);
            return Err(Failure::Rust(
                skinning::Error::RangeOutOfBounds { start, end, len },
                Some(self.names.stream),
            ));
        }
        Ok((self.planes.map(|p| p.wrapping_add(range.start)), range.len()))
    }
}

/// Slices of `len` floats at each pointer.
///
/// # Safety
/// Each pointer passed [`slice`]'s checks for at least `len` floats (so making the
/// slice cannot fail: the empty fallback is unreachable), and the floats stay valid and
/// unwritten by anyone else for `'a`.
unsafe fn planes<'a, const N: usize>((p, len): ([*const f32; N], usize)) -> [&'a [f32]; N] {
    // SAFETY: the caller's contract.
    p.map(|p| unsafe { slice(p, len, c"") }.unwrap_or(&[]))
}

/// Mutable slices of `len` floats at each pointer.
///
/// # Safety
/// As [`planes`], and nothing else reads or writes the floats for `'a`.
unsafe fn planes_mut<'a, const N: usize>((p, len): ([*const f32; N], usize)) -> [&'a mut [f32]; N] {
    // SAFETY: the caller's contract.
    p.map(|p| unsafe { slice_mut(p as *mut f32, len, c"") }.unwrap_or(&mut []))
}

/// A C input as raw streams (optional ones `None` when absent).
#[allow(clippy::type_complexity)]
fn raw_input(i: &skinning_input) -> (Raw<f32, 3>, Option<Raw<f32, 3>>, Option<Raw<f32, 4>>) {
    let p = Raw {
        planes: [i.positions.x, i.positions.y, i.positions.z],
        len: i.positions.len,
        names: &IN_POSITIONS,
    };
    let n = Raw {
        planes: [i.normals.x, i.normals.y, i.normals.z],
        len: i.normals.len,
        names: &IN_NORMALS,
    };
    let t = &i.tangents;
    let t = Raw { planes: [t.x, t.y, t.z, t.w], len: t.len, names: &IN_TANGENTS };
    (p, n.given().then_some(n), t.given().then_some(t))
}

/// A C output as raw streams.
#[allow(clippy::type_complexity)]
fn raw_output(o: &skinning_output) -> (Raw<f32, 3>, Option<Raw<f32, 3>>, Option<Raw<f32, 4>>) {
    let c = |p: *mut f32| p as *const f32;
    let q = &o.positions;
    let p = Raw { planes: [c(q.x), c(q.y), c(q.z)], len: q.len, names: &OUT_POSITIONS };
    let q = &o.normals;
    let n = Raw { planes: [c(q.x), c(q.y), c(q.z)], len: q.len, names: &OUT_NORMALS };
    let q = &o.tangents;
    let t = Raw { planes: [c(q.x), c(q.y), c(q.z), c(q.w)], len: q.len, names: &OUT_TANGENTS };
    (p, n.given().then_some(n), t.given().then_some(t))
}

/// The backend a C value names (`None` for `SKINNING_BACKEND_AUTO`).
fn backend(value: skinning_backend) -> Result<Option<Backend>, Fault> {
    match value {
        SKINNING_BACKEND_AUTO => Ok(None),
        v => usize::try_from(v - 1)
            .ok()
            .and_then(|i| Backend::ALL.get(i).copied())
            .map(Some)
            .ok_or(Fault::InvalidEnum { argument: c"backend", value: v as u32 }),
    }
}

/// The C value of a backend.
fn backend_value(b: Backend) -> skinning_backend {
    Backend::ALL.iter().position(|&x| x == b).map_or(SKINNING_BACKEND_SCALAR, |i| i as i32 + 1)
}

/// A backend's name as a static C string.
pub(crate) fn backend_c_name(b: Backend) -> &'static CStr {
    match b {
        Backend::Scalar => c"scalar",
        Backend::Sse2 => c"sse2",
        Backend::Avx2 => c"avx2",
        Backend::Avx512 => c"avx512",
        Backend::Neon => c"neon",
        Backend::Simd128 => c"simd128",
        Backend::Portable => c"portable",
    }
}

/// One skinning call, whole (`range` `None`) or on vertices `first..first + count`.
///
/// # Safety
/// The contract of the exported skinning functions.
#[allow(clippy::too_many_arguments)]
unsafe fn skin_c<P: CPalette>(
    palette: *const P,
    palette_len: usize,
    influences: *const skinning_influences,
    input: *const skinning_input,
    output: *const skinning_output,
    range: Option<(usize, usize)>,
    backend_value: skinning_backend,
    flags: skinning_flags,
) -> Result<(), Failure> {
    // SAFETY: each is NULL or points to the caller's struct (the contract).
    let (infl, input, output) = unsafe { (influences.as_ref(), input.as_ref(), output.as_ref()) };
    let infl = infl.ok_or(Fault::Null { argument: c"influences" })?;
    let input = input.ok_or(Fault::Null { argument: c"input" })?;
    let output = output.ok_or(Fault::Null { argument: c"output" })?;
    let forced = backend(backend_value)?;
    if flags & !SKINNING_FLAG_RENORMALIZE != 0 {
        return Err(Fault::InvalidEnum { argument: c"flags", value: flags }.into());
    }
    let options = SkinOptions::default().with_renormalize(flags & SKINNING_FLAG_RENORMALIZE != 0);
    // SAFETY: the caller keeps the planes `infl` was filled from alive (the contract).
    let view = unsafe { infl.view() }.ok_or(Fault::Uninitialized { argument: c"influences" })?;

    // Every pointer of the call is checked before the first slice is made; then the
    // outputs are proven disjoint from each other and from everything the call reads.
    check(palette, palette_len, c"palette")?;
    let (ip, inn, it) = raw_input(input);
    let (op, on, ot) = raw_output(output);
    ip.check()?;
    inn.as_ref().map(Raw::check).transpose()?;
    it.as_ref().map(Raw::check).transpose()?;
    op.check()?;
    on.as_ref().map(Raw::check).transpose()?;
    ot.as_ref().map(Raw::check).transpose()?;
    if !output.bounds.is_null() {
        check(output.bounds as *const skinning_aabb, 1, c"output.bounds")?;
    }
    let mut outputs = Outputs::new();
    op.add_to(&mut outputs)?;
    on.as_ref().map(|s| s.add_to(&mut outputs)).transpose()?;
    ot.as_ref().map(|s| s.add_to(&mut outputs)).transpose()?;
    outputs.add(output.bounds, 1, c"output.bounds")?;
    outputs.check(palette, palette_len, c"palette")?;
    ip.check_against(&outputs)?;
    inn.as_ref().map(|s| s.check_against(&outputs)).transpose()?;
    it.as_ref().map(|s| s.check_against(&outputs)).transpose()?;
    check_influences(&outputs, &view)?;

    // The views: for a sub-range, each stream is cut to it before any slice exists, so
    // that calls on disjoint ranges of the same buffers never hold overlapping slices.
    let sliced;
    let (view, range) = match range {
        None => (&view, None),
        Some((first, count)) => {
            let end = first.checked_add(count).ok_or(Fault::RangeOverflow { first, count })?;
            sliced = slice_any(&view, first..end).map_err(about(SKINNING_STREAM_INFLUENCES))?;
            (&sliced, Some(first..end))
        }
    };
    let range = range.as_ref();
    // For this and every `planes`/`planes_mut` below: each pointer passed the checks
    // above for its stream's whole length, and a cut is a sub-range of it; outputs
    // overlap nothing else; the caller keeps all of them valid, and unwritten by
    // anyone else, for the call (the contract).
    // SAFETY: checked pointers, sub-ranges, no overlap, the contract (just above).
    let [x, y, z] = unsafe { planes(ip.cut(range)?) };
    let mut sin = SkinInput::new(Vec3Planes::new(x, y, z)?);
    if let Some(s) = &inn {
        // SAFETY: as above.
        let [x, y, z] = unsafe { planes(s.cut(range)?) };
        sin = sin.with_normals(Vec3Planes::new(x, y, z)?);
    }
    if let Some(s) = &it {
        // SAFETY: as above.
        let [x, y, z, w] = unsafe { planes(s.cut(range)?) };
        sin = sin.with_tangents(Vec4Planes::new(x, y, z, w)?);
    }
    // SAFETY: as above.
    let [x, y, z] = unsafe { planes_mut(op.cut(range)?) };
    let mut sout = SkinOutput::new(Vec3PlanesMut::new(x, y, z)?);
    if let Some(s) = &on {
        // SAFETY: as above.
        let [x, y, z] = unsafe { planes_mut(s.cut(range)?) };
        sout = sout.with_normals(Vec3PlanesMut::new(x, y, z)?);
    }
    if let Some(s) = &ot {
        // SAFETY: as above.
        let [x, y, z, w] = unsafe { planes_mut(s.cut(range)?) };
        sout = sout.with_tangents(Vec4PlanesMut::new(x, y, z, w)?);
    }
    // The box goes to a local and is copied out after the call succeeded.
    let mut bounds = Aabb::EMPTY;
    if !output.bounds.is_null() {
        sout = sout.with_bounds(&mut bounds);
    }
    // SAFETY: checked above (non-NULL, aligned, valid by the contract).
    let palette = unsafe { slice(palette, palette_len, c"palette") }?;
    // Same size and alignment (asserted at compile time): the cast cannot fail.
    let palette: &[P::Rust] = bytemuck::try_cast_slice(palette).map_err(|_| Failure::Panic)?;
    match forced {
        None => skinning::skin_any(palette, view, &sin, &mut sout, options)?,
        Some(b) => b.skin_any(palette, view, &sin, &mut sout, options)?,
    }
    if !output.bounds.is_null() {
        // SAFETY: checked non-NULL and aligned, disjoint from every other buffer; no
        // reference to it exists.
        unsafe { output.bounds.write(bounds.into()) };
    }
    Ok(())
}

/// Checks the influences' planes (read) against the outputs.
fn check_influences(outputs: &Outputs, view: &AnyInfluences<'_>) -> Result<(), Fault> {
    struct Check<'r>(&'r Outputs);
    impl skinning::InfluencesVisitor for Check<'_> {
        type Output = Result<(), Fault>;
        fn visit<J: skinning::JointIndex, W: skinning::Weight>(
            self,
            i: &skinning::Influences<'_, J, W>,
        ) -> Result<(), Fault> {
            for p in i.joint_planes() {
                self.0.check(p.as_ptr(), p.len(), c"influences (a joint plane)")?;
            }
            for p in i.weight_planes() {
                self.0.check(p.as_ptr(), p.len(), c"influences (a weight plane)")?;
            }
            Ok(())
        }
    }
    view.visit(Check(outputs))
}

/// Vertices `range` of run-time-typed influences (the crate's `Influences::slice`).
fn slice_any<'a>(
    view: &AnyInfluences<'a>,
    range: core::ops::Range<usize>,
) -> Result<AnyInfluences<'a>, skinning::Error> {
    Ok(match view {
        AnyInfluences::U8F32(i) => AnyInfluences::U8F32(i.slice(range)?),
        AnyInfluences::U8Unorm8(i) => AnyInfluences::U8Unorm8(i.slice(range)?),
        AnyInfluences::U8Unorm16(i) => AnyInfluences::U8Unorm16(i.slice(range)?),
        AnyInfluences::U16F32(i) => AnyInfluences::U16F32(i.slice(range)?),
        AnyInfluences::U16Unorm8(i) => AnyInfluences::U16Unorm8(i.slice(range)?),
        AnyInfluences::U16Unorm16(i) => AnyInfluences::U16Unorm16(i.slice(range)?),
    })
}

/// Linear blend skinning of every vertex: `x = Σ_k w_k · K[j_k] · X` with the
/// `palette_len` matrices at `palette`, through `backend` (`SKINNING_BACKEND_AUTO`: the
/// fastest available), `flags` from `SKINNING_FLAG_*`. No allocation; on error nothing
/// is written.
///
/// Errors, in the order checked: `SKINNING_ERROR_NULL_POINTER` (`influences`, `input`,
/// `output`), `SKINNING_ERROR_INVALID_ENUM` (`backend`, `flags`),
/// `SKINNING_ERROR_UNINITIALIZED`, then for the palette, the input streams, the
/// outputs and the box `SKINNING_ERROR_NULL_POINTER` / `SKINNING_ERROR_MISALIGNED` /
/// `SKINNING_ERROR_SIZE_OVERFLOW`, `SKINNING_ERROR_OVERLAP`, then the crate's checks:
/// `SKINNING_ERROR_BACKEND_UNAVAILABLE` (a forced backend),
/// `SKINNING_ERROR_LENGTH_MISMATCH` (a stream's length is not the influences' vertex
/// count: positions, output positions, input normals, input tangents, then output
/// normals and tangents), `SKINNING_ERROR_MISSING_INPUT`, and last
/// `SKINNING_ERROR_PALETTE_TOO_SHORT`.
///
/// # Safety
/// `palette` points to `palette_len` entries (or anything if 0); `influences` to a
/// struct filled by `skinning_influences_init` whose planes are alive and unmodified;
/// `input` and `output` to structs whose non-NULL plane pointers each point to `len`
/// floats, the output ones writable; `output.bounds` NULL or writable; `info` NULL or
/// writable. None of them is written by another thread during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skinning_skin_lbs(
    palette: *const skinning_joint_matrix,
    palette_len: usize,
    influences: *const skinning_influences,
    input: *const skinning_input,
    output: *const skinning_output,
    backend: skinning_backend,
    flags: skinning_flags,
    info: *mut skinning_error_info,
) -> skinning_status {
    // SAFETY: this function's contract is `skin_c`'s.
    entry(info, || unsafe {
        skin_c(palette, palette_len, influences, input, output, None, backend, flags)
    })
}

/// Dual quaternion skinning of every vertex with the `palette_len` dual quaternions at
/// `palette` (from `skinning_dual_quats_from_matrices`); otherwise exactly
/// `skinning_skin_lbs`: the same streams, flags, backends, checks and errors.
///
/// # Safety
/// As `skinning_skin_lbs`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skinning_skin_dqs(
    palette: *const skinning_dual_quat,
    palette_len: usize,
    influences: *const skinning_influences,
    input: *const skinning_input,
    output: *const skinning_output,
    backend: skinning_backend,
    flags: skinning_flags,
    info: *mut skinning_error_info,
) -> skinning_status {
    // SAFETY: this function's contract is `skin_c`'s.
    entry(info, || unsafe {
        skin_c(palette, palette_len, influences, input, output, None, backend, flags)
    })
}

/// `skinning_skin_lbs` on vertices `first .. first + count` only: every stream (the
/// influences, each input and each output) describes the whole mesh and is cut to the
/// range, which is read and written in place; nothing outside it is touched, and
/// `output.bounds` gets the box of the range. The result is bit-identical to the same
/// vertices of a whole call, on every backend; cut on multiples of 16 so that every
/// piece but the last runs whole SIMD blocks. Calls on disjoint ranges of the same
/// buffers may run on different threads at once (each with its own `bounds`, merged
/// afterwards with `skinning_aabb_merge`).
///
/// Errors: as `skinning_skin_lbs`, except that a stream too short for the range is
/// `SKINNING_ERROR_RANGE_OUT_OF_BOUNDS` (`stream` names it; `SKINNING_STREAM_INFLUENCES`
/// for the influences, checked first), and `first + count` overflowing `size_t` is
/// `SKINNING_ERROR_SIZE_OVERFLOW`.
///
/// # Safety
/// As `skinning_skin_lbs`, for the vertices of the range; other threads may use the
/// rest of the output buffers.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skinning_skin_lbs_range(
    palette: *const skinning_joint_matrix,
    palette_len: usize,
    influences: *const skinning_influences,
    input: *const skinning_input,
    output: *const skinning_output,
    first: usize,
    count: usize,
    backend: skinning_backend,
    flags: skinning_flags,
    info: *mut skinning_error_info,
) -> skinning_status {
    let range = Some((first, count));
    // SAFETY: this function's contract is `skin_c`'s.
    entry(info, || unsafe {
        skin_c(palette, palette_len, influences, input, output, range, backend, flags)
    })
}

/// `skinning_skin_dqs` on vertices `first .. first + count` only, as
/// `skinning_skin_lbs_range`.
///
/// # Safety
/// As `skinning_skin_lbs_range`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skinning_skin_dqs_range(
    palette: *const skinning_dual_quat,
    palette_len: usize,
    influences: *const skinning_influences,
    input: *const skinning_input,
    output: *const skinning_output,
    first: usize,
    count: usize,
    backend: skinning_backend,
    flags: skinning_flags,
    info: *mut skinning_error_info,
) -> skinning_status {
    let range = Some((first, count));
    // SAFETY: this function's contract is `skin_c`'s.
    entry(info, || unsafe {
        skin_c(palette, palette_len, influences, input, output, range, backend, flags)
    })
}

/// The box of no points: `min = +∞`, `max = −∞`.
#[unsafe(no_mangle)]
pub extern "C" fn skinning_aabb_empty() -> skinning_aabb {
    Aabb::EMPTY.into()
}

/// The smallest box containing `a` and `b` (the crate's `Aabb::merge`): the boxes of
/// the pieces of a split mesh merge into the box of the whole, bit for bit.
#[unsafe(no_mangle)]
pub extern "C" fn skinning_aabb_merge(a: skinning_aabb, b: skinning_aabb) -> skinning_aabb {
    Aabb::from(a).merge(Aabb::from(b)).into()
}

/// The backend `SKINNING_BACKEND_AUTO` uses here: the fastest available one (detected
/// once on x86_64, fixed at compile time elsewhere). Never `SKINNING_BACKEND_AUTO`.
#[unsafe(no_mangle)]
pub extern "C" fn skinning_backend_detect() -> skinning_backend {
    backend_value(Backend::detect())
}

/// Whether `backend` can run here (compiled in, and the CPU has it). True for
/// `SKINNING_BACKEND_AUTO`, false for values the header does not define.
#[unsafe(no_mangle)]
pub extern "C" fn skinning_backend_available(backend: skinning_backend) -> bool {
    match self::backend(backend) {
        Ok(None) => true,
        Ok(Some(b)) => b.is_available(),
        Err(_) => false,
    }
}

/// The backend's short lower-case name (`"avx2"`; `"auto"` for
/// `SKINNING_BACKEND_AUTO`), a static string; NULL for values the header does not define.
#[unsafe(no_mangle)]
pub extern "C" fn skinning_backend_name(backend: skinning_backend) -> *const c_char {
    match self::backend(backend) {
        Ok(None) => c"auto".as_ptr(),
        Ok(Some(b)) => backend_c_name(b).as_ptr(),
        Err(_) => core::ptr::null(),
    }
}

/// The version of the library, `"MAJOR.MINOR.PATCH"`, a static string.
#[unsafe(no_mangle)]
pub extern "C" fn skinning_version() -> *const c_char {
    const V: &CStr =
        match CStr::from_bytes_with_nul(concat!(env!("CARGO_PKG_VERSION"), "\0").as_bytes()) {
            Ok(v) => v,
            Err(_) => c"unknown",
        };
    V.as_ptr()
}
