//! The one error type of the crate. Every variant names what is wrong and where: which
//! vertex, which influence slot, which joint, which stream.

use core::fmt;

/// Which data stream an error is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Stream {
    /// Vertex positions (input).
    Positions,
    /// Vertex normals (input).
    Normals,
    /// Vertex tangents (input).
    Tangents,
    /// Skinned positions (output).
    OutPositions,
    /// Skinned normals (output).
    OutNormals,
    /// Skinned tangents (output).
    OutTangents,
    /// The joint plane of one influence slot.
    Joints {
        /// The influence slot (0-based).
        slot: usize,
    },
    /// The weight plane of one influence slot.
    Weights {
        /// The influence slot (0-based).
        slot: usize,
    },
    /// The inverse bind (or bind) matrices of a skeleton.
    InverseBinds,
    /// Local joint transforms, one per joint.
    LocalTransforms,
    /// Model-space joint transforms written by a palette computation.
    WorldTransforms,
    /// The skinning palette.
    Palette,
    /// Joint pivots of an articulated body.
    Pivots,
    /// Per-joint axis-angle rotations of an articulated body.
    Rotations,
    /// Interleaved (array-of-structures) data being converted.
    Interleaved,
    /// Per-vertex influence counts of compacted influences.
    Counts,
    /// A vertex permutation (new → old).
    Permutation,
    /// A per-vertex stream being put into or out of a vertex order.
    VertexData,
    /// An interleaved vertex buffer being written (lengths in bytes).
    VertexBuffer,
}

/// Everything that can be wrong with the input to this crate.
///
/// On any error, no output buffer has been written.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A plane or stream has a different length from the one it must match.
    LengthMismatch {
        /// The stream whose length is wrong.
        stream: Stream,
        /// The length it must have.
        expected: usize,
        /// The length it has.
        found: usize,
    },
    /// The planes of one vector stream (x, y, z and w) have different lengths.
    PlaneMismatch {
        /// The plane whose length differs from the x plane: `'y'`, `'z'` or `'w'`.
        axis: char,
        /// The x plane's length.
        expected: usize,
        /// This plane's length.
        found: usize,
    },
    /// An output stream was requested whose input stream was not given.
    MissingInput {
        /// The input stream that is missing.
        stream: Stream,
    },
    /// The number of influence slots is not in `1..=8`.
    InfluenceCount {
        /// The number of slots given.
        found: usize,
    },
    /// The joint planes and weight planes have different slot counts.
    SlotCountMismatch {
        /// Number of joint planes.
        joints: usize,
        /// Number of weight planes.
        weights: usize,
    },
    /// `vertex count × influence count` does not fit in `usize`.
    SizeOverflow {
        /// The vertex count.
        vertices: usize,
        /// The influences per vertex.
        influences: usize,
    },
    /// A vertex refers to a joint the skeleton does not have.
    JointOutOfRange {
        /// The vertex.
        vertex: usize,
        /// The influence slot.
        slot: usize,
        /// The joint index found.
        joint: u32,
        /// The skeleton's joint count (valid joints are `0..joint_count`).
        joint_count: usize,
    },
    /// The palette has fewer matrices than the influences need.
    PaletteTooShort {
        /// The largest joint index any vertex uses.
        max_joint: u32,
        /// The palette's length.
        palette_len: usize,
    },
    /// A weight is NaN or infinite.
    WeightNotFinite {
        /// The vertex.
        vertex: usize,
        /// The influence slot.
        slot: usize,
        /// The weight found.
        value: f32,
    },
    /// A weight is negative.
    WeightNegative {
        /// The vertex.
        vertex: usize,
        /// The influence slot.
        slot: usize,
        /// The weight found.
        value: f32,
    },
    /// A skinning matrix cannot become a dual quaternion: its 3×3 part is more than
    /// [`RIGID_TOLERANCE`](crate::dual_quat::RIGID_TOLERANCE) from a rotation (it scales,
    /// shears or mirrors) or is not finite.
    NotRigid {
        /// The joint (palette index).
        joint: usize,
        /// [`DualQuat::rigid_deviation`](crate::DualQuat::rigid_deviation) of its matrix
        /// (NaN if not finite).
        deviation: f32,
    },
    /// A vertex's weights do not sum to 1 within the requested tolerance.
    WeightSum {
        /// The vertex.
        vertex: usize,
        /// The sum found (dequantised, in f32).
        sum: f32,
    },
    /// All of a vertex's weights are zero (only reported when sums are checked; see
    /// [`crate::WeightSumPolicy`]).
    ZeroWeights {
        /// The vertex.
        vertex: usize,
    },
    /// A joint's parent does not come before it (a forward reference, a self-reference
    /// or a cycle: with parents-before-children order, every cycle contains one).
    ParentOrder {
        /// The joint.
        joint: usize,
        /// Its parent.
        parent: usize,
    },
    /// A joint's parent index is not a joint of the skeleton.
    ParentOutOfRange {
        /// The joint.
        joint: usize,
        /// Its parent.
        parent: usize,
        /// The skeleton's joint count.
        joint_count: usize,
    },
    /// More joints than the index type can address.
    TooManyJoints {
        /// The joint count requested.
        count: usize,
        /// The largest count allowed.
        max: usize,
    },
    /// A bind matrix cannot be inverted (determinant zero or not finite).
    SingularBind {
        /// The joint.
        joint: usize,
    },
    /// The requested backend cannot run on this CPU or target.
    BackendUnavailable {
        /// The backend's name.
        backend: &'static str,
    },
    /// A compacted vertex's influence count is not in `1..=slots`.
    CountOutOfRange {
        /// The vertex.
        vertex: usize,
        /// Its count.
        count: u8,
        /// The influence slots per vertex.
        slots: usize,
    },
    /// A compacted vertex has a non-zero weight in a slot at or past its count (the
    /// kernel may skip those slots, so they must hold zero).
    WeightBeyondCount {
        /// The vertex.
        vertex: usize,
        /// The slot.
        slot: usize,
        /// The vertex's count.
        count: u8,
    },
    /// A vertex permutation is not a permutation of `0..len`: the entry at `position`
    /// is out of range or repeats an earlier one.
    NotAPermutation {
        /// Where in the permutation.
        position: usize,
        /// The entry there.
        index: u32,
        /// The number of vertices.
        len: usize,
    },
    /// An index buffer refers to a vertex that does not exist.
    IndexOutOfRange {
        /// Where in the index buffer.
        position: usize,
        /// The index there.
        index: u32,
        /// The number of vertices.
        vertices: usize,
    },
    /// A sub-range of a view (`start..end`) does not lie within its `len` vertices.
    RangeOutOfBounds {
        /// The range's first vertex.
        start: usize,
        /// One past the range's last vertex.
        end: usize,
        /// The number of vertices of the view.
        len: usize,
    },
    /// Compacted influences cut at a vertex that is not a multiple of
    /// [`GROUP`](crate::compact::GROUP): the pieces would group their vertices
    /// differently from the whole, so their bits could differ from one call's.
    UnalignedSplit {
        /// Where the cut was asked for.
        at: usize,
        /// The multiple it must be of.
        group: usize,
    },
    /// An attribute of an interleaved vertex layout does not fit in one vertex: its
    /// bytes `offset..offset + size` go past `stride`.
    AttributeOutsideStride {
        /// The attribute ([`Stream::OutPositions`], [`Stream::OutNormals`] or
        /// [`Stream::OutTangents`]).
        stream: Stream,
        /// Its byte offset within a vertex.
        offset: usize,
        /// Its size in bytes.
        size: usize,
        /// The layout's stride.
        stride: usize,
    },
    /// Two attributes of an interleaved vertex layout share bytes.
    AttributesOverlap {
        /// The attribute with the lower offset.
        first: Stream,
        /// The attribute it overlaps.
        second: Stream,
    },
}

impl fmt::Display for Stream {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Stream::Positions => f.write_str("positions"),
            Stream::Normals => f.write_str("normals"),
            Stream::Tangents => f.write_str("tangents"),
            Stream::OutPositions => f.write_str("output positions"),
            Stream::OutNormals => f.write_str("output normals"),
            Stream::OutTangents => f.write_str("output tangents"),
            Stream::Joints { slot } => write!(f, "joint plane {slot}"),
            Stream::Weights { slot } => write!(f, "weight plane {slot}"),
            Stream::InverseBinds => f.write_str("inverse bind matrices"),
            Stream::LocalTransforms => f.write_str("local transforms"),
            Stream::WorldTransforms => f.write_str("world transforms"),
            Stream::Palette => f.write_str("palette"),
            Stream::Pivots => f.write_str("pivots"),
            Stream::Rotations => f.write_str("rotations"),
            Stream::Interleaved => f.write_str("interleaved data"),
            Stream::Counts => f.write_str("influence counts"),
            Stream::Permutation => f.write_str("vertex permutation"),
            Stream::VertexData => f.write_str("per-vertex data"),
            Stream::VertexBuffer => f.write_str("vertex buffer (bytes)"),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::LengthMismatch { stream, expected, found } => {
                write!(f, "{stream} has length {found}, expected {expected}")
            }
            Error::PlaneMismatch { axis, expected, found } => {
                write!(f, "{axis} plane has length {found}, but the x plane has {expected}")
            }
            Error::MissingInput { stream } => {
                write!(f, "output {stream} requested but no input {stream} given")
            }
            Error::InfluenceCount { found } => {
                write!(f, "{found} influence slots given, expected 1 to 8")
            }
            Error::SlotCountMismatch { joints, weights } => {
                write!(f, "{joints} joint planes but {weights} weight planes")
            }
            Error::SizeOverflow { vertices, influences } => {
                write!(f, "{vertices} vertices × {influences} influences overflows usize")
            }
            Error::JointOutOfRange { vertex, slot, joint, joint_count } => write!(
                f,
                "vertex {vertex}, slot {slot}: joint {joint} out of range (skeleton has {joint_count} joints)"
            ),
            Error::PaletteTooShort { max_joint, palette_len } => {
                write!(f, "palette has {palette_len} matrices but influences use joint {max_joint}")
            }
            Error::WeightNotFinite { vertex, slot, value } => {
                write!(f, "vertex {vertex}, slot {slot}: weight {value} is not finite")
            }
            Error::WeightNegative { vertex, slot, value } => {
                write!(f, "vertex {vertex}, slot {slot}: weight {value} is negative")
            }
            Error::WeightSum { vertex, sum } => {
                write!(f, "vertex {vertex}: weights sum to {sum}, not 1")
            }
            Error::ZeroWeights { vertex } => write!(f, "vertex {vertex}: all weights are zero"),
            Error::NotRigid { joint, deviation } => write!(
                f,
                "joint {joint}: skinning matrix is not a rotation and translation (deviation {deviation}), so it has no dual quaternion"
            ),
            Error::ParentOrder { joint, parent } => write!(
                f,
                "joint {joint} has parent {parent}, which does not come before it (forward reference or cycle)"
            ),
            Error::ParentOutOfRange { joint, parent, joint_count } => write!(
                f,
                "joint {joint} has parent {parent}, but there are only {joint_count} joints"
            ),
            Error::TooManyJoints { count, max } => {
                write!(f, "{count} joints, at most {max} can be indexed")
            }
            Error::SingularBind { joint } => {
                write!(f, "bind matrix of joint {joint} cannot be inverted")
            }
            Error::BackendUnavailable { backend } => {
                write!(f, "backend {backend} is not available on this CPU or target")
            }
            Error::CountOutOfRange { vertex, count, slots } => {
                write!(f, "vertex {vertex}: influence count {count} is not in 1..={slots}")
            }
            Error::WeightBeyondCount { vertex, slot, count } => write!(
                f,
                "vertex {vertex}: slot {slot} has a non-zero weight but the vertex's count is {count}"
            ),
            Error::NotAPermutation { position, index, len } => write!(
                f,
                "permutation entry {position} is {index}, which is out of range for {len} vertices or repeats an earlier entry"
            ),
            Error::IndexOutOfRange { position, index, vertices } => {
                write!(f, "index {position} is {index}, but there are only {vertices} vertices")
            }
            Error::RangeOutOfBounds { start, end, len } => {
                write!(
                    f,
                    "vertex range {start}..{end} is not within the {len} vertices of the view"
                )
            }
            Error::AttributeOutsideStride { stream, offset, size, stride } => write!(
                f,
                "{stream}: bytes {offset}..{} of a vertex go past the stride of {stride} bytes",
                offset.saturating_add(size)
            ),
            Error::AttributesOverlap { first, second } => {
                write!(f, "{first} and {second} overlap in the vertex layout")
            }
            Error::UnalignedSplit { at, group } => write!(
                f,
                "compacted influences cut at vertex {at}, which is not a multiple of the {group}-vertex group"
            ),
        }
    }
}

impl core::error::Error for Error {}

/// `Ok` if `start..end` lies within `0..len`, [`Error::RangeOutOfBounds`] otherwise: the
/// one check of every sub-range view.
#[inline]
pub(crate) fn check_range(start: usize, end: usize, len: usize) -> Result<(), Error> {
    if start <= end && end <= len {
        Ok(())
    } else {
        Err(Error::RangeOutOfBounds { start, end, len })
    }
}

/// `Ok` if `found == expected`, the length error for `stream` otherwise: the one length
/// check every layer uses.
#[inline]
pub(crate) fn check_len(stream: Stream, expected: usize, found: usize) -> Result<(), Error> {
    if found == expected { Ok(()) } else { Err(Error::LengthMismatch { stream, expected, found }) }
}

/// [`Error::LengthMismatch`] unless `found ≥ needed` (`expected` is then the least length
/// that would do).
pub(crate) fn check_at_least(stream: Stream, needed: usize, found: usize) -> Result<(), Error> {
    if found >= needed {
        Ok(())
    } else {
        Err(Error::LengthMismatch { stream, expected: needed, found })
    }
}
