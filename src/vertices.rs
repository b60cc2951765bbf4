//! Array-of-structures vertices in and out: glam slices (`&[Vec3]` in, `&mut [Vec3]`
//! out) and interleaved GPU vertex buffers (position, normal and tangent at byte offsets
//! within a stride).
//!
//! The kernel writes these outputs itself: a job with records output runs the records
//! instance of the same kernel, which stores each block's results from its registers as
//! whole vertex records (each backend's shuffles and 16-, 8- and 4-byte stores) into the
//! caller's buffer. Attributes that follow each other in a vertex are written together, and no
//! byte outside them is touched. A vertex buffer from planar input is one kernel call;
//! glam values in are split into planes on the stack first, [`RUN`] vertices at a time
//! (every run starts on a multiple of [`RUN`], a multiple of every backend's block and of
//! [`crate::compact::GROUP`], so the bits are those of one `skin` call on the same data).
//! [`Vec3A`] values out go through a run-sized stack stage (their padding is not plain
//! bytes, so they have no byte view). Nothing is allocated; the stack holds at most
//! 20 KiB.

use core::ops::Range;

use glam::{Vec3, Vec3A, Vec4};

use crate::bounds::Aabb;
use crate::compact::CompactInfluences;
use crate::dispatch::{Backend, Dest, SkinInput, SkinOptions, Token, job_to, run_one};
use crate::error::{Error, Stream, check_at_least, check_len};
use crate::job::{Columns, Records, Segment};
use crate::palette::{PaletteEntry, PaletteRef};
use crate::streams::{
    AnyInfluences, Influences, InfluencesVisitor, JointIndex, Vec3Planes, Vec4Planes, Weight,
};

/// Vertices per run of values in: a multiple of every backend's block (16 lanes at most)
/// and of [`crate::compact::GROUP`], and small enough that a run's ten input planes of
/// 1 KiB stay in L1.
pub const RUN: usize = 256;

mod sealed {
    use super::*;

    /// What the value and vertex-buffer calls need of influences: their size, and the typed view (with
    /// a compacted view's counts) handed to a visitor that skins a run of it.
    pub trait RunRange {
        fn vertices(&self) -> usize;
        fn max_joint(&self) -> Option<u32>;
        fn visit_counted<V: CountedVisitor>(&self, v: V) -> V::Output;
    }

    /// A call on typed influences and, for compacted ones, their per-vertex counts.
    pub trait CountedVisitor {
        type Output;
        fn visit<J: JointIndex, W: Weight>(
            self,
            influences: &Influences<'_, J, W>,
            counts: Option<&[u8]>,
        ) -> Self::Output;
    }

    pub trait Sealed {}
    impl Sealed for glam::Vec3 {}
    impl Sealed for glam::Vec3A {}
    impl Sealed for [f32; 3] {}
    impl Sealed for glam::Vec4 {}
    impl Sealed for [f32; 4] {}

    /// How slices of a three-float value type are written as records: in place for
    /// plain-byte types, through a stack stage for [`Vec3A`] (its padding is not plain
    /// bytes, so it has no byte view).
    pub trait Records3: Sized {
        type Stage: Default;
        /// Runs `f` on byte views of `pos` and `nrm` (`nrm` may be empty), then copies
        /// the stage into them if one was used.
        fn with_records<R>(
            pos: &mut [Self],
            nrm: &mut [Self],
            stage: &mut Self::Stage,
            f: impl FnOnce(&mut [u8], &mut [u8]) -> R,
        ) -> R;
    }

    /// The byte view of a slice of four-float values.
    pub trait Records4: Sized {
        fn record_bytes(s: &mut [Self]) -> &mut [u8];
    }

    /// The stage of values that are not plain bytes: one run of `[f32; 3]` records, copied
    /// into the caller's values after the run.
    pub struct ValueStage {
        pos: [[f32; 3]; RUN],
        nrm: [[f32; 3]; RUN],
    }

    impl Default for ValueStage {
        fn default() -> Self {
            Self { pos: [[0.0; 3]; RUN], nrm: [[0.0; 3]; RUN] }
        }
    }

    macro_rules! in_place {
        ($($t:ty),*) => {$(
            impl Records3 for $t {
                type Stage = ();
                #[inline]
                fn with_records<R>(
                    pos: &mut [Self],
                    nrm: &mut [Self],
                    _: &mut (),
                    f: impl FnOnce(&mut [u8], &mut [u8]) -> R,
                ) -> R {
                    f(bytemuck::cast_slice_mut(pos), bytemuck::cast_slice_mut(nrm))
                }
            }
        )*};
    }
    in_place!(glam::Vec3, [f32; 3]);

    impl Records3 for glam::Vec3A {
        type Stage = ValueStage;
        fn with_records<R>(
            pos: &mut [Self],
            nrm: &mut [Self],
            stage: &mut ValueStage,
            f: impl FnOnce(&mut [u8], &mut [u8]) -> R,
        ) -> R {
            let (p, q) = (pos.len().min(RUN), nrm.len().min(RUN));
            let out = f(
                bytemuck::cast_slice_mut(&mut stage.pos[..p]),
                bytemuck::cast_slice_mut(&mut stage.nrm[..q]),
            );
            for (d, s) in pos.iter_mut().zip(&stage.pos[..p]) {
                *d = glam::Vec3A::from_array(*s);
            }
            for (d, s) in nrm.iter_mut().zip(&stage.nrm[..q]) {
                *d = glam::Vec3A::from_array(*s);
            }
            out
        }
    }

    impl Records4 for glam::Vec4 {
        #[inline]
        fn record_bytes(s: &mut [Self]) -> &mut [u8] {
            bytemuck::cast_slice_mut(s)
        }
    }
    impl Records4 for [f32; 4] {
        #[inline]
        fn record_bytes(s: &mut [Self]) -> &mut [u8] {
            bytemuck::cast_slice_mut(s)
        }
    }
}

/// A three-float vertex attribute stored as one value per vertex: [`Vec3`], [`Vec3A`] or
/// `[f32; 3]`.
pub trait Vec3Like: Copy + sealed::Sealed + sealed::Records3 {
    /// The components.
    fn components(self) -> [f32; 3];
    /// From components.
    fn from_components(a: [f32; 3]) -> Self;
}

/// A four-float vertex attribute (tangents: xyz and the handedness w): [`Vec4`] or
/// `[f32; 4]`.
pub trait Vec4Like: Copy + sealed::Sealed + sealed::Records4 {
    /// The components.
    fn components(self) -> [f32; 4];
    /// From components.
    fn from_components(a: [f32; 4]) -> Self;
}

/// `components`/`from_components` through the type's own conversions.
macro_rules! like {
    ($trait:ident, $n:literal: $($t:ty => $to:expr, $from:expr;)*) => {$(
        impl $trait for $t {
            #[inline(always)]
            fn components(self) -> [f32; $n] {
                $to(self)
            }
            #[inline(always)]
            fn from_components(a: [f32; $n]) -> Self {
                $from(a)
            }
        }
    )*};
}
like!(Vec3Like, 3:
    Vec3 => |v: Vec3| Vec3::to_array(&v), Vec3::from_array;
    Vec3A => |v: Vec3A| Vec3A::to_array(&v), Vec3A::from_array;
    [f32; 3] => |v| v, |a| a;
);
like!(Vec4Like, 4:
    Vec4 => |v: Vec4| Vec4::to_array(&v), Vec4::from_array;
    [f32; 4] => |v| v, |a| a;
);

/// Bind-pose vertices as slices of values ([`Vec3`] or `[f32; 3]`, tangents [`Vec4`] or
/// `[f32; 4]`). Normals and tangents are read when their output is asked for; their
/// lengths are checked either way.
#[derive(Clone, Copy, Debug)]
pub struct AosInput<'a, V3 = Vec3, V4 = Vec4> {
    /// Bind-pose positions.
    pub positions: &'a [V3],
    /// Bind-pose normals, if any.
    pub normals: Option<&'a [V3]>,
    /// Bind-pose tangents, if any.
    pub tangents: Option<&'a [V4]>,
}

impl<'a, V3> AosInput<'a, V3, Vec4> {
    /// Positions only (tangents, if added, may be [`Vec4`] or `[f32; 4]`).
    pub fn new(positions: &'a [V3]) -> Self {
        Self { positions, normals: None, tangents: None }
    }
}

impl<'a, V3, V4> AosInput<'a, V3, V4> {
    /// Adds normals.
    pub fn with_normals(mut self, normals: &'a [V3]) -> Self {
        self.normals = Some(normals);
        self
    }

    /// Adds tangents.
    pub fn with_tangents<T4>(self, tangents: &'a [T4]) -> AosInput<'a, V3, T4> {
        AosInput { positions: self.positions, normals: self.normals, tangents: Some(tangents) }
    }
}

/// Where skinned vertices go, as slices of values. A stream is skinned exactly when its
/// output is given.
#[derive(Debug)]
pub struct AosOutput<'a, V3 = Vec3, V4 = Vec4> {
    /// Skinned positions.
    pub positions: &'a mut [V3],
    /// Skinned normals (needs input normals).
    pub normals: Option<&'a mut [V3]>,
    /// Skinned tangents (needs input tangents; w is copied).
    pub tangents: Option<&'a mut [V4]>,
    /// Where to write the box of the skinned positions, if wanted.
    pub bounds: Option<&'a mut Aabb>,
}

impl<'a, V3> AosOutput<'a, V3, Vec4> {
    /// Positions only (tangents, if added, may be [`Vec4`] or `[f32; 4]`).
    pub fn new(positions: &'a mut [V3]) -> Self {
        Self { positions, normals: None, tangents: None, bounds: None }
    }
}

impl<'a, V3, V4> AosOutput<'a, V3, V4> {
    /// Adds normals.
    pub fn with_normals(mut self, normals: &'a mut [V3]) -> Self {
        self.normals = Some(normals);
        self
    }

    /// Adds tangents.
    pub fn with_tangents<T4>(self, tangents: &'a mut [T4]) -> AosOutput<'a, V3, T4> {
        let Self { positions, normals, bounds, .. } = self;
        AosOutput { positions, normals, tangents: Some(tangents), bounds }
    }

    /// Asks for the box of the skinned positions (as [`crate::SkinOutput::with_bounds`]).
    pub fn with_bounds(mut self, bounds: &'a mut Aabb) -> Self {
        self.bounds = Some(bounds);
        self
    }
}

/// Where each skinned attribute goes in an interleaved vertex buffer: a GPU vertex
/// layout. Positions and normals are three native-endian `f32`, tangents four; offsets
/// are in bytes from the start of a vertex and need no alignment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VertexLayout {
    /// Bytes from one vertex to the next.
    pub stride: usize,
    /// Byte offset of the position.
    pub position: usize,
    /// Byte offset of the normal, if the buffer has one.
    pub normal: Option<usize>,
    /// Byte offset of the tangent, if the buffer has one.
    pub tangent: Option<usize>,
}

impl VertexLayout {
    /// Position, then normal, then tangent, tightly packed (12, 24 or 40 bytes a vertex
    /// with both).
    pub const fn packed(normals: bool, tangents: bool) -> Self {
        let normal = if normals { Some(12) } else { None };
        let tangent = if tangents { Some(if normals { 24 } else { 12 }) } else { None };
        let stride = 12 + if normals { 12 } else { 0 } + if tangents { 16 } else { 0 };
        Self { stride, position: 0, normal, tangent }
    }

    /// The attributes written, with their sizes.
    fn attributes(&self) -> [(Stream, Option<usize>, usize); 3] {
        [
            (Stream::OutPositions, Some(self.position), 12),
            (Stream::OutNormals, self.normal, 12),
            (Stream::OutTangents, self.tangent, 16),
        ]
    }

    /// Checks that every attribute fits within the stride and no two overlap.
    ///
    /// # Errors
    /// [`Error::AttributeOutsideStride`], then [`Error::AttributesOverlap`].
    pub fn check(&self) -> Result<(), Error> {
        let attrs = self.attributes();
        for (stream, offset, size) in attrs {
            if let Some(offset) = offset
                && offset.checked_add(size).is_none_or(|end| end > self.stride)
            {
                return Err(Error::AttributeOutsideStride {
                    stream,
                    offset,
                    size,
                    stride: self.stride,
                });
            }
        }
        for (i, &(a, oa, sa)) in attrs.iter().enumerate() {
            for &(b, ob, sb) in &attrs[i + 1..] {
                if let (Some(oa), Some(ob)) = (oa, ob)
                    && oa < ob + sb
                    && ob < oa + sa
                {
                    let (first, second) = if oa <= ob { (a, b) } else { (b, a) };
                    return Err(Error::AttributesOverlap { first, second });
                }
            }
        }
        Ok(())
    }
}

/// An interleaved vertex buffer to skin into: `bytes` holds one vertex every
/// `layout.stride` bytes; the call writes each attribute the layout has (and only
/// those bytes: whatever else a vertex holds, UVs or colours, is left as it is).
#[derive(Debug)]
pub struct VertexBufferOutput<'a> {
    /// The buffer: at least `vertices × stride` bytes.
    pub bytes: &'a mut [u8],
    /// Where the attributes go.
    pub layout: VertexLayout,
    /// Where to write the box of the skinned positions, if wanted.
    pub bounds: Option<&'a mut Aabb>,
}

impl<'a> VertexBufferOutput<'a> {
    /// A buffer with its layout.
    pub fn new(bytes: &'a mut [u8], layout: VertexLayout) -> Self {
        Self { bytes, layout, bounds: None }
    }

    /// Asks for the box of the skinned positions (as [`crate::SkinOutput::with_bounds`]).
    pub fn with_bounds(mut self, bounds: &'a mut Aabb) -> Self {
        self.bounds = Some(bounds);
        self
    }
}

/// One run's input planes on the stack (values in only: planar input is read in place).
struct Scratch {
    pos: [[f32; RUN]; 3],
    nrm: [[f32; RUN]; 3],
    tan: [[f32; RUN]; 4],
}

impl Default for Scratch {
    fn default() -> Self {
        Self { pos: [[0.0; RUN]; 3], nrm: [[0.0; RUN]; 3], tan: [[0.0; RUN]; 4] }
    }
}

fn planes3(p: &[[f32; RUN]; 3], n: usize) -> Result<Vec3Planes<'_>, Error> {
    Vec3Planes::new(&p[0][..n], &p[1][..n], &p[2][..n])
}

/// What a run reads: planar input sliced in place (the whole mesh is one run), or
/// values split into planes on the stack, [`RUN`] vertices at a time.
trait Source {
    /// The stack planes a run is split into (`()` for planar input).
    type Scratch: Default;
    /// Vertices per run.
    const RUN: usize;
    fn len_check(&self, n: usize) -> Result<(), Error>;
    fn has(&self) -> (bool, bool);
    /// Run `r`'s input: the streams `want` (normals, tangents) asks for, and positions.
    fn run<'s>(
        &'s self,
        r: Range<usize>,
        s: &'s mut Self::Scratch,
        want: (bool, bool),
    ) -> Result<SkinInput<'s>, Error>;
}

impl Source for SkinInput<'_> {
    type Scratch = ();
    const RUN: usize = usize::MAX;
    fn len_check(&self, n: usize) -> Result<(), Error> {
        check_len(Stream::Positions, n, self.positions.len())?;
        if let Some(i) = &self.normals {
            check_len(Stream::Normals, n, i.len())?;
        }
        if let Some(i) = &self.tangents {
            check_len(Stream::Tangents, n, i.len())?;
        }
        Ok(())
    }
    fn has(&self) -> (bool, bool) {
        (self.normals.is_some(), self.tangents.is_some())
    }
    fn run<'s>(
        &'s self,
        r: Range<usize>,
        _: &'s mut (),
        want: (bool, bool),
    ) -> Result<SkinInput<'s>, Error> {
        let mut input = self.slice(r)?;
        if !want.0 {
            input.normals = None;
        }
        if !want.1 {
            input.tangents = None;
        }
        Ok(input)
    }
}

impl<V3: Vec3Like, V4: Vec4Like> Source for AosInput<'_, V3, V4> {
    type Scratch = Scratch;
    const RUN: usize = RUN;
    fn len_check(&self, n: usize) -> Result<(), Error> {
        check_len(Stream::Positions, n, self.positions.len())?;
        if let Some(i) = self.normals {
            check_len(Stream::Normals, n, i.len())?;
        }
        if let Some(i) = self.tangents {
            check_len(Stream::Tangents, n, i.len())?;
        }
        Ok(())
    }
    fn has(&self) -> (bool, bool) {
        (self.normals.is_some(), self.tangents.is_some())
    }
    fn run<'s>(
        &'s self,
        r: Range<usize>,
        s: &'s mut Scratch,
        want: (bool, bool),
    ) -> Result<SkinInput<'s>, Error> {
        let n = r.len();
        let normals = self.normals.filter(|_| want.0);
        let tangents = self.tangents.filter(|_| want.1);
        // Zipped, so no element is bounds-checked and the loop vectorises.
        let split3 = |src: &[V3], [a, b, c]: &mut [[f32; RUN]; 3]| {
            for (((v, x), y), z) in src.iter().zip(a).zip(b).zip(c) {
                [*x, *y, *z] = v.components();
            }
        };
        let pos = self.positions.get(r.clone()).unwrap_or_default();
        split3(pos, &mut s.pos);
        if let Some(nrm) = normals {
            split3(nrm.get(r.clone()).unwrap_or_default(), &mut s.nrm);
        }
        if let Some(tan) = tangents {
            let [a, b, c, d] = &mut s.tan;
            let src = tan.get(r.clone()).unwrap_or_default();
            for ((((v, x), y), z), w) in src.iter().zip(a).zip(b).zip(c).zip(d) {
                [*x, *y, *z, *w] = v.components();
            }
        }
        let Scratch { pos, nrm, tan } = s;
        let mut input = SkinInput::new(planes3(pos, n)?);
        if normals.is_some() {
            input = input.with_normals(planes3(nrm, n)?);
        }
        if tangents.is_some() {
            let [x, y, z, w] = &*tan;
            input = input.with_tangents(Vec4Planes::new(&x[..n], &y[..n], &z[..n], &w[..n])?);
        }
        Ok(input)
    }
}

/// Where the kernel writes: records (interleaved vertices) straight into the caller's
/// memory, each block from the registers it computed them in.
trait Sink {
    /// Stack memory for what cannot be written in place ([`Vec3A`] values: their padding
    /// is not plain bytes), `()` otherwise.
    type Stage: Default;
    fn len_check(&self, n: usize) -> Result<(), Error>;
    fn has(&self) -> (bool, bool);
    fn wants_bounds(&self) -> bool;
    fn set_bounds(&mut self, b: Aabb);
    /// Runs `skin` on the records of vertices `r` (at most [`RUN`] long when a stage is
    /// used) and returns what it returns.
    fn run<R>(
        &mut self,
        r: Range<usize>,
        stage: &mut Self::Stage,
        skin: impl FnOnce(Records<'_>) -> R,
    ) -> R;
}

/// The records of separate value slices: positions, normals and tangents each in their
/// own buffer, one attribute per record.
fn value_records<'a>(
    bufs: [&'a mut [u8]; 3],
    strides: [usize; 3],
    has: (bool, bool),
) -> Records<'a> {
    let seg = |columns, buf| Some(Segment { columns, buf, offset: 0 });
    Records {
        bufs,
        strides,
        segments: [
            seg(Columns::Pos, 0),
            if has.0 { seg(Columns::Nrm, 1) } else { None },
            if has.1 { seg(Columns::Tan, 2) } else { None },
        ],
        tw: &[],
    }
}

impl<V3: Vec3Like, V4: Vec4Like> Sink for AosOutput<'_, V3, V4> {
    type Stage = V3::Stage;
    fn len_check(&self, n: usize) -> Result<(), Error> {
        check_len(Stream::OutPositions, n, self.positions.len())?;
        if let Some(o) = &self.normals {
            check_len(Stream::OutNormals, n, o.len())?;
        }
        if let Some(o) = &self.tangents {
            check_len(Stream::OutTangents, n, o.len())?;
        }
        Ok(())
    }
    fn has(&self) -> (bool, bool) {
        (self.normals.is_some(), self.tangents.is_some())
    }
    fn wants_bounds(&self) -> bool {
        self.bounds.is_some()
    }
    fn set_bounds(&mut self, b: Aabb) {
        if let Some(o) = &mut self.bounds {
            **o = b;
        }
    }
    fn run<R>(
        &mut self,
        r: Range<usize>,
        stage: &mut V3::Stage,
        skin: impl FnOnce(Records<'_>) -> R,
    ) -> R {
        let has = (self.normals.is_some(), self.tangents.is_some());
        let tan = match &mut self.tangents {
            Some(t) => V4::record_bytes(t.get_mut(r.clone()).unwrap_or_default()),
            None => &mut [],
        };
        let nrm = self.normals.as_deref_mut().unwrap_or_default();
        let (v3, v4) = (core::mem::size_of::<[f32; 3]>(), core::mem::size_of::<[f32; 4]>());
        V3::with_records(
            self.positions.get_mut(r.clone()).unwrap_or_default(),
            nrm.get_mut(r).unwrap_or_default(),
            stage,
            |pos, nrm| skin(value_records([pos, nrm, tan], [v3, v3, v4], has)),
        )
    }
}

impl VertexLayout {
    /// The layout's attributes as record segments in buffer 0, each at the index of the
    /// attribute it starts with: positions, normals and tangents that follow each other
    /// without a gap in that order are one segment (written together by the kernel).
    fn segments(&self) -> [Option<Segment>; 3] {
        let mut attrs = [
            Some((self.position, Columns::Pos)),
            self.normal.map(|o| (o, Columns::Nrm)),
            self.tangent.map(|o| (o, Columns::Tan)),
        ];
        attrs.sort_unstable_by_key(|a| a.map_or(usize::MAX, |a| a.0));
        let mut segs: [Option<Segment>; 3] = [None; 3];
        let mut last: Option<Segment> = None;
        for (offset, c) in attrs.into_iter().flatten() {
            if let Some(l) = &mut last
                && l.offset + 4 * l.columns.floats() == offset
                && let Some(merged) = l.columns.then(c)
            {
                l.columns = merged;
                continue;
            }
            if let Some(l) = last {
                segs[l.columns.lead()] = Some(l);
            }
            last = Some(Segment { columns: c, buf: 0, offset });
        }
        if let Some(l) = last {
            segs[l.columns.lead()] = Some(l);
        }
        segs
    }
}

impl Sink for VertexBufferOutput<'_> {
    type Stage = ();
    fn len_check(&self, n: usize) -> Result<(), Error> {
        self.layout.check()?;
        let needed = n.checked_mul(self.layout.stride).ok_or(Error::LengthMismatch {
            stream: Stream::VertexBuffer,
            expected: usize::MAX,
            found: self.bytes.len(),
        })?;
        check_at_least(Stream::VertexBuffer, needed, self.bytes.len())
    }
    fn has(&self) -> (bool, bool) {
        (self.layout.normal.is_some(), self.layout.tangent.is_some())
    }
    fn wants_bounds(&self) -> bool {
        self.bounds.is_some()
    }
    fn set_bounds(&mut self, b: Aabb) {
        if let Some(o) = &mut self.bounds {
            **o = b;
        }
    }
    fn run<R>(&mut self, r: Range<usize>, _: &mut (), skin: impl FnOnce(Records<'_>) -> R) -> R {
        let stride = self.layout.stride;
        let bytes = self.bytes.get_mut(r.start * stride..r.end * stride).unwrap_or_default();
        skin(Records {
            bufs: [bytes, &mut [], &mut []],
            strides: [stride, 0, 0],
            segments: self.layout.segments(),
            tw: &[],
        })
    }
}

/// Influences the value and vertex-buffer calls take: a typed [`Influences`] view,
/// compacted [`CompactInfluences`] (each run blends only its groups' counts, as
/// [`crate::skin_compact`]) or run-time-typed [`AnyInfluences`].
pub trait SkinInfluences: sealed::RunRange {}

impl<J: JointIndex, W: Weight> SkinInfluences for Influences<'_, J, W> {}
impl<J: JointIndex, W: Weight> SkinInfluences for CompactInfluences<'_, J, W> {}
impl SkinInfluences for AnyInfluences<'_> {}

impl<J: JointIndex, W: Weight> sealed::RunRange for Influences<'_, J, W> {
    fn vertices(&self) -> usize {
        self.len()
    }
    fn max_joint(&self) -> Option<u32> {
        Influences::max_joint(self)
    }
    fn visit_counted<V: sealed::CountedVisitor>(&self, v: V) -> V::Output {
        v.visit(self, None)
    }
}

impl<J: JointIndex, W: Weight> sealed::RunRange for CompactInfluences<'_, J, W> {
    fn vertices(&self) -> usize {
        self.len()
    }
    fn max_joint(&self) -> Option<u32> {
        self.influences().max_joint()
    }
    fn visit_counted<V: sealed::CountedVisitor>(&self, v: V) -> V::Output {
        v.visit(self.influences(), Some(self.counts()))
    }
}

impl sealed::RunRange for AnyInfluences<'_> {
    fn vertices(&self) -> usize {
        self.len()
    }
    fn max_joint(&self) -> Option<u32> {
        AnyInfluences::max_joint(self)
    }
    fn visit_counted<V: sealed::CountedVisitor>(&self, v: V) -> V::Output {
        struct Plain<V>(V);
        impl<V: sealed::CountedVisitor> InfluencesVisitor for Plain<V> {
            type Output = V::Output;
            fn visit<J: JointIndex, W: Weight>(self, i: &Influences<'_, J, W>) -> Self::Output {
                self.0.visit(i, None)
            }
        }
        self.visit(Plain(v))
    }
}

/// One run: vertices `r` (a multiple of [`RUN`] from the start, itself a multiple of
/// [`crate::compact::GROUP`], so compacted pieces group their vertices as the whole
/// does) from `input` into `records`, both `r.len()` long; the run's box if asked for.
struct RecordRun<'c, 'i, 'o> {
    token: Token,
    palette: PaletteRef<'c>,
    r: Range<usize>,
    input: &'c SkinInput<'i>,
    records: Records<'o>,
    streams: (bool, bool),
    bounds: bool,
    options: SkinOptions,
}

impl sealed::CountedVisitor for RecordRun<'_, '_, '_> {
    type Output = Result<Option<Aabb>, Error>;
    fn visit<J: JointIndex, W: Weight>(
        self,
        influences: &Influences<'_, J, W>,
        counts: Option<&[u8]>,
    ) -> Self::Output {
        let piece = influences.slice(self.r.clone())?;
        let (normals, tangents) = self.streams;
        let dest = Dest::Records { records: self.records, normals, tangents, bounds: self.bounds };
        let mut job = job_to(self.palette, &piece, self.input, dest, self.options)?;
        job.counts = counts.map(|c| c.get(self.r).unwrap_or_default());
        Ok(run_one(self.token, job))
    }
}

/// Validates once, then skins run by run (one run for planar input), the kernel writing
/// each block's vertices into the output from its registers. Nothing is written on
/// error.
fn skin_records<I: Source, O: Sink>(
    token: Token,
    palette: PaletteRef<'_>,
    influences: &impl SkinInfluences,
    input: &I,
    output: &mut O,
    options: SkinOptions,
) -> Result<(), Error> {
    let n = influences.vertices();
    input.len_check(n)?;
    output.len_check(n)?;
    let ((in_n, in_t), (out_n, out_t)) = (input.has(), output.has());
    if out_n && !in_n {
        return Err(Error::MissingInput { stream: Stream::Normals });
    }
    if out_t && !in_t {
        return Err(Error::MissingInput { stream: Stream::Tangents });
    }
    if let Some(max_joint) = influences.max_joint()
        && max_joint as usize >= palette.len()
    {
        return Err(Error::PaletteTooShort { max_joint, palette_len: palette.len() });
    }
    let mut scratch = I::Scratch::default();
    let mut stage = O::Stage::default();
    // A stage holds one run.
    let step = if core::mem::size_of::<O::Stage>() > 0 { RUN } else { I::RUN };
    let mut bounds = output.wants_bounds().then_some(Aabb::EMPTY);
    let mut start = 0;
    while start < n {
        let len = step.min(n - start);
        let r = start..start + len;
        // Streams whose output is off are not read (the kernel would not either).
        let input = input.run(r.clone(), &mut scratch, (out_n, out_t))?;
        let run_box = output.run(r.clone(), &mut stage, |records| {
            influences.visit_counted(RecordRun {
                token,
                palette,
                r,
                input: &input,
                records,
                streams: (out_n, out_t),
                bounds: bounds.is_some(),
                options,
            })
        })?;
        if let (Some(b), Some(run_box)) = (&mut bounds, run_box) {
            *b = b.raw_merge(run_box);
        }
        start += len;
    }
    if let Some(b) = bounds {
        output.set_bounds(b.canonical());
    }
    Ok(())
}

impl Backend {
    /// Skins values in, values out: `&[Vec3]` (or `Vec3A`, `[f32; 3]`) to `&mut [Vec3]`,
    /// with normals and tangents if given. The same bits as [`Backend::skin`] (or
    /// [`Backend::skin_compact`] for compacted influences) on the same data in planes
    /// (see the [module docs](crate::vertices) for how).
    ///
    /// # Errors
    /// [`Error::BackendUnavailable`], then [`Error::LengthMismatch`] for the inputs and
    /// the outputs, [`Error::MissingInput`] and [`Error::PaletteTooShort`]. Nothing is
    /// written on error.
    pub fn skin_aos<P: PaletteEntry, V3: Vec3Like, V4: Vec4Like>(
        self,
        palette: &[P],
        influences: &impl SkinInfluences,
        input: &AosInput<'_, V3, V4>,
        output: &mut AosOutput<'_, V3, V4>,
        options: SkinOptions,
    ) -> Result<(), Error> {
        let token = self.token()?;
        skin_records(token, PaletteRef::of(palette), influences, input, output, options)
    }

    /// Skins planar streams into an interleaved vertex buffer (a GPU upload), writing the
    /// attributes `output.layout` has; its normals and tangents are skinned from the
    /// input's. The same bits as [`Backend::skin`].
    ///
    /// # Errors
    /// [`Error::BackendUnavailable`]; [`Error::LengthMismatch`] for the inputs;
    /// [`Error::AttributeOutsideStride`] / [`Error::AttributesOverlap`] for the layout;
    /// [`Error::LengthMismatch`] ([`Stream::VertexBuffer`], in bytes) if the buffer is
    /// shorter than `vertices × stride`; [`Error::MissingInput`] for a normal or tangent
    /// attribute without its input; [`Error::PaletteTooShort`]. Nothing is written on
    /// error.
    pub fn skin_vertex_buffer<P: PaletteEntry>(
        self,
        palette: &[P],
        influences: &impl SkinInfluences,
        input: &SkinInput<'_>,
        output: &mut VertexBufferOutput<'_>,
        options: SkinOptions,
    ) -> Result<(), Error> {
        let token = self.token()?;
        skin_records(token, PaletteRef::of(palette), influences, input, output, options)
    }
}

/// [`Backend::skin_aos`] with the fastest backend: glam values in, glam values out.
///
/// ```
/// use skinning::glam::{Affine3A, Vec3};
/// use skinning::*;
/// let palette = [JointMatrix::from(Affine3A::from_translation(Vec3::Y))];
/// let (j, w) = ([0u8; 2], [1.0f32; 2]);
/// let infl = Influences::new(&[&j], &[&w], 1, WeightSumPolicy::DEFAULT)?;
/// let rest = [Vec3::ZERO, Vec3::X];
/// let mut posed = [Vec3::ZERO; 2];
/// skin_aos(&palette, &infl, &AosInput::new(&rest), &mut AosOutput::new(&mut posed), SkinOptions::default())?;
/// assert_eq!(posed, [Vec3::Y, Vec3::new(1.0, 1.0, 0.0)]);
/// # Ok::<(), skinning::Error>(())
/// ```
///
/// # Errors
/// As [`Backend::skin_aos`].
pub fn skin_aos<P: PaletteEntry, V3: Vec3Like, V4: Vec4Like>(
    palette: &[P],
    influences: &impl SkinInfluences,
    input: &AosInput<'_, V3, V4>,
    output: &mut AosOutput<'_, V3, V4>,
    options: SkinOptions,
) -> Result<(), Error> {
    Backend::detect().skin_aos(palette, influences, input, output, options)
}

/// [`Backend::skin_vertex_buffer`] with the fastest backend: planar streams in, an
/// interleaved GPU vertex buffer out.
///
/// # Errors
/// As [`Backend::skin_vertex_buffer`].
pub fn skin_vertex_buffer<P: PaletteEntry>(
    palette: &[P],
    influences: &impl SkinInfluences,
    input: &SkinInput<'_>,
    output: &mut VertexBufferOutput<'_>,
    options: SkinOptions,
) -> Result<(), Error> {
    Backend::detect().skin_vertex_buffer(palette, influences, input, output, options)
}
