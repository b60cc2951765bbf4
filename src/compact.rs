//! Compaction: skin only the influences a vertex has.
//!
//! Real characters rarely use every influence slot: glTF meshes store four, and most
//! vertices have one to three non-zero weights. [`compact_into`] (or
//! [`CompactBuffer::new`]) moves each vertex's non-zero slots to the front, in their
//! original slot order, and records how many there are (its *count*, `1..=K`; a vertex
//! whose weights are all zero keeps slot 0 with its zero weight and count 1).
//! [`skin_compact`](crate::skin_compact) then blends each group of
//! [`GROUP`] consecutive vertices with the largest count in the group instead of all `K`
//! slots, with no per-vertex branch: up to four slots in one kernel pass that switches
//! slot count per group, five to eight as one kernel call per stretch of groups with the
//! same count.
//!
//! Sorting the vertices by count first ([`VertexOrder::by_count`]) makes every group
//! but the few at the boundaries exact; it is what an engine does once at import, with
//! the permutation applied to every per-vertex stream and the index buffer remapped
//! ([`VertexOrder::apply`], [`VertexOrder::remap_indices_u32`]).
//!
//! # Result contract
//! Compacted skinning returns, for every vertex whose dropped weights were exactly zero
//! and whose palette entries are finite, values that compare `==` (as `f32`, so
//! `-0.0 == 0.0`) to [`skin`](crate::skin) on the uncompacted influences, and it is bit
//! identical across backends like every other path. The bits may differ from the
//! uncompacted call in two places only:
//! - **the sign of a zero**: a dropped slot added `0 · K[j]_e = ±0` to a matrix element,
//!   and `-0 + +0 = +0`, so an element that was `-0` with the slot can be `+0` without it
//!   (and a slot kept as zero padding in a group can do the reverse);
//! - **non-finite palette entries behind a zero weight**: `0 · ∞` is NaN, so the
//!   uncompacted call returns NaN for a vertex whose zero-weight slot points at a
//!   non-finite matrix, and the compacted one, which no longer reads that slot, does not.
//!
//! Both are exactly the cases where a zero weight was meant to contribute nothing.

use crate::error::{Error, Stream, check_len};
use crate::streams::{Influences, JointIndex, MAX_INFLUENCES, Weight};

#[cfg(feature = "alloc")]
use crate::streams::{InfluenceBuffer, Vec3Buffer, Vec3Planes, Vec4Buffer, Vec4Planes};
#[cfg(feature = "alloc")]
use alloc::vec::Vec;

/// Vertices per slot-count group: each group of `GROUP` consecutive vertices (from the
/// first) is blended with the largest count among them. It is the widest backend's
/// block (AVX-512, 16 lanes) and a multiple of every backend's, so every backend blends
/// the same slots for every vertex and returns the same bits.
pub const GROUP: usize = 16;

/// Validated compacted influences: an [`Influences`] view whose vertices have their
/// non-zero slots first, and each vertex's count of slots to blend.
///
/// Invariants (checked by [`CompactInfluences::new`]): one count per vertex, every count
/// in `1..=slots`, and every weight at a slot at or past its vertex's count is zero.
#[derive(Clone, Copy, Debug)]
pub struct CompactInfluences<'a, J, W> {
    influences: Influences<'a, J, W>,
    counts: &'a [u8],
}

impl<'a, J: JointIndex, W: Weight> CompactInfluences<'a, J, W> {
    /// Checks `counts` against `influences` in O(vertices × K).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] ([`Stream::Counts`]) unless there is one count per
    /// vertex, then per vertex in order [`Error::CountOutOfRange`] and
    /// [`Error::WeightBeyondCount`].
    pub fn new(influences: Influences<'a, J, W>, counts: &'a [u8]) -> Result<Self, Error> {
        let n = influences.len();
        check_len(Stream::Counts, n, counts.len())?;
        let slots = influences.slots();
        let planes = influences.weight_planes();
        for (vertex, &count) in counts.iter().enumerate() {
            if count == 0 || usize::from(count) > slots {
                return Err(Error::CountOutOfRange { vertex, count, slots });
            }
            for (slot, plane) in planes.iter().enumerate().skip(usize::from(count)) {
                if plane[vertex].to_f32() != 0.0 {
                    return Err(Error::WeightBeyondCount { vertex, slot, count });
                }
            }
        }
        Ok(Self { influences, counts })
    }

    /// The influences (slots past a vertex's count hold zero weights).
    pub fn influences(&self) -> &Influences<'a, J, W> {
        &self.influences
    }

    /// Each vertex's count of slots to blend.
    pub fn counts(&self) -> &'a [u8] {
        self.counts
    }

    /// Vertices `range`, in O(1) and without re-validation (see
    /// [`Influences::slice`]). The range must start on a multiple of [`GROUP`]: groups
    /// are counted from a job's first vertex, so only then does the piece blend each
    /// vertex with the slots the whole would, and give the same bits.
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `range` is not within `0..len()`,
    /// [`Error::UnalignedSplit`] if `range.start` is not a multiple of [`GROUP`].
    pub fn slice(&self, range: core::ops::Range<usize>) -> Result<Self, Error> {
        let influences = self.influences.slice(range.clone())?;
        if !range.start.is_multiple_of(GROUP) {
            return Err(Error::UnalignedSplit { at: range.start, group: GROUP });
        }
        Ok(Self { influences, counts: &self.counts[range] })
    }

    /// The vertices before `mid` and from `mid` on (see [`slice`](Self::slice)).
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `mid > len()`, [`Error::UnalignedSplit`] unless
    /// `mid` is a multiple of [`GROUP`] (or `len()`).
    pub fn split_at(&self, mid: usize) -> Result<(Self, Self), Error> {
        let head = self.slice(0..mid)?;
        if mid == self.len() {
            return Ok((head, Self { influences: self.influences.slice(mid..mid)?, counts: &[] }));
        }
        Ok((head, self.slice(mid..self.len())?))
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.counts.len()
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.counts.is_empty()
    }

    /// How many vertices have each count: `histogram()[c]` for `c` in `1..=8` (entry 0 is
    /// always 0).
    pub fn histogram(&self) -> [usize; MAX_INFLUENCES + 1] {
        histogram(self.counts)
    }

    /// The influences the kernel blends: the sum over groups of [`GROUP`] vertices of
    /// the group's size times its largest count (against `len() × slots()` without
    /// compaction).
    pub fn blended_influences(&self) -> usize {
        self.counts
            .chunks(GROUP)
            .map(|g| g.len() * usize::from(g.iter().copied().max().unwrap_or(0)))
            .sum()
    }
}

/// How many vertices have each count (`[c]` for `c` in `0..=8`; out-of-range counts
/// are not counted).
fn histogram(counts: &[u8]) -> [usize; MAX_INFLUENCES + 1] {
    let mut h = [0; MAX_INFLUENCES + 1];
    for &c in counts {
        if let Some(e) = h.get_mut(usize::from(c)) {
            *e += 1;
        }
    }
    h
}

/// Compacts `src` into caller planes, without allocating: for each vertex the non-zero
/// slots are written first, in slot order, then zero-weight padding (the vertex's first
/// kept joint, weight zero); `counts[v]` receives the number of non-zero slots (1 for a
/// vertex whose weights are all zero, which keeps its slot 0).
///
/// The output has as many slots as `src` and its planes as many vertices.
///
/// # Errors
/// [`Error::SlotCountMismatch`] unless there are `src.slots()` joint and weight planes,
/// [`Error::LengthMismatch`] naming the first plane (or [`Stream::Counts`]) that does
/// not hold `src.len()` entries. Nothing is written on error.
pub fn compact_into<'o, J: JointIndex, W: Weight>(
    src: &Influences<'_, J, W>,
    joints: &'o mut [&'o mut [J]],
    weights: &'o mut [&'o mut [W]],
    counts: &'o mut [u8],
) -> Result<CompactInfluences<'o, J, W>, Error> {
    let (n, slots) = (src.len(), src.slots());
    if joints.len() != slots || weights.len() != slots {
        return Err(Error::SlotCountMismatch { joints: joints.len(), weights: weights.len() });
    }
    for (slot, (j, w)) in joints.iter().zip(weights.iter()).enumerate() {
        check_len(Stream::Joints { slot }, n, j.len())?;
        check_len(Stream::Weights { slot }, n, w.len())?;
    }
    check_len(Stream::Counts, n, counts.len())?;
    let (sj, sw) = (src.joint_planes(), src.weight_planes());
    for v in 0..n {
        let mut c = 0;
        for k in 0..slots {
            if sw[k][v].to_f32() != 0.0 {
                joints[c][v] = sj[k][v];
                weights[c][v] = sw[k][v];
                c += 1;
            }
        }
        if c == 0 {
            joints[0][v] = sj[0][v];
            weights[0][v] = sw[0][v];
            c = 1;
        }
        let pad = joints[0][v];
        for k in c..slots {
            joints[k][v] = pad;
            weights[k][v] = W::default();
        }
        counts[v] = c as u8;
    }
    let joints: &'o [&'o mut [J]] = joints;
    let weights: &'o [&'o mut [W]] = weights;
    let mut jp: [&'o [J]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
    let mut wp: [&'o [W]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
    for k in 0..slots {
        jp[k] = &joints[k][..];
        wp[k] = &weights[k][..];
    }
    // Same joints as `src` (so the same largest joint), same non-zero weights in the
    // same order (so the same sums): still valid influences.
    let influences = Influences::from_validated(jp, wp, slots, n, src.max_joint());
    Ok(CompactInfluences { influences, counts })
}

/// Owned compacted influences: an [`InfluenceBuffer`] with each vertex's non-zero slots
/// first, and the counts.
#[cfg(feature = "alloc")]
#[derive(Clone, Debug, PartialEq)]
pub struct CompactBuffer<J, W> {
    influences: InfluenceBuffer<J, W>,
    counts: Vec<u8>,
}

#[cfg(feature = "alloc")]
impl<J: JointIndex, W: Weight> CompactBuffer<J, W> {
    /// Compacts `src` (see [`compact_into`]).
    pub fn new(src: &Influences<'_, J, W>) -> Self {
        let (n, slots) = (src.len(), src.slots());
        let mut joints = alloc::vec![J::default(); n * slots];
        let mut weights = alloc::vec![W::default(); n * slots];
        let mut counts = alloc::vec![0u8; n];
        {
            let mut jp: Vec<&mut [J]> = chunks_mut(&mut joints, n, slots);
            let mut wp: Vec<&mut [W]> = chunks_mut(&mut weights, n, slots);
            // The planes were sized from `src`, so this cannot fail.
            let _ = compact_into(src, &mut jp, &mut wp, &mut counts);
        }
        let influences =
            InfluenceBuffer::from_validated_planes(joints, weights, slots, n, src.max_joint());
        Self { influences, counts }
    }

    /// The validated view for [`skin_compact`](crate::skin_compact). O(1).
    pub fn view(&self) -> CompactInfluences<'_, J, W> {
        CompactInfluences { influences: self.influences.view(), counts: &self.counts }
    }

    /// The compacted influences as plain influences (for [`skin`](crate::skin)).
    pub fn influences(&self) -> &InfluenceBuffer<J, W> {
        &self.influences
    }

    /// Each vertex's count.
    pub fn counts(&self) -> &[u8] {
        &self.counts
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.counts.len()
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.counts.is_empty()
    }

    /// The same influences in `order` (vertex `new` of the result is vertex
    /// `order.new_to_old()[new]` of `self`).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] ([`Stream::Permutation`]) unless `order` has one entry
    /// per vertex.
    pub fn reordered(&self, order: &VertexOrder) -> Result<Self, Error> {
        let n = self.len();
        order.check_vertices(n)?;
        let slots = self.influences.slots();
        let mut joints = Vec::with_capacity(n * slots);
        let mut weights = Vec::with_capacity(n * slots);
        if n > 0 {
            for plane in self.influences.joints().chunks_exact(n) {
                joints.extend(order.new_to_old.iter().map(|&o| plane[o as usize]));
            }
            for plane in self.influences.weights().chunks_exact(n) {
                weights.extend(order.new_to_old.iter().map(|&o| plane[o as usize]));
            }
        }
        let counts = order.new_to_old.iter().map(|&o| self.counts[o as usize]).collect();
        let max_joint = self.influences.view().max_joint();
        let influences =
            InfluenceBuffer::from_validated_planes(joints, weights, slots, n, max_joint);
        Ok(Self { influences, counts })
    }
}

#[cfg(feature = "alloc")]
fn chunks_mut<T>(v: &mut [T], n: usize, slots: usize) -> Vec<&mut [T]> {
    if n == 0 {
        (0..slots).map(|_| <&mut [T]>::default()).collect()
    } else {
        v.chunks_exact_mut(n).collect()
    }
}

/// A vertex order: a permutation `new → old` of a mesh's vertices, with its inverse.
///
/// [`VertexOrder::by_count`] builds the stable partition of the vertices by their
/// compaction count; apply it to every per-vertex stream ([`apply`](Self::apply),
/// [`apply_vec3`](Self::apply_vec3), [`CompactBuffer::reordered`]) and remap the index
/// buffer ([`remap_indices_u32`](Self::remap_indices_u32)), once, at load time. Skinned
/// outputs come back to the original order with [`restore_into`](Self::restore_into).
#[cfg(feature = "alloc")]
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VertexOrder {
    new_to_old: Vec<u32>,
    old_to_new: Vec<u32>,
    /// Start of each count's range (`starts[c - 1]..starts[c]` has count `c`), when the
    /// order was built by count.
    starts: Option<[usize; MAX_INFLUENCES + 1]>,
}

#[cfg(feature = "alloc")]
impl VertexOrder {
    /// The stable partition of the vertices by count (count 1 first, original order
    /// within each count).
    ///
    /// # Errors
    /// [`Error::CountOutOfRange`] for a count outside `1..=8` (reported with `slots` 8),
    /// [`Error::SizeOverflow`] if there are more than `u32::MAX` vertices.
    pub fn by_count(counts: &[u8]) -> Result<Self, Error> {
        let n = counts.len();
        if u32::try_from(n).is_err() {
            return Err(Error::SizeOverflow { vertices: n, influences: 1 });
        }
        if let Some((vertex, &count)) =
            counts.iter().enumerate().find(|(_, c)| **c == 0 || usize::from(**c) > MAX_INFLUENCES)
        {
            return Err(Error::CountOutOfRange { vertex, count, slots: MAX_INFLUENCES });
        }
        let h = histogram(counts);
        let mut starts = [0usize; MAX_INFLUENCES + 1];
        for c in 1..=MAX_INFLUENCES {
            starts[c] = starts[c - 1] + h[c];
        }
        let mut next = starts;
        let mut new_to_old = alloc::vec![0u32; n];
        for (old, &c) in counts.iter().enumerate() {
            let slot = &mut next[usize::from(c) - 1];
            new_to_old[*slot] = old as u32;
            *slot += 1;
        }
        let old_to_new = invert(&new_to_old);
        Ok(Self { new_to_old, old_to_new, starts: Some(starts) })
    }

    /// A permutation handed back by the caller (e.g. stored with the mesh).
    ///
    /// # Errors
    /// [`Error::NotAPermutation`] naming the first entry that is out of range or repeats
    /// an earlier one; [`Error::SizeOverflow`] past `u32::MAX` vertices.
    pub fn from_new_to_old(new_to_old: Vec<u32>) -> Result<Self, Error> {
        let len = new_to_old.len();
        if u32::try_from(len).is_err() {
            return Err(Error::SizeOverflow { vertices: len, influences: 1 });
        }
        let mut seen = alloc::vec![false; len];
        for (position, &index) in new_to_old.iter().enumerate() {
            match seen.get_mut(index as usize) {
                Some(s) if !*s => *s = true,
                _ => return Err(Error::NotAPermutation { position, index, len }),
            }
        }
        let old_to_new = invert(&new_to_old);
        Ok(Self { new_to_old, old_to_new, starts: None })
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.new_to_old.len()
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.new_to_old.is_empty()
    }

    /// `new_to_old()[new]` is the original index of vertex `new`.
    pub fn new_to_old(&self) -> &[u32] {
        &self.new_to_old
    }

    /// `old_to_new()[old]` is where original vertex `old` went.
    pub fn old_to_new(&self) -> &[u32] {
        &self.old_to_new
    }

    /// The new-order range of the vertices with count `c`, if this order was built by
    /// [`by_count`](Self::by_count) (`None` otherwise, or for `c` outside `1..=8`).
    pub fn count_range(&self, c: usize) -> Option<core::ops::Range<usize>> {
        let s = self.starts?;
        (1..=MAX_INFLUENCES).contains(&c).then(|| s[c - 1]..s[c])
    }

    /// The order's own length against the `vertices` of what it is applied to.
    fn check_vertices(&self, vertices: usize) -> Result<(), Error> {
        check_len(Stream::Permutation, vertices, self.len())
    }

    /// `src` in the new order: `dst[new] = src[new_to_old[new]]`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] ([`Stream::VertexData`]) unless `src` has one entry per
    /// vertex.
    pub fn apply<T: Copy>(&self, src: &[T]) -> Result<Vec<T>, Error> {
        check_len(Stream::VertexData, self.len(), src.len())?;
        Ok(self.new_to_old.iter().map(|&o| src[o as usize]).collect())
    }

    /// [`apply`](Self::apply) into a caller buffer.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] ([`Stream::VertexData`]) unless both have one entry per
    /// vertex. Nothing is written on error.
    pub fn apply_into<T: Copy>(&self, src: &[T], dst: &mut [T]) -> Result<(), Error> {
        check_len(Stream::VertexData, self.len(), src.len())?;
        check_len(Stream::VertexData, self.len(), dst.len())?;
        for (d, &o) in dst.iter_mut().zip(&self.new_to_old) {
            *d = src[o as usize];
        }
        Ok(())
    }

    /// Back to the original order: `dst[new_to_old[new]] = src[new]` (for skinned
    /// outputs of a reordered mesh).
    ///
    /// # Errors
    /// As [`apply_into`](Self::apply_into).
    pub fn restore_into<T: Copy>(&self, src: &[T], dst: &mut [T]) -> Result<(), Error> {
        check_len(Stream::VertexData, self.len(), src.len())?;
        check_len(Stream::VertexData, self.len(), dst.len())?;
        for (d, &n) in dst.iter_mut().zip(&self.old_to_new) {
            *d = src[n as usize];
        }
        Ok(())
    }

    /// Three planes in the new order.
    ///
    /// # Errors
    /// As [`apply`](Self::apply).
    pub fn apply_vec3(&self, src: &Vec3Planes<'_>) -> Result<Vec3Buffer, Error> {
        check_len(Stream::VertexData, self.len(), src.len())?;
        let mut out = Vec3Buffer::zeroed(self.len());
        let mut o = out.planes_mut();
        for (d, s) in o.planes_mut().into_iter().zip(src.planes()) {
            self.apply_into(s, d)?;
        }
        Ok(out)
    }

    /// Four planes in the new order.
    ///
    /// # Errors
    /// As [`apply`](Self::apply).
    pub fn apply_vec4(&self, src: &Vec4Planes<'_>) -> Result<Vec4Buffer, Error> {
        check_len(Stream::VertexData, self.len(), src.len())?;
        let mut out = Vec4Buffer::zeroed(self.len());
        let mut o = out.planes_mut();
        let [x, y, z] = src.xyz().planes();
        for (d, s) in o.planes_mut().into_iter().zip([x, y, z, src.w()]) {
            self.apply_into(s, d)?;
        }
        Ok(out)
    }

    /// Rewrites an index buffer (triangles, lines, …) of the original vertices to the new
    /// order, in place.
    ///
    /// # Errors
    /// [`Error::IndexOutOfRange`] naming the first index that is not a vertex; nothing is
    /// written on error.
    pub fn remap_indices_u32(&self, indices: &mut [u32]) -> Result<(), Error> {
        self.check_indices(indices.iter().copied())?;
        for i in indices {
            *i = self.old_to_new[*i as usize];
        }
        Ok(())
    }

    /// [`remap_indices_u32`](Self::remap_indices_u32) for 16-bit indices.
    ///
    /// # Errors
    /// As [`remap_indices_u32`](Self::remap_indices_u32), and [`Error::IndexOutOfRange`]
    /// with `vertices` 65,536 when a vertex's new index does not fit 16 bits (a mesh of
    /// more than 65,536 vertices). Nothing is written on error.
    pub fn remap_indices_u16(&self, indices: &mut [u16]) -> Result<(), Error> {
        self.check_indices(indices.iter().map(|&i| u32::from(i)))?;
        for (position, &i) in indices.iter().enumerate() {
            let index = self.old_to_new[usize::from(i)];
            if index > u32::from(u16::MAX) {
                return Err(Error::IndexOutOfRange { position, index, vertices: 1 << 16 });
            }
        }
        for i in indices {
            // Checked above: in range and below 2^16.
            *i = self.old_to_new[usize::from(*i)] as u16;
        }
        Ok(())
    }

    fn check_indices(&self, indices: impl Iterator<Item = u32>) -> Result<(), Error> {
        let vertices = self.len();
        for (position, index) in indices.enumerate() {
            if index as usize >= vertices {
                return Err(Error::IndexOutOfRange { position, index, vertices });
            }
        }
        Ok(())
    }
}

#[cfg(feature = "alloc")]
fn invert(new_to_old: &[u32]) -> Vec<u32> {
    let mut old_to_new = alloc::vec![0u32; new_to_old.len()];
    for (new, &old) in new_to_old.iter().enumerate() {
        old_to_new[old as usize] = new as u32;
    }
    old_to_new
}
