//! Owned storage (`alloc` feature): vertex planes in one staggered allocation, and
//! validated influence planes.

use alloc::vec::Vec;

use glam::{Vec3, Vec4};

use super::{
    GltfSet, Influences, JointIndex, MAX_INFLUENCES, Vec3Planes, Vec3PlanesMut, Vec4Planes,
    Vec4PlanesMut, Weight, WeightSumPolicy, deinterleave_slots, normalize_weights,
};
use crate::error::{Error, Stream, check_len};

/// Where the planes of one owned buffer start inside its single allocation.
///
/// Structure-of-arrays skinning reads and writes many planes at the same vertex index.
/// When two of them start at the same address modulo 4 KiB (what separate large
/// allocations get: the allocator hands them out page-aligned), a load from one can be
/// held up behind a store to another that only looks like it overlaps (4 KiB aliasing;
/// measured at 0.64–0.68× of the staggered speed on AMD Zen 3). So an owned buffer puts
/// its planes `spacing` bytes apart modulo 4 KiB (`4096 / planes`, rounded down to a
/// cache line), and successive large buffers shift the whole set by another 256 bytes,
/// so the input and output buffers of one call do not line up with each other either.
/// Small buffers (all planes within one 4 KiB page) are packed without padding.
fn plane_layout<const P: usize>(len: usize) -> (usize, [usize; P]) {
    const PAGE: usize = 4096 / 4; // floats
    const LINE: usize = 64 / 4;
    let packed = len.div_ceil(LINE) * LINE;
    if packed * P <= PAGE {
        return (packed * P, core::array::from_fn(|p| p * packed));
    }
    // Plane stride ≡ spacing (mod 4 KiB), at most one page of padding per plane.
    let spacing = PAGE / P / LINE * LINE;
    let stride = packed + (spacing + PAGE - packed % PAGE) % PAGE;
    let shift = 4 * LINE * (next_color() % 4);
    (shift + stride * P, core::array::from_fn(|p| shift + p * stride))
}

/// A counter that gives successive large buffers different 4 KiB offsets.
fn next_color() -> usize {
    #[cfg(target_has_atomic = "ptr")]
    {
        use core::sync::atomic::{AtomicUsize, Ordering};
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        NEXT.fetch_add(1, Ordering::Relaxed)
    }
    #[cfg(not(target_has_atomic = "ptr"))]
    {
        0
    }
}

/// `P` planes of `len` floats in one allocation, laid out by [`plane_layout`].
#[derive(Clone, Debug)]
struct Planes<const P: usize> {
    data: Vec<f32>,
    len: usize,
    starts: [usize; P],
}

impl<const P: usize> Planes<P> {
    fn zeroed(len: usize) -> Self {
        let (total, starts) = plane_layout::<P>(len);
        Self { data: alloc::vec![0.0; total], len, starts }
    }

    /// Planes filled from `len` items, component `p` of item `v` by `get(v, p)`.
    fn from_fn(len: usize, get: impl Fn(usize, usize) -> f32) -> Self {
        let mut this = Self::zeroed(len);
        for (p, plane) in this.planes_mut().into_iter().enumerate() {
            for (v, d) in plane.iter_mut().enumerate() {
                *d = get(v, p);
            }
        }
        this
    }

    fn plane(&self, p: usize) -> &[f32] {
        &self.data[self.starts[p]..self.starts[p] + self.len]
    }

    fn planes(&self) -> [&[f32]; P] {
        core::array::from_fn(|p| self.plane(p))
    }

    fn planes_mut(&mut self) -> [&mut [f32]; P] {
        let len = self.len;
        let mut rest: &mut [f32] = &mut self.data;
        let mut consumed = 0;
        let mut out: [&mut [f32]; P] = core::array::from_fn(|_| &mut [][..]);
        for (o, &start) in out.iter_mut().zip(&self.starts) {
            let (_, tail) = core::mem::take(&mut rest).split_at_mut(start - consumed);
            let (plane, tail) = tail.split_at_mut(len);
            *o = plane;
            rest = tail;
            consumed = start + len;
        }
        out
    }
}

impl<const P: usize> PartialEq for Planes<P> {
    fn eq(&self, other: &Self) -> bool {
        self.planes() == other.planes()
    }
}

/// Owned three-plane storage (`alloc` feature): one allocation, planes staggered so
/// they never share an offset modulo 4 KiB (see the crate's README, "Memory layout").
#[derive(Clone, Debug, PartialEq)]
pub struct Vec3Buffer(Planes<3>);

impl Default for Vec3Buffer {
    fn default() -> Self {
        Self::zeroed(0)
    }
}

impl Vec3Buffer {
    /// `n` zero vectors.
    pub fn zeroed(n: usize) -> Self {
        Self(Planes::zeroed(n))
    }

    /// Splits interleaved `[x, y, z]` triples into planes.
    pub fn from_interleaved(src: &[[f32; 3]]) -> Self {
        Self(Planes::from_fn(src.len(), |v, p| src[v][p]))
    }

    /// Splits glam vectors into planes.
    pub fn from_vec3(src: &[Vec3]) -> Self {
        Self(Planes::from_fn(src.len(), |v, p| src[v][p]))
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.0.len
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.0.len == 0
    }

    /// A read view.
    pub fn planes(&self) -> Vec3Planes<'_> {
        let [x, y, z] = self.0.planes();
        Vec3Planes { x, y, z }
    }

    /// A write view.
    pub fn planes_mut(&mut self) -> Vec3PlanesMut<'_> {
        let [x, y, z] = self.0.planes_mut();
        Vec3PlanesMut { x, y, z }
    }

    /// The x plane.
    pub fn x(&self) -> &[f32] {
        self.0.plane(0)
    }

    /// The y plane.
    pub fn y(&self) -> &[f32] {
        self.0.plane(1)
    }

    /// The z plane.
    pub fn z(&self) -> &[f32] {
        self.0.plane(2)
    }

    /// Vertex `i`, if there is one.
    pub fn get(&self, i: usize) -> Option<Vec3> {
        self.planes().get(i)
    }

    /// Interleaves back into `[x, y, z]` triples.
    pub fn to_interleaved(&self) -> Vec<[f32; 3]> {
        let [x, y, z] = self.0.planes();
        x.iter().zip(y).zip(z).map(|((&x, &y), &z)| [x, y, z]).collect()
    }

    /// Interleaves back into glam vectors.
    pub fn to_vec3(&self) -> Vec<Vec3> {
        let [x, y, z] = self.0.planes();
        x.iter().zip(y).zip(z).map(|((&x, &y), &z)| Vec3::new(x, y, z)).collect()
    }
}

/// Owned four-plane storage for tangents (`alloc` feature), laid out like
/// [`Vec3Buffer`]: one allocation, planes staggered modulo 4 KiB.
#[derive(Clone, Debug, PartialEq)]
pub struct Vec4Buffer(Planes<4>);

impl Default for Vec4Buffer {
    fn default() -> Self {
        Self::zeroed(0)
    }
}

impl Vec4Buffer {
    /// `n` zero vectors.
    pub fn zeroed(n: usize) -> Self {
        Self(Planes::zeroed(n))
    }

    /// Splits interleaved `[x, y, z, w]` quadruples into planes.
    pub fn from_interleaved(src: &[[f32; 4]]) -> Self {
        Self(Planes::from_fn(src.len(), |v, p| src[v][p]))
    }

    /// Splits glam vectors into planes.
    pub fn from_vec4(src: &[Vec4]) -> Self {
        Self(Planes::from_fn(src.len(), |v, p| src[v][p]))
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.0.len
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.0.len == 0
    }

    /// A read view.
    pub fn planes(&self) -> Vec4Planes<'_> {
        let [x, y, z, w] = self.0.planes();
        Vec4Planes { xyz: Vec3Planes { x, y, z }, w }
    }

    /// A write view.
    pub fn planes_mut(&mut self) -> Vec4PlanesMut<'_> {
        let [x, y, z, w] = self.0.planes_mut();
        Vec4PlanesMut { xyz: Vec3PlanesMut { x, y, z }, w }
    }

    /// The x plane.
    pub fn x(&self) -> &[f32] {
        self.0.plane(0)
    }

    /// The y plane.
    pub fn y(&self) -> &[f32] {
        self.0.plane(1)
    }

    /// The z plane.
    pub fn z(&self) -> &[f32] {
        self.0.plane(2)
    }

    /// The w plane (tangent handedness, carried through skinning unchanged).
    pub fn w(&self) -> &[f32] {
        self.0.plane(3)
    }

    /// Interleaves back into `[x, y, z, w]`.
    pub fn to_interleaved(&self) -> Vec<[f32; 4]> {
        let [x, y, z, w] = self.0.planes();
        (0..self.len()).map(|i| [x[i], y[i], z[i], w[i]]).collect()
    }
}

/// The shape of plane-major influence storage ([`InfluenceBuffer::from_planes`]): named
/// fields, so the two counts cannot be swapped silently.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlaneLayout {
    /// Influence slots per vertex (`K`, 1–8): the number of planes.
    pub slots: usize,
    /// Vertices: the length of each plane.
    pub vertices: usize,
}

/// Owned, validated influence planes (`alloc` feature): what a mesh loader keeps.
#[derive(Clone, Debug, PartialEq)]
pub struct InfluenceBuffer<J, W> {
    joints: Vec<J>,
    weights: Vec<W>,
    slots: usize,
    len: usize,
    joint_count: usize,
    /// The largest joint index, recorded when the planes were validated (joints never
    /// change afterwards), so [`view`](Self::view) is O(1).
    max_joint: Option<u32>,
}

impl<J: JointIndex, W: Weight> InfluenceBuffer<J, W> {
    /// Builds planes from glTF-style interleaved sets: `sets[s]` is `(JOINTS_s,
    /// WEIGHTS_s)`, each `[T; 4]` per vertex, so one set gives K = 4 and two give K = 8.
    /// Use [`InfluenceBuffer::from_interleaved`] for other group sizes.
    ///
    /// # Errors
    /// As [`InfluenceBuffer::from_interleaved`].
    pub fn from_gltf(
        sets: &[GltfSet<'_, J, W>],
        joint_count: usize,
        policy: WeightSumPolicy,
    ) -> Result<Self, Error> {
        let slots = sets.len() * 4;
        if sets.is_empty() || slots > MAX_INFLUENCES {
            return Err(Error::InfluenceCount { found: slots });
        }
        let len = sets[0].0.len();
        let total = len
            .checked_mul(slots)
            .ok_or(Error::SizeOverflow { vertices: len, influences: slots })?;
        let mut joints = Vec::with_capacity(total);
        let mut weights = Vec::with_capacity(total);
        for (s, &(js, ws)) in sets.iter().enumerate() {
            check_len(Stream::Joints { slot: 4 * s }, len, js.len())?;
            check_len(Stream::Weights { slot: 4 * s }, len, ws.len())?;
            for k in 0..4 {
                joints.extend(js.iter().map(|j| j[k]));
                weights.extend(ws.iter().map(|w| w[k]));
            }
        }
        Self::from_planes(
            joints,
            weights,
            PlaneLayout { slots, vertices: len },
            joint_count,
            policy,
        )
    }

    /// Builds `N` slots from interleaved `[J; N]` / `[W; N]` groups, one per vertex.
    ///
    /// # Errors
    /// [`Error::InfluenceCount`] unless `1 ≤ N ≤ 8`, [`Error::LengthMismatch`] if the two
    /// slices differ in length, [`Error::SizeOverflow`], then everything
    /// [`Influences::new`] reports.
    pub fn from_interleaved<const N: usize>(
        joints: &[[J; N]],
        weights: &[[W; N]],
        joint_count: usize,
        policy: WeightSumPolicy,
    ) -> Result<Self, Error> {
        if N == 0 || N > MAX_INFLUENCES {
            return Err(Error::InfluenceCount { found: N });
        }
        let len = joints.len();
        check_len(Stream::Weights { slot: 0 }, len, weights.len())?;
        let total =
            len.checked_mul(N).ok_or(Error::SizeOverflow { vertices: len, influences: N })?;
        let mut jp = alloc::vec![J::default(); total];
        let mut wp = alloc::vec![W::default(); total];
        deinterleave_slots(joints, &mut jp)?;
        deinterleave_slots(weights, &mut wp)?;
        Self::from_planes(jp, wp, PlaneLayout { slots: N, vertices: len }, joint_count, policy)
    }

    /// Takes plane-major storage (`joints[k * vertices + v]`) of the given shape and
    /// validates it.
    ///
    /// ```
    /// use skinning::{InfluenceBuffer, PlaneLayout, WeightSumPolicy};
    /// // Two slots of three vertices: slot 0's plane, then slot 1's.
    /// let joints = vec![0u8, 1, 2, 1, 0, 0];
    /// let weights = vec![1.0f32, 0.5, 0.25, 0.0, 0.5, 0.75];
    /// let layout = PlaneLayout { slots: 2, vertices: 3 };
    /// let b = InfluenceBuffer::from_planes(joints, weights, layout, 3, WeightSumPolicy::DEFAULT)?;
    /// assert_eq!((b.len(), b.slots()), (3, 2));
    /// # Ok::<(), skinning::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::InfluenceCount`], [`Error::SizeOverflow`], [`Error::LengthMismatch`] if a
    /// vector is not `slots × vertices` long, then everything [`Influences::new`]
    /// reports.
    pub fn from_planes(
        joints: Vec<J>,
        weights: Vec<W>,
        layout: PlaneLayout,
        joint_count: usize,
        policy: WeightSumPolicy,
    ) -> Result<Self, Error> {
        let PlaneLayout { slots, vertices: len } = layout;
        if slots == 0 || slots > MAX_INFLUENCES {
            return Err(Error::InfluenceCount { found: slots });
        }
        let total = len
            .checked_mul(slots)
            .ok_or(Error::SizeOverflow { vertices: len, influences: slots })?;
        check_len(Stream::Joints { slot: 0 }, total, joints.len())?;
        check_len(Stream::Weights { slot: 0 }, total, weights.len())?;
        let mut this = Self { joints, weights, slots, len, joint_count, max_joint: None };
        this.max_joint = this.validate(policy)?.max_joint();
        Ok(this)
    }

    /// Plane-major storage derived from a validated buffer or view (the same joints and
    /// non-zero weights per vertex, moved between slots or vertices): not re-validated.
    pub(crate) fn from_validated_planes(
        joints: Vec<J>,
        weights: Vec<W>,
        slots: usize,
        len: usize,
        max_joint: Option<u32>,
    ) -> Self {
        let joint_count = max_joint.map_or(0, |m| m as usize + 1);
        Self { joints, weights, slots, len, joint_count, max_joint }
    }

    /// The planes as slices, one per slot (empty slices past `slots`).
    #[allow(clippy::type_complexity)]
    fn planes(&self) -> ([&[J]; MAX_INFLUENCES], [&[W]; MAX_INFLUENCES]) {
        let mut jp: [&[J]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
        let mut wp: [&[W]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
        if self.len > 0 {
            for (k, c) in self.joints.chunks_exact(self.len).enumerate() {
                jp[k] = c;
            }
            for (k, c) in self.weights.chunks_exact(self.len).enumerate() {
                wp[k] = c;
            }
        }
        (jp, wp)
    }

    fn validate(&self, policy: WeightSumPolicy) -> Result<Influences<'_, J, W>, Error> {
        let (jp, wp) = self.planes();
        Influences::new(&jp[..self.slots], &wp[..self.slots], self.joint_count, policy)
    }

    /// A validated view for skinning.
    ///
    /// O(1): the planes were validated when the buffer was built and can only change
    /// through [`normalize`](Self::normalize), which keeps them valid and never touches
    /// joints, so the view reuses the recorded largest joint instead of re-scanning.
    pub fn view(&self) -> Influences<'_, J, W> {
        let (joints, weights) = self.planes();
        Influences::from_validated(joints, weights, self.slots, self.len, self.max_joint)
    }

    /// Rescales weights so every vertex sums to one (see [`normalize_weights`]).
    pub fn normalize(&mut self) {
        if self.len == 0 {
            return;
        }
        let mut planes: Vec<&mut [W]> = self.weights.chunks_exact_mut(self.len).collect();
        // Weights were validated finite and non-negative, so this cannot fail.
        let _ = normalize_weights(&mut planes);
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Influence slots per vertex.
    pub fn slots(&self) -> usize {
        self.slots
    }

    /// Plane-major weights (`weights[k * len + v]`).
    pub fn weights(&self) -> &[W] {
        &self.weights
    }

    /// Plane-major joints (`joints[k * len + v]`).
    pub fn joints(&self) -> &[J] {
        &self.joints
    }
}
