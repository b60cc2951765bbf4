//! Skins a glTF 2.0 model with this crate: loads a `.glb` or `.gltf` (GLB binary chunk,
//! base64 data URIs or buffer files next to the model), samples an animation, builds
//! every skin's palette with `skinning::gltf::GltfSkeleton` and skins every skinned
//! primitive (positions, and normals and tangents where present) with the default
//! backend. The pipeline itself is `gltf/pipeline.rs`, which the tests share.
//!
//! ```text
//! cargo run --release --example gltf -- MODEL.glb [--anim I] [--time T | --fraction F]
//!                                      [--compact | --reorder] [--method lbs|dqs]
//!                                      [--out FILE.bin] [--obj FILE.obj]
//!
//!   --anim I        sample animation I (default: none, the rest pose as authored)
//!   --time T        at T seconds (default 0); outside the key range the keys clamp
//!   --fraction F    at F × the animation's duration (its largest key time) instead
//!   --compact       skin with `skin_compact` on the compacted influences
//!   --reorder       the same on each primitive reordered by count (what an importer would
//!                   store), outputs put back in accessor order
//!   --method M      lbs (linear blend skinning, default) or dqs: each skin's palette
//!                   converted to dual quaternions (an error naming the joint if one of its
//!                   matrices scales or shears) and skinned with dual quaternion skinning
//!   --out FILE.bin  write the world-space positions (layout below)
//!   --obj FILE.obj  write the skinned primitives as a Wavefront OBJ (one `o` each)
//! ```
//!
//! Sampling: LINEAR, STEP and CUBICSPLINE for translation, rotation and scale, in f64,
//! rounded once to f32. LINEAR rotation is three.js r187 `Quaternion.slerpFlat` (the rule
//! in `../shared/models/README.md`), so results compare with that reference; CUBICSPLINE
//! rotations are renormalised.
//!
//! Prints one line per skinned primitive: node, mesh, primitive, vertex count, skin and
//! joint count, influences per vertex with their joint and weight types, the streams
//! skinned, the backend and the time sampled, then how many vertices have 1, 2, … non-zero
//! weights. With `--compact` or `--reorder` the `--out` file keeps the accessor's vertex
//! order, so it compares directly with a plain run and with the references (`==` per
//! value, the compaction contract).
//!
//! # `--out` layout
//! World-space skinned positions, float32 little-endian, `[n, 3]` per primitive (x, y, z
//! of vertex 0, then vertex 1, …, in accessor order), concatenated with no header and no
//! padding. Order: for each node that has both a mesh and a skin, in ascending node
//! index, that mesh's skinned primitives (those with `JOINTS_0`) in their order in the
//! mesh. The file is `4 · 3 · Σn` bytes. World space follows the glTF rule: positions are
//! `Σ_k w_k · world(joint_k) · IBM_k · POSITION`, and the transform of the node carrying
//! the skinned mesh does not apply. Weights are normalised per vertex (divided by their
//! sum; all zero → weight one on slot 0), as the three.js reference does.

#[cfg(not(target_arch = "wasm32"))]
#[path = "gltf/pipeline.rs"]
mod pipeline;

#[cfg(target_arch = "wasm32")]
fn main() {
    eprintln!("the gltf example needs the `gltf` crate, which is not a wasm32 dev-dependency");
}

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

#[cfg(not(target_arch = "wasm32"))]
const USAGE: &str = "usage: gltf MODEL.glb [--anim I] [--time T | --fraction F] [--compact | --reorder] [--method lbs|dqs] [--out FILE.bin] [--obj FILE.obj]";

#[cfg(not(target_arch = "wasm32"))]
fn run() -> Result<(), String> {
    use std::path::PathBuf;

    let mut args = std::env::args().skip(1);
    let (mut model, mut anim, mut time, mut fraction, mut out, mut obj) =
        (None, None, None, None, None, None);
    let mut mode = pipeline::Mode::Plain;
    let mut method = pipeline::Method::Lbs;
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value\n{USAGE}"));
        let number = |v: String| v.parse::<f64>().map_err(|e| format!("{a} {v}: {e}"));
        match a.as_str() {
            "--anim" => {
                let v = value()?;
                anim = Some(v.parse::<usize>().map_err(|e| format!("--anim {v}: {e}"))?);
            }
            "--time" => time = Some(number(value()?)?),
            "--fraction" => fraction = Some(number(value()?)?),
            "--out" => out = Some(PathBuf::from(value()?)),
            "--obj" => obj = Some(PathBuf::from(value()?)),
            "--method" => {
                method = match value()?.as_str() {
                    "lbs" => pipeline::Method::Lbs,
                    "dqs" => pipeline::Method::Dqs,
                    other => return Err(format!("--method: expected lbs or dqs, got {other}")),
                }
            }
            "--compact" if mode == pipeline::Mode::Plain => mode = pipeline::Mode::Compact,
            "--reorder" if mode == pipeline::Mode::Plain => mode = pipeline::Mode::Reorder,
            "--compact" | "--reorder" => {
                return Err("--compact and --reorder exclude each other".into());
            }
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            _ if model.is_none() && !a.starts_with("--") => model = Some(PathBuf::from(a)),
            _ => return Err(format!("unexpected argument {a}\n{USAGE}")),
        }
    }
    let path = model.ok_or(USAGE)?;
    if time.is_some() && fraction.is_some() {
        return Err("--time and --fraction exclude each other".into());
    }
    if anim.is_none() && (time.is_some() || fraction.is_some()) {
        return Err("--time and --fraction need --anim".into());
    }

    let m = pipeline::Model::load(&path)?;
    let sample = match anim {
        None => None,
        Some(i) => {
            let t = match fraction {
                Some(f) => f * m.duration(i)?,
                None => time.unwrap_or(0.0),
            };
            Some((i, t))
        }
    };
    let frame = m.frame_with(sample, mode, method)?;
    if frame.skinned.is_empty() {
        return Err(format!("{}: no node has both a mesh and a skin", path.display()));
    }

    let backend = skinning::Backend::detect();
    let when =
        sample.map_or("rest pose".to_string(), |(i, t)| format!("animation {i} at {t:.6} s"));
    for s in &frame.skinned {
        let streams = match (&s.normals, &s.tangents) {
            (Some(_), Some(_)) => "positions+normals+tangents",
            (Some(_), None) => "positions+normals",
            (None, Some(_)) => "positions+tangents",
            (None, None) => "positions",
        };
        println!(
            "node {} mesh {} primitive {}: {} vertices, skin {} ({} joints), {} influences \
             ({} joints, {} weights), {streams}, {}, backend {backend}, {when}",
            s.node,
            s.mesh,
            s.primitive,
            s.positions.len(),
            s.skin,
            s.joints,
            s.influences,
            s.joint_type,
            s.weight_type,
            if method == pipeline::Method::Dqs { "DQS" } else { "LBS" },
        );
        let counts: Vec<String> =
            (1..=s.influences).map(|c| format!("{}", s.histogram[c])).collect();
        let path = match mode {
            pipeline::Mode::Plain => "skin, all slots",
            pipeline::Mode::Compact => "skin_compact",
            pipeline::Mode::Reorder => "skin_compact, reordered by count",
        };
        println!(
            "  non-zero weights per vertex, 1..{}: {} ({path})",
            s.influences,
            counts.join(" / ")
        );
        let (lo, hi) = (s.bounds.min, s.bounds.max);
        println!(
            "  bounds (world space, from the skinning call): min ({:.6}, {:.6}, {:.6}) max ({:.6}, {:.6}, {:.6})",
            lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
        );
    }

    if let Some(out) = out {
        let bytes = pipeline::positions_le_bytes(&frame.skinned);
        std::fs::write(&out, &bytes).map_err(|e| format!("{}: {e}", out.display()))?;
        println!("wrote {} bytes to {}", bytes.len(), out.display());
    }
    if let Some(obj) = obj {
        std::fs::write(&obj, wavefront(&frame.skinned))
            .map_err(|e| format!("{}: {e}", obj.display()))?;
        println!("wrote {}", obj.display());
    }
    Ok(())
}

/// The skinned primitives as OBJ text: `o node<N>_mesh<M>_prim<P>`, its `v` lines, and
/// `f` lines for TRIANGLES primitives (OBJ indices are 1-based and global).
#[cfg(not(target_arch = "wasm32"))]
fn wavefront(skinned: &[pipeline::Skinned]) -> String {
    use std::fmt::Write;

    let mut f = String::new();
    let mut base = 1usize;
    for s in skinned {
        let _ = writeln!(f, "o node{}_mesh{}_prim{}", s.node, s.mesh, s.primitive);
        for p in &s.positions {
            let _ = writeln!(f, "v {} {} {}", p[0], p[1], p[2]);
        }
        for t in s.triangles.iter().flat_map(|t| t.chunks_exact(3)) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize + base);
            let _ = writeln!(f, "f {a} {b} {c}");
        }
        base += s.positions.len();
    }
    f
}
