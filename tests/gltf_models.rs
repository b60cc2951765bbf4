//! The glTF pipeline (`examples/gltf/pipeline.rs`, the code the `gltf` example runs)
//! against three.js reference outputs for real models.
//!
//! Set `SKINNING_MODELS` to the folder holding the models and `refs/` (see
//! `../shared/models/README.md`; `.ci/run` sets it); without it both tests print that they
//! skipped and pass. For every model and pose:
//! * `palettes_match_bone_matrices`: each skin's palette against `bone_matrices_f32`,
//!   so a failure there is sampling or hierarchy;
//! * `world_positions_match`: the exact bytes `--out` writes against
//!   `positions_world_f32`, primitive by primitive in the reference's order, so a failure
//!   there with good palettes is skinning (or the output layout).
//!
//! Tolerance: max |Δ| ≤ 1e-6 × the model's bounding-box diagonal (of the reference world
//! positions over the three poses); for the palette, translations the same and the 3×3
//! part 1e-6 absolute. Run with `--nocapture` to see the measured maxima.
#![cfg(not(target_arch = "wasm32"))]

#[path = "../examples/gltf/pipeline.rs"]
mod pipeline;

use std::path::{Path, PathBuf};

use serde_json::Value;

const MODELS: [&str; 4] =
    ["SimpleSkin.gltf", "RiggedSimple.glb", "RiggedFigure.glb", "CesiumMan.glb"];
const POSES: [&str; 3] = ["rest", "anim0_f0.25", "anim0_f0.6"];
const TOLERANCE: f32 = 1e-6;

/// One reference pose: its header, its data and what to sample.
struct Pose {
    name: &'static str,
    json: Value,
    bin: Vec<u8>,
    anim: Option<(usize, f64)>,
}

/// A model with its reference poses and bounding-box diagonal.
struct Case {
    file: &'static str,
    model: pipeline::Model,
    poses: Vec<Pose>,
    diag: f32,
}

fn f32s(bin: &[u8], desc: &Value) -> Vec<f32> {
    let off = desc["byteOffset"].as_u64().unwrap() as usize;
    let n: u64 = desc["shape"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).product();
    bin[off..off + 4 * n as usize]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// Every model with its poses, or `None` (after printing why) without `SKINNING_MODELS`.
fn cases(test: &str) -> Option<Vec<Case>> {
    let dir = std::env::var_os("SKINNING_MODELS").map(PathBuf::from);
    let Some(dir) = dir.filter(|d| d.join("refs").is_dir()) else {
        println!("{test}: SKIPPED: SKINNING_MODELS is not set or has no refs/ folder");
        return None;
    };
    Some(MODELS.iter().map(|&file| load(&dir, file)).collect())
}

fn load(dir: &Path, file: &'static str) -> Case {
    let stem = file.rsplit_once('.').unwrap().0;
    let model = pipeline::Model::load(&dir.join(file)).unwrap();
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    let poses: Vec<Pose> = POSES
        .iter()
        .map(|&name| {
            let r = dir.join("refs").join(stem);
            let json: Value =
                serde_json::from_slice(&std::fs::read(r.join(format!("{name}.json"))).unwrap())
                    .unwrap();
            let bin = std::fs::read(r.join(json["bin"].as_str().unwrap())).unwrap();
            let anim = match &json["sampled"] {
                Value::Object(s) if name != "rest" => {
                    Some((s["animation"].as_u64().unwrap() as usize, s["time"].as_f64().unwrap()))
                }
                _ => None,
            };
            for p in json["primitives"].as_array().unwrap() {
                for v in f32s(&bin, &p["positions_world_f32"]).chunks_exact(3) {
                    for a in 0..3 {
                        lo[a] = lo[a].min(v[a]);
                        hi[a] = hi[a].max(v[a]);
                    }
                }
            }
            Pose { name, json, bin, anim }
        })
        .collect();
    let diag = (0..3).map(|a| (hi[a] - lo[a]).powi(2)).sum::<f32>().sqrt();
    assert!(diag > 0.0, "{file}: empty bounding box");
    Case { file, model, poses, diag }
}

#[test]
fn palettes_match_bone_matrices() {
    let Some(cases) = cases("palettes_match_bone_matrices") else { return };
    for c in &cases {
        let (mut worst_linear, mut worst_translation) = (0.0f32, 0.0f32);
        for pose in &c.poses {
            let locals = c.model.node_locals(pose.anim).unwrap();
            let palettes = c.model.palettes(&locals).unwrap();
            let skeletons = pose.json["skeletons"].as_array().unwrap();
            assert_eq!(skeletons.len(), palettes.len(), "{} {}: skin count", c.file, pose.name);
            let (mut linear, mut translation) = (0.0f32, 0.0f32);
            for sk in skeletons {
                let s = sk["skin"].as_u64().unwrap() as usize;
                let nodes: Vec<usize> = sk["joint_nodes"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|n| n.as_u64().unwrap() as usize)
                    .collect();
                let joints: Vec<usize> =
                    c.model.doc.skins().nth(s).unwrap().joints().map(|j| j.index()).collect();
                assert_eq!(nodes, joints, "{} {}: skin {s} joint order", c.file, pose.name);
                let want = f32s(&pose.bin, &sk["bone_matrices_f32"]);
                assert_eq!(
                    want.len(),
                    16 * palettes[s].len(),
                    "{} {}: joint count",
                    c.file,
                    pose.name
                );
                for (k, w) in palettes[s].iter().zip(want.chunks_exact(16)) {
                    let got = glam::Mat4::from(*k).to_cols_array();
                    assert!(
                        got.iter().all(|v| v.is_finite()),
                        "{} {}: non-finite palette",
                        c.file,
                        pose.name
                    );
                    for col in 0..4 {
                        for row in 0..3 {
                            let d = (got[4 * col + row] - w[4 * col + row]).abs();
                            if col < 3 {
                                linear = linear.max(d);
                            } else {
                                translation = translation.max(d / c.diag);
                            }
                        }
                    }
                }
            }
            println!(
                "palette   {:18} {:12} 3x3 max|Δ| {linear:.3e}, translation max|Δ|/diag {translation:.3e}",
                c.file, pose.name
            );
            assert!(
                linear <= TOLERANCE,
                "{} {}: palette 3x3 part differs by {linear}",
                c.file,
                pose.name
            );
            assert!(
                translation <= TOLERANCE,
                "{} {}: palette translation differs by {translation} × diag",
                c.file,
                pose.name
            );
            worst_linear = worst_linear.max(linear);
            worst_translation = worst_translation.max(translation);
        }
        println!(
            "palette   {:18} all poses    3x3 max|Δ| {worst_linear:.3e}, translation max|Δ|/diag {worst_translation:.3e}",
            c.file
        );
    }
}

#[test]
fn world_positions_match() {
    let Some(cases) = cases("world_positions_match") else { return };
    for c in &cases {
        let mut worst = 0.0f32;
        for pose in &c.poses {
            let frame = c.model.frame(pose.anim).unwrap();
            let prims = pose.json["primitives"].as_array().unwrap();
            let ids = |n: u64, m: u64, p: u64| format!("node {n} mesh {m} primitive {p}");
            let got_ids: Vec<String> = frame
                .skinned
                .iter()
                .map(|s| ids(s.node as u64, s.mesh as u64, s.primitive as u64))
                .collect();
            let want_ids: Vec<String> = prims
                .iter()
                .map(|p| {
                    ids(
                        p["node"].as_u64().unwrap(),
                        p["mesh"].as_u64().unwrap(),
                        p["primitive"].as_u64().unwrap(),
                    )
                })
                .collect();
            assert_eq!(got_ids, want_ids, "{} {}: primitives and their order", c.file, pose.name);
            // What `--out` writes, against the reference primitives concatenated.
            let bytes = pipeline::positions_le_bytes(&frame.skinned);
            let got: Vec<f32> =
                bytes.chunks_exact(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect();
            let want: Vec<f32> =
                prims.iter().flat_map(|p| f32s(&pose.bin, &p["positions_world_f32"])).collect();
            let vertices: u64 = prims.iter().map(|p| p["vertex_count"].as_u64().unwrap()).sum();
            assert_eq!(want.len() as u64, 3 * vertices);
            assert_eq!(got.len(), want.len(), "{} {}: --out length", c.file, pose.name);
            assert!(
                got.iter().all(|v| v.is_finite()),
                "{} {}: non-finite output",
                c.file,
                pose.name
            );
            let err =
                got.iter().zip(&want).map(|(g, w)| (g - w).abs()).fold(0.0f32, f32::max) / c.diag;
            println!(
                "positions {:18} {:12} max|Δ|/diag {err:.3e} (diag {:.4})",
                c.file, pose.name, c.diag
            );
            assert!(err <= TOLERANCE, "{} {}: positions differ by {err} × diag", c.file, pose.name);
            worst = worst.max(err);
        }
        println!("positions {:18} all poses    max|Δ|/diag {worst:.3e}", c.file);
    }
}

/// The example's `--compact` and `--reorder` paths on every real model and pose: the
/// same positions, normals and tangents as the plain path (`==` per value, the
/// compaction contract), in accessor order, and the counts the models have.
#[test]
fn compacted_and_reordered_paths_match_plain() {
    let Some(cases) = cases("compacted_and_reordered_paths_match_plain") else { return };
    for c in &cases {
        for pose in &c.poses {
            let plain = c.model.frame(pose.anim).unwrap().skinned;
            for mode in [pipeline::Mode::Compact, pipeline::Mode::Reorder] {
                let got = c.model.frame_mode(pose.anim, mode).unwrap().skinned;
                assert_eq!(got.len(), plain.len());
                for (g, p) in got.iter().zip(&plain) {
                    let what = format!("{} {} {mode:?}", c.file, pose.name);
                    assert_eq!(g.positions, p.positions, "{what}: positions");
                    assert_eq!(g.normals, p.normals, "{what}: normals");
                    assert_eq!(g.tangents, p.tangents, "{what}: tangents");
                    assert_eq!(g.histogram, p.histogram, "{what}: counts");
                    assert_eq!(g.bounds, p.bounds, "{what}: box");
                    // The box from the call is the min/max of the positions it wrote.
                    let axis = |i: usize| {
                        let v = g.positions.iter().map(|q| q[i]);
                        (
                            v.clone().fold(f32::INFINITY, f32::min),
                            v.fold(f32::NEG_INFINITY, f32::max),
                        )
                    };
                    let (lo, hi) = (g.bounds.min.to_array(), g.bounds.max.to_array());
                    for i in 0..3 {
                        assert_eq!((lo[i], hi[i]), axis(i), "{what}: box axis {i}");
                    }
                    let n: usize = g.histogram.iter().sum();
                    assert_eq!(n, g.positions.len(), "{what}: every vertex counted once");
                }
            }
        }
        if c.file == "CesiumMan.glb" {
            let s = &c.model.frame(None).unwrap().skinned[0];
            // The measurement of the file: 458 / 1,678 / 717 / 420.
            assert_eq!(s.histogram[1..=4], [458, 1678, 717, 420]);
        }
    }
}
