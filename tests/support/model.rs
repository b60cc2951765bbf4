//! An independent model of what the crate documents, for tests to compare against.
//!
//! Written from the documentation only — README.md "The arithmetic contract" and
//! "Errors", the `# Errors` sections of `Influences::new`, `Vec3Planes::new` and `skin`,
//! and the docs of `SkinInput` — never from `src/kernel.rs` or the crate's validation
//! code, so that a change to either shows up as a disagreement with this file instead
//! of being copied into the expectation. It is deliberately plain: one vertex at a
//! time, one numbered contract step after another, no lanes and no blocks.
//!
//! Shared test-support code: `tests/backends.rs` includes it with `#[path]`, and so does
//! the fuzz crate (`fuzz/src/lib.rs`). Each includer uses a different part of it, hence
//! the `dead_code` allowance. It must compile wherever the test suites run (x86_64,
//! aarch64 under qemu, wasm32 under Node, miri), so it uses `std` and `skinning` only.
#![allow(dead_code)]

use skinning::{DualQuat, Error, JointMatrix, Stream, Unorm8, Unorm16, WeightSumPolicy};

/// A joint index type as the docs define it: an unsigned integer naming a palette entry.
pub trait ModelJoint: Copy {
    /// The palette entry this index names.
    fn joint(self) -> usize;
}

impl ModelJoint for u8 {
    fn joint(self) -> usize {
        usize::from(self)
    }
}

impl ModelJoint for u16 {
    fn joint(self) -> usize {
        usize::from(self)
    }
}

/// A weight type with the contract's dequantisation (step 1): `f32` as given, `Unorm8`
/// as `q as f32 / 255.0`, `Unorm16` as `q as f32 / 65535.0`.
pub trait ModelWeight: Copy {
    /// The weight's value in the contract's arithmetic.
    fn dequantised(self) -> f32;
}

impl ModelWeight for f32 {
    fn dequantised(self) -> f32 {
        self
    }
}

impl ModelWeight for Unorm8 {
    fn dequantised(self) -> f32 {
        self.0 as f32 / 255.0
    }
}

impl ModelWeight for Unorm16 {
    fn dequantised(self) -> f32 {
        self.0 as f32 / 65535.0
    }
}

/// The input vertex streams of one call: planes of `n` values each.
#[derive(Clone, Copy, Debug)]
pub struct Vertices<'a> {
    /// Positions x, y, z.
    pub positions: [&'a [f32]; 3],
    /// Normals x, y, z, when normals are skinned.
    pub normals: Option<[&'a [f32]; 3]>,
    /// Tangents x, y, z, w, when tangents are skinned.
    pub tangents: Option<[&'a [f32]; 4]>,
}

/// What the contract says the output planes hold.
#[derive(Clone, Debug, PartialEq)]
pub struct Skinned {
    /// Positions x, y, z.
    pub positions: [Vec<f32>; 3],
    /// Normals x, y, z, if skinned.
    pub normals: Option<[Vec<f32>; 3]>,
    /// Tangents x, y, z, w, if skinned.
    pub tangents: Option<[Vec<f32>; 4]>,
}

impl Skinned {
    /// The ten planes in the order positions xyz, normals xyz, tangents xyzw; `None`
    /// for a stream that is not skinned.
    pub fn into_planes(self) -> [Option<Vec<f32>>; 10] {
        let [px, py, pz] = self.positions.map(Some);
        let [nx, ny, nz] = self.normals.map_or([None, None, None], |p| p.map(Some));
        let [tx, ty, tz, tw] = self.tangents.map_or([None, None, None, None], |p| p.map(Some));
        [px, py, pz, nx, ny, nz, tx, ty, tz, tw]
    }
}

/// Step 4 (and 5 if `renormalize`) for one direction, given the blended 3×4 matrix.
fn direction(m: &[[f32; 4]; 3], d: [f32; 3], renormalize: bool) -> [f32; 3] {
    // 4. n'_r = (m_r0·nx + m_r1·ny) + m_r2·nz
    let mut n = [0.0f32; 3];
    for (r, out) in n.iter_mut().enumerate() {
        *out = (m[r][0] * d[0] + m[r][1] * d[1]) + m[r][2] * d[2];
    }
    // 5. s = (n'_0² + n'_1²) + n'_2²; if s > 0, each component divided by sqrt(s);
    //    otherwise unchanged (zero stays zero, NaN stays NaN).
    if renormalize {
        let s = (n[0] * n[0] + n[1] * n[1]) + n[2] * n[2];
        if s > 0.0 {
            let len = s.sqrt();
            n = [n[0] / len, n[1] / len, n[2] / len];
        }
    }
    n
}

/// The arithmetic contract, one vertex at a time: what every backend must write.
///
/// `joints[k]` and `weights[k]` are slot `k` (1 ≤ K ≤ 8, planes of `n` entries, every
/// joint inside `palette`: call it only on influences the crate accepted). Every
/// operation below is one binary32 operation with round-to-nearest-even; Rust never
/// fuses `a * b + c` into an FMA, and `f32::sqrt` and `/` are the IEEE operations.
pub fn skin<J: ModelJoint, W: ModelWeight>(
    palette: &[JointMatrix],
    joints: &[&[J]],
    weights: &[&[W]],
    input: &Vertices<'_>,
    renormalize: bool,
) -> Skinned {
    let n = input.positions[0].len();
    let planes = |k: usize| (0..k).map(|_| Vec::with_capacity(n)).collect::<Vec<Vec<f32>>>();
    let mut pos = planes(3);
    let mut nrm = planes(if input.normals.is_some() { 3 } else { 0 });
    let mut tan = planes(if input.tangents.is_some() { 4 } else { 0 });
    for v in 0..n {
        // 2. Blend, element by element of [K | t] (row r, column c), in slot order:
        //    m = w_0·K[j_0], then m = m + w_k·K[j_k] for k = 1 … K−1, zero weights
        //    included. 1. The weight of each slot is dequantised first.
        let mut m = [[0.0f32; 4]; 3];
        for (r, row) in m.iter_mut().enumerate() {
            for (c, e) in row.iter_mut().enumerate() {
                let term = |k: usize| {
                    let w = weights[k][v].dequantised();
                    w * palette[joints[k][v].joint()].rows[r][c]
                };
                let mut acc = term(0);
                for k in 1..joints.len() {
                    // m = m + w_k·K[j_k]: the product rounded, then the sum.
                    acc += term(k);
                }
                *e = acc;
            }
        }
        // 3. p'_r = ((m_r0·x + m_r1·y) + m_r2·z) + m_r3
        let [x, y, z] = input.positions.map(|p| p[v]);
        for (r, out) in pos.iter_mut().enumerate() {
            out.push(((m[r][0] * x + m[r][1] * y) + m[r][2] * z) + m[r][3]);
        }
        if let Some(p) = input.normals {
            let d = direction(&m, [p[0][v], p[1][v], p[2][v]], renormalize);
            for (out, val) in nrm.iter_mut().zip(d) {
                out.push(val);
            }
        }
        if let Some(p) = input.tangents {
            let d = direction(&m, [p[0][v], p[1][v], p[2][v]], renormalize);
            for (out, val) in tan.iter_mut().zip(d) {
                out.push(val);
            }
            // 6. Tangent w is copied bit for bit.
            tan[3].push(p[3][v]);
        }
    }
    Skinned {
        positions: pos.try_into().expect("three planes"),
        normals: input.normals.map(|_| nrm.try_into().expect("three planes")),
        tangents: input.tangents.map(|_| tan.try_into().expect("four planes")),
    }
}

/// The DQS contract (`skinning::contract`, "Dual quaternion skinning"), one vertex at a
/// time: steps 1–3 make each vertex's rigid matrix, then the LBS steps 3–6 apply it.
pub fn skin_dq<J: ModelJoint, W: ModelWeight>(
    palette: &[DualQuat],
    joints: &[&[J]],
    weights: &[&[W]],
    input: &Vertices<'_>,
    renormalize: bool,
) -> Skinned {
    let n = input.positions[0].len();
    let matrices: Vec<JointMatrix> = (0..n)
        .map(|v| {
            let q = |k: usize| {
                let e = &palette[joints[k][v].joint()];
                [
                    e.real[0], e.real[1], e.real[2], e.real[3], e.dual[0], e.dual[1], e.dual[2],
                    e.dual[3],
                ]
            };
            // 1.–2. b = w_0·Q[j_0]; then, slot by slot, the weight negated when the real
            // parts' dot product with slot 0's is below zero.
            let q0 = q(0);
            let w0 = weights[0][v].dequantised();
            let mut b = q0.map(|c| w0 * c);
            // `k` indexes the joint and the weight planes.
            #[allow(clippy::needless_range_loop)]
            for k in 1..joints.len() {
                let qk = q(k);
                let d = ((q0[0] * qk[0] + q0[1] * qk[1]) + q0[2] * qk[2]) + q0[3] * qk[3];
                let w = weights[k][v].dequantised();
                let w = if d < 0.0 { -w } else { w };
                for (b, q) in b.iter_mut().zip(qk) {
                    *b += w * q;
                }
            }
            // 3. The rigid matrix, term by term as the contract writes it.
            let [x, y, z, w, dx, dy, dz, dw] = b;
            let (xx, yy, zz, ww) = (x * x, y * y, z * z, w * w);
            let f = 2.0 / (((xx + yy) + zz) + ww);
            let (xy, xz, yz, wx, wy, wz) = (x * y, x * z, y * z, w * x, w * y, w * z);
            JointMatrix::from_rows([
                [
                    1.0 - f * (yy + zz),
                    f * (xy - wz),
                    f * (xz + wy),
                    f * ((w * dx - dw * x) + (y * dz - z * dy)),
                ],
                [
                    f * (xy + wz),
                    1.0 - f * (xx + zz),
                    f * (yz - wx),
                    f * ((w * dy - dw * y) + (z * dx - x * dz)),
                ],
                [
                    f * (xz - wy),
                    f * (yz + wx),
                    1.0 - f * (xx + yy),
                    f * ((w * dz - dw * z) + (x * dy - y * dx)),
                ],
            ])
        })
        .collect();
    // 4. Each vertex's own matrix, as one slot of weight 1 in the LBS model: `1·m` is
    // `m` for every float, and the LBS steps 3–6 follow.
    let own: Vec<u32> = (0..n as u32).collect();
    let one = vec![1.0f32; n];
    skin_with_joints(&matrices, &own, &one, input, renormalize)
}

/// [`skin`] with one slot whose joint indices are `u32` (one palette entry per vertex).
fn skin_with_joints(
    palette: &[JointMatrix],
    joints: &[u32],
    weights: &[f32],
    input: &Vertices<'_>,
    renormalize: bool,
) -> Skinned {
    #[derive(Clone, Copy)]
    struct Wide(u32);
    impl ModelJoint for Wide {
        fn joint(self) -> usize {
            self.0 as usize
        }
    }
    let j: Vec<Wide> = joints.iter().map(|&j| Wide(j)).collect();
    skin(palette, &[&j], &[weights], input, renormalize)
}

/// What `Influences::new(joints, weights, joint_count, policy)` must return: `None` for
/// success, else the error its documentation names, "in the order checked":
///
/// 1. `InfluenceCount` unless 1 ≤ slots ≤ 8;
/// 2. `SlotCountMismatch` if there are not as many weight planes as joint planes;
/// 3. `LengthMismatch` for a plane whose length differs from `joints[0]`'s;
/// 4. then vertex by vertex: `JointOutOfRange` (joint ≥ `joint_count`),
///    `WeightNotFinite`, `WeightNegative`, and with `NearOne` the vertex's
///    `ZeroWeights` (every weight zero) and `WeightSum` (`|Σw − 1| ≤ tolerance` fails;
///    a NaN tolerance therefore fails).
///
/// Where the docs leave an order open this model reads them as: planes slot by slot,
/// the joint plane before the weight plane of the same slot; within a vertex, slot by
/// slot, each slot's joint before its weight; the sum accumulated in f32 in slot order
/// (the value `WeightSum` reports is "the sum found (dequantised, in f32)").
pub fn influences_error<J: ModelJoint, W: ModelWeight>(
    joints: &[&[J]],
    weights: &[&[W]],
    joint_count: usize,
    policy: WeightSumPolicy,
) -> Option<Error> {
    let slots = joints.len();
    if !(1..=8).contains(&slots) {
        return Some(Error::InfluenceCount { found: slots });
    }
    if weights.len() != slots {
        return Some(Error::SlotCountMismatch { joints: slots, weights: weights.len() });
    }
    let n = joints[0].len();
    let lengths = (0..slots).flat_map(|slot| {
        [
            (Stream::Joints { slot }, joints[slot].len()),
            (Stream::Weights { slot }, weights[slot].len()),
        ]
    });
    if let Some((stream, found)) = lengths.into_iter().find(|&(_, len)| len != n) {
        return Some(Error::LengthMismatch { stream, expected: n, found });
    }
    (0..n).find_map(|vertex| {
        let mut w = [0.0f32; 8];
        for slot in 0..slots {
            let joint = joints[slot][vertex].joint();
            if joint >= joint_count {
                return Some(Error::JointOutOfRange {
                    vertex,
                    slot,
                    joint: joint as u32,
                    joint_count,
                });
            }
            let value = weights[slot][vertex].dequantised();
            if value.is_nan() || value.is_infinite() {
                return Some(Error::WeightNotFinite { vertex, slot, value });
            }
            if value < 0.0 {
                return Some(Error::WeightNegative { vertex, slot, value });
            }
            w[slot] = value;
        }
        let w = &w[..slots];
        let WeightSumPolicy::NearOne { tolerance } = policy else { return None };
        if w.iter().all(|&x| x == 0.0) {
            return Some(Error::ZeroWeights { vertex });
        }
        let sum = w.iter().fold(0.0f32, |s, &x| s + x);
        if (sum - 1.0).abs() <= tolerance { None } else { Some(Error::WeightSum { vertex, sum }) }
    })
}

/// `Influences::max_joint` as documented: the largest joint index any vertex uses,
/// `None` when there are no vertices.
pub fn max_joint<J: ModelJoint>(joints: &[&[J]]) -> Option<u32> {
    joints.iter().flat_map(|p| p.iter()).map(|j| j.joint() as u32).max()
}

/// What `Vec3Planes::new` / `Vec4Planes::new` (and the `Mut` views) must return for
/// planes of these lengths (x first): `PlaneMismatch` naming a plane whose length
/// differs from x's (the first such, in y, z, w order), else `None`.
pub fn plane_error(lens: &[usize]) -> Option<Error> {
    let axes = ['x', 'y', 'z', 'w'];
    (1..lens.len()).find(|&i| lens[i] != lens[0]).map(|i| Error::PlaneMismatch {
        axis: axes[i],
        expected: lens[0],
        found: lens[i],
    })
}

/// The lengths a `skin` call sees, each stream's planes already of one length.
#[derive(Clone, Copy, Debug)]
pub struct CallShape {
    /// `influences.len()`.
    pub vertices: usize,
    /// `influences.max_joint()`.
    pub max_joint: Option<u32>,
    /// The palette's length.
    pub palette_len: usize,
    /// Input positions' length.
    pub positions: usize,
    /// Input normals' length, if given.
    pub normals: Option<usize>,
    /// Input tangents' length, if given.
    pub tangents: Option<usize>,
    /// Output positions' length.
    pub out_positions: usize,
    /// Output normals' length, if requested.
    pub out_normals: Option<usize>,
    /// Output tangents' length, if requested.
    pub out_tangents: Option<usize>,
}

/// Every error a `skin` call of this shape may report; empty when it must succeed.
///
/// From `skin`'s docs: every input and output stream has `influences.len()` vertices
/// (`LengthMismatch` naming the stream), each requested output stream has its input
/// (`MissingInput`), and the palette covers `max_joint` (`PaletteTooShort`). From
/// `SkinInput`'s docs: normals and tangents are read only when their output is given,
/// so an input stream without its output is not checked. The docs fix no order among
/// these, so the call may report any one of them (and `Backend::skin` the same one on
/// every backend, which the caller checks).
pub fn skin_errors(s: &CallShape) -> Vec<Error> {
    let n = s.vertices;
    let mut errors = Vec::new();
    let mut length = |stream, found: usize| {
        if found != n {
            errors.push(Error::LengthMismatch { stream, expected: n, found });
        }
    };
    length(Stream::Positions, s.positions);
    length(Stream::OutPositions, s.out_positions);
    let mut missing = Vec::new();
    let pairs = [
        (Stream::Normals, Stream::OutNormals, s.normals, s.out_normals),
        (Stream::Tangents, Stream::OutTangents, s.tangents, s.out_tangents),
    ];
    for (input, output, given, requested) in pairs {
        match (given, requested) {
            (_, None) => {}
            (None, Some(_)) => missing.push(Error::MissingInput { stream: input }),
            (Some(inp), Some(out)) => {
                length(input, inp);
                length(output, out);
            }
        }
    }
    errors.extend(missing);
    if let Some(m) = s.max_joint
        && m as usize >= s.palette_len
    {
        errors.push(Error::PaletteTooShort { max_joint: m, palette_len: s.palette_len });
    }
    errors
}
