//! [`Job`]: one skinning call after validation — the planes, the palette and the options
//! the kernel runs on — and its O(1) cuts into sub-ranges (for tails, compacted stretches
//! and parallel chunks).
//!
//! It sits between the validated views ([`crate::streams`]) and the kernel: the public
//! entry points ([`crate::dispatch`]) build it, [`crate::kernel`] runs it, the backends
//! pass it through.

use crate::bounds::Aabb;
use crate::palette::PaletteRef;
use crate::streams::{JointIndex, MAX_INFLUENCES, Weight};

/// Everything one skinning call needs, already validated: all planes have length `len`,
/// every joint is below `palette.len()`, `joints.len() == weights.len()` is in 1..=8.
pub(crate) struct Job<'a, J, W> {
    /// Matrices (LBS) or dual quaternions (DQS): the method.
    pub palette: PaletteRef<'a>,
    pub joints: [&'a [J]; MAX_INFLUENCES],
    pub weights: [&'a [W]; MAX_INFLUENCES],
    pub slots: usize,
    /// Per-vertex slot counts of compacted influences (`len` entries in `1..=slots`):
    /// see [`crate::backend::select`]. `None`: every vertex blends all `slots`.
    pub counts: Option<&'a [u8]>,
    pub len: usize,
    pub renormalize: bool,
    /// Input planes: x, y, z of positions; normals (empty when off); tangents x, y, z, w.
    pub pos: [&'a [f32]; 3],
    pub nrm: Option<[&'a [f32]; 3]>,
    pub tan: Option<[&'a [f32]; 4]>,
    pub out_pos: [&'a mut [f32]; 3],
    pub out_nrm: Option<[&'a mut [f32]; 3]>,
    pub out_tan: Option<[&'a mut [f32]; 4]>,
    /// The box of the positions written so far, when asked for (`None`: not computed).
    /// Every run merges the box of its vertices into it (see [`crate::bounds`]).
    pub bounds: Option<Aabb>,
    /// Interleaved output (vertex buffers, glam values): when set, the kernel writes each
    /// block's vertices as records from its registers and the `out_*` planes are empty.
    pub records: Option<Records<'a>>,
}

/// Which of a block's output columns one record run holds, in memory order: positions
/// (3 floats), normals (3), tangents (4, w last), contiguous within each vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Columns {
    Pos,
    Nrm,
    Tan,
    PosNrm,
    NrmTan,
    PosNrmTan,
    /// Positions, then tangents, without normals between.
    PosTan,
}

impl Columns {
    /// Floats per vertex.
    pub(crate) const fn floats(self) -> usize {
        match self {
            Columns::Pos | Columns::Nrm => 3,
            Columns::Tan => 4,
            Columns::PosNrm => 6,
            Columns::NrmTan | Columns::PosTan => 7,
            Columns::PosNrmTan => 10,
        }
    }

    /// The attribute they start with: 0 positions, 1 normals, 2 tangents (the index of
    /// their segment in [`Records::segments`]).
    pub(crate) const fn lead(self) -> usize {
        match self {
            Columns::Pos | Columns::PosNrm | Columns::PosTan | Columns::PosNrmTan => 0,
            Columns::Nrm | Columns::NrmTan => 1,
            Columns::Tan => 2,
        }
    }

    /// These columns followed directly by `next`'s, if that is a kind of its own.
    pub(crate) const fn then(self, next: Columns) -> Option<Columns> {
        match (self, next) {
            (Columns::Pos, Columns::Nrm) => Some(Columns::PosNrm),
            (Columns::Pos, Columns::Tan) => Some(Columns::PosTan),
            (Columns::Nrm, Columns::Tan) => Some(Columns::NrmTan),
            (Columns::PosNrm, Columns::Tan) => Some(Columns::PosNrmTan),
            _ => None,
        }
    }
}

/// One run of contiguous attributes in a record: its columns, the destination buffer
/// (an index into [`Records::bufs`]) and its byte offset within each vertex's record.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Segment {
    pub columns: Columns,
    pub buf: usize,
    pub offset: usize,
}

/// Interleaved destinations: vertex `v`'s record in buffer `b` starts at byte
/// `v · strides[b]` (each buffer at least `len · strides[b]` bytes; unused buffers are
/// empty), and each [`Segment`] fits in its record (validated: `offset + 4 · floats ≤
/// stride`). Bytes no segment covers are never written.
pub(crate) struct Records<'a> {
    pub bufs: [&'a mut [u8]; 3],
    pub strides: [usize; 3],
    /// The segment each attribute leads (index [`Columns::lead`]): positions' first,
    /// then one led by normals, one by tangents. Segments never overlap.
    pub segments: [Option<Segment>; 3],
    /// Tangent w when the tangents run through the normals instance
    /// ([`crate::backend::select`]); empty otherwise.
    pub tw: &'a [f32],
}

impl<'a> Records<'a> {
    /// Vertices `from..to` (`from ≤ to ≤ len`), reborrowed.
    pub(crate) fn range(&mut self, from: usize, to: usize) -> Records<'_> {
        let [a, b, c] = &mut self.bufs;
        let st = self.strides;
        fn cut(p: &mut [u8], s: usize, from: usize, to: usize) -> &mut [u8] {
            if p.is_empty() { p } else { &mut p[from * s..to * s] }
        }
        Records {
            bufs: [cut(a, st[0], from, to), cut(b, st[1], from, to), cut(c, st[2], from, to)],
            strides: st,
            segments: self.segments,
            tw: if self.tw.is_empty() { self.tw } else { &self.tw[from..to] },
        }
    }

    /// The records cut in two at vertex `mid`.
    #[cfg_attr(not(feature = "rayon"), allow(dead_code))]
    pub(crate) fn split_at(self, mid: usize) -> (Records<'a>, Records<'a>) {
        let st = self.strides;
        let mut i = 0;
        let mut second: [&'a mut [u8]; 3] = [&mut [], &mut [], &mut []];
        let first = self.bufs.map(|p| {
            let (x, y) = if p.is_empty() { (p, &mut [][..]) } else { p.split_at_mut(mid * st[i]) };
            second[i] = y;
            i += 1;
            x
        });
        let (t0, t1) = if self.tw.is_empty() { (self.tw, self.tw) } else { self.tw.split_at(mid) };
        let segments = self.segments;
        (
            Records { bufs: first, strides: st, segments, tw: t0 },
            Records { bufs: second, strides: st, segments, tw: t1 },
        )
    }
}

impl<'a, J: JointIndex, W: Weight> Job<'a, J, W> {
    /// The same job for vertices `from..len` only (`from ≤ len`).
    pub(crate) fn suffix(&mut self, from: usize) -> Job<'_, J, W> {
        let len = self.len;
        self.range(from, len)
    }

    /// The same job for vertices `from..to` only (`from ≤ to ≤ len`), with an empty box
    /// of its own when boxes are on (merge it back with [`Job::merge_bounds`]).
    pub(crate) fn range(&mut self, from: usize, to: usize) -> Job<'_, J, W> {
        // Slot planes past `slots` and absent streams are empty: they stay empty.
        fn cut<T>(from: usize, to: usize) -> impl Fn(&[T]) -> &[T] {
            move |p| if p.is_empty() { p } else { &p[from..to] }
        }
        let [a, b, c] = &mut self.out_pos;
        Job {
            palette: self.palette,
            joints: self.joints.map(cut(from, to)),
            weights: self.weights.map(cut(from, to)),
            slots: self.slots,
            counts: self.counts.map(cut(from, to)),
            len: to - from,
            renormalize: self.renormalize,
            pos: self.pos.map(cut(from, to)),
            nrm: self.nrm.map(|p| p.map(cut(from, to))),
            tan: self.tan.map(|p| p.map(cut(from, to))),
            // Empty with records output.
            out_pos: if a.is_empty() {
                [&mut [], &mut [], &mut []]
            } else {
                [&mut a[from..to], &mut b[from..to], &mut c[from..to]]
            },
            out_nrm: self
                .out_nrm
                .as_mut()
                .map(|[a, b, c]| [&mut a[from..to], &mut b[from..to], &mut c[from..to]]),
            out_tan: self.out_tan.as_mut().map(|[a, b, c, d]| {
                [&mut a[from..to], &mut b[from..to], &mut c[from..to], &mut d[from..to]]
            }),
            bounds: self.bounds.map(|_| Aabb::EMPTY),
            records: self.records.as_mut().map(|r| r.range(from, to)),
        }
    }

    /// The job cut in two at vertex `mid` (`mid ≤ len`): the pieces own disjoint parts
    /// of the outputs, so they can run at once on two threads. Each gets an empty box
    /// of its own when boxes are on. Compacted pieces count groups from their own first
    /// vertex: callers cut them on multiples of [`GROUP`].
    #[cfg_attr(not(feature = "rayon"), allow(dead_code))]
    pub(crate) fn split_at(self, mid: usize) -> (Job<'a, J, W>, Job<'a, J, W>) {
        // Slot planes past `slots` are empty and stay empty on both sides.
        fn cut<T, const P: usize>(p: [&[T]; P], mid: usize) -> ([&[T]; P], [&[T]; P]) {
            let h = p.map(|p| if p.is_empty() { (p, p) } else { p.split_at(mid) });
            (h.map(|x| x.0), h.map(|x| x.1))
        }
        fn cut_mut<'s, const P: usize>(
            p: [&'s mut [f32]; P],
            mid: usize,
        ) -> ([&'s mut [f32]; P], [&'s mut [f32]; P]) {
            let mut second: [&'s mut [f32]; P] = core::array::from_fn(|_| Default::default());
            let mut i = 0;
            let first = p.map(|q| {
                let (a, b) = q.split_at_mut(mid);
                second[i] = b;
                i += 1;
                a
            });
            (first, second)
        }
        fn pair<T>(o: Option<(T, T)>) -> (Option<T>, Option<T>) {
            o.map_or((None, None), |(a, b)| (Some(a), Some(b)))
        }
        let (j0, j1) = cut(self.joints, mid);
        let (w0, w1) = cut(self.weights, mid);
        let (c0, c1) = pair(self.counts.map(|c| c.split_at(mid)));
        let (p0, p1) = cut(self.pos, mid);
        let (n0, n1) = pair(self.nrm.map(|p| cut(p, mid)));
        let (t0, t1) = pair(self.tan.map(|p| cut(p, mid)));
        let (op0, op1) = cut_mut(self.out_pos, mid);
        let (on0, on1) = pair(self.out_nrm.map(|p| cut_mut(p, mid)));
        let (ot0, ot1) = pair(self.out_tan.map(|p| cut_mut(p, mid)));
        let (palette, slots, renormalize) = (self.palette, self.slots, self.renormalize);
        let bounds = self.bounds.map(|_| Aabb::EMPTY);
        let (r0, r1) = pair(self.records.map(|r| r.split_at(mid)));
        let first = Job {
            palette,
            joints: j0,
            weights: w0,
            slots,
            counts: c0,
            len: mid,
            renormalize,
            pos: p0,
            nrm: n0,
            tan: t0,
            out_pos: op0,
            out_nrm: on0,
            out_tan: ot0,
            bounds,
            records: r0,
        };
        let second = Job {
            palette,
            joints: j1,
            weights: w1,
            slots,
            counts: c1,
            len: self.len - mid,
            renormalize,
            pos: p1,
            nrm: n1,
            tan: t1,
            out_pos: op1,
            out_nrm: on1,
            out_tan: ot1,
            bounds,
            records: r1,
        };
        (first, second)
    }

    /// Merges a box into this job's (nothing when boxes are off).
    pub(crate) fn merge_bounds(&mut self, b: Option<Aabb>) {
        if let (Some(a), Some(b)) = (&mut self.bounds, b) {
            *a = a.raw_merge(b);
        }
    }
}
