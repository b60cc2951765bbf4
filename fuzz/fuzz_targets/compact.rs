//! Untrusted compaction: arbitrary bytes become influences (every joint and weight
//! type, many zero weights), caller-supplied counts, a vertex permutation and an index
//! buffer, pushed through `compact_into`, `CompactBuffer`, `CompactInfluences::new`,
//! `VertexOrder` and `skin_compact`.
//!
//! Checked on every input:
//! * nothing panics;
//! * `compact_into` and `CompactBuffer::new` agree, keep each vertex's non-zero slots in
//!   order with zero padding after them, and count them (at least 1);
//! * `CompactInfluences::new` on arbitrary counts returns exactly the documented first
//!   error, or succeeds where the counts are valid;
//! * `skin_compact` on every available backend gives the bits of the scalar backend's
//!   `skin_compact`, and values `==` to the plain `skin` (finite palette);
//! * reordered by count, skinned and restored, the values are `==` to the plain call;
//! * `VertexOrder::from_new_to_old` accepts exactly the permutations, naming the first
//!   bad entry otherwise; `remap_indices_u32` / `_u16` reject exactly the index buffers
//!   with an index past the vertex count (the first one named) and write nothing then.
//!
//! # Input encoding (little-endian; reads past the end give zeros)
//! ```text
//! u8   types: bit 0 = u16 joints; (types >> 1) % 3 = f32 / Unorm8 / Unorm16 weights
//! u8   n = byte % 70 vertices
//! u8   slots = 1 + byte % 8
//! u8   joint_count = 1 + byte
//! u8   flags: bit 0 normals, bit 1 tangents, bit 2 renormalise
//! 3 palette matrices × 12 floats (i16 / 256); palette[i] = mats[i % 3], t += i / 64
//! per slot and vertex: joint (u8 or u16, reduced mod joint_count), then per slot and
//!   vertex a weight byte w: below 128 the weight is zero, else (w − 128) scaled to the
//!   weight type's range (f32: / 127; Unorm8: × 2; Unorm16: × 516)
//! n counts (u8 each, raw)
//! n permutation entries (u8 each, raw)
//! u8 m, then m u16 indices (raw)
//! 7 input planes of n floats each (i16 / 256)
//! ```
#![no_main]

use libfuzzer_sys::fuzz_target;
use skinning::*;
use skinning_fuzz::{Bytes, FuzzJoint, exact};

/// A weight from a byte: zero below 128, else scaled into the type's range.
trait ZeroWeight: Weight {
    fn from_byte(b: u8) -> Self;
}
impl ZeroWeight for f32 {
    fn from_byte(b: u8) -> Self {
        if b < 128 { 0.0 } else { f32::from(b - 128) / 127.0 }
    }
}
impl ZeroWeight for Unorm8 {
    fn from_byte(b: u8) -> Self {
        Unorm8(if b < 128 { 0 } else { (b - 128) * 2 })
    }
}
impl ZeroWeight for Unorm16 {
    fn from_byte(b: u8) -> Self {
        Unorm16(if b < 128 { 0 } else { u16::from(b - 128) * 516 })
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let types = b.u8();
    match (types & 1 == 1, (types >> 1) % 3) {
        (false, 0) => run::<u8, f32>(&mut b),
        (false, 1) => run::<u8, Unorm8>(&mut b),
        (false, _) => run::<u8, Unorm16>(&mut b),
        (true, 0) => run::<u16, f32>(&mut b),
        (true, 1) => run::<u16, Unorm8>(&mut b),
        (true, _) => run::<u16, Unorm16>(&mut b),
    }
});

/// Seven input planes and ten output planes; `skin_with` fills the outputs.
type Out = Vec<Vec<f32>>;

fn skin_with(
    planes: &[Box<[f32]>],
    n: usize,
    flags: u8,
    f: impl FnOnce(&SkinInput<'_>, &mut SkinOutput<'_>, SkinOptions) -> Result<(), Error>,
) -> Out {
    let (normals, tangents) = (flags & 1 != 0, flags & 2 != 0);
    let mut out: Vec<Box<[f32]>> = (0..10).map(|_| exact(vec![f32::NAN; n])).collect();
    let p = |i: usize| &planes[i][..];
    let mut input = SkinInput::new(Vec3Planes::new(p(0), p(1), p(2)).unwrap());
    if normals {
        input = input.with_normals(Vec3Planes::new(p(3), p(4), p(5)).unwrap());
    }
    if tangents {
        input = input.with_tangents(Vec4Planes::new(p(4), p(5), p(6), p(3)).unwrap());
    }
    {
        let [px, py, pz, nx, ny, nz, tx, ty, tz, tw] = &mut out[..] else { unreachable!() };
        let mut output = SkinOutput::new(Vec3PlanesMut::new(px, py, pz).unwrap());
        if normals {
            output = output.with_normals(Vec3PlanesMut::new(nx, ny, nz).unwrap());
        }
        if tangents {
            output = output.with_tangents(Vec4PlanesMut::new(tx, ty, tz, tw).unwrap());
        }
        f(&input, &mut output, SkinOptions::default().with_renormalize(flags & 4 != 0)).unwrap();
    }
    out.into_iter().map(|p| p.into_vec()).collect()
}

fn eq(a: &Out, b: &Out) -> bool {
    a.iter().zip(b).all(|(a, b)| a.iter().zip(b).all(|(x, y)| x == y || (x.is_nan() && y.is_nan())))
}

fn bits(a: &Out) -> Vec<Vec<u32>> {
    a.iter().map(|p| p.iter().map(|v| v.to_bits()).collect()).collect()
}

fn run<J: FuzzJoint, W: ZeroWeight>(b: &mut Bytes<'_>) {
    let n = usize::from(b.u8() % 70);
    let slots = 1 + usize::from(b.u8() % 8);
    let joint_count = 1 + usize::from(b.u8());
    let flags = b.u8();
    let mats: Vec<[f32; 12]> = (0..3).map(|_| core::array::from_fn(|_| b.small())).collect();
    let palette: Vec<JointMatrix> = (0..joint_count)
        .map(|i| {
            let m = mats[i % 3];
            JointMatrix::from_rows(core::array::from_fn(|r| {
                let mut row: [f32; 4] = m[4 * r..4 * r + 4].try_into().unwrap();
                row[3] += i as f32 / 64.0;
                row
            }))
        })
        .collect();
    let joints: Vec<Box<[J]>> = (0..slots)
        .map(|_| exact((0..n).map(|_| J::wrap(J::read(b).index() % joint_count))))
        .collect();
    let weights: Vec<Box<[W]>> =
        (0..slots).map(|_| exact((0..n).map(|_| W::from_byte(b.u8())))).collect();
    let raw_counts: Box<[u8]> = exact((0..n).map(|_| b.u8()));
    let raw_perm: Vec<u32> = (0..n).map(|_| u32::from(b.u8())).collect();
    let m = usize::from(b.u8());
    let indices: Vec<u16> = (0..m).map(|_| b.u16()).collect();
    let planes: Vec<Box<[f32]>> = (0..7).map(|_| exact((0..n).map(|_| b.small()))).collect();

    let jp: Vec<&[J]> = joints.iter().map(|p| &p[..]).collect();
    let wp: Vec<&[W]> = weights.iter().map(|p| &p[..]).collect();
    let infl = Influences::new(&jp, &wp, joint_count, WeightSumPolicy::Unchecked)
        .expect("joints reduced into range, weights finite and non-negative");

    // Compaction, both forms.
    let owned = CompactBuffer::new(&infl);
    let mut cj: Vec<Box<[J]>> = (0..slots).map(|_| exact(vec![J::wrap(0); n])).collect();
    let mut cw: Vec<Box<[W]>> = (0..slots).map(|_| exact(vec![W::default(); n])).collect();
    let mut counts = exact(vec![0u8; n]);
    {
        let mut cjm: Vec<&mut [J]> = cj.iter_mut().map(|p| &mut p[..]).collect();
        let mut cwm: Vec<&mut [W]> = cw.iter_mut().map(|p| &mut p[..]).collect();
        let view = compact_into(&infl, &mut cjm, &mut cwm, &mut counts).unwrap();
        assert_eq!(view.counts(), owned.counts());
        for v in 0..n {
            let kept: Vec<(usize, f32)> = (0..slots)
                .filter_map(|k| infl.get(v, k))
                .filter(|(_, w)| w.to_f32() != 0.0)
                .map(|(j, w)| (j.index(), w.to_f32()))
                .collect();
            let c = usize::from(view.counts()[v]);
            assert_eq!(c, kept.len().max(1), "vertex {v}: count");
            for k in 0..slots {
                let (j, w) = view.influences().get(v, k).unwrap();
                let o = owned.view().influences().get(v, k).unwrap();
                assert_eq!((j.index(), w.to_f32()), (o.0.index(), o.1.to_f32()));
                if k < kept.len() {
                    assert_eq!((j.index(), w.to_f32()), kept[k], "vertex {v} slot {k}");
                } else {
                    assert_eq!(w.to_f32(), 0.0, "vertex {v} slot {k}: padding");
                }
            }
        }
    }

    // Caller counts: the documented first error, or success exactly where valid.
    let cview = owned.view();
    let got = CompactInfluences::new(*cview.influences(), &raw_counts);
    let mut expected = None;
    'v: for (vertex, &count) in raw_counts.iter().enumerate() {
        if count == 0 || usize::from(count) > slots {
            expected = Some(Error::CountOutOfRange { vertex, count, slots });
            break;
        }
        for slot in usize::from(count)..slots {
            if cview.influences().get(vertex, slot).unwrap().1.to_f32() != 0.0 {
                expected = Some(Error::WeightBeyondCount { vertex, slot, count });
                break 'v;
            }
        }
    }
    match (&got, expected) {
        (Ok(_), None) => {}
        (Err(e), Some(x)) => assert_eq!(*e, x),
        (g, x) => panic!("CompactInfluences::new: {g:?}, expected {x:?}"),
    }

    // Skinning: compacted == plain, bits equal across backends.
    let plain =
        skin_with(&planes, n, flags, |i, o, opt| Backend::Scalar.skin(&palette, &infl, i, o, opt));
    let reference = skin_with(&planes, n, flags, |i, o, opt| {
        Backend::Scalar.skin_compact(&palette, &cview, i, o, opt)
    });
    assert!(eq(&reference, &plain), "skin_compact != skin");
    let caller = got.ok();
    for be in Backend::available() {
        let out =
            skin_with(&planes, n, flags, |i, o, opt| be.skin_compact(&palette, &cview, i, o, opt));
        assert_eq!(bits(&out), bits(&reference), "backend {be}");
        if let Some(c) = &caller {
            // Valid caller counts at least as large as compaction's: the same values.
            if c.counts().iter().zip(cview.counts()).all(|(a, b)| a >= b) {
                let out = skin_with(&planes, n, flags, |i, o, opt| {
                    be.skin_compact(&palette, c, i, o, opt)
                });
                assert!(eq(&out, &plain), "backend {be}: caller counts");
            }
        }
    }

    // Reordered by count, skinned, restored.
    let order = VertexOrder::by_count(cview.counts()).unwrap();
    let sorted = owned.reordered(&order).unwrap();
    let sorted_planes: Vec<Box<[f32]>> =
        planes.iter().map(|p| exact(order.apply(p).unwrap())).collect();
    let sview = sorted.view();
    let out = skin_with(&sorted_planes, n, flags, |i, o, opt| {
        Backend::detect().skin_compact(&palette, &sview, i, o, opt)
    });
    let restored: Out = out
        .iter()
        .map(|p| {
            let mut d = vec![0.0; n];
            order.restore_into(p, &mut d).unwrap();
            d
        })
        .collect();
    assert!(eq(&restored, &plain), "reordered != plain");

    // Permutations handed back.
    let mut seen = vec![false; n];
    let bad = raw_perm.iter().enumerate().find_map(|(position, &index)| {
        match seen.get_mut(index as usize) {
            Some(s) if !*s => {
                *s = true;
                None
            }
            _ => Some(Error::NotAPermutation { position, index, len: n }),
        }
    });
    match (VertexOrder::from_new_to_old(raw_perm.clone()), bad) {
        (Ok(o), None) => {
            for (new, &old) in o.new_to_old().iter().enumerate() {
                assert_eq!(o.old_to_new()[old as usize] as usize, new);
            }
        }
        (Err(e), Some(x)) => assert_eq!(e, x),
        (g, x) => panic!("from_new_to_old: {g:?}, expected {x:?}"),
    }

    // Index buffers.
    let first_bad = indices.iter().position(|&i| usize::from(i) >= n);
    let mut i32s: Vec<u32> = indices.iter().map(|&i| u32::from(i)).collect();
    let mut i16s = indices.clone();
    let r32 = order.remap_indices_u32(&mut i32s);
    let r16 = order.remap_indices_u16(&mut i16s);
    match first_bad {
        Some(position) => {
            let e = Error::IndexOutOfRange {
                position,
                index: u32::from(indices[position]),
                vertices: n,
            };
            assert_eq!(r32, Err(e));
            assert_eq!(r16, Err(e));
            assert!(i32s.iter().zip(&indices).all(|(&a, &b)| a == u32::from(b)), "u32 written");
            assert_eq!(i16s, indices, "u16 written");
        }
        None => {
            assert_eq!(r32, Ok(()));
            assert_eq!(r16, Ok(()));
            for ((&a, &b), &i) in i32s.iter().zip(&i16s).zip(&indices) {
                assert_eq!(a, order.old_to_new()[usize::from(i)]);
                assert_eq!(u32::from(b), a);
            }
        }
    }
}
