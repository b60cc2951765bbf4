//! Splitting a job (issue 13): `par_skin`, `par_skin_compact` and `par_skin_batch`
//! against one `skin` call, bit for bit and box for box, on every backend this machine
//! runs, for chunk sizes 1, 15, 16, 17, random ones and ones larger than the mesh; the
//! sub-range views' errors. (Cuts at random points through the views, every backend,
//! every type pair, with boxes, are in `tests/backends.rs`.)
#![cfg(feature = "rayon")]

use glam::Vec3;
use proptest::prelude::*;
use skinning::*;

/// As `tests/backends.rs`: proptest ignores its environment variables on wasm32.
fn config() -> ProptestConfig {
    let mut c = ProptestConfig { failure_persistence: None, ..ProptestConfig::default() };
    if let Some(n) = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse::<u32>().ok()) {
        // Each case skins up to ~5,000 vertices several times per backend.
        c.cases = (n / 20).max(16);
    }
    c
}

#[derive(Clone, Debug)]
struct Case {
    n: usize,
    slots: usize,
    chunk: usize,
    seed: u64,
    normals: bool,
    /// Zero weights on about half the slots past the first (compaction has work to do).
    sparse: bool,
}

fn case() -> impl Strategy<Value = Case> {
    (
        prop_oneof![0usize..100, 100usize..5000],
        1usize..=8,
        prop_oneof![Just(1usize), Just(15), Just(16), Just(17), 1usize..3000, Just(100_000)],
        any::<(u64, bool, bool)>(),
    )
        .prop_map(|(n, slots, chunk, (seed, normals, sparse))| Case {
            n,
            slots,
            chunk,
            seed,
            normals,
            sparse,
        })
}

struct Mesh {
    palette: Vec<JointMatrix>,
    joints: Vec<Vec<u16>>,
    weights: Vec<Vec<f32>>,
    pos: Vec3Buffer,
    nrm: Vec3Buffer,
}

fn next(s: &mut u64) -> f32 {
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    (*s >> 40) as f32 / (1u64 << 24) as f32
}

fn mesh(c: &Case) -> Mesh {
    let mut s = c.seed | 1;
    let palette = (0..40)
        .map(|_| {
            JointMatrix::from_rows(core::array::from_fn(|_| {
                core::array::from_fn(|_| next(&mut s) * 4.0 - 2.0)
            }))
        })
        .collect();
    let joints = (0..c.slots)
        .map(|_| (0..c.n).map(|_| (next(&mut s) * 40.0) as u16 % 40).collect())
        .collect();
    let weights = (0..c.slots)
        .map(|k| {
            (0..c.n)
                .map(|_| {
                    let w = next(&mut s);
                    if k > 0 && c.sparse && w < 0.5 { 0.0 } else { w }
                })
                .collect()
        })
        .collect();
    let v = |s: &mut u64| {
        (0..c.n).map(|_| Vec3::new(next(s), next(s), next(s)) * 20.0 - 10.0).collect::<Vec<_>>()
    };
    let pos = Vec3Buffer::from_vec3(&v(&mut s));
    let nrm = Vec3Buffer::from_vec3(&v(&mut s));
    Mesh { palette, joints, weights, pos, nrm }
}

impl Mesh {
    fn influences(&self) -> Influences<'_, u16, f32> {
        let j: Vec<&[u16]> = self.joints.iter().map(|p| &p[..]).collect();
        let w: Vec<&[f32]> = self.weights.iter().map(|p| &p[..]).collect();
        Influences::new(&j, &w, self.palette.len(), WeightSumPolicy::Unchecked).unwrap()
    }

    fn input(&self, normals: bool) -> SkinInput<'_> {
        let i = SkinInput::new(self.pos.planes());
        if normals { i.with_normals(self.nrm.planes()) } else { i }
    }
}

/// Output planes and the box of one call.
type Out = (Vec3Buffer, Vec3Buffer, Aabb);

fn bits(o: &Out) -> (Vec<u32>, Vec<u32>, [u32; 6]) {
    let b = |v: &Vec3Buffer| {
        [v.x(), v.y(), v.z()].iter().flat_map(|p| p.iter().map(|f| f.to_bits())).collect()
    };
    let bx = [o.2.min.to_array(), o.2.max.to_array()].concat();
    (b(&o.0), b(&o.1), core::array::from_fn(|i| bx[i].to_bits()))
}

/// Skins with `f` into fresh buffers, asking for the box.
fn with_out(n: usize, normals: bool, f: impl FnOnce(&mut SkinOutput<'_>)) -> Out {
    let (mut pos, mut nrm) = (Vec3Buffer::zeroed(n), Vec3Buffer::zeroed(n));
    let mut aabb = Aabb { min: Vec3::NAN, max: Vec3::NAN };
    {
        let mut out = SkinOutput::new(pos.planes_mut()).with_bounds(&mut aabb);
        if normals {
            out = out.with_normals(nrm.planes_mut());
        }
        f(&mut out);
    }
    (pos, nrm, aabb)
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn par_skin_is_skin(c in case()) {
        let m = mesh(&c);
        let (infl, input) = (m.influences(), m.input(c.normals));
        let compact = CompactBuffer::new(&infl);
        let opts = SkinOptions::default();
        for b in Backend::available() {
            let whole = with_out(c.n, c.normals, |o| b.skin(&m.palette, &infl, &input, o, opts).unwrap());
            let par = with_out(c.n, c.normals, |o| {
                b.par_skin(&m.palette, &infl, &input, o, opts, Some(c.chunk)).unwrap()
            });
            prop_assert_eq!(bits(&whole), bits(&par), "{} par_skin, chunk {}", b, c.chunk);
            let cv = compact.view();
            let cw = with_out(c.n, c.normals, |o| b.skin_compact(&m.palette, &cv, &input, o, opts).unwrap());
            let cp = with_out(c.n, c.normals, |o| {
                b.par_skin_compact(&m.palette, &cv, &input, o, opts, Some(c.chunk)).unwrap()
            });
            prop_assert_eq!(bits(&cw), bits(&cp), "{} par_skin_compact, chunk {}", b, c.chunk);
        }
    }
}

#[test]
fn a_batch_is_its_calls_and_names_the_failing_one() {
    let cases: Vec<Case> = (0..5)
        .map(|i| Case {
            n: 700 * i + 3,
            slots: 1 + i,
            chunk: 64,
            seed: i as u64 + 7,
            normals: i % 2 == 0,
            sparse: true,
        })
        .collect();
    let meshes: Vec<Mesh> = cases.iter().map(mesh).collect();
    let opts = SkinOptions::default();
    let b = Backend::detect();
    let alone: Vec<Out> = meshes
        .iter()
        .zip(&cases)
        .map(|(m, c)| {
            with_out(c.n, c.normals, |o| {
                b.skin(&m.palette, &m.influences(), &m.input(c.normals), o, opts).unwrap()
            })
        })
        .collect();
    let mut outs: Vec<(Vec3Buffer, Vec3Buffer, Aabb)> = cases
        .iter()
        .map(|c| (Vec3Buffer::zeroed(c.n), Vec3Buffer::zeroed(c.n), Aabb::EMPTY))
        .collect();
    {
        let mut calls: Vec<SkinCall<'_, u16, f32>> = outs
            .iter_mut()
            .zip(&meshes)
            .zip(&cases)
            .map(|(((p, n, bx), m), c)| {
                let mut output = SkinOutput::new(p.planes_mut()).with_bounds(bx);
                if c.normals {
                    output = output.with_normals(n.planes_mut());
                }
                SkinCall {
                    palette: &m.palette,
                    influences: m.influences(),
                    input: m.input(c.normals),
                    output,
                }
            })
            .collect();
        b.par_skin_batch(&mut calls, opts, Some(100)).unwrap();
    }
    for (i, (a, o)) in alone.iter().zip(&outs).enumerate() {
        assert_eq!(bits(a), bits(o), "call {i}");
    }

    // Call 3 has a palette too short for its joints: the batch fails naming it, and no
    // call's output is written.
    let mut fresh: Vec<Vec3Buffer> = cases.iter().map(|c| Vec3Buffer::zeroed(c.n)).collect();
    let short = [JointMatrix::IDENTITY];
    let mut calls: Vec<SkinCall<'_, u16, f32>> = fresh
        .iter_mut()
        .zip(&meshes)
        .enumerate()
        .map(|(i, (p, m))| SkinCall {
            palette: if i == 3 { &short[..] } else { &m.palette },
            influences: m.influences(),
            input: m.input(false),
            output: SkinOutput::new(p.planes_mut()),
        })
        .collect();
    let err = b.par_skin_batch(&mut calls, opts, None).unwrap_err();
    assert_eq!(err.call, 3);
    assert!(matches!(err.error, Error::PaletteTooShort { palette_len: 1, .. }), "{err}");
    let _ = calls;
    assert!(fresh.iter().all(|p| p.x().iter().chain(p.y()).chain(p.z()).all(|&v| v == 0.0)));
}

#[test]
fn par_skin_errors_as_skin_and_writes_nothing() {
    let c = Case { n: 50_000, slots: 4, chunk: 16, seed: 3, normals: true, sparse: false };
    let m = mesh(&c);
    let infl = m.influences();
    let (mut pos, mut nrm) = (Vec3Buffer::zeroed(c.n), Vec3Buffer::zeroed(c.n - 1));
    let mut aabb = Aabb::EMPTY;
    let mut out =
        SkinOutput::new(pos.planes_mut()).with_normals(nrm.planes_mut()).with_bounds(&mut aabb);
    let want =
        Err(Error::LengthMismatch { stream: Stream::OutNormals, expected: c.n, found: c.n - 1 });
    let input = m.input(true);
    assert_eq!(skin(&m.palette, &infl, &input, &mut out, SkinOptions::default()), want);
    assert_eq!(par_skin(&m.palette, &infl, &input, &mut out, SkinOptions::default(), None), want);
    let _ = out;
    assert_eq!(aabb, Aabb::EMPTY, "box untouched on error");
    assert!(pos.x().iter().all(|&v| v == 0.0), "positions untouched on error");
}

#[test]
fn sub_range_views_name_bad_ranges() {
    let c = Case { n: 40, slots: 2, chunk: 16, seed: 9, normals: true, sparse: true };
    let m = mesh(&c);
    let infl = m.influences();
    let oob = |start, end| Err(Error::RangeOutOfBounds { start, end, len: 40 });
    assert_eq!(infl.slice(3..41).map(|v| v.len()), oob(3, 41));
    assert_eq!(infl.split_at(41).map(|v| v.0.len()), oob(0, 41));
    assert_eq!(m.pos.planes().slice(39..41).map(|v| v.len()), oob(39, 41));
    assert_eq!(m.input(true).slice(41..41).map(|v| v.positions.len()), oob(41, 41));
    let mut pos = Vec3Buffer::zeroed(40);
    assert_eq!(pos.planes_mut().split_at(41).map(|v| v.0.len()), oob(0, 41));
    assert_eq!(
        SkinOutput::new(pos.planes_mut()).split_at(50).map(|v| v.0.positions.len()),
        Err(Error::RangeOutOfBounds { start: 0, end: 50, len: 40 })
    );
    // In range: the pieces are views of the same data.
    let (a, b) = infl.split_at(17).unwrap();
    assert_eq!(
        (a.len(), b.len(), a.max_joint(), b.max_joint()),
        (17, 23, infl.max_joint(), infl.max_joint())
    );
    assert_eq!(b.get(0, 1), infl.get(17, 1));
    // Compacted influences cut only on a group boundary.
    let compact = CompactBuffer::new(&infl);
    let cv = compact.view();
    assert_eq!(cv.slice(8..40).map(|v| v.len()), Err(Error::UnalignedSplit { at: 8, group: 16 }));
    assert_eq!(
        cv.split_at(20).map(|v| v.0.len()),
        Err(Error::UnalignedSplit { at: 20, group: 16 })
    );
    let (h, t) = cv.split_at(32).unwrap();
    assert_eq!((h.len(), t.len(), t.counts()), (32, 8, &compact.counts()[32..]));
    assert_eq!(cv.split_at(40).map(|v| (v.0.len(), v.1.len())), Ok((40, 0)));
    assert_eq!(
        cv.slice(16..50).map(|v| v.len()),
        Err(Error::RangeOutOfBounds { start: 16, end: 50, len: 40 })
    );
}
