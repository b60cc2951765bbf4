//! Every backend gives the same bits as the scalar reference, over random inputs that
//! reach every lane width, tail length, slice offset, slot count, joint and weight type
//! and stream combination, with values from denormal to 1e30.
//!
//! One generic body, expanded once per backend other than scalar, the reference. A backend this machine cannot run is
//! reported as skipped on stderr, never silently passed. `PROPTEST_CASES` sets the case
//! count (CI raises it to 10,000).

use proptest::prelude::*;
use skinning::*;

/// Raw material for one call; the typed inputs are derived from it.
#[derive(Clone, Debug)]
struct Case {
    n: usize,
    slots: usize,
    offset: usize,
    palette: Vec<[f32; 12]>,
    joints: Vec<u16>,
    weights: Vec<u32>,
    planes: Vec<f32>,
    normals: bool,
    tangents: bool,
    renormalize: bool,
    /// Which joint/weight type pair (see [`outputs`]): `types.1` in 0..3.
    types: (u8, u8),
}

/// A float from one of several classes: ordinary, tiny, denormal, huge, signed zeros,
/// integers; never NaN or infinite (those are tested on their own below).
#[cfg(not(miri))]
fn value() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -10.0f32..10.0,
        1 => -1e-30f32..1e-30,
        1 => (1u32..0x0080_0000).prop_map(f32::from_bits),
        1 => (1u32..0x0080_0000).prop_map(|b| -f32::from_bits(b)),
        1 => -1e30f32..1e30,
        1 => Just(0.0f32),
        1 => Just(-0.0f32),
        1 => (-1000i32..1000).prop_map(|i| i as f32),
        1 => -1e6f32..1e6,
    ]
}

/// Vertex counts: 0…49 (every tail around lane widths 1, 4, 8 and 16) and random large
/// ones. Under miri, which interprets every operation, only 0…3·8+1 (every AVX2 and SSE2
/// tail, more than one full block of each) and palettes of up to 8 joints.
#[cfg(not(miri))]
fn sizes() -> impl Strategy<Value = (usize, usize, usize, usize)> {
    (prop_oneof![3 => 0usize..=49, 1 => 50usize..400], 1usize..=8, 0usize..17, 1usize..70)
}

#[cfg(miri)]
fn sizes() -> impl Strategy<Value = (usize, usize, usize, usize)> {
    (0usize..=25, 1usize..=8, 0usize..9, 1usize..9)
}

/// The same classes under miri, drawn from integers: proptest's float-range sampler
/// costs seconds per value when interpreted, and a case holds hundreds of values.
#[cfg(miri)]
fn value() -> impl Strategy<Value = f32> {
    (0u8..12, any::<u32>()).prop_map(|(class, r)| {
        // A float in [0, 1) from the top 24 bits, then a signed one in [-1, 1).
        let unit = (r >> 8) as f32 / (1u32 << 24) as f32;
        let signed = 2.0 * unit - 1.0;
        match class {
            0..=3 => 10.0 * signed,
            4 => 1e-30 * signed,
            5 => f32::from_bits(1 + r % 0x007f_ffff),
            6 => -f32::from_bits(1 + r % 0x007f_ffff),
            7 => 1e30 * signed,
            8 => 0.0,
            9 => -0.0,
            10 => (r % 2000) as f32 - 1000.0,
            _ => 1e6 * signed,
        }
    })
}

fn case() -> impl Strategy<Value = Case> {
    sizes()
        .prop_flat_map(|(n, slots, offset, pal)| {
            let total = n * slots;
            let plane = n + offset;
            (
                Just((n, slots, offset)),
                proptest::collection::vec(proptest::array::uniform12(value()), pal),
                proptest::collection::vec(0u16..pal as u16, total),
                proptest::collection::vec(any::<u32>(), total),
                proptest::collection::vec(value(), plane * 10),
                any::<(bool, bool, bool)>(),
                (0u8..2, 0u8..3),
            )
        })
        .prop_map(|((n, slots, offset), palette, joints, weights, planes, flags, types)| Case {
            n,
            slots,
            offset,
            palette,
            joints,
            weights,
            planes,
            normals: flags.0,
            tangents: flags.1,
            renormalize: flags.2,
            types,
        })
}

trait FromRaw: Copy {
    fn from_raw(r: u32) -> Self;
}
impl FromRaw for f32 {
    fn from_raw(r: u32) -> Self {
        // Non-negative and finite: a mix of ordinary weights and extreme ones.
        let v = f32::from_bits(r & 0x7fff_ffff);
        if v.is_finite() { if r & 1 == 0 { v % 1.0 } else { v } } else { 0.5 }
    }
}
impl FromRaw for Unorm8 {
    fn from_raw(r: u32) -> Self {
        Unorm8(r as u8)
    }
}
impl FromRaw for Unorm16 {
    fn from_raw(r: u32) -> Self {
        Unorm16(r as u16)
    }
}

/// Output planes (10: positions, normals, tangents) after one call.
fn run<J: JointIndex, W: Weight + FromRaw>(
    backend: Backend,
    c: &Case,
    jconv: fn(u16) -> J,
) -> Vec<Vec<f32>> {
    let palette: Vec<JointMatrix> = c.palette.iter().map(|&r| bytemuck::cast(r)).collect();
    let joints: Vec<J> = c.joints.iter().map(|&j| jconv(j)).collect();
    let weights: Vec<W> = c.weights.iter().map(|&w| W::from_raw(w)).collect();
    let jp: Vec<&[J]> = (0..c.slots).map(|k| &joints[k * c.n..(k + 1) * c.n]).collect();
    let wp: Vec<&[W]> = (0..c.slots).map(|k| &weights[k * c.n..(k + 1) * c.n]).collect();
    let infl = Influences::new(&jp, &wp, palette.len(), WeightSumPolicy::Unchecked).unwrap();
    let stride = c.n + c.offset;
    let p: Vec<&[f32]> =
        (0..10).map(|i| &c.planes[i * stride + c.offset..(i + 1) * stride]).collect();
    let mut out: [Vec<f32>; 10] =
        core::array::from_fn(|_| vec![f32::from_bits(0x7fc0_1234); stride]);
    let mut input = SkinInput::new(Vec3Planes::new(p[0], p[1], p[2]).unwrap());
    if c.normals {
        input = input.with_normals(Vec3Planes::new(p[3], p[4], p[5]).unwrap());
    }
    if c.tangents {
        input = input.with_tangents(Vec4Planes::new(p[6], p[7], p[8], p[9]).unwrap());
    }
    {
        let [o0, o1, o2, o3, o4, o5, o6, o7, o8, o9] = out.each_mut().map(|v| &mut v[c.offset..]);
        let mut output = SkinOutput::new(Vec3PlanesMut::new(o0, o1, o2).unwrap());
        if c.normals {
            output = output.with_normals(Vec3PlanesMut::new(o3, o4, o5).unwrap());
        }
        if c.tangents {
            output = output.with_tangents(Vec4PlanesMut::new(o6, o7, o8, o9).unwrap());
        }
        let opts = SkinOptions { renormalize: c.renormalize };
        backend.skin(&palette, &infl, &input, &mut output, opts).unwrap();
    }
    out.to_vec()
}

/// Three type pairs cover both joint types and all three weight types. The joint type
/// only enters the block's offset computation and the weight type only its weight
/// conversion, independently of each other, so the remaining pairings would add compile
/// time (32 kernel instances per pair and backend) without adding a code path.
fn outputs(backend: Backend, c: &Case) -> Vec<Vec<f32>> {
    match c.types.1 {
        0 => run::<u16, f32>(backend, c, |j| j),
        1 => run::<u8, Unorm8>(backend, c, |j| j as u8),
        _ => run::<u8, Unorm16>(backend, c, |j| j as u8),
    }
}

/// Bitwise equality, with every NaN equal to every NaN.
fn same(a: f32, b: f32) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn check(backend: Backend, c: &Case) -> Result<(), TestCaseError> {
    let want = outputs(Backend::Scalar, c);
    let got = outputs(backend, c);
    for (plane, (w, g)) in want.iter().zip(&got).enumerate() {
        for (i, (&a, &b)) in w.iter().zip(g).enumerate() {
            prop_assert!(
                same(a, b),
                "{backend}: plane {plane}, index {i}: scalar {a:e} ({:#x}) vs {b:e} ({:#x})",
                a.to_bits(),
                b.to_bits()
            );
        }
    }
    Ok(())
}

/// The proptest configuration, with `PROPTEST_CASES` read here: proptest ignores its
/// environment variables on wasm32 (`contextualize_config` is a no-op there). Failure
/// persistence is off (the failing case is printed; integration tests have no source
/// file proptest could find to place a regressions file beside).
fn config() -> ProptestConfig {
    let mut c = ProptestConfig { failure_persistence: None, ..ProptestConfig::default() };
    if let Some(n) = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()) {
        c.cases = n;
    }
    c
}

macro_rules! backend_tests {
    ($($name:ident => $backend:expr),* $(,)?) => {$(
        mod $name {
            use super::*;

            fn available() -> bool {
                let b: Backend = $backend;
                if !b.is_available() {
                    eprintln!("SKIPPED: backend {b} is not available on this machine");
                }
                b.is_available()
            }

            #[test]
            fn bit_identical_to_scalar() {
                // Checked before any case is generated: a missing backend costs nothing.
                if !available() {
                    return;
                }
                proptest!(config(), |(c in case())| {
                    check($backend, &c)?;
                });
            }

            #[test]
            fn non_finite_palette_entries_agree() {
                if !available() {
                    return;
                }
                let specials = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -0.0, 1e38];
                for (s, &v) in specials.iter().enumerate() {
                    let mut palette = vec![[0.5f32; 12]; 3];
                    palette[1][s % 12] = v;
                    palette[2][(s * 5) % 12] = -v;
                    for n in [1usize, 5, 17, 33] {
                        let c = Case {
                            n,
                            slots: 3,
                            offset: 1,
                            palette: palette.clone(),
                            joints: (0..3 * n).map(|i| (i % 3) as u16).collect(),
                            weights: (0..3 * n as u32).map(|i| (i * 977) % 3).collect(),
                            planes: (0..10 * (n + 1)).map(|i| i as f32 * 0.25 - 3.0).collect(),
                            normals: true,
                            tangents: true,
                            renormalize: s % 2 == 0,
                            types: (1, (s % 3) as u8),
                        };
                        let want = outputs(Backend::Scalar, &c);
                        let got = outputs($backend, &c);
                        for (w, g) in want.iter().zip(&got) {
                            for (&a, &b) in w.iter().zip(g) {
                                assert!(same(a, b), "{a} vs {b}");
                            }
                        }
                    }
                }
            }
        }
    )*};
}

backend_tests! {
    sse2 => Backend::Sse2,
    avx2 => Backend::Avx2,
    avx512 => Backend::Avx512,
    neon => Backend::Neon,
    simd128 => Backend::Simd128,
    portable => Backend::Portable,
}

#[test]
fn detected_backend_is_available_and_lists_itself() {
    let d = Backend::detect();
    assert!(d.is_available());
    assert!(Backend::available().any(|b| b == d));
    assert!(Backend::Scalar.is_available());
    for b in Backend::ALL {
        assert!(!b.is_available() || b.is_compiled(), "{b}");
    }
}
