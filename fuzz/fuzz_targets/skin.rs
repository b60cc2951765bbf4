//! Untrusted skinning: arbitrary bytes become a vertex count, influence planes of every
//! joint and weight type, a palette and optional streams, pushed through the validating
//! API. It must never panic; when a call succeeds, every available backend must give
//! the same bits as scalar.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skinning::*;

/// Reads little-endian values off the input, then zeros once it runs out.
struct Bytes<'a>(&'a [u8]);
impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        let (&b, rest) = self.0.split_first().unwrap_or((&0, &[]));
        self.0 = rest;
        b
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
}

fn run<J: JointIndex, W: Weight>(
    b: &mut Bytes<'_>,
    joint: impl Fn(&mut Bytes<'_>) -> J,
    weight: impl Fn(&mut Bytes<'_>) -> W,
) {
    let n = usize::from(b.u8() % 80);
    let slots = usize::from(b.u8() % 10); // 0 and 9 are invalid on purpose
    let joint_count = usize::from(b.u8());
    let pal_len = usize::from(b.u8() % 64);
    let flags = b.u8();
    let lens: Vec<usize> = (0..slots).map(|_| if flags & 0x80 != 0 { n + (b.u8() % 2) as usize } else { n }).collect();
    let joints: Vec<Vec<J>> = lens.iter().map(|&l| (0..l).map(|_| joint(b)).collect()).collect();
    let weights: Vec<Vec<W>> = lens.iter().map(|_| (0..n).map(|_| weight(b)).collect()).collect();
    let palette: Vec<JointMatrix> =
        (0..pal_len).map(|_| JointMatrix::from_rows(core::array::from_fn(|_| core::array::from_fn(|_| b.f32())))).collect();
    let planes: Vec<Vec<f32>> = (0..10).map(|_| (0..n).map(|_| b.f32()).collect()).collect();
    let jp: Vec<&[J]> = joints.iter().map(|v| v.as_slice()).collect();
    let wp: Vec<&[W]> = weights.iter().map(|v| v.as_slice()).collect();
    let policy = if flags & 1 != 0 { WeightSumPolicy::DEFAULT } else { WeightSumPolicy::Unchecked };
    let Ok(infl) = Influences::new(&jp, &wp, joint_count, policy) else { return };
    let normals = flags & 2 != 0;
    let tangents = flags & 4 != 0;
    let opts = SkinOptions { renormalize: flags & 8 != 0 };
    let mut reference: Option<Vec<Vec<f32>>> = None;
    for backend in Backend::available() {
        let mut out: Vec<Vec<f32>> = (0..10).map(|_| vec![0.0; n]).collect();
        let result = {
            let input = {
                let p = |i: usize| planes[i].as_slice();
                let mut s = SkinInput::new(Vec3Planes::new(p(0), p(1), p(2)).unwrap());
                if normals {
                    s = s.with_normals(Vec3Planes::new(p(3), p(4), p(5)).unwrap());
                }
                if tangents {
                    s = s.with_tangents(Vec4Planes::new(p(6), p(7), p(8), p(9)).unwrap());
                }
                s
            };
            let [o0, o1, o2, o3, o4, o5, o6, o7, o8, o9] = &mut out[..] else { unreachable!() };
            let mut output = SkinOutput::new(Vec3PlanesMut::new(o0, o1, o2).unwrap());
            if normals {
                output = output.with_normals(Vec3PlanesMut::new(o3, o4, o5).unwrap());
            }
            if tangents {
                output = output.with_tangents(Vec4PlanesMut::new(o6, o7, o8, o9).unwrap());
            }
            backend.skin(&palette, &infl, &input, &mut output, opts)
        };
        match result {
            Err(_) => {
                assert!(out.iter().all(|p| p.iter().all(|&v| v == 0.0)), "output written on error");
                return;
            }
            Ok(()) => match &reference {
                None => reference = Some(out),
                Some(r) => {
                    for (a, b) in r.iter().flatten().zip(out.iter().flatten()) {
                        assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "{backend}: {a} vs {b}");
                    }
                }
            },
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    match b.u8() % 6 {
        0 => run(&mut b, |b| b.u8(), |b| b.f32()),
        1 => run(&mut b, |b| b.u8(), |b| Unorm8(b.u8())),
        2 => run(&mut b, |b| b.u8(), |b| Unorm16(b.u16())),
        3 => run(&mut b, |b| b.u16() % 300, |b| b.f32()),
        4 => run(&mut b, |b| b.u16() % 300, |b| Unorm8(b.u8())),
        _ => run(&mut b, |b| b.u16() % 300, |b| Unorm16(b.u16())),
    }
});
