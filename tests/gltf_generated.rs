//! Generated glTF files for what the four real models lack, loaded and skinned through
//! the example's pipeline (`examples/gltf/pipeline.rs`) and compared with a straightforward
//! f64 computation written here from the glTF 2.0 specification:
//!
//! * `JOINTS_1`/`WEIGHTS_1` (8 influences), `u8` and `u16` joints, `f32`, `u8n` and `u16n`
//!   weights, an interleaved (strided) joints/weights view, mixed types across sets;
//! * STEP, LINEAR and CUBICSPLINE channels for translation, rotation and scale, sampled
//!   before, on, between and after the keys, and a second animation;
//! * joints with non-joint ancestors (one given by a matrix), a joint list that is not
//!   parents-first, a skin without inverse bind matrices, two skins, several primitives
//!   sharing one skin, mesh nodes with transforms of their own (which must not apply), a
//!   primitive without `JOINTS_0` and a mesh node without a skin (both skipped);
//! * the three containers: `.gltf` with a base64 data URI, `.glb`, `.gltf` + `.bin` file;
//! * malformed files, which must give errors naming the problem, not panics.
#![cfg(not(target_arch = "wasm32"))]

#[path = "../examples/gltf/pipeline.rs"]
mod pipeline;

use glam::{DMat4, DQuat, DVec3, Mat4, Quat, Vec3};
use pipeline::{Interp, Model, sample, slerp_flat};
use serde_json::{Value, json};

const FLOAT: u32 = 5126;
const UNSIGNED_BYTE: u32 = 5121;
const UNSIGNED_SHORT: u32 = 5123;

/// xorshift64*: deterministic test data.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in [lo, hi).
    fn f(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    /// `k` distinct values of `0..n`.
    fn distinct(&mut self, k: usize, n: usize) -> Vec<usize> {
        let mut all: Vec<usize> = (0..n).collect();
        for i in 0..k {
            let j = i + self.below(n - i);
            all.swap(i, j);
        }
        all.truncate(k);
        all
    }
    fn unit(&mut self) -> [f32; 3] {
        let v = Vec3::new(self.f(-1.0, 1.0), self.f(-1.0, 1.0), self.f(-1.0, 1.0) + 2.0);
        v.normalize().to_array()
    }
    /// `k` non-negative integers summing to exactly `total`.
    fn split(&mut self, k: usize, total: u32) -> Vec<u32> {
        let mut cuts: Vec<u32> =
            (0..k - 1).map(|_| (self.next() % (u64::from(total) + 1)) as u32).collect();
        cuts.push(0);
        cuts.push(total);
        cuts.sort_unstable();
        cuts.windows(2).map(|w| w[1] - w[0]).collect()
    }
}

/// One binary buffer with its buffer views and accessors.
#[derive(Default)]
struct Bin {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Bin {
    /// A buffer view over `bytes` (4-byte aligned), with `byteStride` if given.
    fn view(&mut self, bytes: &[u8], stride: Option<usize>) -> usize {
        pad4(&mut self.data, 0);
        let mut v = json!({"buffer": 0, "byteOffset": self.data.len(), "byteLength": bytes.len()});
        if let Some(stride) = stride {
            v["byteStride"] = json!(stride);
        }
        self.views.push(v);
        self.data.extend_from_slice(bytes);
        self.views.len() - 1
    }

    /// An accessor at `offset` in `view`; `extra` adds fields.
    fn accessor_on(
        &mut self,
        view: usize,
        offset: usize,
        component: u32,
        ty: &str,
        count: usize,
        extra: Value,
    ) -> usize {
        let mut a = json!({"bufferView": view, "byteOffset": offset, "componentType": component, "type": ty, "count": count});
        if let Value::Object(extra) = extra {
            a.as_object_mut().unwrap().extend(extra);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    /// A tightly packed view over `bytes` and one accessor over it.
    fn accessor(
        &mut self,
        bytes: &[u8],
        component: u32,
        ty: &str,
        count: usize,
        extra: Value,
    ) -> usize {
        let view = self.view(bytes, None);
        self.accessor_on(view, 0, component, ty, count, extra)
    }

    fn floats<const N: usize>(&mut self, v: &[[f32; N]]) -> usize {
        let ty = match N {
            1 => "SCALAR",
            3 => "VEC3",
            4 => "VEC4",
            16 => "MAT4",
            _ => unreachable!(),
        };
        let bytes: Vec<u8> = v.iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
        self.accessor(&bytes, FLOAT, ty, v.len(), json!({}))
    }

    fn times(&mut self, t: &[f32]) -> usize {
        let min = t.iter().copied().fold(f32::INFINITY, f32::min);
        let max = t.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let bytes: Vec<u8> = t.iter().flat_map(|c| c.to_le_bytes()).collect();
        self.accessor(&bytes, FLOAT, "SCALAR", t.len(), json!({"min": [min], "max": [max]}))
    }

    fn positions(&mut self, v: &[[f32; 3]]) -> usize {
        let a = self.floats(v);
        let (lo, hi) =
            v.iter().fold(([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]), |(lo, hi), p| {
                (std::array::from_fn(|i| lo[i].min(p[i])), std::array::from_fn(|i| hi[i].max(p[i])))
            });
        self.accessors[a]["min"] = json!(lo);
        self.accessors[a]["max"] = json!(hi);
        a
    }

    fn u8x4(&mut self, v: &[[u8; 4]], normalized: bool) -> usize {
        self.accessor(
            v.as_flattened(),
            UNSIGNED_BYTE,
            "VEC4",
            v.len(),
            json!({"normalized": normalized}),
        )
    }

    fn u16x4(&mut self, v: &[[u16; 4]], normalized: bool) -> usize {
        let bytes: Vec<u8> = v.iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
        self.accessor(&bytes, UNSIGNED_SHORT, "VEC4", v.len(), json!({"normalized": normalized}))
    }

    /// `u8` joints and `u8n` weights interleaved in one view (byteStride 8).
    fn interleaved_u8(&mut self, j: &[[u8; 4]], w: &[[u8; 4]]) -> (usize, usize) {
        let bytes: Vec<u8> = j.iter().zip(w).flat_map(|(j, w)| [*j, *w]).flatten().collect();
        let view = self.view(&bytes, Some(8));
        let ja = self.accessor_on(view, 0, UNSIGNED_BYTE, "VEC4", j.len(), json!({}));
        let wa =
            self.accessor_on(view, 4, UNSIGNED_BYTE, "VEC4", w.len(), json!({"normalized": true}));
        (ja, wa)
    }
}

/// Pads to a multiple of 4 bytes (buffer views and GLB chunks are 4-byte aligned).
fn pad4(v: &mut Vec<u8>, byte: u8) {
    v.resize(v.len().next_multiple_of(4), byte);
}

/// How the glTF file is packaged.
#[derive(Clone, Copy, Debug)]
enum Container {
    /// `.gltf` with the buffer as a base64 data URI.
    DataUri,
    /// `.glb` with a BIN chunk.
    Glb,
}

fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in bytes.chunks(3) {
        let b = |i: usize| u32::from(c.get(i).copied().unwrap_or(0));
        let n = b(0) << 16 | b(1) << 8 | b(2);
        for i in 0..4 {
            s.push(if i <= c.len() { A[(n >> (18 - 6 * i)) as usize & 63] as char } else { '=' });
        }
    }
    s
}

/// `doc` with the buffer views, the accessors and `buffer` as its one buffer.
fn with_buffer(doc: &Value, bin: &Bin, buffer: Value) -> Value {
    let mut doc = doc.clone();
    doc["bufferViews"] = json!(bin.views);
    doc["accessors"] = json!(bin.accessors);
    doc["buffers"] = json!([buffer]);
    doc
}

/// The complete file: `doc` plus the buffer, its views and accessors.
fn file(doc: &Value, bin: &Bin, container: Container) -> Vec<u8> {
    let len = bin.data.len();
    match container {
        Container::DataUri => {
            let uri = format!("data:application/octet-stream;base64,{}", base64(&bin.data));
            serde_json::to_vec(&with_buffer(doc, bin, json!({"byteLength": len, "uri": uri})))
                .unwrap()
        }
        Container::Glb => {
            let mut j =
                serde_json::to_vec(&with_buffer(doc, bin, json!({"byteLength": len}))).unwrap();
            let mut b = bin.data.clone();
            pad4(&mut j, b' ');
            pad4(&mut b, 0);
            let mut out = Vec::new();
            out.extend_from_slice(b"glTF");
            for word in [2, (28 + j.len() + b.len()) as u32, j.len() as u32, 0x4E4F_534A] {
                out.extend_from_slice(&word.to_le_bytes());
            }
            out.extend_from_slice(&j);
            out.extend_from_slice(&(b.len() as u32).to_le_bytes());
            out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
            out.extend_from_slice(&b);
            out
        }
    }
}

/// A node's authored local transform.
#[derive(Clone, Copy)]
enum Local {
    Trs(Vec3, Quat, Vec3),
    Matrix(Mat4),
}

/// One animation channel: node, path, interpolation, key times and outputs (`[in,
/// value, out]` per key for CUBICSPLINE).
struct Channel {
    node: usize,
    path: &'static str,
    interp: Interp,
    times: Vec<f32>,
    values: Vec<Vec<f32>>,
}

/// One generated primitive: what it is and the data the reference needs.
struct Prim {
    positions: Vec<[f32; 3]>,
    normals: Option<Vec<[f32; 3]>>,
    tangents: Option<Vec<[f32; 4]>>,
    /// Per vertex: (joint, weight as stored, dequantised to f64).
    influences: Vec<Vec<(usize, f64)>>,
}

/// A skin: its joint nodes and inverse bind matrices (`None`: identity).
struct Skin {
    joints: Vec<usize>,
    ibm: Option<Vec<[f32; 16]>>,
}

/// The generated scene (see the module docs) and everything the reference needs.
struct Scene {
    doc: Value,
    bin: Bin,
    parents: Vec<Option<usize>>,
    locals: Vec<Local>,
    /// Per skin: joint nodes and inverse bind matrices (`None`: identity).
    skins: Vec<Skin>,
    /// (node, skin, primitives) in output order.
    skinned: Vec<(usize, usize, Vec<Prim>)>,
    animations: Vec<Vec<Channel>>,
}

const N: usize = 37; // vertices per primitive: not a multiple of any lane count

/// Nodes 0–12: 0 a non-joint root (TRS), 1 joint, 2 non-joint (matrix), 3, 4 joints
/// below it, 5–9 joints, 10 mesh node of skin 0 (translated by 100), 11 mesh node of
/// skin 1 below the root, 12 a mesh node without a skin.
fn scene() -> Scene {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let q = |axis: Vec3, a: f32| Quat::from_axis_angle(axis.normalize(), a);
    let t = Vec3::new;
    let trs = |tr: Vec3, r: Quat, s: Vec3| Local::Trs(tr, r, s);
    let matrix =
        Mat4::from_scale_rotation_translation(t(1.0, 0.8, 1.2), q(Vec3::X, 0.2), t(0.0, 1.0, 0.1));
    let locals = vec![
        trs(t(0.5, -1.0, 0.25), q(Vec3::Y, 0.4), Vec3::splat(1.5)),
        trs(t(0.0, 1.0, 0.0), q(Vec3::Z, 0.3), Vec3::ONE),
        Local::Matrix(matrix),
        trs(t(0.0, 1.0, 0.0), Quat::IDENTITY, Vec3::ONE),
        trs(t(0.0, 0.8, 0.0), q(t(1.0, 0.0, 1.0), -0.2), Vec3::ONE),
        trs(t(0.6, 0.2, 0.0), Quat::IDENTITY, t(1.0, 1.1, 0.9)),
        trs(t(0.5, 0.0, 0.0), q(Vec3::Y, 0.1), Vec3::ONE),
        trs(t(-0.6, 0.2, 0.0), Quat::IDENTITY, Vec3::ONE),
        trs(t(-0.5, 0.0, 0.0), q(Vec3::X, -0.3), Vec3::ONE),
        trs(t(0.0, 0.5, 0.0), Quat::IDENTITY, Vec3::ONE),
        trs(t(100.0, 0.0, 0.0), Quat::IDENTITY, Vec3::ONE),
        trs(t(0.0, 0.0, 50.0), q(Vec3::X, 1.0), Vec3::splat(3.0)),
        trs(t(0.0, 0.0, -5.0), Quat::IDENTITY, Vec3::ONE),
    ];
    let parents = vec![
        None,
        Some(0),
        Some(1),
        Some(2),
        Some(3),
        Some(0),
        Some(5),
        Some(1),
        Some(7),
        Some(4),
        None,
        Some(0),
        None,
    ];
    let mut nodes: Vec<Value> = locals
        .iter()
        .map(|l| match *l {
            Local::Trs(tr, r, s) => json!({"translation": tr.to_array(), "rotation": r.to_array(), "scale": s.to_array()}),
            Local::Matrix(m) => json!({"matrix": m.to_cols_array()}),
        })
        .collect();
    for (c, p) in parents.iter().enumerate() {
        if let Some(p) = p {
            let children =
                nodes[*p].as_object_mut().unwrap().entry("children").or_insert(json!([]));
            children.as_array_mut().unwrap().push(json!(c));
        }
    }
    nodes[10]["mesh"] = json!(0);
    nodes[10]["skin"] = json!(0);
    nodes[11]["mesh"] = json!(1);
    nodes[11]["skin"] = json!(1);
    nodes[12]["mesh"] = json!(2);

    let mut bin = Bin::default();
    // Skin 0: eight joints, child before parent; inverse binds of the rest pose.
    let joints0 = vec![9, 4, 1, 6, 3, 8, 5, 7];
    let rest: Vec<DMat4> = world64(&parents, &locals64(&locals));
    let ibm0: Vec<[f32; 16]> =
        joints0.iter().map(|&j| rest[j].inverse().as_mat4().to_cols_array()).collect();
    let ibm_accessor = bin.floats(&ibm0);
    // Skin 1: three joints, no inverse bind matrices (identity).
    let joints1 = vec![3, 1, 5];
    let skins_json = json!([
        {"joints": joints0, "inverseBindMatrices": ibm_accessor},
        {"joints": joints1},
    ]);

    let positions = |rng: &mut Rng| -> Vec<[f32; 3]> {
        (0..N).map(|_| [rng.f(-1.0, 1.0), rng.f(0.0, 3.5), rng.f(-1.0, 1.0)]).collect()
    };
    // Mesh 0, primitive 0: 8 influences, u8 joints, f32 weights, normals, tangents.
    let (pos, nrm) = (positions(&mut rng), (0..N).map(|_| rng.unit()).collect::<Vec<_>>());
    let tan: Vec<[f32; 4]> = (0..N)
        .map(|v| {
            let u = rng.unit();
            [u[0], u[1], u[2], if v % 2 == 0 { 1.0 } else { -1.0 }]
        })
        .collect();
    let mut j8 = Vec::new();
    let mut w8 = Vec::new();
    for v in 0..N {
        let js = rng.distinct(8, 8);
        let mut ws: Vec<f32> =
            (0..8).map(|k| if (v + k) % 5 == 0 { 0.0 } else { rng.f(0.05, 1.0) }).collect();
        let s: f32 = ws.iter().sum();
        ws.iter_mut().for_each(|w| *w /= s);
        j8.push(js);
        w8.push(ws);
    }
    let set = |v: &[Vec<usize>], k: usize| -> Vec<[u8; 4]> {
        v.iter().map(|j| std::array::from_fn(|i| j[4 * k + i] as u8)).collect()
    };
    let wset = |v: &[Vec<f32>], k: usize| -> Vec<[f32; 4]> {
        v.iter().map(|w| std::array::from_fn(|i| w[4 * k + i])).collect()
    };
    let p0 = json!({"attributes": {
        "POSITION": bin.positions(&pos), "NORMAL": bin.floats(&nrm), "TANGENT": bin.floats(&tan),
        "JOINTS_0": bin.u8x4(&set(&j8, 0), false), "WEIGHTS_0": bin.floats(&wset(&w8, 0)),
        "JOINTS_1": bin.u8x4(&set(&j8, 1), false), "WEIGHTS_1": bin.floats(&wset(&w8, 1)),
    }});
    let prim0 = Prim {
        positions: pos,
        normals: Some(nrm),
        tangents: Some(tan),
        influences: j8
            .iter()
            .zip(&w8)
            .map(|(j, w)| j.iter().zip(w).map(|(&j, &w)| (j, f64::from(w))).collect())
            .collect(),
    };

    // Primitive 1: 4 influences, u16 joints, u16n weights summing to 65535, normals.
    let (pos, nrm) = (positions(&mut rng), (0..N).map(|_| rng.unit()).collect::<Vec<_>>());
    let j16: Vec<[u16; 4]> = (0..N)
        .map(|_| rng.distinct(4, 8).try_into().map(|j: [usize; 4]| j.map(|j| j as u16)).unwrap())
        .collect();
    let w16: Vec<[u16; 4]> = (0..N)
        .map(|_| rng.split(4, 65535).try_into().map(|w: [u32; 4]| w.map(|w| w as u16)).unwrap())
        .collect();
    let p1 = json!({"attributes": {
        "POSITION": bin.positions(&pos), "NORMAL": bin.floats(&nrm),
        "JOINTS_0": bin.u16x4(&j16, false), "WEIGHTS_0": bin.u16x4(&w16, true),
    }});
    let prim1 = Prim {
        positions: pos,
        normals: Some(nrm),
        tangents: None,
        influences: j16
            .iter()
            .zip(&w16)
            .map(|(j, w)| (0..4).map(|k| (usize::from(j[k]), f64::from(w[k]) / 65535.0)).collect())
            .collect(),
    };

    // Primitive 2: u8 joints + u8n weights interleaved (slots 0–3), u16 joints + u16n
    // weights (slots 4–7): mixed types, one vertex with all weights zero.
    let pos = positions(&mut rng);
    let ja: Vec<[u8; 4]> = (0..N).map(|_| std::array::from_fn(|_| rng.below(8) as u8)).collect();
    let jb: Vec<[u16; 4]> = (0..N).map(|_| std::array::from_fn(|_| rng.below(8) as u16)).collect();
    let wa: Vec<[u8; 4]> = (0..N)
        .map(|v| if v == 5 { [0; 4] } else { std::array::from_fn(|_| rng.below(120) as u8) })
        .collect();
    let wb: Vec<[u16; 4]> = (0..N)
        .map(|v| if v == 5 { [0; 4] } else { std::array::from_fn(|_| rng.below(30000) as u16) })
        .collect();
    let (ja_acc, wa_acc) = bin.interleaved_u8(&ja, &wa);
    let p2 = json!({"attributes": {
        "POSITION": bin.positions(&pos),
        "JOINTS_0": ja_acc, "WEIGHTS_0": wa_acc,
        "JOINTS_1": bin.u16x4(&jb, false), "WEIGHTS_1": bin.u16x4(&wb, true),
    }});
    let prim2 = Prim {
        positions: pos,
        normals: None,
        tangents: None,
        influences: (0..N)
            .map(|v| {
                let a = (0..4).map(|k| (usize::from(ja[v][k]), f64::from(wa[v][k]) / 255.0));
                a.chain((0..4).map(|k| (usize::from(jb[v][k]), f64::from(wb[v][k]) / 65535.0)))
                    .collect()
            })
            .collect(),
    };
    // Primitive 3: not skinned (no JOINTS_0).
    let p3 = json!({"attributes": {"POSITION": bin.positions(&positions(&mut rng))}});

    // Mesh 1 (skin 1, three joints): u8 joints, u8n weights summing to 255.
    let pos = positions(&mut rng);
    let j: Vec<[u8; 4]> = (0..N).map(|_| std::array::from_fn(|_| rng.below(3) as u8)).collect();
    let w: Vec<[u8; 4]> = (0..N)
        .map(|_| rng.split(4, 255).try_into().map(|w: [u32; 4]| w.map(|w| w as u8)).unwrap())
        .collect();
    let q0 = json!({"attributes": {
        "POSITION": bin.positions(&pos), "JOINTS_0": bin.u8x4(&j, false), "WEIGHTS_0": bin.u8x4(&w, true),
    }});
    let prim_b = Prim {
        positions: pos,
        normals: None,
        tangents: None,
        influences: j
            .iter()
            .zip(&w)
            .map(|(j, w)| (0..4).map(|k| (usize::from(j[k]), f64::from(w[k]) / 255.0)).collect())
            .collect(),
    };
    let static_mesh = json!({"attributes": {"POSITION": bin.positions(&positions(&mut rng))}});

    // Animations.
    let rot = |r: Quat| r.to_array().to_vec();
    let v3 = |x: f32, y: f32, z: f32| vec![x, y, z];
    use Interp::{CubicSpline, Linear, Step};
    let ch = |node, path, interp, times: &[f32], values: Vec<Vec<f32>>| Channel {
        node,
        path,
        interp,
        times: times.to_vec(),
        values,
    };
    let zero = || v3(0.0, 0.0, 0.0);
    let anim0 = vec![
        // A non-joint ancestor, animated.
        ch(0, "translation", Linear, &[0.0, 2.0], vec![v3(0.5, -1.0, 0.25), v3(0.0, -0.5, 0.5)]),
        ch(
            1,
            "rotation",
            Linear,
            &[0.0, 1.0, 2.0],
            vec![rot(q(Vec3::Z, 0.3)), rot(q(t(0.3, 0.2, 1.0), 1.2)), rot(q(Vec3::X, -0.4))],
        ),
        ch(3, "translation", Step, &[0.5, 1.5], vec![v3(0.0, 1.0, 0.0), v3(0.3, 1.2, -0.1)]),
        // [in, value, out] per key.
        ch(
            4,
            "rotation",
            CubicSpline,
            &[0.0, 1.0, 2.0],
            vec![
                vec![0.0, 0.1, 0.0, 0.0],
                rot(q(Vec3::X, 0.2)),
                vec![0.3, 0.0, 0.1, 0.0],
                vec![0.1, 0.2, 0.0, 0.0],
                rot(q(Vec3::Y, 0.9)),
                vec![-0.2, 0.4, 0.0, 0.1],
                vec![0.0, 0.0, 0.3, 0.0],
                rot(q(Vec3::Z, -0.5)),
                vec![0.0, 0.0, 0.0, 0.0],
            ],
        ),
        ch(
            5,
            "scale",
            CubicSpline,
            &[0.0, 2.0],
            vec![
                zero(),
                v3(1.0, 1.1, 0.9),
                v3(0.4, -0.2, 0.1),
                v3(0.1, 0.3, 0.0),
                v3(1.3, 0.8, 1.0),
                zero(),
            ],
        ),
        ch(
            6,
            "translation",
            CubicSpline,
            &[0.25, 1.25],
            vec![
                zero(),
                v3(0.5, 0.0, 0.0),
                v3(0.0, 1.0, 0.0),
                v3(1.0, 0.0, 0.0),
                v3(0.6, 0.4, 0.2),
                zero(),
            ],
        ),
        ch(7, "rotation", Step, &[0.0, 1.0], vec![rot(Quat::IDENTITY), rot(q(Vec3::Z, 0.7))]),
        ch(9, "scale", Linear, &[0.25, 1.75], vec![v3(1.0, 1.0, 1.0), v3(0.5, 2.0, 1.0)]),
    ];
    let anim1 =
        vec![ch(1, "translation", Linear, &[0.0, 1.0], vec![v3(0.0, 1.0, 0.0), v3(0.0, 2.0, 1.0)])];
    let animations = vec![anim0, anim1];
    let mut anims_json = Vec::new();
    for a in &animations {
        let (mut channels, mut samplers) = (Vec::new(), Vec::new());
        for (i, c) in a.iter().enumerate() {
            let input = bin.times(&c.times);
            let output = match c.values[0].len() {
                3 => bin.floats(&c.values.iter().map(|v| [v[0], v[1], v[2]]).collect::<Vec<_>>()),
                _ => bin
                    .floats(&c.values.iter().map(|v| [v[0], v[1], v[2], v[3]]).collect::<Vec<_>>()),
            };
            let interpolation = match c.interp {
                Linear => "LINEAR",
                Step => "STEP",
                CubicSpline => "CUBICSPLINE",
            };
            samplers
                .push(json!({"input": input, "output": output, "interpolation": interpolation}));
            channels.push(json!({"sampler": i, "target": {"node": c.node, "path": c.path}}));
        }
        anims_json.push(json!({"channels": channels, "samplers": samplers}));
    }

    let doc = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 10, 12]}],
        "nodes": nodes,
        "skins": skins_json,
        "meshes": [{"primitives": [p0, p1, p2, p3]}, {"primitives": [q0]}, {"primitives": [static_mesh]}],
        "animations": anims_json,
    });
    Scene {
        doc,
        bin,
        parents,
        locals,
        skins: vec![Skin { joints: joints0, ibm: Some(ibm0) }, Skin { joints: joints1, ibm: None }],
        skinned: vec![(10, 0, vec![prim0, prim1, prim2]), (11, 1, vec![prim_b])],
        animations,
    }
}

// ---- The reference: glTF 2.0 in f64, written without the pipeline ----------------

fn locals64(locals: &[Local]) -> Vec<DMat4> {
    locals
        .iter()
        .map(|l| match *l {
            Local::Trs(t, r, s) => trs64(t.as_dvec3(), r.as_dquat(), s.as_dvec3()),
            Local::Matrix(m) => m.as_dmat4(),
        })
        .collect()
}

fn trs64(t: DVec3, r: DQuat, s: DVec3) -> DMat4 {
    DMat4::from_translation(t) * DMat4::from_quat(r) * DMat4::from_scale(s)
}

fn world64(parents: &[Option<usize>], locals: &[DMat4]) -> Vec<DMat4> {
    (0..locals.len())
        .map(|mut n| {
            let mut m = locals[n];
            while let Some(p) = parents[n] {
                m = locals[p] * m;
                n = p;
            }
            m
        })
        .collect()
}

/// The glTF 2.0 appendix C sampler: clamp, find the interval, STEP / LINEAR (textbook
/// slerp for rotations) / CUBICSPLINE (Hermite; rotations normalised).
fn sample64(c: &Channel, t: f64) -> Vec<f64> {
    let cubic = c.interp == Interp::CubicSpline;
    let v = |k: usize, part: usize| -> Vec<f64> {
        let i = if cubic { 3 * k + part } else { k };
        c.values[i].iter().map(|&x| f64::from(x)).collect()
    };
    let times: Vec<f64> = c.times.iter().map(|&x| f64::from(x)).collect();
    let last = times.len() - 1;
    if t <= times[0] {
        return v(0, 1);
    }
    if t >= times[last] {
        return v(last, 1);
    }
    let k = (0..last).find(|&k| times[k] <= t && t < times[k + 1]).unwrap();
    let td = times[k + 1] - times[k];
    let u = (t - times[k]) / td;
    let rotation = c.path == "rotation";
    let out: Vec<f64> = match c.interp {
        Interp::Step => v(k, 1),
        Interp::Linear if rotation => {
            let (a, b) = (v(k, 1), v(k + 1, 1));
            let q = DQuat::from_xyzw(a[0], a[1], a[2], a[3])
                .slerp(DQuat::from_xyzw(b[0], b[1], b[2], b[3]), u);
            q.to_array().to_vec()
        }
        Interp::Linear => v(k, 1).iter().zip(v(k + 1, 1)).map(|(a, b)| a + u * (b - a)).collect(),
        Interp::CubicSpline => {
            let (p0, m0, p1, m1) = (v(k, 1), v(k, 2), v(k + 1, 1), v(k + 1, 0));
            let (u2, u3) = (u * u, u * u * u);
            (0..p0.len())
                .map(|i| {
                    (2.0 * u3 - 3.0 * u2 + 1.0) * p0[i]
                        + (u3 - 2.0 * u2 + u) * td * m0[i]
                        + (-2.0 * u3 + 3.0 * u2) * p1[i]
                        + (u3 - u2) * td * m1[i]
                })
                .collect()
        }
    };
    if rotation && cubic {
        let len = out.iter().map(|x| x * x).sum::<f64>().sqrt();
        return out.iter().map(|x| x / len).collect();
    }
    out
}

/// Every node's local matrix in a pose.
fn pose64(s: &Scene, anim: Option<(usize, f64)>) -> Vec<DMat4> {
    let mut trs: Vec<(DVec3, DQuat, DVec3)> = s
        .locals
        .iter()
        .map(|l| match *l {
            Local::Trs(t, r, sc) => (t.as_dvec3(), r.as_dquat(), sc.as_dvec3()),
            Local::Matrix(_) => (DVec3::ZERO, DQuat::IDENTITY, DVec3::ONE),
        })
        .collect();
    if let Some((a, t)) = anim {
        for c in &s.animations[a] {
            let v = sample64(c, t);
            let e = &mut trs[c.node];
            match c.path {
                "translation" => e.0 = DVec3::new(v[0], v[1], v[2]),
                "rotation" => e.1 = DQuat::from_xyzw(v[0], v[1], v[2], v[3]),
                _ => e.2 = DVec3::new(v[0], v[1], v[2]),
            }
        }
    }
    s.locals
        .iter()
        .zip(trs)
        .map(|(l, (t, r, sc))| match *l {
            Local::Trs(..) => trs64(t, r, sc),
            Local::Matrix(m) => m.as_dmat4(),
        })
        .collect()
}

/// Every skin's palette `world(joint_i) · IBM_i`.
fn palettes64(s: &Scene, anim: Option<(usize, f64)>) -> Vec<Vec<DMat4>> {
    let world = world64(&s.parents, &pose64(s, anim));
    s.skins
        .iter()
        .map(|skin| {
            let ibm = |i: usize| {
                skin.ibm
                    .as_ref()
                    .map_or(DMat4::IDENTITY, |m| Mat4::from_cols_array(&m[i]).as_dmat4())
            };
            skin.joints.iter().enumerate().map(|(i, &j)| world[j] * ibm(i)).collect()
        })
        .collect()
}

/// One vertex's blended matrix, weights divided by their sum (all zero: slot 0 alone);
/// `slots` limits the influences looked at.
fn blend64(palette: &[DMat4], influences: &[(usize, f64)], slots: usize) -> DMat4 {
    let inf = &influences[..slots];
    let sum: f64 = inf.iter().map(|&(_, w)| w).sum();
    if sum == 0.0 {
        return palette[inf[0].0];
    }
    inf.iter().fold(DMat4::ZERO, |m, &(j, w)| m + palette[j] * (w / sum))
}

/// The reference streams of one primitive.
struct Skinned64 {
    positions: Vec<[f64; 3]>,
    normals: Option<Vec<[f64; 3]>>,
    tangents: Option<Vec<[f64; 4]>>,
}

/// Skins one primitive in f64 with the first `slots` influences of each vertex.
fn skin64(palette: &[DMat4], p: &Prim, slots: usize) -> Skinned64 {
    let m: Vec<DMat4> =
        p.influences.iter().map(|inf| blend64(palette, inf, slots.min(inf.len()))).collect();
    let dir = |v: &[f32; 3], m: &DMat4| m.transform_vector3(Vec3::from(*v).as_dvec3()).to_array();
    Skinned64 {
        positions: p
            .positions
            .iter()
            .zip(&m)
            .map(|(v, m)| m.transform_point3(Vec3::from(*v).as_dvec3()).to_array())
            .collect(),
        normals: p.normals.as_ref().map(|n| n.iter().zip(&m).map(|(n, m)| dir(n, m)).collect()),
        tangents: p.tangents.as_ref().map(|t| {
            t.iter()
                .zip(&m)
                .map(|(t, m)| {
                    let [x, y, z] = dir(&[t[0], t[1], t[2]], m);
                    [x, y, z, f64::from(t[3])]
                })
                .collect()
        }),
    }
}

// ---- The tests -------------------------------------------------------------------

fn load(s: &Scene, container: Container) -> Model {
    Model::from_slice(&file(&s.doc, &s.bin, container), None).unwrap()
}

fn max_abs<const K: usize>(got: &[[f32; K]], want: &[[f64; K]]) -> f64 {
    assert_eq!(got.len(), want.len());
    let d =
        got.iter().zip(want).flat_map(|(g, w)| (0..K).map(move |i| (f64::from(g[i]) - w[i]).abs()));
    d.fold(0.0, |m, d| if d.is_nan() || d > m { d } else { m })
}

/// The poses checked: the rest pose; animation 0 before its first key, on keys, between
/// keys (both sides of the STEP key at 1.5), after its last key; animation 1.
const POSES: [Option<(usize, f64)>; 11] = [
    None,
    Some((0, -0.5)),
    Some((0, 0.0)),
    Some((0, 0.37)),
    Some((0, 1.0)),
    Some((0, 1.49)),
    Some((0, 1.5)),
    Some((0, 1.9)),
    Some((0, 2.0)),
    Some((0, 7.0)),
    Some((1, 0.5)),
];

#[test]
fn generated_scene_matches_f64_reference() {
    let s = scene();
    let model = load(&s, Container::DataUri);
    let rest = model.frame(None).unwrap();
    let mut worst = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut slots_4_to_7 = 0.0f64;
    for anim in POSES {
        let frame = model.frame(anim).unwrap();
        let want_pal = palettes64(&s, anim);
        // Palettes: sampling and hierarchy.
        for (skin, (got, want)) in frame.palettes.iter().zip(&want_pal).enumerate() {
            assert_eq!(got.len(), want.len());
            for (i, (g, w)) in got.iter().zip(want).enumerate() {
                let d = (Mat4::from(*g).as_dmat4() - *w)
                    .to_cols_array()
                    .iter()
                    .fold(0.0f64, |m, x| m.max(x.abs()));
                assert!(d < 2e-6, "{anim:?} skin {skin} joint {i}: palette off by {d}");
                worst.0 = worst.0.max(d);
            }
        }
        // Skinned primitives: which, in which order, with which types.
        let ids: Vec<_> = frame
            .skinned
            .iter()
            .map(|p| {
                (p.node, p.mesh, p.primitive, p.skin, p.influences, p.joint_type, p.weight_type)
            })
            .collect();
        assert_eq!(
            ids,
            [
                (10, 0, 0, 0, 8, "u8", "f32"),
                (10, 0, 1, 0, 4, "u16", "u16n"),
                (10, 0, 2, 0, 8, "u16", "f32"),
                (11, 1, 0, 1, 4, "u8", "u8n"),
            ]
        );
        let want_prims =
            s.skinned.iter().flat_map(|(_, skin, prims)| prims.iter().map(move |p| (*skin, p)));
        for (got, (skin, want)) in frame.skinned.iter().zip(want_prims) {
            let what = format!("{anim:?} node {} primitive {}", got.node, got.primitive);
            let r = skin64(&want_pal[skin], want, 8);
            let (lo, hi) =
                r.positions.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(DVec3::from(*p)), hi.max(DVec3::from(*p)))
                });
            let diag = (hi - lo).length();
            let pos = max_abs(&got.positions, &r.positions) / diag;
            assert!(pos <= 1e-6, "{what}: positions off by {pos} × diag");
            worst.1 = worst.1.max(pos);
            assert_eq!(got.normals.is_some(), r.normals.is_some(), "{what}");
            if let (Some(g), Some(w)) = (&got.normals, &r.normals) {
                let d = max_abs(g, w);
                assert!(d <= 2e-6, "{what}: normals off by {d}");
                worst.2 = worst.2.max(d);
            }
            assert_eq!(got.tangents.is_some(), r.tangents.is_some(), "{what}");
            if let (Some(g), Some(w)) = (&got.tangents, &r.tangents) {
                let d = max_abs(g, w);
                assert!(d <= 2e-6, "{what}: tangents off by {d}");
                worst.3 = worst.3.max(d);
            }
            // How far a reference that ignored JOINTS_1/WEIGHTS_1 would be.
            if got.influences == 8 {
                let four = max_abs(&got.positions, &skin64(&want_pal[skin], want, 4).positions);
                slots_4_to_7 = slots_4_to_7.max(four / diag);
            }
        }
        if anim.is_some() {
            let rest: Vec<[f64; 3]> =
                rest.skinned[0].positions.iter().map(|p| p.map(f64::from)).collect();
            let moved = max_abs(&frame.skinned[0].positions, &rest);
            assert!(moved > 1e-2, "{anim:?}: the animation does not move the mesh ({moved})");
        }
    }
    assert!(slots_4_to_7 > 1e-2, "slots 4-7 make no difference ({slots_4_to_7} × diag)");
    println!(
        "generated scene: palette max|Δ| {:.3e}, positions max|Δ|/diag {:.3e}, normals max|Δ| \
         {:.3e}, tangents max|Δ| {:.3e}; ignoring slots 4-7 would be {slots_4_to_7:.3e} × diag off",
        worst.0, worst.1, worst.2, worst.3
    );
}

#[test]
fn the_three_containers_give_the_same_bytes() {
    let s = scene();
    let pose = Some((0, 0.8));
    let from_uri =
        pipeline::positions_le_bytes(&load(&s, Container::DataUri).frame(pose).unwrap().skinned);
    let from_glb =
        pipeline::positions_le_bytes(&load(&s, Container::Glb).frame(pose).unwrap().skinned);
    // .gltf with the buffer in a file next to it.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("gltf_generated");
    std::fs::create_dir_all(&dir).unwrap();
    let doc =
        with_buffer(&s.doc, &s.bin, json!({"byteLength": s.bin.data.len(), "uri": "scene.bin"}));
    std::fs::write(dir.join("scene.bin"), &s.bin.data).unwrap();
    std::fs::write(dir.join("scene.gltf"), serde_json::to_vec(&doc).unwrap()).unwrap();
    let from_file = pipeline::positions_le_bytes(
        &Model::load(&dir.join("scene.gltf")).unwrap().frame(pose).unwrap().skinned,
    );
    assert_eq!(from_uri.len(), 4 * 3 * 4 * N);
    assert_eq!(from_uri, from_glb);
    assert_eq!(from_uri, from_file);
    // Without a base directory an external buffer is an error, not a guess.
    let e = Model::from_slice(&serde_json::to_vec(&doc).unwrap(), None).err().unwrap();
    assert!(e.contains("external URI"), "{e}");
}

/// A scene changed by `edit` (which may add accessors) must fail to load or to skin,
/// with an error that contains `expect`.
fn expect_error(edit: impl FnOnce(&mut Value, &mut Bin), expect: &str) {
    let mut s = scene();
    edit(&mut s.doc, &mut s.bin);
    let bytes = file(&s.doc, &s.bin, Container::Glb);
    let e = match Model::from_slice(&bytes, None) {
        Err(e) => e,
        Ok(m) => m.frame(Some((0, 0.5))).err().expect("the malformed file was accepted"),
    };
    assert!(e.contains(expect), "error {e:?} does not mention {expect:?}");
}

#[test]
fn malformed_files_give_errors() {
    // A joint index past the skin's three joints.
    expect_error(
        |d, b| {
            d["meshes"][1]["primitives"][0]["attributes"]["JOINTS_0"] =
                json!(b.u8x4(&[[3, 0, 0, 0]; N], false))
        },
        "joint 3",
    );
    // Sparse weights.
    expect_error(
        |d, b| {
            let a = b.u8x4(&[[255, 0, 0, 0]; N], true);
            let (iv, vv) = (b.view(&[0, 0], None), b.view(&[255, 0, 0, 0], None));
            b.accessors[a]["sparse"] = json!({"count": 1, "indices": {"bufferView": iv, "componentType": UNSIGNED_SHORT}, "values": {"bufferView": vv}});
            d["meshes"][1]["primitives"][0]["attributes"]["WEIGHTS_0"] = json!(a);
        },
        "sparse",
    );
    // Weights as plain (not normalised) bytes.
    expect_error(
        |d, b| {
            d["meshes"][1]["primitives"][0]["attributes"]["WEIGHTS_0"] =
                json!(b.u8x4(&[[255, 0, 0, 0]; N], false))
        },
        "normalized false",
    );
    // An element count far beyond its buffer view: an error, not a huge allocation.
    expect_error(
        |d, b| {
            let a = b.u8x4(&[[0, 0, 0, 0]; N], false);
            b.accessors[a]["count"] = json!(1u64 << 40);
            d["meshes"][1]["primitives"][0]["attributes"]["JOINTS_0"] = json!(a);
        },
        "1099511627776 elements overrun",
    );
    // JOINTS_1 without WEIGHTS_1.
    expect_error(
        |d, _| {
            let attrs = d["meshes"][0]["primitives"][0]["attributes"].as_object_mut().unwrap();
            attrs.remove("WEIGHTS_1");
        },
        "no WEIGHTS_1",
    );
    // A CUBICSPLINE sampler with one output per key instead of three.
    expect_error(
        |d, b| {
            let out = b.floats(&[[1.0f32; 3]; 2]);
            d["animations"][0]["samplers"][4]["output"] = json!(out);
        },
        "need 6 CubicSpline outputs, found 2",
    );
    // A buffer view running past its buffer: the bytes are not there.
    expect_error(|_, b| b.views[0]["byteLength"] = json!(b.data.len() + 64), "out of its buffer");
    // Fewer inverse bind matrices than joints.
    expect_error(
        |d, b| {
            d["skins"][0]["inverseBindMatrices"] =
                json!(b.floats(&[Mat4::IDENTITY.to_cols_array(); 3]))
        },
        "inverse bind",
    );
    // A joint whose ancestors loop.
    expect_error(
        |d, _| d["nodes"][9]["children"] = json!([0]), // 0 → 1 → 2 → 3 → 4 → 9 → 0
        "cycle",
    );
}

#[test]
fn step_and_cubic_spline_and_clamping() {
    let times = [0.0f32, 1.0, 2.0];
    let vals = [[0.0f32, 0.0, 0.0], [10.0, 0.0, 0.0], [20.0, 0.0, 0.0]];
    assert_eq!(sample(&times, &vals, Interp::Step, false, 1.5), [10.0, 0.0, 0.0]);
    assert_eq!(sample(&times, &vals, Interp::Step, false, 2.0), [20.0, 0.0, 0.0]);
    assert_eq!(sample(&times, &vals, Interp::Linear, false, 1.5), [15.0, 0.0, 0.0]);
    assert_eq!(sample(&times, &vals, Interp::Linear, false, -1.0), [0.0, 0.0, 0.0]);
    assert_eq!(sample(&times, &vals, Interp::Linear, false, 9.0), [20.0, 0.0, 0.0]);
    // CUBICSPLINE [in, value, out] per key; tangents of 10/s reproduce the straight line.
    let cs: Vec<[f32; 3]> = (0..3)
        .flat_map(|k| [[10.0, 0.0, 0.0], [10.0 * k as f32, 0.0, 0.0], [10.0, 0.0, 0.0]])
        .collect();
    assert_eq!(sample(&times, &cs, Interp::CubicSpline, false, 0.25), [2.5, 0.0, 0.0]);
    assert_eq!(sample(&times, &cs, Interp::CubicSpline, false, 5.0), [20.0, 0.0, 0.0]);
    // Zero tangents: the Hermite ease, 3u² − 2u³ of the way.
    let cs0: Vec<[f32; 3]> =
        (0..3).flat_map(|k| [[0.0; 3], [10.0 * k as f32, 0.0, 0.0], [0.0; 3]]).collect();
    assert_eq!(sample(&times, &cs0, Interp::CubicSpline, false, 0.25), [1.5625, 0.0, 0.0]);
    assert!(pipeline::check_channel(3, 3, Interp::CubicSpline).is_err());
    assert!(pipeline::check_channel(0, 0, Interp::Linear).is_err());
}

#[test]
fn slerp_flat_follows_the_three_js_rule() {
    let a = Quat::from_rotation_z(0.2).to_array().map(f64::from);
    let b = Quat::from_rotation_z(1.4).to_array().map(f64::from);
    // Equal keys are copied exactly; t at or beyond the ends returns the key.
    assert_eq!(slerp_flat(a, a, 0.3), a);
    assert_eq!(slerp_flat(a, b, 0.0), a);
    assert_eq!(slerp_flat(a, b, 1.0), b);
    // Shortest path: the negated key gives the same rotation.
    let nb = b.map(|v| -v);
    let (r, rn) = (slerp_flat(a, b, 0.4), slerp_flat(a, nb, 0.4));
    assert!(r.iter().zip(rn).all(|(x, y)| (x - y).abs() < 1e-15));
    // |dot| < 0.9995: the acos slerp, here a rotation of 0.2 + 0.4 · 1.2 about z.
    let want = Quat::from_rotation_z(0.68).to_array();
    assert!(r.iter().zip(want).all(|(x, y)| (x - f64::from(y)).abs() < 2e-7), "{r:?}");
    // Close keys: lerp then normalise (unit length even for unnormalised keys).
    let c = [0.0, 0.0, 0.01, 1.0];
    let d = [0.0, 0.0, 0.011, 1.0001];
    let r = slerp_flat(c, d, 0.5);
    assert!((r.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-15);
    // A far unnormalised pair is not renormalised.
    let e = [0.0, 0.0, 0.0, 0.5];
    let f = [0.0, 0.0, 0.8, 0.6];
    let r = slerp_flat(e, f, 0.5);
    assert!((r.iter().map(|x| x * x).sum::<f64>().sqrt() - 1.0).abs() > 0.1);
}
