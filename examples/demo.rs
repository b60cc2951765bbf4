//! # The `skinning` demo: a procedural character walking
//!
//! Everything is generated in code, no asset files: a fox-like biped of 43 joints (spine,
//! neck, head, arms with fingers and thumbs, legs with feet and toes, a tail) and a closed
//! triangle mesh of about 56,000 vertices swept along its bones, with four smooth skin
//! weights per vertex (see `demo/character.rs`). The demo then
//!
//! 1. poses the skeleton as an [`ArticulatedBody`]: every frame each joint gets a rotation
//!    vector ω from a procedural walk cycle, and [`ArticulatedBody::compute_palette`]
//!    turns them into the skinning palette, into buffers allocated once;
//! 2. skins positions and normals of the whole mesh with [`skinning::skin_compact`] (or
//!    the backend named by `--backend`) on influences compacted once at load time (each
//!    vertex's non-zero weights first: the report prints how many vertices have 1–4),
//!    timing palette and skinning separately; with `--method dqs` it converts each
//!    frame's palette to dual quaternions ([`skinning::dual_quats_from_matrices`], timed
//!    with the palette) and skins with dual quaternion skinning instead;
//! 3. prints a report: mesh size, backend, median skinning throughput, palette time, and a
//!    checksum of the last frame, which is the same on every backend (the report also
//!    re-skins the last frame with every available backend and compares the bits, and
//!    with the plain [`skinning::skin`] on all four slots, which must give equal values);
//! 4. writes the last frame as a Wavefront OBJ and a 1200×1200 PNG made by a small
//!    software rasterizer: the rest pose coloured by skin weights (each joint a colour,
//!    blended by the vertex's weights) on the left, the posed frame on the right, and
//!    below them a limb twisted half a turn between two joints, skinned with LBS (left:
//!    the candy wrapper) and with DQS (right), see `demo/twist.rs`.
//!
//! ```text
//! cargo run --release --example demo [-- [--frames N] [--out DIR] [--backend NAME] [--method M]]
//!
//!   --frames N      frames to animate at 60 fps (default 240, four walk cycles)
//!   --method M      lbs (linear blend skinning, default) or dqs (dual quaternions)
//!   --out DIR       directory for skinning-demo.obj and skinning-demo.png
//!                   (default target/demo, relative to the working directory)
//!   --backend NAME  skin with this backend instead of the detected one:
//!                   scalar, sse2, avx2, avx512, neon, simd128 or portable
//! ```
//!
//! The walk cycle lasts exactly 60 frames, so when `N` is a multiple of 60 the last frame
//! is at the same phase of the stride (left heel about to strike); the slower head turn
//! and breathing make every `N` a slightly different pose, hence a different checksum.
//! `--frames 60` is the quick run for CI.

use std::error::Error;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use glam::{Affine3A, Vec3, Vec3A};
use skinning::skeleton::ArticulatedBody;
use skinning::{
    Backend, CompactBuffer, DualQuat, Influences, JointMatrix, SkinInput, SkinOptions, SkinOutput,
    Vec3Buffer, Vec3Planes, WeightSumPolicy,
};

#[path = "demo/character.rs"]
mod character;
#[path = "demo/output.rs"]
mod output;
#[path = "demo/raster.rs"]
mod raster;
#[path = "demo/twist.rs"]
mod twist;
#[path = "demo/walk.rs"]
mod walk;

/// Frames per second of the animation clock.
const FPS: f32 = 60.0;
/// Size of the character's part of the picture; the twisted limbs go below it.
const IMAGE_SIZE: (usize, usize) = (1200, 800);
/// Height of the twisted-limb strip.
const TWIST_HEIGHT: usize = 400;

const USAGE: &str = "\
usage: cargo run --release --example demo [-- [--frames N] [--out DIR] [--backend NAME] [--method M]]
  --frames N      frames to animate at 60 fps (default 240)
  --method M      lbs (default) or dqs (dual quaternion skinning)
  --out DIR       output directory (default target/demo)
  --backend NAME  force a backend: scalar, sse2, avx2, avx512, neon, simd128, portable";

/// Command-line options.
struct Args {
    frames: usize,
    out: PathBuf,
    backend: Option<Backend>,
    dqs: bool,
}

/// Parses the command line; `Ok(None)` means `--help` was printed.
fn parse_args() -> Result<Option<Args>, String> {
    let mut args =
        Args { frames: 240, out: PathBuf::from("target/demo"), backend: None, dqs: false };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let (flag, inline) = match arg.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f.to_owned(), Some(v.to_owned())),
            _ => (arg, None),
        };
        let mut value = |name: &str| {
            inline.clone().or_else(|| it.next()).ok_or_else(|| format!("{name} needs a value"))
        };
        match flag.as_str() {
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(None);
            }
            "--frames" => {
                let v = value("--frames")?;
                args.frames =
                    v.parse().ok().filter(|&n| n > 0).ok_or_else(|| {
                        format!("--frames: expected a positive integer, got `{v}`")
                    })?;
            }
            "--out" => args.out = PathBuf::from(value("--out")?),
            "--backend" => args.backend = Some(parse_backend(&value("--backend")?)?),
            "--method" => {
                args.dqs = match value("--method")?.as_str() {
                    "lbs" => false,
                    "dqs" => true,
                    other => return Err(format!("--method: expected lbs or dqs, got `{other}`")),
                }
            }
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    Ok(Some(args))
}

fn names(backends: impl Iterator<Item = Backend>) -> String {
    backends.map(Backend::name).collect::<Vec<_>>().join(", ")
}

/// A backend by name, if it exists and can run here.
fn parse_backend(name: &str) -> Result<Backend, String> {
    let wanted = name.to_ascii_lowercase();
    let Ok(backend) = wanted.parse::<Backend>() else {
        return Err(format!(
            "--backend: unknown backend `{name}`; known: {}",
            names(Backend::ALL.into_iter())
        ));
    };
    if !backend.is_available() {
        let why = if backend.is_compiled() {
            "this CPU lacks its instruction set"
        } else {
            "it is not compiled into this build for this target"
        };
        return Err(format!(
            "--backend: `{backend}` is not available here ({why}); available: {}",
            names(Backend::available())
        ));
    }
    Ok(backend)
}

/// A fingerprint of one skinned frame.
struct Checksum {
    /// Sum of all position components, in f64.
    sum: f64,
    /// FNV-1a over the bits of every position and normal component, plane by plane.
    hash: u64,
}

fn checksum(positions: Vec3Planes<'_>, normals: Vec3Planes<'_>) -> Checksum {
    let sum = positions.planes().iter().flat_map(|p| p.iter()).map(|&v| f64::from(v)).sum();
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    for plane in positions.planes().into_iter().chain(normals.planes()) {
        for &v in plane {
            for byte in v.to_bits().to_le_bytes() {
                hash = (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    Checksum { sum, hash }
}

fn median(times: &mut [Duration]) -> Duration {
    times.sort_unstable();
    times.get(times.len() / 2).copied().unwrap_or_default()
}

/// `12345678` → `"12,345,678"`.
fn thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::with_capacity(s.len() + s.len() / 3);
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// A distinct colour per joint (golden-ratio hues), sRGB.
fn joint_color(j: usize) -> Vec3 {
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

/// Every vertex's joint colours blended by its weights: a picture of the skin weights.
fn weight_colors(influences: &Influences<'_, u8, f32>) -> Vec<Vec3> {
    (0..influences.len())
        .map(|v| {
            (0..influences.slots())
                .filter_map(|k| influences.get(v, k))
                .map(|(j, w)| joint_color(usize::from(j)) * w)
                .sum()
        })
        .collect()
}

/// Range of `|posed edge| / |rest edge|` over all triangle edges, and whether every
/// output value is finite: a check for exploding or collapsing vertices.
fn edge_stretch(
    rest: Vec3Planes<'_>,
    posed: Vec3Planes<'_>,
    triangles: &[[u32; 3]],
) -> (f32, f32, bool) {
    let finite = posed.planes().iter().all(|p| p.iter().all(|v| v.is_finite()));
    let (mut lo, mut hi) = (f32::INFINITY, 0.0f32);
    let get = |s: Vec3Planes<'_>, i: u32| s.get(i as usize).unwrap_or(Vec3::ZERO);
    for t in triangles {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            let r = get(rest, a).distance(get(rest, b));
            if r > 1e-5 {
                let ratio = get(posed, a).distance(get(posed, b)) / r;
                lo = lo.min(ratio);
                hi = hi.max(ratio);
            }
        }
    }
    (lo, hi, finite)
}

fn run(args: &Args) -> Result<(), Box<dyn Error>> {
    let started = Instant::now();
    let ch = character::build()?;
    let build_time = started.elapsed();
    let body = ArticulatedBody::new(&ch.parents, &ch.pivots)?;
    let influences = ch.influences.view();
    // Compacted once at load time: each vertex's non-zero influences first, so the frame
    // loop blends only the slots a 16-vertex group uses (`skin_compact`).
    let compact = CompactBuffer::new(&influences);
    let compacted = compact.view();
    let input = SkinInput::new(ch.positions.planes()).with_normals(ch.normals.planes());
    let (vertices, joints) = (influences.len(), body.joint_count());
    let options = SkinOptions::default();
    let backend = args.backend.unwrap_or_else(Backend::detect);

    // Everything the frame loop touches is allocated here, once.
    let mut omega = vec![Vec3A::ZERO; joints];
    let mut world = vec![Affine3A::IDENTITY; joints];
    let mut palette = vec![JointMatrix::IDENTITY; joints];
    let mut dq_palette = vec![DualQuat::IDENTITY; joints];
    let mut out_pos = Vec3Buffer::zeroed(vertices);
    let mut out_nrm = Vec3Buffer::zeroed(vertices);
    let mut skin_times = Vec::with_capacity(args.frames);
    let mut palette_times = Vec::with_capacity(args.frames);
    {
        let mut output = SkinOutput::new(out_pos.planes_mut()).with_normals(out_nrm.planes_mut());
        for frame in 0..args.frames {
            let root = walk::pose(&ch.rig, frame as f32 / FPS, &mut omega);
            let t0 = Instant::now();
            body.compute_palette(&omega, root, &mut world, &mut palette)?;
            if args.dqs {
                skinning::dual_quats_from_matrices(&palette, &mut dq_palette)?;
            }
            let t1 = Instant::now();
            match (args.backend, args.dqs) {
                (Some(b), false) => {
                    b.skin_compact(&palette, &compacted, &input, &mut output, options)?
                }
                (Some(b), true) => {
                    b.skin_compact(&dq_palette, &compacted, &input, &mut output, options)?
                }
                (None, false) => {
                    skinning::skin_compact(&palette, &compacted, &input, &mut output, options)?
                }
                (None, true) => {
                    skinning::skin_compact(&dq_palette, &compacted, &input, &mut output, options)?
                }
            }
            let t2 = Instant::now();
            palette_times.push(t1 - t0);
            skin_times.push(t2 - t1);
        }
    }
    let loop_time = started.elapsed() - build_time;
    let (posed_pos, posed_nrm) = (out_pos.planes(), out_nrm.planes());
    let sum = checksum(posed_pos, posed_nrm);
    let (stretch_lo, stretch_hi, finite) = edge_stretch(input.positions, posed_pos, &ch.triangles);

    // The same last frame on every backend that can run here must give the same bits.
    let mut check_pos = Vec3Buffer::zeroed(vertices);
    let mut check_nrm = Vec3Buffer::zeroed(vertices);
    let mut mismatches = Vec::new();
    for b in Backend::available() {
        let mut output =
            SkinOutput::new(check_pos.planes_mut()).with_normals(check_nrm.planes_mut());
        if args.dqs {
            b.skin_compact(&dq_palette, &compacted, &input, &mut output, options)?;
        } else {
            b.skin_compact(&palette, &compacted, &input, &mut output, options)?;
        }
        if checksum(check_pos.planes(), check_nrm.planes()).hash != sum.hash {
            mismatches.push(b.name());
        }
    }
    // The compacted path against the plain one on all slots: equal values (`==`, the
    // compaction contract; only the sign of a zero may differ).
    let plain_equal = {
        let mut output =
            SkinOutput::new(check_pos.planes_mut()).with_normals(check_nrm.planes_mut());
        if args.dqs {
            backend.skin(&dq_palette, &influences, &input, &mut output, options)?;
        } else {
            backend.skin(&palette, &influences, &input, &mut output, options)?;
        }
        let eq = |a: Vec3Planes<'_>, b: Vec3Planes<'_>| a.planes() == b.planes();
        eq(check_pos.planes(), posed_pos) && eq(check_nrm.planes(), posed_nrm)
    };

    // Files: the last frame as OBJ and as a picture next to the rest pose.
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create output directory {}: {e}", args.out.display()))?;
    let stem = args.out.join("skinning-demo");
    let obj = stem.with_extension("obj");
    let last = args.frames - 1;
    let comment = format!(
        "skinning demo: frame {last} (t = {:.3} s) of a procedural walk, skinned with {backend}",
        last as f32 / FPS
    );
    output::write_obj(&obj, &comment, posed_pos, posed_nrm, &ch.triangles)
        .map_err(|e| format!("cannot write {}: {e}", obj.display()))?;
    let render_start = Instant::now();
    let rest_colors = weight_colors(&influences);
    let image = raster::render(
        IMAGE_SIZE.0,
        IMAGE_SIZE.1,
        &[
            raster::Mesh {
                positions: input.positions,
                normals: ch.normals.planes(),
                albedo: &rest_colors,
                triangles: &ch.triangles,
            },
            raster::Mesh {
                positions: posed_pos,
                normals: posed_nrm,
                albedo: &ch.albedo,
                triangles: &ch.triangles,
            },
        ],
    );
    let (image, thinnest) = with_twisted_limbs(image, backend)?;
    let picture = output::write_image(&stem, &image)
        .map_err(|e| format!("cannot write the picture next to {}: {e}", stem.display()))?;
    let render_time = render_start.elapsed();

    // The report.
    let skin = median(&mut skin_times);
    let pal = median(&mut palette_times);
    let nonzero = (0..vertices)
        .map(|v| {
            (0..influences.slots())
                .filter(|&k| influences.get(v, k).is_some_and(|(_, w)| w > 0.0))
                .count()
        })
        .sum::<usize>() as f64
        / vertices.max(1) as f64;
    let chosen = if args.backend.is_some() { "forced by --backend" } else { "detected" };
    let method = if args.dqs { "dual quaternion skinning" } else { "linear blend skinning" };
    println!("skinning demo: {method} of a procedural walking character");
    println!(
        "  character    {} vertices, {} triangles, {joints} joints (built in {:.0} ms)",
        thousands(vertices),
        thousands(ch.triangles.len()),
        build_time.as_secs_f64() * 1e3
    );
    let h = compacted.histogram();
    println!(
        "  influences   {} per vertex (u8 joints, f32 weights; {nonzero:.2} non-zero on average: {} vertices with 1 / 2 / 3 / 4)",
        influences.slots(),
        (1..=influences.slots()).map(|c| thousands(h[c])).collect::<Vec<_>>().join(" / ")
    );
    println!(
        "  compacted    {:.2} slots blended per vertex of {} (16-vertex groups take their largest count)",
        compacted.blended_influences() as f64 / vertices.max(1) as f64,
        influences.slots()
    );
    println!(
        "  animation    {} frames at {FPS} fps ({:.2} s, walk cycle {} s), loop {:.0} ms",
        args.frames,
        args.frames as f32 / FPS,
        walk::CYCLE,
        loop_time.as_secs_f64() * 1e3
    );
    println!(
        "  backend      {backend} ({} lane{}, {chosen}; available: {})",
        backend.lanes(),
        if backend.lanes() == 1 { "" } else { "s" },
        names(Backend::available())
    );
    println!(
        "  skinning     positions + normals: {:.3} ms/frame median -> {:.1} M vertices/s",
        skin.as_secs_f64() * 1e3,
        vertices as f64 / skin.as_secs_f64().max(1e-12) / 1e6
    );
    println!(
        "  palette      {:.2} us/frame median ({joints} joints, compute_palette{})",
        pal.as_secs_f64() * 1e6,
        if args.dqs { " + dual_quats_from_matrices" } else { "" }
    );
    println!(
        "  last frame   #{last}: edge length posed/rest {stretch_lo:.2}..{stretch_hi:.2}, {}",
        if finite { "all values finite" } else { "NON-FINITE VALUES" }
    );
    println!(
        "  checksum     positions sum {:.6}, fnv1a(positions, normals) {:016x}",
        sum.sum, sum.hash
    );
    if mismatches.is_empty() {
        println!("  cross-check  bit-identical on {}", names(Backend::available()));
    } else {
        println!("  cross-check  MISMATCH on {}", mismatches.join(", "));
    }
    println!(
        "  compaction   skin_compact {} skin on all slots ({backend}, last frame)",
        if plain_equal { "==" } else { "DIFFERS FROM" }
    );
    println!("  wrote        {}", obj.display());
    println!(
        "               {} ({}x{}, left: rest pose coloured by skin weights, right: frame {last}; rendered in {:.0} ms)",
        picture.display(),
        image.width,
        image.height,
        render_time.as_secs_f64() * 1e3
    );
    println!(
        "               below: a limb twisted 180°, thinnest ring LBS {:.1} % / DQS {:.1} % of the rest radius",
        thinnest.0 * 100.0,
        thinnest.1 * 100.0
    );
    if !mismatches.is_empty() {
        return Err("backends disagree on the last frame".into());
    }
    if !plain_equal {
        return Err("skin_compact and skin disagree on the last frame".into());
    }
    if !finite {
        return Err("the skinned mesh has non-finite values".into());
    }
    Ok(())
}

/// The character's picture with the twisted-limb strip below it: LBS on the left, DQS
/// on the right (the same limb, the same two joints). Returns the picture and the
/// thinnest ring of each, relative to the rest radius.
fn with_twisted_limbs(
    image: raster::Image,
    backend: Backend,
) -> Result<(raster::Image, (f32, f32)), Box<dyn Error>> {
    let limb = twist::limb(joint_color);
    let (matrices, dq) = twist::palettes()?;
    let [j0, j1] = &limb.joints;
    let [w0, w1] = &limb.weights;
    let infl = Influences::new(&[j0, j1], &[w0, w1], 2, WeightSumPolicy::DEFAULT)?;
    let input = SkinInput::new(limb.positions.planes()).with_normals(limb.normals.planes());
    let n = infl.len();
    let (mut lp, mut ln) = (Vec3Buffer::zeroed(n), Vec3Buffer::zeroed(n));
    let (mut dp, mut dn) = (Vec3Buffer::zeroed(n), Vec3Buffer::zeroed(n));
    let o = SkinOptions::default();
    let mut out = SkinOutput::new(lp.planes_mut()).with_normals(ln.planes_mut());
    backend.skin(&matrices, &infl, &input, &mut out, o)?;
    let mut out = SkinOutput::new(dp.planes_mut()).with_normals(dn.planes_mut());
    backend.skin(&dq, &infl, &input, &mut out, o)?;
    let mesh = |positions, normals| raster::Mesh {
        positions,
        normals,
        albedo: &limb.albedo,
        triangles: &limb.triangles,
    };
    let strip = raster::render(
        image.width,
        TWIST_HEIGHT,
        &[mesh(lp.planes(), ln.planes()), mesh(dp.planes(), dn.planes())],
    );
    let thinnest = (twist::thinnest_ring(lp.planes()), twist::thinnest_ring(dp.planes()));
    let mut rgb = image.rgb;
    rgb.extend_from_slice(&strip.rgb);
    Ok((raster::Image { width: image.width, height: image.height + TWIST_HEIGHT, rgb }, thinnest))
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(Some(args)) => args,
        Ok(None) => return ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
