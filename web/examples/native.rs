//! The page's numbers from a native build of the same library: the checksums every
//! backend this CPU runs gives for a frame (the browser test compares the wasm modules'
//! against them), and with `--bench` the native throughput on the benchmark scene.
//!
//! ```text
//! cargo run --manifest-path web/Cargo.toml --release --example native -- [options]
//!
//!   --frame F      the character's (and the glTF file's) frame, F/60 s (default 30)
//!   --seed S       the benchmark scene's seed, decimal or 0x-hex (default the benches')
//!   --vertices N   the benchmark scene's vertex count (default 10000)
//!   --gltf FILE    also a .glb / .gltf file (embedded buffers) at the same frame
//!   --bench        time every backend on the scene and the character (--release!)
//!   --rounds R     benchmark rounds, alternating backends, medians (default 21)
//! ```
//!
//! Prints one JSON object.
//!
//! # One math library on both sides
//!
//! The skinning kernel is bit-exact everywhere, but the inputs the page skins are made
//! with transcendental functions: the demo's character (`examples/demo/character.rs`)
//! computes its skin weights with `f32::exp`, the walk cycle and the glTF sampling call
//! `sin`, `cos` and `acos`. Through `std` those are the C library's on Linux (glibc) and
//! Rust's `libm` on wasm32, and the two round differently in the last bit (glibc's
//! `expf` and `libm::expf` disagree on one `f32` in ten of [−20, 0]): the character's
//! weights, and so its checksum, would differ before the kernel ran. So this binary
//! defines the C math functions those calls reach ([`libm_calls`]) and forwards them to
//! the `libm` crate, the code wasm32's `std` runs; an executable's own definitions take
//! precedence over the shared C library's. [`check_libm_calls`] proves at start-up that
//! the calls arrive there, and `.ci/web` checks that the binary imports no math symbol
//! from glibc.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use skinning::Backend;
use skinning_web::{BenchScene, Figure, hex};

const USAGE: &str = "usage: native [--frame F] [--seed S] [--vertices N] [--gltf FILE] \
                     [--bench] [--rounds R]";

struct Args {
    frame: f64,
    seed: u64,
    vertices: usize,
    gltf: Option<String>,
    bench: bool,
    rounds: usize,
}

fn parse_seed(s: &str) -> Option<u64> {
    match s.strip_prefix("0x") {
        Some(h) => u64::from_str_radix(h, 16).ok(),
        None => s.parse().ok(),
    }
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        frame: 30.0,
        seed: skinning_web::BENCH_SEED,
        vertices: 10_000,
        gltf: None,
        bench: false,
        rounds: 21,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--frame" => a.frame = value()?.parse().map_err(|e| format!("--frame: {e}"))?,
            "--seed" => a.seed = parse_seed(&value()?).ok_or("--seed: not a u64")?,
            "--vertices" => {
                a.vertices = value()?.parse().map_err(|e| format!("--vertices: {e}"))?
            }
            "--gltf" => a.gltf = Some(value()?),
            "--rounds" => a.rounds = value()?.parse().map_err(|e| format!("--rounds: {e}"))?,
            "--bench" => a.bench = true,
            "-h" | "--help" => return Err(USAGE.to_owned()),
            other => return Err(format!("unknown argument `{other}`\n{USAGE}")),
        }
    }
    Ok(a)
}

/// `"name":"hex"` for every available backend.
fn checksums(mut skin: impl FnMut(Backend) -> Result<u64, String>) -> Result<String, String> {
    let mut parts = Vec::new();
    for b in Backend::available() {
        parts.push(format!(r#""{b}":"{}""#, hex(skin(b)?)));
    }
    Ok(format!("{{{}}}", parts.join(",")))
}

/// The CPU as /proc/cpuinfo names it (model name, family, model).
fn cpu() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let field = |name: &str| {
        info.lines()
            .find(|l| l.split(':').next().is_some_and(|k| k.trim() == name))
            .and_then(|l| l.split_once(':'))
            .map_or(String::new(), |(_, v)| v.trim().to_owned())
    };
    format!("{} (family {}, model {})", field("model name"), field("cpu family"), field("model"))
        .replace('"', "'")
}

/// Median M vertices/s of each backend: `rounds` rounds, each timing every backend once
/// in turn (so drift hits all alike) for at least 20 ms.
fn bench(
    vertices: usize,
    rounds: usize,
    mut run: impl FnMut(Backend) -> Result<(), String>,
) -> Result<String, String> {
    let backends: Vec<Backend> = Backend::available().collect();
    // Calibrate: repetitions for ≥ 20 ms a sample.
    let mut reps = Vec::new();
    for &b in &backends {
        let mut n = 1u32;
        loop {
            let t = Instant::now();
            for _ in 0..n {
                run(b)?;
            }
            if t.elapsed() >= Duration::from_millis(20) || n >= 1 << 20 {
                break;
            }
            n *= 2;
        }
        reps.push(n);
    }
    let mut rates = vec![Vec::new(); backends.len()];
    for _ in 0..rounds.max(1) {
        for (i, &b) in backends.iter().enumerate() {
            let t = Instant::now();
            for _ in 0..reps[i] {
                run(b)?;
            }
            let s = t.elapsed().as_secs_f64();
            rates[i].push(vertices as f64 * f64::from(reps[i]) / s / 1e6);
        }
    }
    let parts: Vec<String> = backends
        .iter()
        .zip(&mut rates)
        .map(|(b, r)| {
            r.sort_by(f64::total_cmp);
            format!(r#""{b}":{:.1}"#, r[r.len() / 2])
        })
        .collect();
    Ok(format!("{{{}}}", parts.join(",")))
}

fn run(a: &Args) -> Result<String, String> {
    let e = |e: skinning::Error| e.to_string();
    let mut out = Vec::new();
    let names: Vec<String> = Backend::available().map(|b| format!("\"{b}\"")).collect();
    out.push(format!(r#""cpu":"{}""#, cpu()));
    out.push(format!(r#""detected":"{}","backends":[{}]"#, Backend::detect(), names.join(",")));
    out.push(format!(r#""frame":{},"seed":"{:#x}""#, a.frame, a.seed));

    let mut character = Figure::character()?;
    character.pose(a.frame)?;
    let sums = checksums(|b| {
        character.skin(Some(b)).map_err(e)?;
        Ok(character.checksum())
    })?;
    out.push(format!(
        r#""character":{{"vertices":{},"checksums":{sums}}}"#,
        character.vertex_count()
    ));

    let mut scene = BenchScene::new(a.vertices, a.seed).map_err(e)?;
    let sums = checksums(|b| {
        scene.skin(Some(b)).map_err(e)?;
        Ok(scene.checksum())
    })?;
    out.push(format!(r#""scene":{{"vertices":{},"checksums":{sums}}}"#, scene.len()));

    if let Some(path) = &a.gltf {
        let bytes = std::fs::read(path).map_err(|err| format!("{path}: {err}"))?;
        let mut g = Figure::gltf(&bytes).map_err(|err| format!("{path}: {err}"))?;
        g.pose(a.frame)?;
        let sums = checksums(|b| {
            g.skin(Some(b)).map_err(e)?;
            Ok(g.checksum())
        })?;
        let file = path.replace(['"', '\\'], "_");
        out.push(format!(
            r#""gltf":{{"file":"{file}","vertices":{},"checksums":{sums}}}"#,
            g.vertex_count()
        ));
    }

    if a.bench {
        let scene_rates =
            bench(scene.len(), a.rounds, |b| scene.skin(Some(b)).map_err(|err| err.to_string()))?;
        let character_rates = bench(character.vertex_count(), a.rounds, |b| {
            character.skin(Some(b)).map_err(|err| err.to_string())
        })?;
        out.push(format!(
            r#""bench":{{"rounds":{},"profile":"{}","scene":{scene_rates},"character":{character_rates}}}"#,
            a.rounds,
            if cfg!(debug_assertions) { "debug" } else { "release" }
        ));
    }
    Ok(format!("{{{}}}", out.join(",")))
}

/// The C math functions `std`'s float methods call on Linux, defined here so that they
/// run the `libm` crate (what wasm32's `std` calls) instead of glibc's.
///
/// `#[unsafe(no_mangle)]` is unsafe because it can define a symbol twice: that is the
/// intent here, and sound, since an ELF executable's definitions interpose on those of
/// the shared libraries it loads (every caller in the process gets these; glibc's own
/// internal calls use its private aliases). Each has the C signature of the function it
/// replaces.
#[cfg(not(target_arch = "wasm32"))]
#[allow(unsafe_code)]
mod libm_calls {
    /// `expf`.
    #[unsafe(no_mangle)]
    pub extern "C" fn expf(x: f32) -> f32 {
        libm::expf(x)
    }

    /// `sinf`.
    #[unsafe(no_mangle)]
    pub extern "C" fn sinf(x: f32) -> f32 {
        libm::sinf(x)
    }

    /// `cosf`.
    #[unsafe(no_mangle)]
    pub extern "C" fn cosf(x: f32) -> f32 {
        libm::cosf(x)
    }

    /// `sincosf`: LLVM fuses `sin(x)` and `cos(x)` into it; computed as the two calls
    /// wasm32 makes.
    ///
    /// # Safety
    /// `s` and `c` point to writable `f32`s (the C contract; LLVM passes stack slots).
    #[unsafe(no_mangle)]
    pub unsafe extern "C" fn sincosf(x: f32, s: *mut f32, c: *mut f32) {
        // SAFETY: the caller passes two valid, aligned, writable f32 locations (above).
        unsafe {
            *s = libm::sinf(x);
            *c = libm::cosf(x);
        }
    }

    /// `atan2f`.
    #[unsafe(no_mangle)]
    pub extern "C" fn atan2f(y: f32, x: f32) -> f32 {
        libm::atan2f(y, x)
    }

    /// `acosf`.
    #[unsafe(no_mangle)]
    pub extern "C" fn acosf(x: f32) -> f32 {
        libm::acosf(x)
    }

    /// `sin` (f64: the glTF rotation slerp).
    #[unsafe(no_mangle)]
    pub extern "C" fn sin(x: f64) -> f64 {
        libm::sin(x)
    }

    /// `cos` (f64).
    #[unsafe(no_mangle)]
    pub extern "C" fn cos(x: f64) -> f64 {
        libm::cos(x)
    }

    /// `sincos` (f64), as two calls.
    ///
    /// # Safety
    /// `s` and `c` point to writable `f64`s.
    #[unsafe(no_mangle)]
    pub unsafe extern "C" fn sincos(x: f64, s: *mut f64, c: *mut f64) {
        // SAFETY: the caller passes two valid, aligned, writable f64 locations (above).
        unsafe {
            *s = libm::sin(x);
            *c = libm::cos(x);
        }
    }

    /// `acos` (f64: the glTF rotation slerp).
    #[unsafe(no_mangle)]
    pub extern "C" fn acos(x: f64) -> f64 {
        libm::acos(x)
    }
}

/// Fails unless `std`'s float methods reach [`libm_calls`]: inputs where glibc and
/// `libm` round differently must give `libm`'s bits.
fn check_libm_calls() -> Result<(), String> {
    use std::hint::black_box;
    // Found by search: glibc's result differs from libm's at each of these.
    let (e, s) = (black_box(f32::from_bits(0xbbb8_27fa)), black_box(0.02728f32));
    let (sin, cos) = s.sin_cos();
    let ok = e.exp().to_bits() == libm::expf(e).to_bits()
        && s.sin().to_bits() == libm::sinf(s).to_bits()
        && (sin.to_bits(), cos.to_bits()) == (libm::sinf(s).to_bits(), libm::cosf(s).to_bits());
    if ok {
        Ok(())
    } else {
        Err("std's f32 math does not reach the libm crate: the checksums would not be \
             comparable with wasm's"
            .to_owned())
    }
}

fn main() -> ExitCode {
    if let Err(e) = check_libm_calls() {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(json) => {
            println!("{json}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
