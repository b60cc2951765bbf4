//! Status codes, the error details a call can hand back, and the one entry wrapper every
//! exported function runs in (panics caught, details written only on error).

use core::ffi::{CStr, c_char};
use core::fmt::{self, Write};

use skinning::{Error, Stream};

/// What a call returned: `SKINNING_OK` (0) or one of the `SKINNING_ERROR_*` codes. On
/// any error no output of the call has been written. `skinning_error_message` names
/// each code; a `skinning_error_info` says where it was.
///
/// Codes 1–7 are faults only a C caller can make (a NULL pointer, a value the header
/// does not define, ...). Codes from 16 up are the Rust crate's `skinning::Error`
/// variants, one each, in the crate's order; a few belong to parts of the crate this
/// version of the C API does not expose yet and are never returned (each says so).
pub type skinning_status = i32;

/// The call succeeded.
pub const SKINNING_OK: i32 = 0;
/// A pointer that must not be NULL is NULL (`argument` names it). A NULL pointer
/// is accepted wherever its length is 0, and where a stream is optional.
pub const SKINNING_ERROR_NULL_POINTER: i32 = 1;
/// A pointer is not aligned for its element type: 2 bytes for `uint16_t`, 4 for
/// `float`, 64 for `skinning_joint_matrix`, 16 for `skinning_dual_quat` (`argument`;
/// `expected` the alignment, `found` the address modulo it).
pub const SKINNING_ERROR_MISALIGNED: i32 = 2;
/// A size overflows: `count × element size` does not fit the address space for a
/// pointer + length pair (`argument`, `found` = the count), or `first + count` of a
/// sub-range overflows `size_t` (`vertex` = first, `found` = count). (The crate's `SizeOverflow`, vertices × influences,
/// maps here too: `expected` = vertices, `found` = influences.)
pub const SKINNING_ERROR_SIZE_OVERFLOW: i32 = 3;
/// An enum or flags argument holds a value the header does not define (`argument`;
/// `found` = the value as an unsigned 32-bit number).
pub const SKINNING_ERROR_INVALID_ENUM: i32 = 4;
/// An output buffer overlaps an input or another output (`argument` names the output,
/// `message` both). In-place skinning is not supported.
pub const SKINNING_ERROR_OVERLAP: i32 = 5;
/// The `skinning_influences` was not filled by a successful `skinning_influences_init`.
pub const SKINNING_ERROR_UNINITIALIZED: i32 = 6;
/// A Rust panic was caught at the C boundary. The library is written never to panic:
/// this is a bug, please report it with `message`.
pub const SKINNING_ERROR_PANIC: i32 = 7;
/// A buffer or stream has the wrong length (`stream`; `expected`, `found`).
pub const SKINNING_ERROR_LENGTH_MISMATCH: i32 = 16;
/// The planes of one stream differ in length. Not returned by this API (each stream has
/// one length).
pub const SKINNING_ERROR_PLANE_MISMATCH: i32 = 17;
/// An output stream was given without its input stream (`stream` = the input).
pub const SKINNING_ERROR_MISSING_INPUT: i32 = 18;
/// The slot count is not in 1..=8 (`found`).
pub const SKINNING_ERROR_INFLUENCE_COUNT: i32 = 19;
/// Joint and weight slot counts differ. Not returned by this API (one `slots` field).
pub const SKINNING_ERROR_SLOT_COUNT_MISMATCH: i32 = 20;
/// A vertex names a joint at or past the skeleton's joint count (`vertex`, `slot`,
/// `joint`; `expected` = the joint count).
pub const SKINNING_ERROR_JOINT_OUT_OF_RANGE: i32 = 21;
/// The palette is shorter than the largest joint + 1 (`joint` = the largest joint,
/// `expected` = joint + 1, `found` = the palette length).
pub const SKINNING_ERROR_PALETTE_TOO_SHORT: i32 = 22;
/// A weight is NaN or infinite (`vertex`, `slot`, `value`).
pub const SKINNING_ERROR_WEIGHT_NOT_FINITE: i32 = 23;
/// A weight is negative (`vertex`, `slot`, `value`).
pub const SKINNING_ERROR_WEIGHT_NEGATIVE: i32 = 24;
/// A matrix is not a rotation and translation, so it has no dual quaternion (`joint`;
/// `value` = its deviation from a rotation, NaN if not finite).
pub const SKINNING_ERROR_NOT_RIGID: i32 = 25;
/// A vertex's weights do not sum to 1 within the tolerance (`vertex`; `value` = sum).
pub const SKINNING_ERROR_WEIGHT_SUM: i32 = 26;
/// All of a vertex's weights are zero, with sums checked (`vertex`).
pub const SKINNING_ERROR_ZERO_WEIGHTS: i32 = 27;
/// A parent does not come before its joint: a self or forward reference, or a cycle
/// (`joint`; `found` = the parent).
pub const SKINNING_ERROR_PARENT_ORDER: i32 = 28;
/// A parent index is not a joint of the skeleton (`joint`; `found` = the parent,
/// `expected` = the joint count).
pub const SKINNING_ERROR_PARENT_OUT_OF_RANGE: i32 = 29;
/// More than 65536 joints (`found` = the count, `expected` = the limit).
pub const SKINNING_ERROR_TOO_MANY_JOINTS: i32 = 30;
/// A bind matrix cannot be inverted (`joint`). Not returned by this API (it takes
/// inverse binds).
pub const SKINNING_ERROR_SINGULAR_BIND: i32 = 31;
/// The forced backend cannot run on this CPU or build (`argument` = its name).
pub const SKINNING_ERROR_BACKEND_UNAVAILABLE: i32 = 32;
/// A compacted vertex's influence count is out of range. Not returned by this API
/// (compaction is not exposed yet).
pub const SKINNING_ERROR_COUNT_OUT_OF_RANGE: i32 = 33;
/// A compacted vertex has a weight past its count. Not returned by this API.
pub const SKINNING_ERROR_WEIGHT_BEYOND_COUNT: i32 = 34;
/// A vertex order is not a permutation. Not returned by this API.
pub const SKINNING_ERROR_NOT_A_PERMUTATION: i32 = 35;
/// An index buffer names a missing vertex. Not returned by this API.
pub const SKINNING_ERROR_INDEX_OUT_OF_RANGE: i32 = 36;
/// A sub-range is not within a stream (`stream` = which one, `vertex` = first,
/// `found` = first + count, `expected` = the stream's length).
pub const SKINNING_ERROR_RANGE_OUT_OF_BOUNDS: i32 = 37;
/// Compacted influences cut off a group boundary. Not returned by this API.
pub const SKINNING_ERROR_UNALIGNED_SPLIT: i32 = 38;
/// A vertex buffer attribute goes past the stride. Not returned by this API.
pub const SKINNING_ERROR_ATTRIBUTE_OUTSIDE_STRIDE: i32 = 39;
/// Two vertex buffer attributes overlap. Not returned by this API.
pub const SKINNING_ERROR_ATTRIBUTES_OVERLAP: i32 = 40;
/// An error of the Rust crate that this version of the C API has no code for (a crate
/// newer than the header); `message` says what it is.
pub const SKINNING_ERROR_OTHER: i32 = 63;

/// Which stream an error is about (`skinning_error_info::stream`): one of the
/// `SKINNING_STREAM_*` constants.
pub type skinning_stream = i32;

/// The error names no stream.
pub const SKINNING_STREAM_NONE: i32 = 0;
/// Input positions.
pub const SKINNING_STREAM_POSITIONS: i32 = 1;
/// Input normals.
pub const SKINNING_STREAM_NORMALS: i32 = 2;
/// Input tangents.
pub const SKINNING_STREAM_TANGENTS: i32 = 3;
/// Output positions.
pub const SKINNING_STREAM_OUT_POSITIONS: i32 = 4;
/// Output normals.
pub const SKINNING_STREAM_OUT_NORMALS: i32 = 5;
/// Output tangents.
pub const SKINNING_STREAM_OUT_TANGENTS: i32 = 6;
/// The joint plane of slot `slot`.
pub const SKINNING_STREAM_JOINTS: i32 = 7;
/// The weight plane of slot `slot`.
pub const SKINNING_STREAM_WEIGHTS: i32 = 8;
/// Inverse bind matrices.
pub const SKINNING_STREAM_INVERSE_BINDS: i32 = 9;
/// Local joint transforms.
pub const SKINNING_STREAM_LOCAL_TRANSFORMS: i32 = 10;
/// Model-space (world) joint transforms.
pub const SKINNING_STREAM_WORLD_TRANSFORMS: i32 = 11;
/// The palette.
pub const SKINNING_STREAM_PALETTE: i32 = 12;
/// The influences as a whole (a sub-range past their vertex count).
pub const SKINNING_STREAM_INFLUENCES: i32 = 13;
/// A stream of the Rust crate this version of the C API does not expose (pivots,
/// counts, vertex buffers, ...); `message` names it.
pub const SKINNING_STREAM_OTHER: i32 = 63;

/// Where an error was: filled by a failing call when its `info` argument is not NULL
/// (and left alone by a successful one). Fields that do not apply to the error are
/// `SIZE_MAX` (the `size_t` ones), 0 (`value`) or NULL (`argument`); each
/// `SKINNING_ERROR_*` code says which it fills.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct skinning_error_info {
    /// The code the call returned.
    pub status: skinning_status,
    /// The stream, or `SKINNING_STREAM_NONE`.
    pub stream: skinning_stream,
    /// The vertex (or a range's first vertex).
    pub vertex: usize,
    /// The influence slot.
    pub slot: usize,
    /// The joint.
    pub joint: usize,
    /// The length, count or limit that was expected.
    pub expected: usize,
    /// The length, count or value that was found.
    pub found: usize,
    /// A weight, a weight sum or a rigidity deviation.
    pub value: f32,
    /// The C argument at fault, as a static string such as `"output.normals.y"`, or the
    /// name of an unavailable backend.
    pub argument: *const c_char,
    /// The whole error as one line of text, NUL-terminated (cut to fit).
    pub message: [c_char; 256],
}

/// The static text of a status code: never NULL, never to be freed. Unknown codes get
/// `"unknown status code"`.
#[unsafe(no_mangle)]
pub extern "C" fn skinning_error_message(status: skinning_status) -> *const c_char {
    message(status).as_ptr()
}

/// The text of a code, as a Rust string.
pub(crate) fn message(status: skinning_status) -> &'static CStr {
    match status {
        SKINNING_OK => c"no error",
        SKINNING_ERROR_NULL_POINTER => c"a required pointer is NULL",
        SKINNING_ERROR_MISALIGNED => c"a pointer is not aligned for its element type",
        SKINNING_ERROR_SIZE_OVERFLOW => c"a size or a range end overflows",
        SKINNING_ERROR_INVALID_ENUM => c"an enum or flags argument has an undefined value",
        SKINNING_ERROR_OVERLAP => c"an output buffer overlaps an input or another output",
        SKINNING_ERROR_UNINITIALIZED => {
            c"the influences were not set up by a successful skinning_influences_init"
        }
        SKINNING_ERROR_PANIC => c"internal error: a panic was caught at the C boundary (a bug)",
        SKINNING_ERROR_LENGTH_MISMATCH => c"a buffer or stream has the wrong length",
        SKINNING_ERROR_PLANE_MISMATCH => c"the planes of one stream differ in length",
        SKINNING_ERROR_MISSING_INPUT => c"an output stream was given without its input",
        SKINNING_ERROR_INFLUENCE_COUNT => c"the influence slot count is not in 1..=8",
        SKINNING_ERROR_SLOT_COUNT_MISMATCH => c"joint and weight slot counts differ",
        SKINNING_ERROR_JOINT_OUT_OF_RANGE => c"a vertex names a joint the skeleton does not have",
        SKINNING_ERROR_PALETTE_TOO_SHORT => c"the palette is shorter than the largest joint",
        SKINNING_ERROR_WEIGHT_NOT_FINITE => c"a weight is NaN or infinite",
        SKINNING_ERROR_WEIGHT_NEGATIVE => c"a weight is negative",
        SKINNING_ERROR_NOT_RIGID => c"a matrix is not a rotation and translation",
        SKINNING_ERROR_WEIGHT_SUM => c"a vertex's weights do not sum to 1",
        SKINNING_ERROR_ZERO_WEIGHTS => c"all of a vertex's weights are zero",
        SKINNING_ERROR_PARENT_ORDER => c"a joint's parent does not come before it",
        SKINNING_ERROR_PARENT_OUT_OF_RANGE => c"a joint's parent is not a joint",
        SKINNING_ERROR_TOO_MANY_JOINTS => c"more joints than 16-bit indices can address",
        SKINNING_ERROR_SINGULAR_BIND => c"a bind matrix cannot be inverted",
        SKINNING_ERROR_BACKEND_UNAVAILABLE => c"the backend cannot run on this CPU or build",
        SKINNING_ERROR_COUNT_OUT_OF_RANGE => c"a compacted influence count is out of range",
        SKINNING_ERROR_WEIGHT_BEYOND_COUNT => c"a compacted vertex has a weight past its count",
        SKINNING_ERROR_NOT_A_PERMUTATION => c"a vertex order is not a permutation",
        SKINNING_ERROR_INDEX_OUT_OF_RANGE => c"an index names a vertex that does not exist",
        SKINNING_ERROR_RANGE_OUT_OF_BOUNDS => c"a vertex range is not within the stream",
        SKINNING_ERROR_UNALIGNED_SPLIT => c"compacted influences cut off a group boundary",
        SKINNING_ERROR_ATTRIBUTE_OUTSIDE_STRIDE => c"a vertex attribute goes past the stride",
        SKINNING_ERROR_ATTRIBUTES_OVERLAP => c"two vertex attributes overlap",
        SKINNING_ERROR_OTHER => c"an error this version of the C API has no code for",
        _ => c"unknown status code",
    }
}

/// A fault only the C side can make; `argument` names the argument as the header does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Fault {
    Null { argument: &'static CStr },
    Misaligned { argument: &'static CStr, align: usize, address: usize },
    Overflow { argument: &'static CStr, count: usize },
    RangeOverflow { first: usize, count: usize },
    InvalidEnum { argument: &'static CStr, value: u32 },
    Overlap { output: &'static CStr, other: &'static CStr },
    Uninitialized { argument: &'static CStr },
}

/// Why a call failed: a C-side fault, a crate error (with the stream the C layer knows
/// it was about, when the crate's error does not say), or a caught panic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Failure {
    C(Fault),
    Rust(Error, Option<skinning_stream>),
    Panic,
}

impl From<Fault> for Failure {
    fn from(f: Fault) -> Self {
        Failure::C(f)
    }
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure::Rust(e, None)
    }
}

/// Tags a crate error with the stream it was about (for errors such as
/// `RangeOutOfBounds` that do not name one).
pub(crate) fn about(stream: skinning_stream) -> impl Fn(Error) -> Failure {
    move |e| Failure::Rust(e, Some(stream))
}

/// The C stream code of a crate stream and the slot it names.
fn stream_code(s: Stream) -> (skinning_stream, Option<usize>) {
    match s {
        Stream::Positions => (SKINNING_STREAM_POSITIONS, None),
        Stream::Normals => (SKINNING_STREAM_NORMALS, None),
        Stream::Tangents => (SKINNING_STREAM_TANGENTS, None),
        Stream::OutPositions => (SKINNING_STREAM_OUT_POSITIONS, None),
        Stream::OutNormals => (SKINNING_STREAM_OUT_NORMALS, None),
        Stream::OutTangents => (SKINNING_STREAM_OUT_TANGENTS, None),
        Stream::Joints { slot } => (SKINNING_STREAM_JOINTS, Some(slot)),
        Stream::Weights { slot } => (SKINNING_STREAM_WEIGHTS, Some(slot)),
        Stream::InverseBinds => (SKINNING_STREAM_INVERSE_BINDS, None),
        Stream::LocalTransforms => (SKINNING_STREAM_LOCAL_TRANSFORMS, None),
        Stream::WorldTransforms => (SKINNING_STREAM_WORLD_TRANSFORMS, None),
        Stream::Palette => (SKINNING_STREAM_PALETTE, None),
        _ => (SKINNING_STREAM_OTHER, None),
    }
}

/// The NUL-terminated name of a backend the crate reported unavailable.
fn backend_name(name: &str) -> &'static CStr {
    skinning::Backend::ALL
        .into_iter()
        .find(|b| b.name() == name)
        .map_or(c"unknown", crate::skin::backend_c_name)
}

const NONE: usize = usize::MAX;

impl Failure {
    /// The status code and the details of this failure (its message still empty).
    pub(crate) fn info(&self) -> skinning_error_info {
        let mut i = skinning_error_info {
            status: SKINNING_ERROR_OTHER,
            stream: SKINNING_STREAM_NONE,
            vertex: NONE,
            slot: NONE,
            joint: NONE,
            expected: NONE,
            found: NONE,
            value: 0.0,
            argument: core::ptr::null(),
            message: [0; 256],
        };
        let arg = |a: &'static CStr| a.as_ptr();
        match *self {
            Failure::Panic => i.status = SKINNING_ERROR_PANIC,
            Failure::C(f) => match f {
                Fault::Null { argument } => {
                    (i.status, i.argument) = (SKINNING_ERROR_NULL_POINTER, arg(argument));
                }
                Fault::Misaligned { argument, align, address } => {
                    (i.status, i.argument) = (SKINNING_ERROR_MISALIGNED, arg(argument));
                    (i.expected, i.found) = (align, address % align);
                }
                Fault::Overflow { argument, count } => {
                    (i.status, i.argument, i.found) =
                        (SKINNING_ERROR_SIZE_OVERFLOW, arg(argument), count);
                }
                Fault::RangeOverflow { first, count } => {
                    (i.status, i.vertex, i.found) = (SKINNING_ERROR_SIZE_OVERFLOW, first, count);
                }
                Fault::InvalidEnum { argument, value } => {
                    (i.status, i.argument) = (SKINNING_ERROR_INVALID_ENUM, arg(argument));
                    i.found = value as usize;
                }
                Fault::Overlap { output, .. } => {
                    (i.status, i.argument) = (SKINNING_ERROR_OVERLAP, arg(output));
                }
                Fault::Uninitialized { argument } => {
                    (i.status, i.argument) = (SKINNING_ERROR_UNINITIALIZED, arg(argument));
                }
            },
            Failure::Rust(e, stream) => {
                rust_info(&mut i, e);
                if let Some(s) = stream {
                    i.stream = s;
                }
            }
        }
        i
    }

    /// The one-line text of this failure.
    fn write_message(&self, out: &mut impl Write) -> fmt::Result {
        fn s(c: &CStr) -> &str {
            c.to_str().unwrap_or("?")
        }
        match *self {
            Failure::Panic => out.write_str("a Rust panic was caught at the C boundary (a bug)"),
            Failure::C(f) => match f {
                Fault::Null { argument } => write!(out, "{} is NULL", s(argument)),
                Fault::Misaligned { argument, align, address } => write!(
                    out,
                    "{} is at address {address:#x}, not a multiple of {align}",
                    s(argument)
                ),
                Fault::Overflow { argument, count } => {
                    write!(out, "{}: {count} elements overflow the address space", s(argument))
                }
                Fault::RangeOverflow { first, count } => {
                    write!(out, "the range's end, first {first} + count {count}, overflows size_t")
                }
                Fault::InvalidEnum { argument, value } => {
                    write!(out, "{} is {value}, which the header does not define", s(argument))
                }
                Fault::Overlap { output, other } => {
                    write!(out, "{} overlaps {}", s(output), s(other))
                }
                Fault::Uninitialized { argument } => write!(
                    out,
                    "{} was not set up by a successful skinning_influences_init",
                    s(argument)
                ),
            },
            Failure::Rust(e, _) => write!(out, "{e}"),
        }
    }
}

/// The details of a crate error.
fn rust_info(i: &mut skinning_error_info, e: Error) {
    let stream = |i: &mut skinning_error_info, s: Stream| {
        let (code, slot) = stream_code(s);
        i.stream = code;
        if let Some(slot) = slot {
            i.slot = slot;
        }
    };
    i.status = match e {
        Error::LengthMismatch { stream: s, expected, found } => {
            stream(i, s);
            (i.expected, i.found) = (expected, found);
            SKINNING_ERROR_LENGTH_MISMATCH
        }
        Error::PlaneMismatch { expected, found, .. } => {
            (i.expected, i.found) = (expected, found);
            SKINNING_ERROR_PLANE_MISMATCH
        }
        Error::MissingInput { stream: s } => {
            stream(i, s);
            SKINNING_ERROR_MISSING_INPUT
        }
        Error::InfluenceCount { found } => {
            i.found = found;
            SKINNING_ERROR_INFLUENCE_COUNT
        }
        Error::SlotCountMismatch { joints, weights } => {
            (i.expected, i.found) = (joints, weights);
            SKINNING_ERROR_SLOT_COUNT_MISMATCH
        }
        Error::SizeOverflow { vertices, influences } => {
            (i.expected, i.found) = (vertices, influences);
            SKINNING_ERROR_SIZE_OVERFLOW
        }
        Error::JointOutOfRange { vertex, slot, joint, joint_count } => {
            (i.vertex, i.slot, i.joint, i.expected) = (vertex, slot, joint as usize, joint_count);
            SKINNING_ERROR_JOINT_OUT_OF_RANGE
        }
        Error::PaletteTooShort { max_joint, palette_len } => {
            i.joint = max_joint as usize;
            (i.expected, i.found) = ((max_joint as usize).saturating_add(1), palette_len);
            i.stream = SKINNING_STREAM_PALETTE;
            SKINNING_ERROR_PALETTE_TOO_SHORT
        }
        Error::WeightNotFinite { vertex, slot, value } => {
            (i.vertex, i.slot, i.value) = (vertex, slot, value);
            SKINNING_ERROR_WEIGHT_NOT_FINITE
        }
        Error::WeightNegative { vertex, slot, value } => {
            (i.vertex, i.slot, i.value) = (vertex, slot, value);
            SKINNING_ERROR_WEIGHT_NEGATIVE
        }
        Error::NotRigid { joint, deviation } => {
            (i.joint, i.value) = (joint, deviation);
            SKINNING_ERROR_NOT_RIGID
        }
        Error::WeightSum { vertex, sum } => {
            (i.vertex, i.value) = (vertex, sum);
            SKINNING_ERROR_WEIGHT_SUM
        }
        Error::ZeroWeights { vertex } => {
            i.vertex = vertex;
            SKINNING_ERROR_ZERO_WEIGHTS
        }
        Error::ParentOrder { joint, parent } => {
            (i.joint, i.found) = (joint, parent);
            SKINNING_ERROR_PARENT_ORDER
        }
        Error::ParentOutOfRange { joint, parent, joint_count } => {
            (i.joint, i.found, i.expected) = (joint, parent, joint_count);
            SKINNING_ERROR_PARENT_OUT_OF_RANGE
        }
        Error::TooManyJoints { count, max } => {
            (i.found, i.expected) = (count, max);
            SKINNING_ERROR_TOO_MANY_JOINTS
        }
        Error::SingularBind { joint } => {
            i.joint = joint;
            SKINNING_ERROR_SINGULAR_BIND
        }
        Error::BackendUnavailable { backend } => {
            i.argument = backend_name(backend).as_ptr();
            SKINNING_ERROR_BACKEND_UNAVAILABLE
        }
        Error::CountOutOfRange { vertex, count, slots } => {
            (i.vertex, i.found, i.expected) = (vertex, usize::from(count), slots);
            SKINNING_ERROR_COUNT_OUT_OF_RANGE
        }
        Error::WeightBeyondCount { vertex, slot, count } => {
            (i.vertex, i.slot, i.found) = (vertex, slot, usize::from(count));
            SKINNING_ERROR_WEIGHT_BEYOND_COUNT
        }
        Error::NotAPermutation { position, index, len } => {
            (i.vertex, i.found, i.expected) = (position, index as usize, len);
            SKINNING_ERROR_NOT_A_PERMUTATION
        }
        Error::IndexOutOfRange { position, index, vertices } => {
            (i.vertex, i.found, i.expected) = (position, index as usize, vertices);
            SKINNING_ERROR_INDEX_OUT_OF_RANGE
        }
        Error::RangeOutOfBounds { start, end, len } => {
            (i.vertex, i.found, i.expected) = (start, end, len);
            SKINNING_ERROR_RANGE_OUT_OF_BOUNDS
        }
        Error::UnalignedSplit { at, group } => {
            (i.vertex, i.expected) = (at, group);
            SKINNING_ERROR_UNALIGNED_SPLIT
        }
        Error::AttributeOutsideStride { stream: s, offset, size, stride } => {
            stream(i, s);
            (i.found, i.expected) = (offset.saturating_add(size), stride);
            SKINNING_ERROR_ATTRIBUTE_OUTSIDE_STRIDE
        }
        Error::AttributesOverlap { first, .. } => {
            stream(i, first);
            SKINNING_ERROR_ATTRIBUTES_OVERLAP
        }
        _ => SKINNING_ERROR_OTHER,
    };
}

/// Writes into a fixed buffer, cutting what does not fit and keeping the last byte for
/// the NUL (never cutting a UTF-8 sequence in two).
struct Truncating<'a> {
    buf: &'a mut [c_char],
    len: usize,
}

impl Write for Truncating<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = self.buf.len().saturating_sub(1).saturating_sub(self.len);
        let mut take = s.len().min(room);
        while !s.is_char_boundary(take) {
            take -= 1;
        }
        for (d, &b) in self.buf[self.len..].iter_mut().zip(&s.as_bytes()[..take]) {
            *d = b as c_char;
        }
        self.len += take;
        Ok(())
    }
}

/// Runs an entry point's body: a caught panic becomes `SKINNING_ERROR_PANIC`, a failure
/// its status code, and on failure `*info` (when `info` is not NULL and aligned) gets
/// the details. The body must not write `*info`.
pub(crate) fn entry(
    info: *mut skinning_error_info,
    body: impl FnOnce() -> Result<(), Failure>,
) -> skinning_status {
    #[cfg(feature = "std")]
    let result = std::panic::catch_unwind(core::panic::AssertUnwindSafe(body))
        .unwrap_or(Err(Failure::Panic));
    #[cfg(not(feature = "std"))]
    let result = body();
    match result {
        Ok(()) => SKINNING_OK,
        Err(failure) => report(failure, info),
    }
}

/// The status of `failure`, with its details written to `info` if that is not NULL.
#[cold]
#[inline(never)]
fn report(failure: Failure, info: *mut skinning_error_info) -> skinning_status {
    let mut details = failure.info();
    let mut w = Truncating { buf: &mut details.message, len: 0 };
    // A formatting error only shortens the message.
    let _ = failure.write_message(&mut w);
    if !info.is_null() && info.is_aligned() {
        // NULL or a `skinning_error_info` the caller owns: every function's contract.
        // SAFETY: that contract; the pointer is aligned (checked), no reference into it
        // is alive.
        unsafe { info.write(details) };
    }
    details.status
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every crate error variant, one value each.
    fn every_error() -> [Error; 25] {
        [
            Error::LengthMismatch { stream: Stream::OutNormals, expected: 5, found: 4 },
            Error::PlaneMismatch { axis: 'y', expected: 3, found: 2 },
            Error::MissingInput { stream: Stream::Tangents },
            Error::InfluenceCount { found: 9 },
            Error::SlotCountMismatch { joints: 2, weights: 3 },
            Error::SizeOverflow { vertices: 7, influences: 8 },
            Error::JointOutOfRange { vertex: 3, slot: 1, joint: 70, joint_count: 64 },
            Error::PaletteTooShort { max_joint: 9, palette_len: 4 },
            Error::WeightNotFinite { vertex: 1, slot: 2, value: f32::INFINITY },
            Error::WeightNegative { vertex: 1, slot: 0, value: -0.5 },
            Error::NotRigid { joint: 6, deviation: 0.25 },
            Error::WeightSum { vertex: 8, sum: 1.5 },
            Error::ZeroWeights { vertex: 2 },
            Error::ParentOrder { joint: 1, parent: 1 },
            Error::ParentOutOfRange { joint: 2, parent: 9, joint_count: 3 },
            Error::TooManyJoints { count: 70000, max: 65536 },
            Error::SingularBind { joint: 4 },
            Error::BackendUnavailable { backend: "neon" },
            Error::CountOutOfRange { vertex: 5, count: 9, slots: 4 },
            Error::WeightBeyondCount { vertex: 5, slot: 3, count: 2 },
            Error::NotAPermutation { position: 1, index: 7, len: 3 },
            Error::IndexOutOfRange { position: 2, index: 9, vertices: 3 },
            Error::RangeOutOfBounds { start: 2, end: 9, len: 5 },
            Error::UnalignedSplit { at: 3, group: 16 },
            Error::AttributesOverlap { first: Stream::OutPositions, second: Stream::OutNormals },
        ]
    }

    #[test]
    fn every_crate_error_has_its_own_code_and_message() {
        let mut seen = [false; 64];
        for e in every_error() {
            let info = Failure::from(e).info();
            assert!((16..63).contains(&info.status) || info.status == SKINNING_ERROR_SIZE_OVERFLOW);
            assert!(!seen[info.status as usize], "{e:?} shares code {}", info.status);
            seen[info.status as usize] = true;
            assert_ne!(message(info.status), c"unknown status code");
        }
        let stride = Error::AttributeOutsideStride {
            stream: Stream::OutTangents,
            offset: 30,
            size: 16,
            stride: 32,
        };
        let info = Failure::from(stride).info();
        assert_eq!(info.status, SKINNING_ERROR_ATTRIBUTE_OUTSIDE_STRIDE);
        assert_eq!(
            (info.stream, info.found, info.expected),
            (SKINNING_STREAM_OUT_TANGENTS, 46, 32)
        );
    }

    #[test]
    fn details_name_what_the_crate_names() {
        let i = Failure::from(Error::JointOutOfRange {
            vertex: 3,
            slot: 1,
            joint: 70,
            joint_count: 64,
        })
        .info();
        assert_eq!((i.vertex, i.slot, i.joint, i.expected, i.found), (3, 1, 70, 64, NONE));
        let i = Failure::from(Error::LengthMismatch {
            stream: Stream::Weights { slot: 5 },
            expected: 10,
            found: 9,
        })
        .info();
        assert_eq!((i.stream, i.slot, i.expected, i.found), (SKINNING_STREAM_WEIGHTS, 5, 10, 9));
        let i = Failure::from(Error::BackendUnavailable { backend: "neon" }).info();
        // SAFETY: `argument` is one of this crate's static C strings.
        assert_eq!(unsafe { CStr::from_ptr(i.argument) }, c"neon");
        let i = Failure::Rust(
            Error::RangeOutOfBounds { start: 2, end: 9, len: 5 },
            Some(SKINNING_STREAM_OUT_NORMALS),
        )
        .info();
        assert_eq!(
            (i.stream, i.vertex, i.found, i.expected),
            (SKINNING_STREAM_OUT_NORMALS, 2, 9, 5)
        );
    }

    #[test]
    fn messages_are_static_and_unknown_codes_say_so() {
        for code in -2..70 {
            let m = message(code);
            assert!(!m.is_empty());
            // SAFETY: the exported function returns a pointer to a static C string.
            let exported = unsafe { CStr::from_ptr(skinning_error_message(code)) };
            assert_eq!(exported, m);
        }
        assert_eq!(message(8), c"unknown status code");
    }

    #[test]
    fn long_messages_are_cut_on_a_character_boundary_and_terminated() {
        let mut buf = [1 as c_char; 8];
        let mut w = Truncating { buf: &mut buf, len: 0 };
        w.write_str("ab×cdefgh").unwrap();
        // 7 bytes of room: "ab" (2) + "×" (2) + "cde" (3).
        assert_eq!(w.len, 7);
        let mut info = core::mem::MaybeUninit::<skinning_error_info>::uninit();
        let status = entry(info.as_mut_ptr(), || Err(Error::ZeroWeights { vertex: 12 }.into()));
        assert_eq!(status, SKINNING_ERROR_ZERO_WEIGHTS);
        // SAFETY: `entry` wrote the whole struct on failure.
        let info = unsafe { info.assume_init() };
        // SAFETY: `message` is NUL-terminated by construction.
        let text = unsafe { CStr::from_ptr(info.message.as_ptr()) };
        assert_eq!(text.to_str().unwrap(), "vertex 12: all weights are zero");
    }

    #[cfg(feature = "std")]
    #[test]
    fn a_panic_in_a_body_is_reported_not_unwound() {
        let mut info = core::mem::MaybeUninit::<skinning_error_info>::uninit();
        let status = entry(info.as_mut_ptr(), || panic!("deliberately"));
        assert_eq!(status, SKINNING_ERROR_PANIC);
        assert_eq!(entry(core::ptr::null_mut(), || Ok(())), SKINNING_OK);
    }
}
