//! An animated skinned mesh as the page shows it: the demo's procedural character or
//! the skinned primitives of a glTF file, posed at a frame and skinned into planes that
//! the page uploads to WebGL as they are.

use skinning::glam::{Affine3A, Vec3, Vec3A};
use skinning::skeleton::ArticulatedBody;
use skinning::{
    Aabb, Backend, CompactBuffer, InfluenceBuffer, Influences, JointMatrix, PlaneLayout, SkinInput,
    SkinOptions, SkinOutput, Vec3Buffer, WeightSumPolicy,
};

use crate::{FPS, character, pipeline, walk};

/// What moves the skeleton.
enum Rig {
    /// The demo's character: an articulated body posed by the walk cycle.
    Character {
        parents: Vec<Option<u16>>,
        pivots: Vec<Vec3A>,
        rig: character::Rig,
        omega: Vec<Vec3A>,
        root: Affine3A,
        world: Vec<Affine3A>,
    },
    /// A glTF file: every node's local transform, sampled from its first animation.
    Gltf {
        model: Box<pipeline::Model>,
        /// Animation 0 and its duration in seconds, if the file has one.
        animation: Option<(usize, f64)>,
        locals: Vec<Affine3A>,
        /// Where each skin's palette starts in the combined palette.
        offsets: Vec<usize>,
    },
}

/// One animated, skinned mesh with everything the page draws.
///
/// All skinned primitives of a glTF file are one mesh here: their vertices concatenated
/// in the order `examples/gltf/pipeline.rs` skins them (nodes with a mesh and a skin in
/// ascending index, each mesh's `TRIANGLES` primitives with `JOINTS_0` in order), their
/// skins' palettes concatenated and the joints offset into it, so a frame is one
/// [`skinning::skin_compact`] call.
pub struct Figure {
    rig: Rig,
    rest_positions: Vec3Buffer,
    rest_normals: Vec3Buffer,
    influences: CompactBuffer<u16, f32>,
    palette: Vec<JointMatrix>,
    positions: Vec3Buffer,
    normals: Vec3Buffer,
    bounds: Aabb,
    colors: Vec<[f32; 3]>,
    albedo: Option<Vec<[f32; 3]>>,
    indices: Vec<u32>,
    skipped: usize,
}

/// A distinct colour per joint (golden-ratio hues), sRGB: the demo's `joint_color`
/// (`examples/demo.rs`), so the page colours the weights as the demo's picture does.
pub fn joint_color(j: usize) -> Vec3 {
    let h = (j as f32 * 0.618_034 + 0.1).fract() * 6.0;
    let (s, v) = (0.6, 0.95);
    let f = h.fract();
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    let rgb = match h as u32 {
        0 => (v, t, p),
        1 => (q, v, p),
        2 => (p, v, t),
        3 => (p, q, v),
        4 => (t, p, v),
        _ => (v, p, q),
    };
    Vec3::new(rgb.0, rgb.1, rgb.2)
}

/// Every vertex's joint colours blended by its weights (the demo's `weight_colors`).
fn weight_colors(influences: &Influences<'_, u16, f32>) -> Vec<[f32; 3]> {
    (0..influences.len())
        .map(|v| {
            (0..influences.slots())
                .filter_map(|k| influences.get(v, k))
                .map(|(j, w)| joint_color(usize::from(j)) * w)
                .sum::<Vec3>()
                .to_array()
        })
        .collect()
}

/// Area-weighted vertex normals, for glTF primitives without `NORMAL`.
fn area_normals(positions: &[[f32; 3]], indices: &[u32]) -> Vec<[f32; 3]> {
    let mut acc = vec![Vec3::ZERO; positions.len()];
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
        let p = |i: usize| Vec3::from(positions[i]);
        let n = (p(b) - p(a)).cross(p(c) - p(a));
        for i in [a, b, c] {
            acc[i] += n;
        }
    }
    acc.iter().map(|n| n.normalize_or(Vec3::Y).to_array()).collect()
}

fn text(e: impl core::fmt::Display) -> String {
    e.to_string()
}

impl Figure {
    /// The demo's procedural character (`examples/demo/character.rs`), u8 joints widened
    /// to u16 (the joint type does not change a single bit of the result).
    ///
    /// # Errors
    /// Only if the character's construction or validation fails (a bug there).
    pub fn character() -> Result<Figure, String> {
        let ch = character::build().map_err(text)?;
        ArticulatedBody::new(&ch.parents, &ch.pivots).map_err(text)?;
        let n = ch.positions.len();
        let joints: Vec<u16> = ch.influences.joints().iter().map(|&j| u16::from(j)).collect();
        let layout = PlaneLayout { slots: ch.influences.slots(), vertices: n };
        let influences = InfluenceBuffer::from_planes(
            joints,
            ch.influences.weights().to_vec(),
            layout,
            ch.parents.len(),
            WeightSumPolicy::DEFAULT,
        )
        .map_err(text)?;
        let joint_count = ch.parents.len();
        let rig = Rig::Character {
            omega: vec![Vec3A::ZERO; joint_count],
            root: Affine3A::IDENTITY,
            world: vec![Affine3A::IDENTITY; joint_count],
            parents: ch.parents,
            pivots: ch.pivots,
            rig: ch.rig,
        };
        let indices = ch.triangles.iter().flatten().copied().collect();
        let mut figure =
            Figure::new(rig, ch.positions, ch.normals, &influences, joint_count, indices, 0)?;
        figure.albedo = Some(ch.albedo.iter().map(|c| c.to_array()).collect());
        Ok(figure)
    }

    /// The skinned primitives of a `.glb`, or of a `.gltf` whose buffers are data URIs.
    ///
    /// # Errors
    /// What the glTF pipeline reports (parse errors, unsupported accessors), no skinned
    /// `TRIANGLES` primitive, more than 65,536 joints over all skins, or an index past
    /// its primitive's vertices.
    pub fn gltf(bytes: &[u8]) -> Result<Figure, String> {
        let model = pipeline::Model::from_slice(bytes, None)?;
        let mut offsets = Vec::with_capacity(model.skeletons.len());
        let mut joint_count = 0usize;
        for s in &model.skeletons {
            offsets.push(joint_count);
            joint_count += s.joint_count();
        }
        if joint_count > usize::from(u16::MAX) + 1 {
            return Err(format!("{joint_count} joints over all skins: u16 joints hold 65536"));
        }
        let (mut positions, mut normals) = (Vec::new(), Vec::new());
        let mut joints: [Vec<[u16; 4]>; 2] = Default::default();
        let mut weights: [Vec<[f32; 4]>; 2] = Default::default();
        let (mut indices, mut sets, mut skipped) = (Vec::new(), 1, 0);
        let buffers = |b: gltf::Buffer<'_>| model.buffers.get(b.index()).map(|d| &d[..]);
        for node in model.doc.nodes() {
            let (Some(mesh), Some(skin)) = (node.mesh(), node.skin()) else { continue };
            for prim in mesh.primitives() {
                let r = prim.reader(buffers);
                let (Some(p), Some(j0), Some(w0)) =
                    (r.read_positions(), r.read_joints(0), r.read_weights(0))
                else {
                    continue;
                };
                if prim.mode() != gltf::mesh::Mode::Triangles {
                    skipped += 1;
                    continue;
                }
                let (ni, mi, pi) = (node.index(), mesh.index(), prim.index());
                let what = |e: &str| format!("node {ni} mesh {mi} primitive {pi}: {e}");
                let p: Vec<[f32; 3]> = p.collect();
                let base = u32::try_from(positions.len()).map_err(|_| what("too many vertices"))?;
                let local: Vec<u32> = match r.read_indices() {
                    Some(i) => i.into_u32().collect(),
                    None => (0..u32::try_from(p.len()).map_err(|_| what("too large"))?).collect(),
                };
                if local.iter().any(|&i| i as usize >= p.len()) {
                    return Err(what("an index past the primitive's vertices"));
                }
                let n = match r.read_normals() {
                    Some(n) => n.collect(),
                    None => area_normals(&p, &local),
                };
                if n.len() != p.len() {
                    return Err(what("NORMAL and POSITION differ in length"));
                }
                // Joints index the skin's own joints; in the combined palette they start
                // at the skin's offset (below 65536: checked above).
                let (offset, skin_joints) =
                    (offsets[skin.index()], model.skeletons[skin.index()].joint_count());
                let widen = |j: Vec<[u16; 4]>| {
                    let bad = j.iter().flatten().find(|&&j| usize::from(j) >= skin_joints);
                    match bad {
                        Some(j) => Err(what(&format!("joint {j} of a {skin_joints}-joint skin"))),
                        None => Ok(j.iter().map(|j| j.map(|j| (usize::from(j) + offset) as u16))),
                    }
                    .map(Iterator::collect)
                };
                let j1 = r.read_joints(1).map(|j| widen(j.into_u16().collect())).transpose()?;
                let w1 = r.read_weights(1).map(|w| w.into_f32().collect::<Vec<_>>());
                let set0 = (widen(j0.into_u16().collect())?, w0.into_f32().collect());
                let set1 = match (j1, w1) {
                    (Some(j), Some(w)) => {
                        sets = 2;
                        (j, w)
                    }
                    _ => (vec![[offset as u16; 4]; p.len()], vec![[0.0; 4]; p.len()]),
                };
                for (s, (j, w)) in [set0, set1].into_iter().enumerate() {
                    let (j, w): (Vec<[u16; 4]>, Vec<[f32; 4]>) = (j, w);
                    if j.len() != p.len() || w.len() != p.len() {
                        return Err(what(&format!("JOINTS_{s}/WEIGHTS_{s} and POSITION differ")));
                    }
                    joints[s].extend(j);
                    weights[s].extend(w);
                }
                indices.extend(local.iter().map(|&i| base + i));
                positions.extend(p);
                normals.extend(n);
            }
        }
        if positions.is_empty() {
            return Err("no skinned TRIANGLES primitive (POSITION, JOINTS_0, WEIGHTS_0)".into());
        }
        let gltf_sets: Vec<_> = (0..sets).map(|s| (&joints[s][..], &weights[s][..])).collect();
        // As the pipeline does: weights as stored, then each vertex divided by its sum.
        let mut influences =
            InfluenceBuffer::from_gltf(&gltf_sets, joint_count, WeightSumPolicy::Unchecked)
                .map_err(text)?;
        influences.normalize();
        let animation = match model.doc.animations().len() {
            0 => None,
            _ => Some((0, model.duration(0)?)),
        };
        let rig = Rig::Gltf { model: Box::new(model), animation, locals: Vec::new(), offsets };
        let (positions, normals) =
            (Vec3Buffer::from_interleaved(&positions), Vec3Buffer::from_interleaved(&normals));
        Figure::new(rig, positions, normals, &influences, joint_count, indices, skipped)
    }

    fn new(
        rig: Rig,
        rest_positions: Vec3Buffer,
        rest_normals: Vec3Buffer,
        influences: &InfluenceBuffer<u16, f32>,
        joint_count: usize,
        indices: Vec<u32>,
        skipped: usize,
    ) -> Result<Figure, String> {
        let n = rest_positions.len();
        let mut figure = Figure {
            rig,
            colors: weight_colors(&influences.view()),
            albedo: None,
            // Compacted once at load time, as the demo does.
            influences: CompactBuffer::new(&influences.view()),
            palette: vec![JointMatrix::IDENTITY; joint_count],
            positions: Vec3Buffer::zeroed(n),
            normals: Vec3Buffer::zeroed(n),
            rest_positions,
            rest_normals,
            bounds: Aabb::EMPTY,
            indices,
            skipped,
        };
        figure.pose(0.0)?;
        figure.skin(None).map_err(text)?;
        Ok(figure)
    }

    /// Samples the animation at frame `frame` (`frame / 60` seconds: the character's walk
    /// cycle, or a glTF file's animation 0 looped over its duration; a file without
    /// animations keeps its rest pose) and computes the palette.
    ///
    /// # Errors
    /// Those of the glTF pipeline's sampling (none for the character).
    pub fn pose(&mut self, frame: f64) -> Result<(), String> {
        match &mut self.rig {
            Rig::Character { rig, omega, root, .. } => {
                // As the demo: frame as f32 / FPS (exact for whole frames below 2^24).
                *root = walk::pose(rig, frame as f32 / FPS, omega);
            }
            Rig::Gltf { model, animation, locals, .. } => {
                let t = frame / f64::from(FPS);
                let sample =
                    animation.map(|(a, d)| (a, if d > 0.0 { t.rem_euclid(d) } else { 0.0 }));
                *locals = model.node_locals(sample)?;
            }
        }
        self.palette()
    }

    /// Computes the palette from the pose [`pose`](Self::pose) sampled (what the page
    /// times as "palette"): `ArticulatedBody::compute_palette` for the character,
    /// `GltfSkeleton::compute_palette` per skin for a glTF file.
    ///
    /// # Errors
    /// Those of the skeletons (none once loaded).
    pub fn palette(&mut self) -> Result<(), String> {
        match &mut self.rig {
            Rig::Character { parents, pivots, omega, root, world, .. } => {
                let body = ArticulatedBody::new(parents, pivots).map_err(text)?;
                body.compute_palette(omega, *root, world, &mut self.palette).map_err(text)
            }
            Rig::Gltf { model, locals, offsets, .. } => {
                for (p, &at) in model.palettes(locals)?.iter().zip(offsets.iter()) {
                    self.palette[at..at + p.len()].copy_from_slice(p);
                }
                Ok(())
            }
        }
    }

    /// Skins positions and normals with the current palette (`skin_compact`, detected
    /// backend unless `backend` forces one) and records their box.
    ///
    /// # Errors
    /// [`skinning::Error::BackendUnavailable`] for a forced backend this CPU lacks.
    pub fn skin(&mut self, backend: Option<Backend>) -> Result<(), skinning::Error> {
        let input =
            SkinInput::new(self.rest_positions.planes()).with_normals(self.rest_normals.planes());
        let mut bounds = Aabb::EMPTY;
        let mut output = SkinOutput::new(self.positions.planes_mut())
            .with_normals(self.normals.planes_mut())
            .with_bounds(&mut bounds);
        let (palette, influences) = (&self.palette[..], self.influences.view());
        let options = SkinOptions::default();
        match backend {
            Some(b) => b.skin_compact(palette, &influences, &input, &mut output, options)?,
            None => skinning::skin_compact(palette, &influences, &input, &mut output, options)?,
        }
        self.bounds = bounds;
        Ok(())
    }

    /// [`checksum`](crate::checksum) of the last skinned frame.
    pub fn checksum(&self) -> u64 {
        crate::checksum(self.positions.planes(), self.normals.planes())
    }

    /// Skinned positions of the last frame.
    pub fn positions(&self) -> &Vec3Buffer {
        &self.positions
    }

    /// Skinned normals of the last frame.
    pub fn normals(&self) -> &Vec3Buffer {
        &self.normals
    }

    /// The box of the last frame's positions, from the skinning call.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Per-vertex weight colours (sRGB, 0..1), interleaved.
    pub fn colors(&self) -> &[[f32; 3]] {
        &self.colors
    }

    /// Per-vertex albedo (sRGB, 0..1), interleaved: the character's fur colours; none
    /// for a glTF file.
    pub fn albedo(&self) -> Option<&[[f32; 3]]> {
        self.albedo.as_deref()
    }

    /// Triangle list, three indices a triangle.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Palette length (all skins of a glTF file).
    pub fn joint_count(&self) -> usize {
        self.palette.len()
    }

    /// Influence slots per vertex (4, or 8 for a glTF file with `JOINTS_1`).
    pub fn slots(&self) -> usize {
        self.influences.influences().slots()
    }

    /// Vertices by number of non-zero weights (`[c]` for `c` = 1..=8).
    pub fn histogram(&self) -> [usize; 9] {
        self.influences.view().histogram()
    }

    /// Skinned primitives left out because they are not `TRIANGLES`.
    pub fn skipped_primitives(&self) -> usize {
        self.skipped
    }

    /// Length of the animation in seconds (the walk cycle for the character; zero for a
    /// glTF file without animations).
    pub fn duration(&self) -> f64 {
        match &self.rig {
            Rig::Character { .. } => f64::from(walk::CYCLE),
            Rig::Gltf { animation, .. } => animation.map_or(0.0, |(_, d)| d),
        }
    }
}
