//! Read and write views of vertex streams: three or four `f32` planes of equal length,
//! sliced and split in O(1).

use core::ops::Range;

use glam::{Vec3, Vec4};

use crate::error::{Error, Stream, check_len, check_range};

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
    pub(super) x: &'a [f32],
    pub(super) y: &'a [f32],
    pub(super) z: &'a [f32],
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
    pub(super) xyz: Vec3Planes<'a>,
    pub(super) w: &'a [f32],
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
    pub(super) x: &'a mut [f32],
    pub(super) y: &'a mut [f32],
    pub(super) z: &'a mut [f32],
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
    pub(super) xyz: Vec3PlanesMut<'a>,
    pub(super) w: &'a mut [f32],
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
