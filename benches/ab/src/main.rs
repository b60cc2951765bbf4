//! Same-process A/B of this checkout against an earlier revision (`skinning_old`); run
//! through `benches/ab/ab.sh`, which says what the arguments mean.

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn f(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
}

struct Data {
    n: usize,
    pal: Vec<[f32; 12]>,
    buf: Vec<f32>, // all vertex planes: 0..3 pos, 3..6 nrm, 6..9 out pos, 9..12 out nrm
    stride: usize,
    j16: Vec<Vec<u16>>,
    j8: Vec<Vec<u8>>,
    wf: Vec<Vec<f32>>,
    wq: Vec<Vec<u16>>,
    wdq: Vec<Vec<f32>>,
    /// AB_VB: a packed interleaved vertex buffer both revisions skin into instead.
    vb: Vec<u8>,
}

fn data(n: usize, k: usize, aligned: bool, seed: u64) -> Data {
    let mut r = Rng(seed);
    let bones = 64;
    let pal = (0..bones)
        .map(|_| {
            let q = glam::Quat::from_axis_angle(
                glam::Vec3::new(r.f() - 0.5, r.f() - 0.5, r.f() - 0.5 + 1e-3).normalize(),
                r.f() * 3.0,
            );
            let a = glam::Affine3A::from_rotation_translation(
                q,
                glam::Vec3::new(r.f() * 10.0, r.f() * 10.0, r.f() * 10.0),
            );
            let m = a.matrix3;
            let t = a.translation;
            [
                m.x_axis.x, m.y_axis.x, m.z_axis.x, t.x, m.x_axis.y, m.y_axis.y, m.z_axis.y, t.y,
                m.x_axis.z, m.y_axis.z, m.z_axis.z, t.z,
            ]
        })
        .collect();
    // planes: aligned = every plane at the same offset mod 4 KiB; staggered = 4096/12 bytes apart
    let page = 1024; // floats
    let base = n.div_ceil(page) * page;
    let stride = if aligned { base } else { base + 85 };
    let mut buf = vec![0.0f32; stride * 12 + page];
    for p in 0..6 {
        for i in 0..n {
            buf[p * stride + i] = r.f() * 2.0 - 1.0;
        }
    }
    let mut j16 = vec![vec![0u16; n]; k];
    let mut wf = vec![vec![0f32; n]; k];
    // AB_COUNTS: a file of one count byte per vertex (repeated to n); slots past a
    // vertex's count get weight 0, and the run goes through compaction + skin_compact.
    let pattern = std::env::var("AB_COUNTS").ok().map(|f| std::fs::read(f).unwrap());
    for i in 0..n {
        let mut s = 0.0;
        let c = pattern.as_ref().map_or(k, |p| (p[i % p.len()] as usize).clamp(1, k));
        for s_ in 0..k {
            j16[s_][i] = (r.next() % bones as u64) as u16;
            wf[s_][i] = if s_ < c { r.f() + 0.01 } else { 0.0 };
            s += wf[s_][i];
        }
        for w in wf.iter_mut() {
            w[i] /= s;
        }
    }
    let j8 = j16.iter().map(|v| v.iter().map(|&j| j as u8).collect()).collect();
    // quantised: round each, fix sum on slot 0
    let mut wq = vec![vec![0u16; n]; k];
    for i in 0..n {
        let mut s: i64 = 0;
        for s_ in 1..k {
            let q = (wf[s_][i] * 65535.0).round() as i64;
            let q = if wf[s_][i] == 0.0 { 0 } else { q.max(1) };
            wq[s_][i] = q as u16;
            s += q;
        }
        wq[0][i] = (65535 - s).max(0) as u16;
    }
    // The quantised weights as the contract dequantises them (`q / 65535`, one correctly
    // rounded f32 division): `AB_PAIR`'s u16 + f32 side, which gives the same bits.
    let wdq = wq.iter().map(|v| v.iter().map(|&q| f32::from(q) / 65535.0).collect()).collect();
    Data { n, pal, buf, stride, j16, j8, wf, wq, wdq, vb: vec![0; n * 24] }
}

macro_rules! engine {
    ($name:ident, $c:ident) => {
        mod $name {
            use $c::*;
            pub fn backend(s: &str) -> Backend {
                s.parse().unwrap()
            }
            pub struct Ready {
                pub pal: Vec<JointMatrix>,
            }
            pub fn ready(d: &super::Data) -> Ready {
                Ready { pal: d.pal.iter().map(|r| bytemuck_cast(r)).collect() }
            }
            fn bytemuck_cast(r: &[f32; 12]) -> JointMatrix {
                let a = glam::Affine3A::from_cols_array(&[
                    r[0], r[4], r[8], r[1], r[5], r[9], r[2], r[6], r[10], r[3], r[7], r[11],
                ]);
                JointMatrix::from(a)
            }
            pub fn run(
                b: Backend,
                rd: &Ready,
                d: &mut super::Data,
                normals: bool,
                q: bool,
                reps: usize,
            ) -> f64 {
                let n = d.n;
                let st = d.stride;
                let (inp, out) = d.buf.split_at_mut(6 * st);
                let p = |i: usize| &inp[i * st..i * st + n];
                let (o0, rest) = out.split_at_mut(st);
                let (o1, rest) = rest.split_at_mut(st);
                let (o2, rest) = rest.split_at_mut(st);
                let (o3, rest) = rest.split_at_mut(st);
                let (o4, rest) = rest.split_at_mut(st);
                let o5 = &mut rest[..n];
                let mut input = SkinInput::new(Vec3Planes::new(p(0), p(1), p(2)).unwrap());
                if normals {
                    input = input.with_normals(Vec3Planes::new(p(3), p(4), p(5)).unwrap());
                }
                let mut bounds = Aabb::EMPTY;
                let mut output = SkinOutput::new(
                    Vec3PlanesMut::new(&mut o0[..n], &mut o1[..n], &mut o2[..n]).unwrap(),
                );
                if normals {
                    output = output
                        .with_normals(Vec3PlanesMut::new(&mut o3[..n], &mut o4[..n], o5).unwrap());
                }
                // AB_BOUNDS: both revisions also compute the box of the positions.
                if std::env::var_os("AB_BOUNDS").is_some() {
                    output = output.with_bounds(&mut bounds);
                }
                if q {
                    let j: Vec<&[u8]> = d.j8.iter().map(|v| &v[..]).collect();
                    let w: Vec<&[Unorm16]> =
                        d.wq.iter().map(|v| bytemuck::cast_slice(&v[..])).collect();
                    let inf = Influences::new(&j, &w, 64, WeightSumPolicy::DEFAULT).unwrap();
                    if std::env::var_os("AB_COUNTS").is_some() {
                        let c = CompactBuffer::new(&inf);
                        let v = c.view();
                        let t = std::time::Instant::now();
                        for _ in 0..reps {
                            b.skin_compact(&rd.pal, &v, &input, &mut output, SkinOptions::default())
                                .unwrap();
                        }
                        t.elapsed().as_secs_f64()
                    } else {
                        let t = std::time::Instant::now();
                        for _ in 0..reps {
                            b.skin(&rd.pal, &inf, &input, &mut output, SkinOptions::default())
                                .unwrap();
                        }
                        t.elapsed().as_secs_f64()
                    }
                } else if std::env::var_os("AB_J8").is_some() {
                    // u8 joints with f32 weights.
                    let j: Vec<&[u8]> = d.j8.iter().map(|v| &v[..]).collect();
                    let w: Vec<&[f32]> = d.wf.iter().map(|v| &v[..]).collect();
                    let inf = Influences::new(&j, &w, 64, WeightSumPolicy::DEFAULT).unwrap();
                    let t = std::time::Instant::now();
                    for _ in 0..reps {
                        b.skin(&rd.pal, &inf, &input, &mut output, SkinOptions::default()).unwrap();
                    }
                    t.elapsed().as_secs_f64()
                } else {
                    let j: Vec<&[u16]> = d.j16.iter().map(|v| &v[..]).collect();
                    let wsrc = if std::env::var_os("AB_PAIR").is_some() { &d.wdq } else { &d.wf };
                    let w: Vec<&[f32]> = wsrc.iter().map(|v| &v[..]).collect();
                    let inf = Influences::new(&j, &w, 64, WeightSumPolicy::DEFAULT).unwrap();
                    if std::env::var_os("AB_VB").is_some() {
                        // A packed vertex buffer (P or P+N) instead of the output planes.
                        let layout = VertexLayout::packed(normals, false);
                        let bytes = &mut d.vb[..n * layout.stride];
                        let mut vb = VertexBufferOutput::new(bytes, layout);
                        let t = std::time::Instant::now();
                        for _ in 0..reps {
                            b.skin_vertex_buffer(&rd.pal, &inf, &input, &mut vb, SkinOptions::default())
                                .unwrap();
                        }
                        return t.elapsed().as_secs_f64();
                    }
                    if std::env::var_os("AB_COUNTS").is_some() {
                        let c = CompactBuffer::new(&inf);
                        let v = c.view();
                        let t = std::time::Instant::now();
                        for _ in 0..reps {
                            b.skin_compact(&rd.pal, &v, &input, &mut output, SkinOptions::default())
                                .unwrap();
                        }
                        t.elapsed().as_secs_f64()
                    } else {
                        let t = std::time::Instant::now();
                        for _ in 0..reps {
                            b.skin(&rd.pal, &inf, &input, &mut output, SkinOptions::default())
                                .unwrap();
                        }
                        t.elapsed().as_secs_f64()
                    }
                }
            }
        }
    };
}
engine!(new, skinning);
engine!(old, skinning_old);

fn med(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a[1].parse().unwrap();
    let rounds: usize = a[2].parse().unwrap();
    let backends: Vec<&str> = a[3].split(',').collect();
    let ks: Vec<usize> = a[4].split(',').map(|s| s.parse().unwrap()).collect();
    let aligned = a[5] == "aligned";
    let streams: Vec<bool> = a[6].split(',').map(|s| s == "pn").collect();
    let q = a.get(7).map(|s| s == "q").unwrap_or(false);
    // AB_PAIR=1 with `q`: old runs u16 joints + f32 weights (the dequantised u16n ones),
    // new runs u8 joints + u16n weights: the two type pairs side by side, same bits.
    let q_old = q && std::env::var_os("AB_PAIR").is_none();
    println!(
        "n={n} rounds={rounds} layout={} weights={}",
        a[5],
        if q { "u8+u16n" } else { "u16+f32" }
    );
    println!(
        "| backend | K | streams | old M/s | new M/s | new÷old median (min–max) |\n|---|---|---|---:|---:|---:|"
    );
    for &bn in &backends {
        for &k in &ks {
            for &nrm in &streams {
                let mut d = data(n, k, aligned, 0x9e3779b97f4a7c15);
                let (rn, ro) = (new::ready(&d), old::ready(&d));
                let (bnew, bold) = (new::backend(bn), old::backend(bn));
                // bit check
                new::run(bnew, &rn, &mut d, nrm, q, 1);
                let a1: Vec<u32> = d.buf[6 * d.stride..].iter().map(|f| f.to_bits()).collect();
                let v1 = d.vb.clone();
                old::run(bold, &ro, &mut d, nrm, q_old, 1);
                let a2: Vec<u32> = d.buf[6 * d.stride..].iter().map(|f| f.to_bits()).collect();
                // AB_NOBITS: an experiment that changes the bits on purpose (ab.sh).
                let check = std::env::var_os("AB_NOBITS").is_none();
                assert!(!check || (a1 == a2 && v1 == d.vb), "outputs differ {bn} K={k}");
                // reps for ~2 ms
                let t = new::run(bnew, &rn, &mut d, nrm, q, 3);
                let reps = ((0.002 / (t / 3.0)) as usize).max(1);
                let (mut rnew, mut rold, mut ratio) = (vec![], vec![], vec![]);
                for r in 0..rounds {
                    let time = |which: bool, d: &mut Data| {
                        let t = if which {
                            new::run(bnew, &rn, d, nrm, q, reps)
                        } else {
                            old::run(bold, &ro, d, nrm, q_old, reps)
                        };
                        (n * reps) as f64 / t / 1e6
                    };
                    let (x, y) = if r % 2 == 0 {
                        let x = time(true, &mut d);
                        (x, time(false, &mut d))
                    } else {
                        let y = time(false, &mut d);
                        (time(true, &mut d), y)
                    };
                    rnew.push(x);
                    rold.push(y);
                    ratio.push(x / y);
                }
                let (lo, hi) = (
                    ratio.iter().cloned().fold(f64::MAX, f64::min),
                    ratio.iter().cloned().fold(0.0, f64::max),
                );
                println!(
                    "| {bn} | {k} | {} | {:.0} | {:.0} | **{:.3}** ({:.2}–{:.2}) |",
                    if nrm { "P+N" } else { "P" },
                    med(&mut rold),
                    med(&mut rnew),
                    med(&mut ratio),
                    lo,
                    hi
                );
            }
        }
    }
}
