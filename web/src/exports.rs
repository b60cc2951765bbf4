//! The wasm module's interface: plain `extern "C"` functions over one state per module
//! instance, numbers in and out, nothing imported.
//!
//! - Status: every function that can fail returns `0` on success and `1` on failure.
//! - Text: results that are not a number (JSON descriptions, checksums as 16 hex digits,
//!   error messages) are left in a text buffer the page reads at
//!   `sk_text_ptr()`/`sk_text_len()` (UTF-8) until the next call replaces it.
//! - Memory: the page reads the skinned planes and the mesh's colours and indices where
//!   `sk_figure_info` says they are (byte offsets into the module's memory; they stay put
//!   until the next load). Files come in through `sk_staging(len)`: the page copies the
//!   bytes to the returned offset, then calls `sk_load_gltf`. Rust holds no reference
//!   into the staging buffer while the page writes it (between calls, nothing runs).
//!
//! `#[unsafe(no_mangle)]` is this file's only `unsafe`: it is unsafe because two items
//! exported under one symbol name would be undefined behaviour. Every name here starts
//! with `sk_` and is defined once, and nothing else in the module exports symbols.
#![allow(unsafe_code)]

use std::cell::RefCell;
use std::fmt::Write;

use skinning::{Aabb, Backend};

use crate::{BenchScene, Figure, hex};

/// What one module instance holds between calls.
struct State {
    staging: Vec<u8>,
    text: String,
    figure: Option<Figure>,
    scene: Option<BenchScene>,
}

thread_local! {
    // wasm32-unknown-unknown without the atomics feature has one thread: this is a
    // plain static with a borrow check.
    static STATE: RefCell<State> = const {
        RefCell::new(State { staging: Vec::new(), text: String::new(), figure: None, scene: None })
    };
}

/// Runs `f` on the state; its error message goes to the text buffer. 0 or 1.
fn status(f: impl FnOnce(&mut State) -> Result<(), String>) -> i32 {
    STATE.with_borrow_mut(|s| match f(s) {
        Ok(()) => 0,
        Err(e) => {
            s.text = e;
            1
        }
    })
}

fn figure(s: &mut State) -> Result<&mut Figure, String> {
    s.figure.as_mut().ok_or_else(|| "no figure loaded".to_owned())
}

fn scene(s: &mut State) -> Result<&mut BenchScene, String> {
    s.scene.as_mut().ok_or_else(|| "no benchmark scene (sk_scene first)".to_owned())
}

/// A JSON number, or `null` for what JSON cannot hold.
fn number(v: f64) -> String {
    if v.is_finite() { format!("{v}") } else { "null".to_owned() }
}

fn bounds_json(b: Aabb) -> String {
    if b.is_empty() {
        return "null".to_owned();
    }
    let v = |p: skinning::glam::Vec3| {
        let [x, y, z] = p.to_array().map(|c| number(f64::from(c)));
        format!("[{x},{y},{z}]")
    };
    format!(r#"{{"min":{},"max":{}}}"#, v(b.min), v(b.max))
}

/// Where the staging buffer starts after it is resized to `len` zero bytes.
#[unsafe(no_mangle)]
pub extern "C" fn sk_staging(len: usize) -> *mut u8 {
    STATE.with_borrow_mut(|s| {
        s.staging.clear();
        s.staging.resize(len, 0);
        s.staging.as_mut_ptr()
    })
}

/// Where the text buffer starts.
#[unsafe(no_mangle)]
pub extern "C" fn sk_text_ptr() -> *const u8 {
    STATE.with_borrow(|s| s.text.as_ptr())
}

/// The text buffer's length in bytes.
#[unsafe(no_mangle)]
pub extern "C" fn sk_text_len() -> usize {
    STATE.with_borrow(|s| s.text.len())
}

/// Text: `{"backend":…,"lanes":…,"compiled":[…]}`, the backend `skinning::skin` uses in
/// this build and every backend compiled in.
#[unsafe(no_mangle)]
pub extern "C" fn sk_module() -> i32 {
    status(|s| {
        let b = Backend::detect();
        let compiled: Vec<String> =
            Backend::ALL.iter().filter(|b| b.is_compiled()).map(|b| format!("\"{b}\"")).collect();
        s.text = format!(
            r#"{{"backend":"{b}","lanes":{},"compiled":[{}]}}"#,
            b.lanes(),
            compiled.join(",")
        );
        Ok(())
    })
}

/// Loads the demo's character (replacing any figure), posed at frame 0 and skinned.
#[unsafe(no_mangle)]
pub extern "C" fn sk_load_character() -> i32 {
    status(|s| {
        s.figure = None;
        s.figure = Some(Figure::character()?);
        Ok(())
    })
}

/// Loads the glTF file in the staging buffer (replacing any figure; the staging buffer
/// is freed), posed at frame 0 and skinned.
#[unsafe(no_mangle)]
pub extern "C" fn sk_load_gltf() -> i32 {
    status(|s| {
        let bytes = std::mem::take(&mut s.staging);
        s.figure = None;
        s.figure = Some(Figure::gltf(&bytes)?);
        Ok(())
    })
}

/// Text: the loaded figure as JSON: counts, the box of the last frame, and the byte
/// offsets of its planes (`positions`, `normals`: `[x, y, z]`, `f32` each), weight
/// colours and albedo (`f32` RGB interleaved; albedo `null` for a glTF file) and indices
/// (`u32`).
#[unsafe(no_mangle)]
pub extern "C" fn sk_figure_info() -> i32 {
    status(|s| {
        let f = figure(s)?;
        let planes = |b: &skinning::Vec3Buffer| {
            let [x, y, z] = [b.x(), b.y(), b.z()].map(|p| p.as_ptr() as usize);
            format!("[{x},{y},{z}]")
        };
        let mut json = String::new();
        let _ = write!(
            json,
            r#"{{"vertices":{},"triangles":{},"joints":{},"slots":{},"histogram":{:?},"#,
            f.vertex_count(),
            f.indices().len() / 3,
            f.joint_count(),
            f.slots(),
            &f.histogram()[1..=f.slots()],
        );
        let _ = write!(
            json,
            r#""duration":{},"skipped":{},"positions":{},"normals":{},"colors":{},"albedo":{},"indices":{},"index_count":{},"bounds":{}}}"#,
            number(f.duration()),
            f.skipped_primitives(),
            planes(f.positions()),
            planes(f.normals()),
            f.colors().as_ptr() as usize,
            f.albedo().map_or("null".to_owned(), |a| (a.as_ptr() as usize).to_string()),
            f.indices().as_ptr() as usize,
            f.indices().len(),
            bounds_json(f.bounds()),
        );
        s.text = json;
        Ok(())
    })
}

/// Samples the figure's animation at `frame` (`frame / 60` s) and computes its palette.
#[unsafe(no_mangle)]
pub extern "C" fn sk_pose(frame: f64) -> i32 {
    status(|s| figure(s)?.pose(frame))
}

/// Computes the palette of the sampled pose `reps` times (for timing it).
#[unsafe(no_mangle)]
pub extern "C" fn sk_palette(reps: u32) -> i32 {
    status(|s| {
        let f = figure(s)?;
        for _ in 0..reps {
            f.palette()?;
        }
        Ok(())
    })
}

/// Skins the figure with the current palette.
#[unsafe(no_mangle)]
pub extern "C" fn sk_skin() -> i32 {
    status(|s| figure(s)?.skin(None).map_err(|e| e.to_string()))
}

/// Text: the checksum of the figure's last frame, 16 hex digits.
#[unsafe(no_mangle)]
pub extern "C" fn sk_checksum() -> i32 {
    status(|s| {
        s.text = hex(figure(s)?.checksum());
        Ok(())
    })
}

/// Builds the benchmark scene: `vertices` random vertices from `seed` (see
/// [`BenchScene::new`]), skinned once.
#[unsafe(no_mangle)]
pub extern "C" fn sk_scene(vertices: u32, seed: u64) -> i32 {
    status(|s| {
        s.scene = None;
        let mut scene = BenchScene::new(vertices as usize, seed).map_err(|e| e.to_string())?;
        scene.skin(None).map_err(|e| e.to_string())?;
        s.scene = Some(scene);
        Ok(())
    })
}

/// Skins the benchmark scene `reps` times.
#[unsafe(no_mangle)]
pub extern "C" fn sk_scene_skin(reps: u32) -> i32 {
    status(|s| {
        let scene = scene(s)?;
        for _ in 0..reps {
            scene.skin(None).map_err(|e| e.to_string())?;
        }
        Ok(())
    })
}

/// Text: the checksum of the benchmark scene's last output, 16 hex digits.
#[unsafe(no_mangle)]
pub extern "C" fn sk_scene_checksum() -> i32 {
    status(|s| {
        s.text = hex(scene(s)?.checksum());
        Ok(())
    })
}
