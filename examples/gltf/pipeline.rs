//! The glTF pipeline shared by `examples/gltf.rs`, `tests/gltf_models.rs` and
//! `tests/gltf_generated.rs`: load a `.glb` / `.gltf` (GLB binary chunk, base64 data
//! URIs or files next to the model), sample an animation, build each skin's palette with
//! `skinning::gltf::GltfSkeleton` and skin every skinned primitive with the default
//! backend (`skinning::skin`).
//!
//! Joints, weights and inverse bind matrices are read from the accessors' raw bytes with
//! `skinning::gltf::cast_elements` (in place when tightly packed and aligned) or
//! `copy_strided` (interleaved views), keeping their glTF component types (`u8`/`u16`
//! joints, `f32`/`u8n`/`u16n` weights) all the way into the kernel. Not supported, and
//! reported as errors: sparse accessors and accessors without a buffer view, quantised
//! positions, more than 8 influences.
#![allow(dead_code)]

use std::borrow::Cow;
use std::path::Path;

use glam::{Affine3A, Mat4, Quat, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::animation::Property;
use gltf::animation::util::ReadOutputs;
use gltf::mesh::Semantic;
use skinning::gltf::{GltfSkeleton, cast_elements, copy_strided, inverse_binds_from_column_major};
use skinning::skeleton::Trs;
use skinning::{
    Aabb, AnyInfluenceBuffer, AosInput, AosOutput, CompactBuffer, DualQuat, Influences,
    InfluencesVisitor, JointIndex, JointMatrix, JointSet, SkinInfluences, SkinOptions, Unorm8,
    Unorm16, VertexOrder, Weight, WeightSet, WeightSumPolicy, dual_quats_from_matrices,
};

/// How a channel interpolates (glTF `sampler.interpolation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interp {
    /// Piecewise linear (rotations: three.js `slerpFlat`).
    Linear,
    /// Piecewise constant.
    Step,
    /// Cubic Hermite with in/out tangents: `values` holds `[in, value, out]` per key.
    CubicSpline,
}

/// three.js r187 `Quaternion.slerpFlat` in f64, quaternions as `[x, y, z, w]`: equal
/// keys copied exactly, shortest path, acos-based slerp without renormalising when
/// `|dot| < 0.9995`, else lerp then normalise (see ../shared/models/README.md).
pub fn slerp_flat(a: [f64; 4], b: [f64; 4], t: f64) -> [f64; 4] {
    if t <= 0.0 {
        return a;
    }
    if t >= 1.0 {
        return b;
    }
    if a == b {
        return a;
    }
    let mut b = b;
    let mut dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    if dot < 0.0 {
        b = b.map(|v| -v);
        dot = -dot;
    }
    let (s, t) = if dot < 0.9995 {
        let theta = dot.acos();
        let sin = theta.sin();
        (((1.0 - t) * theta).sin() / sin, (t * theta).sin() / sin)
    } else {
        (1.0 - t, t)
    };
    let r = [0, 1, 2, 3].map(|i| a[i] * s + b[i] * t);
    if dot < 0.9995 {
        return r;
    }
    let f = 1.0 / (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]).sqrt();
    r.map(|v| v * f)
}

/// Samples one channel at time `t` (seconds) in f64 and rounds once to f32, as three.js
/// does; times outside the key range clamp to the first or last key.
///
/// `values` holds one element per key (three, `[in, value, out]`, for CUBICSPLINE);
/// [`check_channel`] must have accepted the lengths. `rotation` selects `slerp_flat` for
/// LINEAR and renormalisation for CUBICSPLINE.
pub fn sample<const N: usize>(
    times: &[f32],
    values: &[[f32; N]],
    interp: Interp,
    rotation: bool,
    t: f64,
) -> [f32; N] {
    let cubic = interp == Interp::CubicSpline;
    let key = |k: usize| if cubic { values[3 * k + 1] } else { values[k] };
    let n = times.len();
    if n == 0 {
        return [0.0; N];
    }
    if n == 1 || t <= f64::from(times[0]) {
        return key(0);
    }
    if t >= f64::from(times[n - 1]) {
        return key(n - 1);
    }
    // times[i0] <= t < times[i1] (clamped so that unsorted times cannot index out).
    let i1 = times.partition_point(|&k| f64::from(k) <= t).clamp(1, n - 1);
    let i0 = i1 - 1;
    let (t0, t1) = (f64::from(times[i0]), f64::from(times[i1]));
    let alpha = if t1 > t0 { ((t - t0) / (t1 - t0)).clamp(0.0, 1.0) } else { 0.0 };
    let f64s = |v: [f32; N]| v.map(f64::from);
    let out: [f64; N] = match interp {
        Interp::Step => return key(i0),
        Interp::Linear if rotation && N == 4 => {
            let (a, b) = (f64s(key(i0)), f64s(key(i1)));
            let r = slerp_flat([a[0], a[1], a[2], a[3]], [b[0], b[1], b[2], b[3]], alpha);
            core::array::from_fn(|i| r[i])
        }
        Interp::Linear => {
            let (a, b) = (f64s(key(i0)), f64s(key(i1)));
            core::array::from_fn(|i| a[i] * (1.0 - alpha) + b[i] * alpha)
        }
        Interp::CubicSpline => {
            // glTF 2.0 appendix C (three.js GLTFCubicSplineInterpolant): Hermite basis,
            // tangents scaled by the key interval.
            let td = t1 - t0;
            let (p, pp) = (alpha, alpha * alpha);
            let ppp = pp * p;
            let s2 = -2.0 * ppp + 3.0 * pp;
            let s3 = ppp - pp;
            let s0 = 1.0 - s2;
            let s1 = s3 - pp + p;
            let p0 = f64s(values[3 * i0 + 1]);
            let m0 = f64s(values[3 * i0 + 2]);
            let p1 = f64s(values[3 * i1 + 1]);
            let m1 = f64s(values[3 * i1]);
            let mut r: [f64; N] = core::array::from_fn(|i| {
                s0 * p0[i] + s1 * m0[i] * td + s2 * p1[i] + s3 * m1[i] * td
            });
            if rotation {
                let len = r.iter().map(|v| v * v).sum::<f64>().sqrt();
                if len > 0.0 {
                    r.iter_mut().for_each(|v| *v /= len);
                }
            }
            r
        }
    };
    out.map(|v| v as f32)
}

/// Checks that a channel has keys and one output (three for CUBICSPLINE) per key.
pub fn check_channel(keys: usize, values: usize, interp: Interp) -> Result<(), String> {
    let per_key = if interp == Interp::CubicSpline { 3 } else { 1 };
    if keys == 0 {
        return Err("animation sampler without keys".into());
    }
    if keys.checked_mul(per_key) != Some(values) {
        return Err(format!(
            "animation sampler: {keys} keys need {} {interp:?} outputs, found {values}",
            keys.saturating_mul(per_key)
        ));
    }
    Ok(())
}

/// A loaded glTF file with its skins' skeletons.
pub struct Model {
    /// The parsed document.
    pub doc: gltf::Document,
    /// Buffer contents, by buffer index (each at least the declared `byteLength`).
    pub buffers: Vec<Vec<u8>>,
    /// One skeleton per skin, by skin index.
    pub skeletons: Vec<GltfSkeleton>,
}

/// One skinned primitive's result.
pub struct Skinned {
    /// The glTF node carrying the mesh and the skin.
    pub node: usize,
    /// The mesh index.
    pub mesh: usize,
    /// The primitive index within the mesh.
    pub primitive: usize,
    /// The skin index.
    pub skin: usize,
    /// Number of skin joints (palette length).
    pub joints: usize,
    /// Influence slots per vertex (4 or 8).
    pub influences: usize,
    /// The joint index type as the kernel saw it (`u8`, `u16`).
    pub joint_type: &'static str,
    /// The weight type as the kernel saw it (`f32`, `u8n`, `u16n`).
    pub weight_type: &'static str,
    /// World-space positions.
    pub positions: Vec<[f32; 3]>,
    /// World-space normals (not renormalised), if the primitive has `NORMAL`.
    pub normals: Option<Vec<[f32; 3]>>,
    /// World-space tangents (w copied), if the primitive has `TANGENT`.
    pub tangents: Option<Vec<[f32; 4]>>,
    /// Triangle indices (mode TRIANGLES only; for `--obj`).
    pub triangles: Option<Vec<u32>>,
    /// Vertices with each count of non-zero weights (`[c]`, c = 1..=8), from compaction.
    pub histogram: [usize; 9],
    /// The box of the skinned positions, from the same call (`SkinOutput::with_bounds`).
    pub bounds: Aabb,
}

/// One frame: every skin's palette and every skinned primitive.
pub struct Frame {
    /// `palettes[s][i]`: skin `s`, joint `i`: `world(joint_i) · IBM_i`.
    pub palettes: Vec<Vec<JointMatrix>>,
    /// Skinned primitives in output order (see [`Model::skin_all`]).
    pub skinned: Vec<Skinned>,
}

/// Decodes standard or URL-safe base64 (padding optional).
fn decode_base64(s: &str) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for (i, c) in s.bytes().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => break,
            _ => return Err(format!("data URI: byte {i} ({c:#04x}) is not base64")),
        };
        acc = (acc << 6 | u32::from(v)) & 0xff_ffff;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    Ok(out)
}

/// A JOINTS_n accessor's elements, in their component type.
enum Joints<'a> {
    U8(Cow<'a, [[u8; 4]]>),
    U16(Cow<'a, [[u16; 4]]>),
}

/// A WEIGHTS_n accessor's elements, in their component type.
enum Weights<'a> {
    F32(Cow<'a, [[f32; 4]]>),
    U8(Cow<'a, [[Unorm8; 4]]>),
    U16(Cow<'a, [[Unorm16; 4]]>),
}

/// One influence set as the crate takes it: the types the file chose.
fn set<'s>(j: &'s Joints<'_>, w: &'s Weights<'_>) -> (JointSet<'s>, WeightSet<'s>) {
    let j = match j {
        Joints::U8(c) => JointSet::U8(c),
        Joints::U16(c) => JointSet::U16(c),
    };
    let w = match w {
        Weights::F32(c) => WeightSet::F32(c),
        Weights::U8(c) => WeightSet::Unorm8(c),
        Weights::U16(c) => WeightSet::Unorm16(c),
    };
    (j, w)
}

impl Model {
    /// Loads a `.glb` or `.gltf` file; external buffers are looked up next to it.
    pub fn load(path: &Path) -> Result<Model, String> {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Model::from_slice(&bytes, path.parent()).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Parses glTF JSON or GLB bytes; `base` is where relative buffer URIs resolve
    /// (`None`: only the GLB chunk and data URIs are allowed).
    pub fn from_slice(bytes: &[u8], base: Option<&Path>) -> Result<Model, String> {
        let g = gltf::Gltf::from_slice(bytes).map_err(|e| e.to_string())?;
        let mut buffers = Vec::new();
        for b in g.buffers() {
            let data = match b.source() {
                gltf::buffer::Source::Bin => g.blob.clone().ok_or("GLB without a BIN chunk")?,
                gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                    let (head, data) = uri.split_once(',').ok_or("data URI without a comma")?;
                    if !head.ends_with(";base64") {
                        return Err(format!("buffer {}: only base64 data URIs", b.index()));
                    }
                    decode_base64(data)?
                }
                gltf::buffer::Source::Uri(uri) => {
                    let base = base.ok_or(format!("buffer {}: external URI {uri}", b.index()))?;
                    let p = base.join(uri);
                    std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))?
                }
            };
            if data.len() < b.length() {
                return Err(format!(
                    "buffer {}: {} bytes, byteLength says {}",
                    b.index(),
                    data.len(),
                    b.length()
                ));
            }
            buffers.push(data);
        }
        let mut model = Model { doc: g.document, buffers, skeletons: Vec::new() };
        model.skeletons = model.build_skeletons()?;
        Ok(model)
    }

    /// An accessor's elements as `T` (`size_of::<T>()` must be the accessor's element
    /// size and `component` its component type): borrowed from the buffer when tightly
    /// packed and aligned, copied (`copy_strided`) otherwise.
    fn elements<T: bytemuck::Pod>(
        &self,
        a: &gltf::Accessor,
        component: DataType,
    ) -> Result<Cow<'_, [T]>, String> {
        let what = || format!("accessor {}", a.index());
        let size = std::mem::size_of::<T>();
        if a.data_type() != component || a.size() != size {
            return Err(format!(
                "{}: {:?} {:?}, expected {size}-byte elements of {component:?}",
                what(),
                a.data_type(),
                a.dimensions()
            ));
        }
        if a.sparse().is_some() {
            return Err(format!("{}: sparse accessors are not supported", what()));
        }
        let Some(view) = a.view() else {
            return Err(format!("{}: no buffer view (all zeros) is not supported", what()));
        };
        let buffer = &self.buffers[view.buffer().index()];
        let bytes = buffer
            .get(view.offset()..view.offset().saturating_add(view.length()))
            .and_then(|v| v.get(a.offset()..))
            .ok_or(format!("{}: buffer view {} out of its buffer", what(), view.index()))?;
        let stride = view.stride().unwrap_or(size);
        // A stride is at least an element, so this bounds the allocation below by the file.
        if a.count() > bytes.len() / size {
            return Err(format!(
                "{}: {} elements overrun buffer view {}",
                what(),
                a.count(),
                view.index()
            ));
        }
        let packed = a.count().checked_mul(size).filter(|_| stride == size);
        if let Some(s) = packed.and_then(|n| bytes.get(..n)).and_then(cast_elements) {
            return Ok(Cow::Borrowed(s));
        }
        let mut out = vec![T::zeroed(); a.count()];
        copy_strided(bytes, stride, &mut out).map_err(|e| format!("{}: {e}", what()))?;
        Ok(Cow::Owned(out))
    }

    fn joints(&self, a: &gltf::Accessor) -> Result<Joints<'_>, String> {
        if a.dimensions() != Dimensions::Vec4 {
            return Err(format!("JOINTS accessor {} is not VEC4", a.index()));
        }
        match a.data_type() {
            DataType::U8 => Ok(Joints::U8(self.elements(a, DataType::U8)?)),
            DataType::U16 => Ok(Joints::U16(self.elements(a, DataType::U16)?)),
            t => Err(format!("JOINTS accessor {}: component type {t:?}", a.index())),
        }
    }

    fn weights(&self, a: &gltf::Accessor) -> Result<Weights<'_>, String> {
        if a.dimensions() != Dimensions::Vec4 {
            return Err(format!("WEIGHTS accessor {} is not VEC4", a.index()));
        }
        match (a.data_type(), a.normalized()) {
            (DataType::F32, _) => Ok(Weights::F32(self.elements(a, DataType::F32)?)),
            (DataType::U8, true) => Ok(Weights::U8(self.elements(a, DataType::U8)?)),
            (DataType::U16, true) => Ok(Weights::U16(self.elements(a, DataType::U16)?)),
            (t, n) => Err(format!("WEIGHTS accessor {}: {t:?}, normalized {n}", a.index())),
        }
    }

    fn vectors<T: bytemuck::Pod>(&self, a: &gltf::Accessor) -> Result<Cow<'_, [T]>, String> {
        self.elements(a, DataType::F32)
    }

    /// Every skin's skeleton, with the skin's inverse bind matrices (identity if absent).
    fn build_skeletons(&self) -> Result<Vec<GltfSkeleton>, String> {
        let parents = self.node_parents();
        let mut out = Vec::new();
        for s in self.doc.skins() {
            let joints: Vec<usize> = s.joints().map(|j| j.index()).collect();
            let ibm: Vec<[f32; 16]> = match s.inverse_bind_matrices() {
                Some(a) if a.dimensions() == Dimensions::Mat4 => {
                    self.elements(&a, DataType::F32)?.into_owned()
                }
                Some(a) => {
                    return Err(format!("skin {}: accessor {} is not MAT4", s.index(), a.index()));
                }
                None => vec![Mat4::IDENTITY.to_cols_array(); joints.len()],
            };
            let ibm = inverse_binds_from_column_major(&ibm);
            let skeleton = GltfSkeleton::new(&parents, &joints, &ibm)
                .map_err(|e| format!("skin {}: {e}", s.index()))?;
            out.push(skeleton);
        }
        Ok(out)
    }

    /// Every node's parent (`None` for roots).
    pub fn node_parents(&self) -> Vec<Option<usize>> {
        let mut parents = vec![None; self.doc.nodes().len()];
        for n in self.doc.nodes() {
            for c in n.children() {
                parents[c.index()] = Some(n.index());
            }
        }
        parents
    }

    /// The duration of animation `anim`: its largest key time.
    pub fn duration(&self, anim: usize) -> Result<f64, String> {
        let a = self.doc.animations().nth(anim).ok_or(format!("no animation {anim}"))?;
        let mut d = 0.0f64;
        for c in a.channels() {
            let times = self.vectors::<f32>(&c.sampler().input())?;
            d = times.iter().fold(d, |d, &t| d.max(f64::from(t)));
        }
        Ok(d)
    }

    /// Every node's local transform as authored, with animation `anim` sampled at time
    /// `t` (seconds) applied on top (an animated node given by a matrix is decomposed
    /// into TRS first, as three.js does).
    pub fn node_locals(&self, anim: Option<(usize, f64)>) -> Result<Vec<Affine3A>, String> {
        let mut trs: Vec<Option<Trs>> = Vec::new();
        let mut matrices: Vec<Affine3A> = Vec::new();
        for n in self.doc.nodes() {
            let (t, m) = match n.transform() {
                gltf::scene::Transform::Matrix { matrix } => {
                    (None, Affine3A::from_mat4(Mat4::from_cols_array_2d(&matrix)))
                }
                gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
                    let t = Trs {
                        translation: Vec3::from(translation),
                        rotation: Quat::from_array(rotation),
                        scale: Vec3::from(scale),
                    };
                    (Some(t), Affine3A::IDENTITY)
                }
            };
            trs.push(t);
            matrices.push(m);
        }
        if let Some((index, t)) = anim {
            let a = self.doc.animations().nth(index).ok_or(format!("no animation {index}"))?;
            for c in a.channels() {
                let what = |e: String| format!("animation {index} channel {}: {e}", c.index());
                let interp = match c.sampler().interpolation() {
                    gltf::animation::Interpolation::Linear => Interp::Linear,
                    gltf::animation::Interpolation::Step => Interp::Step,
                    gltf::animation::Interpolation::CubicSpline => Interp::CubicSpline,
                };
                let times = self.vectors::<f32>(&c.sampler().input()).map_err(what)?;
                let output = c.sampler().output();
                let node = c.target().node().index();
                let entry = || {
                    let (scale, rotation, translation) =
                        Mat4::from(matrices[node]).to_scale_rotation_translation();
                    Trs { translation, rotation, scale }
                };
                match c.target().property() {
                    Property::Translation => {
                        let v = self.vectors::<[f32; 3]>(&output).map_err(what)?;
                        check_channel(times.len(), v.len(), interp).map_err(what)?;
                        let e = trs[node].get_or_insert_with(entry);
                        e.translation = Vec3::from(sample(&times, &v, interp, false, t));
                    }
                    Property::Scale => {
                        let v = self.vectors::<[f32; 3]>(&output).map_err(what)?;
                        check_channel(times.len(), v.len(), interp).map_err(what)?;
                        let e = trs[node].get_or_insert_with(entry);
                        e.scale = Vec3::from(sample(&times, &v, interp, false, t));
                    }
                    Property::Rotation => {
                        let v = self.rotations(&c).map_err(what)?;
                        check_channel(times.len(), v.len(), interp).map_err(what)?;
                        let e = trs[node].get_or_insert_with(entry);
                        e.rotation = Quat::from_array(sample(&times, &v, interp, true, t));
                    }
                    Property::MorphTargetWeights => {}
                }
            }
        }
        Ok(trs.iter().zip(matrices).map(|(t, m)| t.map_or(m, |t| t.to_affine())).collect())
    }

    /// A rotation channel's outputs: `f32` as stored, normalised integers through the
    /// `gltf` reader.
    fn rotations(&self, c: &gltf::animation::Channel) -> Result<Cow<'_, [[f32; 4]]>, String> {
        let output = c.sampler().output();
        if output.data_type() == DataType::F32 {
            return self.vectors::<[f32; 4]>(&output);
        }
        // The reader's iterators assume at least one element.
        if output.count() == 0 || output.sparse().is_some() {
            return Err(format!("accessor {}: empty or sparse", output.index()));
        }
        match c.reader(|b| Some(&self.buffers[b.index()][..])).read_outputs() {
            Some(ReadOutputs::Rotations(r)) => Ok(Cow::Owned(r.into_f32().collect())),
            _ => Err(format!("accessor {}: unreadable rotations", output.index())),
        }
    }

    /// Each skin's palette for the given node locals (one per glTF node).
    pub fn palettes(&self, locals: &[Affine3A]) -> Result<Vec<Vec<JointMatrix>>, String> {
        self.skeletons
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let mut scratch = s.scratch();
                let mut palette = vec![JointMatrix::IDENTITY; s.joint_count()];
                s.compute_palette(locals, &mut scratch, &mut palette)
                    .map_err(|e| format!("skin {i}: {e}"))?;
                Ok(palette)
            })
            .collect()
    }

    /// The whole pipeline for one pose: `None` is the rest pose as authored,
    /// `Some((i, t))` animation `i` at `t` seconds.
    pub fn frame(&self, anim: Option<(usize, f64)>) -> Result<Frame, String> {
        self.frame_mode(anim, Mode::Plain)
    }

    /// [`Model::frame`] through the chosen skinning path.
    pub fn frame_mode(&self, anim: Option<(usize, f64)>, mode: Mode) -> Result<Frame, String> {
        self.frame_with(anim, mode, Method::Lbs)
    }

    /// [`Model::frame`] through the chosen path with the chosen method: with
    /// [`Method::Dqs`] each skin's palette is converted to dual quaternions first
    /// (an error naming the joint if one of its matrices is not rigid).
    pub fn frame_with(
        &self,
        anim: Option<(usize, f64)>,
        mode: Mode,
        method: Method,
    ) -> Result<Frame, String> {
        let locals = self.node_locals(anim)?;
        let palettes = self.palettes(&locals)?;
        let skinned = self.skin_all_with(&palettes, mode, method)?;
        Ok(Frame { palettes, skinned })
    }

    /// Skins every skinned primitive, in output order: each node that has both a mesh
    /// and a skin, in ascending node index; that mesh's primitives that have `JOINTS_0`,
    /// in their order.
    pub fn skin_all(&self, palettes: &[Vec<JointMatrix>]) -> Result<Vec<Skinned>, String> {
        self.skin_all_mode(palettes, Mode::Plain)
    }

    /// [`Model::skin_all`] through the chosen path ([`Mode`]); outputs are in the
    /// accessor's vertex order whatever the mode.
    pub fn skin_all_mode(
        &self,
        palettes: &[Vec<JointMatrix>],
        mode: Mode,
    ) -> Result<Vec<Skinned>, String> {
        self.skin_all_with(palettes, mode, Method::Lbs)
    }

    /// [`Model::skin_all_mode`] with the chosen method.
    pub fn skin_all_with(
        &self,
        palettes: &[Vec<JointMatrix>],
        mode: Mode,
        method: Method,
    ) -> Result<Vec<Skinned>, String> {
        let mut out = Vec::new();
        for node in self.doc.nodes() {
            let (Some(mesh), Some(skin)) = (node.mesh(), node.skin()) else { continue };
            for prim in mesh.primitives() {
                if prim.get(&Semantic::Joints(0)).is_none() {
                    continue;
                }
                let what = |e: String| {
                    format!(
                        "node {} mesh {} primitive {}: {e}",
                        node.index(),
                        mesh.index(),
                        prim.index()
                    )
                };
                let palette = &palettes[skin.index()];
                let dq = match method {
                    Method::Lbs => None,
                    Method::Dqs => {
                        let mut dq = vec![DualQuat::IDENTITY; palette.len()];
                        dual_quats_from_matrices(palette, &mut dq)
                            .map_err(|e| format!("skin {}: {e}", skin.index()))?;
                        Some(dq)
                    }
                };
                let mut s =
                    self.skin_primitive(&prim, palette, dq.as_deref(), mode).map_err(what)?;
                (s.node, s.mesh, s.primitive, s.skin) =
                    (node.index(), mesh.index(), prim.index(), skin.index());
                out.push(s);
            }
        }
        Ok(out)
    }

    fn skin_primitive(
        &self,
        prim: &gltf::Primitive,
        palette: &[JointMatrix],
        dq: Option<&[DualQuat]>,
        mode: Mode,
    ) -> Result<Skinned, String> {
        let attr = |s: Semantic| prim.get(&s);
        let pos = self.vectors::<[f32; 3]>(&attr(Semantic::Positions).ok_or("no POSITION")?)?;
        let nrm = attr(Semantic::Normals).map(|a| self.vectors::<[f32; 3]>(&a)).transpose()?;
        let tan = attr(Semantic::Tangents).map(|a| self.vectors::<[f32; 4]>(&a)).transpose()?;
        let sets = if attr(Semantic::Joints(1)).is_some() { 2 } else { 1 };
        if attr(Semantic::Joints(2)).is_some() || attr(Semantic::Weights(2)).is_some() {
            return Err("more than 8 influences (JOINTS_2/WEIGHTS_2)".into());
        }
        let mut joints = Vec::new();
        let mut weights = Vec::new();
        for s in 0..sets as u32 {
            joints.push(self.joints(&attr(Semantic::Joints(s)).ok_or(format!("no JOINTS_{s}"))?)?);
            weights
                .push(self.weights(&attr(Semantic::Weights(s)).ok_or(format!("no WEIGHTS_{s}"))?)?);
        }
        if attr(Semantic::Weights(sets as u32)).is_some() {
            return Err(format!("WEIGHTS_{sets} without JOINTS_{sets}"));
        }
        // Weights normalised as the reference does (each vertex divided by its sum,
        // all-zero → (1, 0, …)).
        let sets: Vec<_> = joints.iter().zip(&weights).map(|(j, w)| set(j, w)).collect();
        let policy = WeightSumPolicy::Unchecked;
        let mut infl = AnyInfluenceBuffer::from_gltf(&sets, palette.len(), policy)
            .map_err(|e| e.to_string())?;
        infl.normalize();
        let job = Job { palette, dq, pos: &pos, nrm: nrm.as_deref(), tan: tan.as_deref(), mode };
        let mut s = infl.view().visit(job)?;
        s.triangles = self.triangles(prim, pos.len());
        Ok(s)
    }

    /// A TRIANGLES primitive's indices (`0..n` when unindexed), if every index is below
    /// `n`; `None` for other modes or bad indices.
    fn triangles(&self, prim: &gltf::Primitive, n: usize) -> Option<Vec<u32>> {
        if prim.mode() != gltf::mesh::Mode::Triangles {
            return None;
        }
        let indices: Vec<u32> = match prim.indices() {
            None => (0..u32::try_from(n).ok()?).collect(),
            // The reader's iterators assume at least one element.
            Some(a) if a.count() == 0 || a.sparse().is_some() => return None,
            Some(_) => {
                let r = prim.reader(|b| Some(&self.buffers[b.index()][..]));
                r.read_indices()?.into_u32().collect()
            }
        };
        let ok = indices.len().is_multiple_of(3) && indices.iter().all(|&i| (i as usize) < n);
        ok.then_some(indices)
    }
}

/// The world-space positions of every skinned primitive as the example's `--out`
/// writes them: float32 little-endian, `[n, 3]` per primitive, concatenated.
pub fn positions_le_bytes(skinned: &[Skinned]) -> Vec<u8> {
    skinned
        .iter()
        .flat_map(|s| s.positions.iter().flatten())
        .flat_map(|c| c.to_le_bytes())
        .collect()
}

/// How [`Model::skin_all_mode`] skins each primitive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// `skinning::skin` on all stored slots.
    Plain,
    /// `skinning::skin_compact` on the compacted influences (`--compact`).
    Compact,
    /// The same on the primitive reordered by count, outputs put back in the
    /// accessor's order (`--reorder`).
    Reorder,
}

/// How each primitive is skinned: linear blend or dual quaternion skinning.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The skin's matrix palette (`--method lbs`, the default).
    Lbs,
    /// The same palette as dual quaternions (`--method dqs`).
    Dqs,
}

/// One primitive's bind-pose streams and its skin's palette (and its dual quaternions
/// when skinning with DQS).
struct Job<'a> {
    palette: &'a [JointMatrix],
    dq: Option<&'a [DualQuat]>,
    pos: &'a [[f32; 3]],
    nrm: Option<&'a [[f32; 3]]>,
    tan: Option<&'a [[f32; 4]]>,
    mode: Mode,
}

impl InfluencesVisitor for Job<'_> {
    type Output = Result<Skinned, String>;

    /// Skins with the default backend, on the path `mode` chooses.
    fn visit<J: JointIndex, W: Weight>(self, infl: &Influences<'_, J, W>) -> Self::Output {
        let e = |e: skinning::Error| e.to_string();
        let compact = CompactBuffer::new(infl);
        let streams = AosInput { positions: self.pos, normals: self.nrm, tangents: self.tan };
        let (positions, normals, tangents, bounds) = match self.mode {
            Mode::Plain => skin_streams(self.palette, self.dq, infl, streams).map_err(e)?,
            Mode::Compact => {
                skin_streams(self.palette, self.dq, &compact.view(), streams).map_err(e)?
            }
            // What an importer stores: the vertices sorted by count. The inputs are put
            // in that order, the outputs back in the accessor's.
            Mode::Reorder => {
                let order = VertexOrder::by_count(compact.counts()).map_err(e)?;
                let sorted = compact.reordered(&order).map_err(e)?;
                let pos = order.apply(self.pos).map_err(e)?;
                let nrm = self.nrm.map(|n| order.apply(n)).transpose().map_err(e)?;
                let tan = self.tan.map(|t| order.apply(t)).transpose().map_err(e)?;
                let streams = AosInput {
                    positions: &pos[..],
                    normals: nrm.as_deref(),
                    tangents: tan.as_deref(),
                };
                let (p, n, t, b) =
                    skin_streams(self.palette, self.dq, &sorted.view(), streams).map_err(e)?;
                (
                    restore(&order, &p).map_err(e)?,
                    n.map(|n| restore(&order, &n)).transpose().map_err(e)?,
                    t.map(|t| restore(&order, &t)).transpose().map_err(e)?,
                    // A box does not depend on the vertex order.
                    b,
                )
            }
        };
        Ok(Skinned {
            node: 0,
            mesh: 0,
            primitive: 0,
            skin: 0,
            joints: self.palette.len(),
            influences: infl.slots(),
            joint_type: J::NAME,
            weight_type: W::NAME,
            positions,
            normals,
            tangents,
            triangles: None,
            histogram: compact.view().histogram(),
            bounds,
        })
    }
}

/// Skinned streams of a primitive, interleaved as glTF stores them, and their box.
type Streams = (Vec<[f32; 3]>, Option<Vec<[f32; 3]>>, Option<Vec<[f32; 4]>>, Aabb);

/// Skins the bind-pose streams as glTF stores them (interleaved) straight into
/// interleaved outputs, and returns their box: with the dual quaternions when given,
/// else with the matrices.
fn skin_streams(
    palette: &[JointMatrix],
    dq: Option<&[DualQuat]>,
    infl: &impl SkinInfluences,
    input: AosInput<'_, [f32; 3], [f32; 4]>,
) -> Result<Streams, skinning::Error> {
    let n = input.positions.len();
    let (nrm, tan) = (input.normals, input.tangents);
    let (mut p, mut nr, mut t) =
        (vec![[0.0; 3]; n], nrm.map(|_| vec![[0.0; 3]; n]), tan.map(|_| vec![[0.0; 4]; n]));
    let mut bounds = Aabb::EMPTY;
    let mut output = AosOutput {
        positions: &mut p,
        normals: nr.as_deref_mut(),
        tangents: t.as_deref_mut(),
        bounds: Some(&mut bounds),
    };
    let o = SkinOptions::default();
    match dq {
        Some(dq) => skinning::skin_aos(dq, infl, &input, &mut output, o)?,
        None => skinning::skin_aos(palette, infl, &input, &mut output, o)?,
    }
    Ok((p, nr, t, bounds))
}

/// Per-vertex values of a reordered primitive back in the original vertex order.
fn restore<T: Copy>(order: &VertexOrder, v: &[T]) -> Result<Vec<T>, skinning::Error> {
    let mut d = v.to_vec();
    order.restore_into(v, &mut d)?;
    Ok(d)
}
