//! Structure-of-arrays vertex streams and influence planes, their conversions from
//! interleaved (glTF-style) data, and the one-time validation the kernel relies on.
//!
//! Everything here is plain data and checks: no matrices, no kernel. What is validated
//! here (plane lengths, joint ranges, finite non-negative weights) is what lets the
//! kernel run with one O(1) check per call.
//!
//! # Layout
//! A vector stream is three (or four) planes `x[]`, `y[]`, `z[]` (`w[]`), one `f32` per
//! vertex each. Influences are `K` slots per vertex (1 ≤ K ≤ 8); slot `k` is one joint
//! plane and one weight plane: `joints[k][v]`, `weights[k][v]` are vertex `v`'s k-th
//! joint and weight. glTF's JOINTS_0/WEIGHTS_0 give slots 0–3, JOINTS_1/WEIGHTS_1 slots
//! 4–7.

#[cfg(feature = "alloc")]
use alloc::vec::Vec;
use glam::{Vec3, Vec4};

use core::ops::Range;

use crate::error::{Error, Stream, check_len, check_range};

/// The largest number of influence slots per vertex.
pub const MAX_INFLUENCES: usize = 8;

/// Tolerance of [`WeightSumPolicy::NearOne`]'s default, [`WeightSumPolicy::DEFAULT`]:
/// `|Σw − 1| ≤ 2·10⁻³`.
///
/// Why this number: float32 rounding of eight weights and their sum stays below 10⁻⁶,
/// and exporters that write weights with three decimals stay below 10⁻³; yet one step of
/// a `u8` weight (1/255 ≈ 3.9·10⁻³) is larger, so a quantised vertex whose integers do
/// not add up to 255 is reported — run [`normalize_weights`] on such data first.
pub const SUM_TOLERANCE: f32 = 2e-3;

fn check_planes(axes: &[(char, usize)]) -> Result<usize, Error> {
    let expected = axes[0].1;
    for &(axis, found) in &axes[1..] {
        if found != expected {
            return Err(Error::PlaneMismatch { axis, expected, found });
        }
    }
    Ok(expected)
}

/// A read view of a 3-component stream stored as three planes.
#[derive(Clone, Copy, Debug)]
pub struct Vec3Planes<'a> {
    x: &'a [f32],
    y: &'a [f32],
    z: &'a [f32],
}

impl<'a> Vec3Planes<'a> {
    /// Views three planes of equal length.
    ///
    /// # Errors
    /// [`Error::PlaneMismatch`] if `y` or `z` differs in length from `x`.
    pub fn new(x: &'a [f32], y: &'a [f32], z: &'a [f32]) -> Result<Self, Error> {
        check_planes(&[('x', x.len()), ('y', y.len()), ('z', z.len())])?;
        Ok(Self { x, y, z })
    }

    /// An empty stream.
    pub const EMPTY: Vec3Planes<'static> = Vec3Planes { x: &[], y: &[], z: &[] };

    /// Number of vertices.
    #[inline]
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether the stream has no vertices.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Vertices `range` of this view, in O(1) (no copy, no re-validation).
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `range` is not within `0..len()`.
    pub fn slice(&self, range: Range<usize>) -> Result<Self, Error> {
        check_range(range.start, range.end, self.len())?;
        let [x, y, z] = self.planes().map(|p| &p[range.clone()]);
        Ok(Self { x, y, z })
    }

    /// The vertices before `mid` and from `mid` on, in O(1).
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `mid > len()`.
    pub fn split_at(&self, mid: usize) -> Result<(Self, Self), Error> {
        Ok((self.slice(0..mid)?, self.slice(mid..self.len())?))
    }

    /// The three planes.
    #[inline]
    pub fn planes(&self) -> [&'a [f32]; 3] {
        [self.x, self.y, self.z]
    }

    /// Vertex `i` as a vector, or `None` past the end.
    #[inline]
    pub fn get(&self, i: usize) -> Option<Vec3> {
        Some(Vec3::new(*self.x.get(i)?, self.y[i], self.z[i]))
    }

    /// Writes the stream into an interleaved slice of the same length.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] (stream [`Stream::Interleaved`]) if `dst` has another
    /// length; nothing is written then.
    pub fn interleave_into(&self, dst: &mut [[f32; 3]]) -> Result<(), Error> {
        check_len(Stream::Interleaved, self.len(), dst.len())?;
        for (i, d) in dst.iter_mut().enumerate() {
            *d = [self.x[i], self.y[i], self.z[i]];
        }
        Ok(())
    }
}

/// A read view of a 4-component stream (tangents: xyz and the handedness sign w).
#[derive(Clone, Copy, Debug)]
pub struct Vec4Planes<'a> {
    xyz: Vec3Planes<'a>,
    w: &'a [f32],
}

impl<'a> Vec4Planes<'a> {
    /// Views four planes of equal length.
    ///
    /// # Errors
    /// [`Error::PlaneMismatch`] if `y`, `z` or `w` differs in length from `x`.
    pub fn new(x: &'a [f32], y: &'a [f32], z: &'a [f32], w: &'a [f32]) -> Result<Self, Error> {
        check_planes(&[('x', x.len()), ('y', y.len()), ('z', z.len()), ('w', w.len())])?;
        Ok(Self { xyz: Vec3Planes { x, y, z }, w })
    }

    /// Number of vertices.
    #[inline]
    pub fn len(&self) -> usize {
        self.w.len()
    }

    /// Whether the stream has no vertices.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.w.is_empty()
    }
    /// Vertices `range` of this view, in O(1) (no copy, no re-validation).
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `range` is not within `0..len()`.
    pub fn slice(&self, range: Range<usize>) -> Result<Self, Error> {
        let xyz = self.xyz.slice(range.clone())?;
        Ok(Self { xyz, w: &self.w[range] })
    }

    /// The vertices before `mid` and from `mid` on, in O(1).
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `mid > len()`.
    pub fn split_at(&self, mid: usize) -> Result<(Self, Self), Error> {
        Ok((self.slice(0..mid)?, self.slice(mid..self.len())?))
    }

    /// The x, y and z planes.
    #[inline]
    pub fn xyz(&self) -> Vec3Planes<'a> {
        self.xyz
    }

    /// The w plane.
    #[inline]
    pub fn w(&self) -> &'a [f32] {
        self.w
    }

    /// Vertex `i` as a vector, or `None` past the end.
    #[inline]
    pub fn get(&self, i: usize) -> Option<Vec4> {
        Some(self.xyz.get(i)?.extend(*self.w.get(i)?))
    }

    /// Writes the stream into an interleaved slice of the same length.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] if `dst` has another length; nothing is written then.
    pub fn interleave_into(&self, dst: &mut [[f32; 4]]) -> Result<(), Error> {
        check_len(Stream::Interleaved, self.len(), dst.len())?;
        let [x, y, z] = self.xyz.planes();
        for (i, d) in dst.iter_mut().enumerate() {
            *d = [x[i], y[i], z[i], self.w[i]];
        }
        Ok(())
    }
}

/// A write view of a 3-component stream stored as three planes.
#[derive(Debug)]
pub struct Vec3PlanesMut<'a> {
    x: &'a mut [f32],
    y: &'a mut [f32],
    z: &'a mut [f32],
}

impl<'a> Vec3PlanesMut<'a> {
    /// Views three planes of equal length.
    ///
    /// # Errors
    /// [`Error::PlaneMismatch`] if `y` or `z` differs in length from `x`.
    pub fn new(x: &'a mut [f32], y: &'a mut [f32], z: &'a mut [f32]) -> Result<Self, Error> {
        check_planes(&[('x', x.len()), ('y', y.len()), ('z', z.len())])?;
        Ok(Self { x, y, z })
    }

    /// Number of vertices.
    #[inline]
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether the stream has no vertices.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// A read view of the same planes.
    #[inline]
    pub fn as_planes(&self) -> Vec3Planes<'_> {
        Vec3Planes { x: self.x, y: self.y, z: self.z }
    }
    /// Vertices `range` of this view, in O(1). Consumes the view (call
    /// [`reborrow`](Self::reborrow) first to keep it).
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `range` is not within `0..len()`.
    pub fn slice(self, range: Range<usize>) -> Result<Self, Error> {
        check_range(range.start, range.end, self.len())?;
        let Self { x, y, z } = self;
        Ok(Self { x: &mut x[range.clone()], y: &mut y[range.clone()], z: &mut z[range] })
    }

    /// The vertices before `mid` and from `mid` on, as two views that can be written
    /// independently (from two threads), in O(1). Consumes the view.
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `mid > len()`.
    pub fn split_at(self, mid: usize) -> Result<(Self, Self), Error> {
        check_range(0, mid, self.len())?;
        let Self { x, y, z } = self;
        let ((x0, x1), (y0, y1), (z0, z1)) =
            (x.split_at_mut(mid), y.split_at_mut(mid), z.split_at_mut(mid));
        Ok((Self { x: x0, y: y0, z: z0 }, Self { x: x1, y: y1, z: z1 }))
    }

    /// Reborrows the view (to pass it on without giving it up).
    #[inline]
    pub fn reborrow(&mut self) -> Vec3PlanesMut<'_> {
        Vec3PlanesMut { x: self.x, y: self.y, z: self.z }
    }

    /// The three planes, mutably.
    #[inline]
    pub fn planes_mut(&mut self) -> [&mut [f32]; 3] {
        [&mut *self.x, &mut *self.y, &mut *self.z]
    }

    /// Fills the planes from an interleaved slice of the same length.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] if `src` has another length; nothing is written then.
    pub fn deinterleave_from(&mut self, src: &[[f32; 3]]) -> Result<(), Error> {
        check_len(Stream::Interleaved, self.len(), src.len())?;
        for (i, s) in src.iter().enumerate() {
            [self.x[i], self.y[i], self.z[i]] = *s;
        }
        Ok(())
    }

    /// Fills the planes from a slice of glam vectors of the same length.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] if `src` has another length; nothing is written then.
    pub fn deinterleave_from_vec3(&mut self, src: &[Vec3]) -> Result<(), Error> {
        check_len(Stream::Interleaved, self.len(), src.len())?;
        for (i, s) in src.iter().enumerate() {
            [self.x[i], self.y[i], self.z[i]] = s.to_array();
        }
        Ok(())
    }
}

/// A write view of a 4-component stream (tangents).
#[derive(Debug)]
pub struct Vec4PlanesMut<'a> {
    xyz: Vec3PlanesMut<'a>,
    w: &'a mut [f32],
}

impl<'a> Vec4PlanesMut<'a> {
    /// Views four planes of equal length.
    ///
    /// # Errors
    /// [`Error::PlaneMismatch`] if `y`, `z` or `w` differs in length from `x`.
    pub fn new(
        x: &'a mut [f32],
        y: &'a mut [f32],
        z: &'a mut [f32],
        w: &'a mut [f32],
    ) -> Result<Self, Error> {
        check_planes(&[('x', x.len()), ('y', y.len()), ('z', z.len()), ('w', w.len())])?;
        Ok(Self { xyz: Vec3PlanesMut { x, y, z }, w })
    }

    /// Number of vertices.
    #[inline]
    pub fn len(&self) -> usize {
        self.w.len()
    }

    /// Whether the stream has no vertices.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.w.is_empty()
    }

    /// A read view of the same planes.
    #[inline]
    pub fn as_planes(&self) -> Vec4Planes<'_> {
        Vec4Planes { xyz: self.xyz.as_planes(), w: self.w }
    }
    /// Vertices `range` of this view, in O(1). Consumes the view (call
    /// [`reborrow`](Self::reborrow) first to keep it).
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `range` is not within `0..len()`.
    pub fn slice(self, range: Range<usize>) -> Result<Self, Error> {
        let Self { xyz, w } = self;
        let xyz = xyz.slice(range.clone())?;
        Ok(Self { xyz, w: &mut w[range] })
    }

    /// The vertices before `mid` and from `mid` on, as two independent views, in O(1).
    /// Consumes the view.
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `mid > len()`.
    pub fn split_at(self, mid: usize) -> Result<(Self, Self), Error> {
        let Self { xyz, w } = self;
        let (a, b) = xyz.split_at(mid)?;
        let (w0, w1) = w.split_at_mut(mid);
        Ok((Self { xyz: a, w: w0 }, Self { xyz: b, w: w1 }))
    }

    /// Reborrows the view.
    #[inline]
    pub fn reborrow(&mut self) -> Vec4PlanesMut<'_> {
        Vec4PlanesMut { xyz: self.xyz.reborrow(), w: self.w }
    }

    /// The x, y, z and w planes, mutably.
    #[inline]
    pub fn planes_mut(&mut self) -> [&mut [f32]; 4] {
        let [x, y, z] = self.xyz.planes_mut();
        [x, y, z, &mut *self.w]
    }

    /// Fills the planes from an interleaved slice of the same length.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] if `src` has another length; nothing is written then.
    pub fn deinterleave_from(&mut self, src: &[[f32; 4]]) -> Result<(), Error> {
        check_len(Stream::Interleaved, self.len(), src.len())?;
        let [x, y, z, w] = self.planes_mut();
        for (i, s) in src.iter().enumerate() {
            [x[i], y[i], z[i], w[i]] = *s;
        }
        Ok(())
    }
}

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
#[cfg(feature = "alloc")]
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
#[cfg(feature = "alloc")]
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
#[cfg(feature = "alloc")]
#[derive(Clone, Debug)]
struct Planes<const P: usize> {
    data: Vec<f32>,
    len: usize,
    starts: [usize; P],
}

#[cfg(feature = "alloc")]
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

#[cfg(feature = "alloc")]
impl<const P: usize> PartialEq for Planes<P> {
    fn eq(&self, other: &Self) -> bool {
        self.planes() == other.planes()
    }
}

/// Owned three-plane storage (`alloc` feature): one allocation, planes staggered so
/// they never share an offset modulo 4 KiB (see the crate's README, "Memory layout").
#[cfg(feature = "alloc")]
#[derive(Clone, Debug, PartialEq)]
pub struct Vec3Buffer(Planes<3>);

#[cfg(feature = "alloc")]
impl Default for Vec3Buffer {
    fn default() -> Self {
        Self::zeroed(0)
    }
}

#[cfg(feature = "alloc")]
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
#[cfg(feature = "alloc")]
#[derive(Clone, Debug, PartialEq)]
pub struct Vec4Buffer(Planes<4>);

#[cfg(feature = "alloc")]
impl Default for Vec4Buffer {
    fn default() -> Self {
        Self::zeroed(0)
    }
}

#[cfg(feature = "alloc")]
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

mod sealed {
    pub trait Sealed {}
    impl Sealed for u8 {}
    impl Sealed for u16 {}
    impl Sealed for f32 {}
    impl Sealed for super::Unorm8 {}
    impl Sealed for super::Unorm16 {}
}

/// A joint index type: `u8` or `u16` (glTF JOINTS_n component types).
pub trait JointIndex:
    bytemuck::Pod + Default + core::fmt::Debug + Send + Sync + sealed::Sealed
{
    /// How many joints this type can address.
    const COUNT: usize;
    /// The index as `usize`.
    fn index(self) -> usize;
    /// The index from a `usize`, or `None` if it does not fit.
    fn from_index(i: usize) -> Option<Self>;
}

impl JointIndex for u8 {
    const COUNT: usize = 256;
    #[inline(always)]
    fn index(self) -> usize {
        self as usize
    }
    #[inline]
    fn from_index(i: usize) -> Option<Self> {
        u8::try_from(i).ok()
    }
}

impl JointIndex for u16 {
    const COUNT: usize = 65536;
    #[inline(always)]
    fn index(self) -> usize {
        self as usize
    }
    #[inline]
    fn from_index(i: usize) -> Option<Self> {
        u16::try_from(i).ok()
    }
}

/// A weight normalised from `u8`: the value is `q / 255` (glTF `UNSIGNED_BYTE`,
/// normalized).
#[repr(transparent)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Unorm8(pub u8);

/// A weight normalised from `u16`: the value is `q / 65535` (glTF `UNSIGNED_SHORT`,
/// normalized).
#[repr(transparent)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Unorm16(pub u16);

/// A weight type: `f32`, [`Unorm8`] or [`Unorm16`] (glTF WEIGHTS_n component types).
///
/// Quantised weights are dequantised as `q as f32 / MAX` (a correctly rounded IEEE
/// division, the glTF formula), so every backend sees the same `f32` weight.
pub trait Weight:
    bytemuck::Pod + Default + core::fmt::Debug + Send + Sync + sealed::Sealed
{
    /// The weight as `f32`.
    fn to_f32(self) -> f32;

    /// For quantised types the divisor of `q / MAX` (255 or 65535); 0 for `f32`.
    #[doc(hidden)]
    const QUANTUM_MAX: u32;

    /// For quantised types the stored integer `q`; 0 for `f32`.
    #[doc(hidden)]
    fn quantum(self) -> i32;

    /// Rescales one vertex's weights so they sum to one: exactly `MAX` for quantised
    /// types, within rounding for `f32`. An all-zero vertex becomes `[1, 0, …]`.
    /// Weights must already be finite and non-negative.
    #[doc(hidden)]
    fn normalize_vertex(ws: &mut [Self]);
}

impl Weight for f32 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }

    const QUANTUM_MAX: u32 = 0;

    #[inline(always)]
    fn quantum(self) -> i32 {
        0
    }

    fn normalize_vertex(ws: &mut [Self]) {
        let sum = ws.iter().fold(0.0f32, |s, &w| s + w);
        if sum > 0.0 && sum.is_finite() {
            for w in ws.iter_mut() {
                *w /= sum;
            }
        } else if let Some((first, rest)) = ws.split_first_mut() {
            // All zero (or, with huge weights, an overflowing sum: fall back to the
            // largest weight's share computed in f64).
            if sum == 0.0 {
                *first = 1.0;
                rest.iter_mut().for_each(|w| *w = 0.0);
            } else {
                let sum64: f64 = ws.iter().map(|&w| f64::from(w)).sum();
                for w in ws.iter_mut() {
                    *w = (f64::from(*w) / sum64) as f32;
                }
            }
        }
    }
}

macro_rules! unorm_weight {
    ($t:ty, $max:expr) => {
        impl Weight for $t {
            #[inline(always)]
            fn to_f32(self) -> f32 {
                self.0 as f32 / $max as f32
            }

            const QUANTUM_MAX: u32 = $max;

            #[inline(always)]
            fn quantum(self) -> i32 {
                i32::from(self.0)
            }

            fn normalize_vertex(ws: &mut [Self]) {
                normalize_quantized(ws, $max, |w| u64::from(w.0), |q| Self(q as _));
            }
        }
    };
}
unorm_weight!(Unorm8, 255u32);
unorm_weight!(Unorm16, 65535u32);

/// Largest-remainder rescaling of integer weights so they add up to exactly `max`.
/// Ties in the remainder go to the lower slot, so the result is deterministic.
fn normalize_quantized<W: Copy>(
    ws: &mut [W],
    max: u32,
    get: impl Fn(W) -> u64,
    put: impl Fn(u64) -> W,
) {
    let max = u64::from(max);
    let sum: u64 = ws.iter().map(|&w| get(w)).sum();
    if sum == 0 {
        for (i, w) in ws.iter_mut().enumerate() {
            *w = put(if i == 0 { max } else { 0 });
        }
        return;
    }
    let mut rem = [0u64; MAX_INFLUENCES];
    let mut total = 0u64;
    for (i, w) in ws.iter_mut().enumerate() {
        let scaled = get(*w) * max;
        let q = scaled / sum;
        rem[i] = scaled % sum;
        total += q;
        *w = put(q);
    }
    // total ≤ max and max − total < number of slots: hand out the missing units to the
    // largest remainders.
    for _ in total..max {
        let mut best = 0;
        for i in 1..ws.len() {
            if rem[i] > rem[best] {
                best = i;
            }
        }
        rem[best] = 0;
        ws[best] = put(get(ws[best]) + 1);
    }
}

/// How [`Influences::new`] treats each vertex's weight sum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WeightSumPolicy {
    /// Only require finite, non-negative weights. Sums other than one scale the skinned
    /// vertex (a rest pose under identity joints moves toward the origin); that is the
    /// caller's decision.
    Unchecked,
    /// Also require `|Σw − 1| ≤ tolerance` for every vertex, and report an all-zero
    /// vertex as [`Error::ZeroWeights`].
    NearOne {
        /// The largest accepted `|Σw − 1|`.
        tolerance: f32,
    },
}

impl WeightSumPolicy {
    /// `NearOne` with [`SUM_TOLERANCE`].
    pub const DEFAULT: Self = Self::NearOne { tolerance: SUM_TOLERANCE };
}

impl Default for WeightSumPolicy {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Validated influence planes: `K` joint planes and `K` weight planes of equal length,
/// every joint below the skeleton's joint count, every weight finite and non-negative.
///
/// Validation runs once, here, in O(vertices × K); skinning then checks only that the
/// palette covers [`Influences::max_joint`], in O(1). Build it once per mesh and keep it.
///
/// ```
/// use skinning::{Influences, Unorm8, WeightSumPolicy};
/// let joints0 = [0u8, 1, 2];
/// let joints1 = [1u8, 0, 0];
/// let weights0 = [Unorm8(255), Unorm8(128), Unorm8(0)];
/// let weights1 = [Unorm8(0), Unorm8(127), Unorm8(255)];
/// let infl = Influences::new(&[&joints0, &joints1], &[&weights0, &weights1], 3, WeightSumPolicy::DEFAULT)?;
/// assert_eq!((infl.len(), infl.slots(), infl.max_joint()), (3, 2, Some(2)));
/// # Ok::<(), skinning::Error>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Influences<'a, J, W> {
    joints: [&'a [J]; MAX_INFLUENCES],
    weights: [&'a [W]; MAX_INFLUENCES],
    slots: usize,
    len: usize,
    max_joint: Option<u32>,
}

impl<'a, J: JointIndex, W: Weight> Influences<'a, J, W> {
    /// A view of planes already known to be valid (derived from validated influences by
    /// moving slots of each vertex, as compaction does). `max_joint` is theirs.
    pub(crate) fn from_validated(
        joints: [&'a [J]; MAX_INFLUENCES],
        weights: [&'a [W]; MAX_INFLUENCES],
        slots: usize,
        len: usize,
        max_joint: Option<u32>,
    ) -> Self {
        Self { joints, weights, slots, len, max_joint }
    }

    /// Validates and views influence planes: `joints[k]` and `weights[k]` are slot `k`.
    ///
    /// # Errors
    /// In the order checked: [`Error::InfluenceCount`] (not 1..=8 slots),
    /// [`Error::SlotCountMismatch`], [`Error::LengthMismatch`] (a plane's length differs
    /// from `joints[0]`'s), then per vertex in order [`Error::JointOutOfRange`],
    /// [`Error::WeightNotFinite`], [`Error::WeightNegative`], and with
    /// [`WeightSumPolicy::NearOne`] [`Error::ZeroWeights`] and [`Error::WeightSum`].
    pub fn new(
        joints: &[&'a [J]],
        weights: &[&'a [W]],
        joint_count: usize,
        policy: WeightSumPolicy,
    ) -> Result<Self, Error> {
        let slots = joints.len();
        if slots == 0 || slots > MAX_INFLUENCES {
            return Err(Error::InfluenceCount { found: slots });
        }
        if weights.len() != slots {
            return Err(Error::SlotCountMismatch { joints: slots, weights: weights.len() });
        }
        let len = joints[0].len();
        for slot in 0..slots {
            check_len(Stream::Joints { slot }, len, joints[slot].len())?;
            check_len(Stream::Weights { slot }, len, weights[slot].len())?;
        }
        let mut max_joint: Option<u32> = None;
        for vertex in 0..len {
            let mut sum = 0.0f32;
            let mut all_zero = true;
            for slot in 0..slots {
                let j = joints[slot][vertex].index();
                if j >= joint_count {
                    return Err(Error::JointOutOfRange {
                        vertex,
                        slot,
                        joint: j as u32,
                        joint_count,
                    });
                }
                max_joint = Some(max_joint.map_or(j as u32, |m| m.max(j as u32)));
                let w = weights[slot][vertex].to_f32();
                if !w.is_finite() {
                    return Err(Error::WeightNotFinite { vertex, slot, value: w });
                }
                if w < 0.0 {
                    return Err(Error::WeightNegative { vertex, slot, value: w });
                }
                all_zero &= w == 0.0;
                sum += w;
            }
            if let WeightSumPolicy::NearOne { tolerance } = policy {
                if all_zero {
                    return Err(Error::ZeroWeights { vertex });
                }
                // Written so that a NaN tolerance rejects rather than accepts.
                let within = (sum - 1.0).abs() <= tolerance;
                if !within {
                    return Err(Error::WeightSum { vertex, sum });
                }
            }
        }
        let mut j: [&'a [J]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
        let mut w: [&'a [W]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
        j[..slots].copy_from_slice(joints);
        w[..slots].copy_from_slice(weights);
        Ok(Self { joints: j, weights: w, slots, len, max_joint })
    }

    /// Number of vertices.
    #[inline]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no vertices.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Influence slots per vertex (`K`).
    #[inline]
    pub fn slots(&self) -> usize {
        self.slots
    }
    /// Vertices `range` of these influences, in O(1) and without re-validation: the
    /// whole view's [`max_joint`](Self::max_joint) stays the piece's bound (a valid one,
    /// perhaps not the tightest). A job split into pieces, each skinned with its own
    /// sub-range views, gives the same bits as the whole job on every backend.
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `range` is not within `0..len()`.
    pub fn slice(&self, range: Range<usize>) -> Result<Self, Error> {
        check_range(range.start, range.end, self.len)?;
        // Slots past `slots` are empty planes and stay empty.
        let (mut joints, mut weights) = (self.joints, self.weights);
        for (j, w) in joints.iter_mut().zip(&mut weights).take(self.slots) {
            (*j, *w) = (&j[range.clone()], &w[range.clone()]);
        }
        Ok(Self { joints, weights, slots: self.slots, len: range.len(), max_joint: self.max_joint })
    }

    /// The vertices before `mid` and from `mid` on, in O(1) (see [`slice`](Self::slice)).
    ///
    /// # Errors
    /// [`Error::RangeOutOfBounds`] if `mid > len()`.
    pub fn split_at(&self, mid: usize) -> Result<(Self, Self), Error> {
        Ok((self.slice(0..mid)?, self.slice(mid..self.len)?))
    }

    /// The largest joint index any vertex uses (`None` when there are no vertices).
    #[inline]
    pub fn max_joint(&self) -> Option<u32> {
        self.max_joint
    }

    /// The joint planes, one per slot.
    #[inline]
    pub fn joint_planes(&self) -> &[&'a [J]] {
        &self.joints[..self.slots]
    }

    /// The weight planes, one per slot.
    #[inline]
    pub fn weight_planes(&self) -> &[&'a [W]] {
        &self.weights[..self.slots]
    }

    /// Vertex `v`'s joint and weight in `slot`, or `None` out of range.
    #[inline]
    pub fn get(&self, v: usize, slot: usize) -> Option<(J, W)> {
        if slot >= self.slots {
            return None;
        }
        Some((*self.joints[slot].get(v)?, *self.weights[slot].get(v)?))
    }
}

/// Rescales every vertex's weights so they sum to one, in place: `f32` weights are
/// divided by their sum; quantised weights are redistributed (largest remainder) so
/// their integers add up to exactly 255 or 65535, the rounding of which is otherwise a
/// visible source of artefacts (a vertex whose `u8` weights sum to 254 shrinks toward
/// the origin by 1/255).
///
/// A vertex whose weights are all zero becomes a rigid binding to its slot-0 joint
/// (weight one there, zero elsewhere): the vertex then follows a real joint instead of
/// collapsing to the origin, and slot 0 is where exporters put the dominant joint.
///
/// `planes[k]` is slot `k`'s weight plane; all must have the same length.
///
/// # Errors
/// [`Error::InfluenceCount`], [`Error::LengthMismatch`], or for `f32`
/// [`Error::WeightNotFinite`] / [`Error::WeightNegative`] naming the first bad weight.
/// Nothing is written on error.
pub fn normalize_weights<W: Weight>(planes: &mut [&mut [W]]) -> Result<(), Error> {
    let slots = planes.len();
    if slots == 0 || slots > MAX_INFLUENCES {
        return Err(Error::InfluenceCount { found: slots });
    }
    let len = planes[0].len();
    for (slot, p) in planes.iter().enumerate() {
        check_len(Stream::Weights { slot }, len, p.len())?;
    }
    for vertex in 0..len {
        for (slot, p) in planes.iter().enumerate() {
            let value = p[vertex].to_f32();
            if !value.is_finite() {
                return Err(Error::WeightNotFinite { vertex, slot, value });
            }
            if value < 0.0 {
                return Err(Error::WeightNegative { vertex, slot, value });
            }
        }
    }
    let mut buf = [W::default(); MAX_INFLUENCES];
    for v in 0..len {
        for (k, p) in planes.iter().enumerate() {
            buf[k] = p[v];
        }
        W::normalize_vertex(&mut buf[..slots]);
        for (k, p) in planes.iter_mut().enumerate() {
            p[v] = buf[k];
        }
    }
    Ok(())
}

/// Splits interleaved per-vertex groups (glTF `JOINTS_n`/`WEIGHTS_n` are `[T; 4]`) into
/// planes: `out[k * n + v] = src[v][k]`, so `out.chunks(n)` are the slot planes.
///
/// # Errors
/// [`Error::LengthMismatch`] if `out.len() != N * src.len()`; nothing is written then.
pub fn deinterleave_slots<T: Copy, const N: usize>(
    src: &[[T; N]],
    out: &mut [T],
) -> Result<(), Error> {
    let n = src.len();
    let total = n.checked_mul(N).ok_or(Error::SizeOverflow { vertices: n, influences: N })?;
    check_len(Stream::Interleaved, total, out.len())?;
    if n == 0 {
        return Ok(());
    }
    for (k, plane) in out.chunks_exact_mut(n).enumerate() {
        for (d, s) in plane.iter_mut().zip(src) {
            *d = s[k];
        }
    }
    Ok(())
}

/// One glTF influence set: `(JOINTS_n, WEIGHTS_n)`, four per vertex.
pub type GltfSet<'a, J, W> = (&'a [[J; 4]], &'a [[W; 4]]);

/// Owned, validated influence planes (`alloc` feature): what a mesh loader keeps.
#[cfg(feature = "alloc")]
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

#[cfg(feature = "alloc")]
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
        Self::from_planes(joints, weights, slots, len, joint_count, policy)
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
        Self::from_planes(jp, wp, N, len, joint_count, policy)
    }

    /// Takes plane-major storage (`joints[k * len + v]`) and validates it.
    ///
    /// # Errors
    /// [`Error::InfluenceCount`], [`Error::LengthMismatch`] if a vector is not
    /// `slots × len` long, then everything [`Influences::new`] reports.
    pub fn from_planes(
        joints: Vec<J>,
        weights: Vec<W>,
        slots: usize,
        len: usize,
        joint_count: usize,
        policy: WeightSumPolicy,
    ) -> Result<Self, Error> {
        if slots == 0 || slots > MAX_INFLUENCES {
            return Err(Error::InfluenceCount { found: slots });
        }
        let total = len
            .checked_mul(slots)
            .ok_or(Error::SizeOverflow { vertices: len, influences: slots })?;
        check_len(Stream::Joints { slot: 0 }, total, joints.len())?;
        check_len(Stream::Weights { slot: 0 }, total, weights.len())?;
        let mut this = Self { joints, weights, slots, len, joint_count, max_joint: None };
        this.max_joint = this.validate(policy)?.max_joint;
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
        Influences { joints, weights, slots: self.slots, len: self.len, max_joint: self.max_joint }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantized_normalization_sums_exactly() {
        let mut a = [Unorm8(100), Unorm8(100), Unorm8(54), Unorm8(0)];
        Unorm8::normalize_vertex(&mut a);
        assert_eq!(a.iter().map(|w| u32::from(w.0)).sum::<u32>(), 255);
        let mut b = [Unorm16(1), Unorm16(1), Unorm16(1)];
        Unorm16::normalize_vertex(&mut b);
        assert_eq!(b.iter().map(|w| u32::from(w.0)).sum::<u32>(), 65535);
        assert_eq!(b, [Unorm16(21845), Unorm16(21845), Unorm16(21845)]);
        let mut z = [Unorm8(0); 4];
        Unorm8::normalize_vertex(&mut z);
        assert_eq!(z, [Unorm8(255), Unorm8(0), Unorm8(0), Unorm8(0)]);
        let mut f = [0.0f32, 0.0];
        f32::normalize_vertex(&mut f);
        assert_eq!(f, [1.0, 0.0]);
        let mut g = [1.0f32, 3.0];
        f32::normalize_vertex(&mut g);
        assert_eq!(g, [0.25, 0.75]);
    }

    #[test]
    fn influences_report_the_bad_vertex() {
        let j = [0u16, 1, 5];
        let w = [1.0f32, 1.0, 1.0];
        let e = Influences::new(&[&j], &[&w], 3, WeightSumPolicy::DEFAULT).unwrap_err();
        assert_eq!(e, Error::JointOutOfRange { vertex: 2, slot: 0, joint: 5, joint_count: 3 });
        let w2 = [1.0f32, f32::NAN, 1.0];
        let e = Influences::new(&[&j], &[&w2], 6, WeightSumPolicy::Unchecked).unwrap_err();
        assert!(matches!(e, Error::WeightNotFinite { vertex: 1, slot: 0, .. }));
    }

    #[test]
    fn deinterleave_is_plane_major() {
        let src = [[1u8, 2, 3, 4], [5, 6, 7, 8]];
        let mut out = [0u8; 8];
        deinterleave_slots(&src, &mut out).unwrap();
        assert_eq!(out, [1, 5, 2, 6, 3, 7, 4, 8]);
    }
}
