//! A benchmark report a person can read: a compact version of the benchmark matrix in
//! one process, every engine (each backend this machine runs, `naive_glam`, `bandwidth`)
//! interleaved round by round so machine noise hits them alike, then a markdown table
//! (median, min–max, ratio to `naive_glam`, fraction of `bandwidth`), the issue's goals
//! checked against those numbers, and a plot of M vertices/s against vertex count.
//! Built through `benches/ozz-rs.sh` (nightly, `--cfg skinning_ozz_rs`) it also runs
//! `ozz_rs` (ozz-animation-rs) and adds a `× ozz_rs` column; the C++ ozz comparison is
//! `benches/ozz-cpp`.
//!
//! ```text
//! cargo run --release --example bench_report                 # ~2 minutes
//! cargo run --release --example bench_report -- --quick      # seconds (smoke run)
//! SKINNING_MODELS=../shared/models cargo run --release --example bench_report -- --real  # real characters only
//! cargo run --release --example bench_report -- --threads    # threads and bounds only
//! cargo run --release --example bench_report -- --values     # glam values and vertex buffers only
//! cargo run --release --example bench_report -- --dqs        # dual quaternions only
//! cargo run --release --example bench_report -- --rounds 31 --out target/report
//! benches/ozz-rs.sh run --release --example bench_report     # with ozz_rs (nightly)
//! ```
//! Writes `<out>/bench_report.md` and, natively, `<out>/bench_report.svg` (default
//! `<out>` is `target/bench_report`). On wasm32 (e.g. wasm32-wasip1 under Node) it
//! prints the table only.
//!
//! Inputs are the benchmarks' (`benches/common`): fixed seed, 64 joints with random
//! rigid motions, normalised random weights; every engine's output is checked against
//! the scalar backend before it is timed.

use std::fmt::Write as _;
use std::time::Instant;

#[cfg(not(target_arch = "wasm32"))]
#[allow(dead_code)] // the report uses the mesh only
#[path = "demo/character.rs"]
mod character;
#[path = "../benches/common/mod.rs"]
mod common;
use common::{Engine, Outputs, Scene, Streams};
use skinning::{Backend, JointIndex, Weight};

/// One row group of the report: a scene shape and the streams skinned.
#[derive(Clone, Copy)]
struct Config {
    n: usize,
    slots: usize,
    streams: Streams,
    quantised: bool,
}

impl Config {
    fn label(&self) -> String {
        let q = if self.quantised { ", u8+u16n" } else { "" };
        format!("{} verts, K={}, {}{q}", thousands(self.n), self.slots, self.streams.label())
    }
}

impl Streams {
    fn label(self) -> &'static str {
        match self {
            Streams::P => "P",
            Streams::Pn => "P+N",
            Streams::Pnt => "P+N+T",
        }
    }
}

/// Per-call times of one engine in one configuration, seconds.
struct Series {
    engine: Engine,
    times: Vec<f64>,
}

impl Series {
    fn sorted(&self) -> Vec<f64> {
        let mut t = self.times.clone();
        t.sort_by(f64::total_cmp);
        t
    }
    /// Median, fastest and slowest in M vertices/s.
    fn rates(&self, n: usize) -> (f64, f64, f64) {
        let t = self.sorted();
        let m = n as f64 / 1e6;
        (m / t[t.len() / 2], m / t[t.len() - 1], m / t[0])
    }
}

struct Results {
    config: Config,
    series: Vec<Series>,
}

impl Results {
    fn median(&self, e: Engine) -> Option<f64> {
        self.series.iter().find(|s| s.engine == e).map(|s| s.rates(self.config.n).0)
    }
    fn best_backend(&self) -> Option<(Engine, f64)> {
        self.series
            .iter()
            .filter(|s| matches!(s.engine, Engine::Crate(_)))
            .map(|s| (s.engine, s.rates(self.config.n).0))
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }
}

fn measure<J: JointIndex, W: Weight>(
    config: Config,
    scene: &Scene<J, W>,
    engines: &[Engine],
    rounds: usize,
) -> Results {
    let mut out = Outputs::new(config.n);
    // Check every engine once, and size each sample to about 2 ms of work so timer
    // resolution does not matter; out-of-cache sizes still take one call per sample.
    // Each engine is warmed up for about 50 ms before its calibration call: on wasm32 a
    // runtime such as Node first runs every function through its baseline compiler and
    // swaps in the optimised code only once the function is hot, and each
    // configuration reaches its own kernel instance, so without this the first rounds
    // (and the calibration) measured baseline code (the 10k K=4 P+N scalar figure of
    // an earlier report was 3× below its own 1k and 100k ones).
    let mut reps = Vec::new();
    for &e in engines {
        scene.check(e, config.streams);
        let warm = Instant::now();
        while warm.elapsed().as_secs_f64() < 0.05 {
            scene.run(e, config.streams, std::hint::black_box(&mut out));
        }
        let t = Instant::now();
        scene.run(e, config.streams, &mut out);
        let once = t.elapsed().as_secs_f64().max(1e-7);
        reps.push(((2e-3 / once) as usize).clamp(1, 10_000));
    }
    let mut series: Vec<Series> =
        engines.iter().map(|&engine| Series { engine, times: Vec::new() }).collect();
    for _ in 0..rounds {
        for (s, &r) in series.iter_mut().zip(&reps) {
            let t = Instant::now();
            for _ in 0..r {
                scene.run(s.engine, config.streams, std::hint::black_box(&mut out));
            }
            s.times.push(t.elapsed().as_secs_f64() / r as f64);
        }
    }
    Results { config, series }
}

fn run_config(c: Config, engines: &[Engine], rounds: usize) -> Results {
    let engines: Vec<Engine> = engines.iter().copied().filter(|e| e.supports(c.streams)).collect();
    let engines = &engines[..];
    if c.quantised {
        let engines: Vec<Engine> =
            engines.iter().copied().filter(|e| e.takes_quantised()).collect();
        measure(c, &common::scene_quantised(c.n, c.slots, 64), &engines, rounds)
    } else {
        measure(c, &common::scene(c.n, c.slots, 64), engines, rounds)
    }
}

/// ozz_rs when this build has it.
#[cfg(skinning_ozz_rs)]
fn ozz_rs() -> Option<Engine> {
    Some(Engine::OzzRs)
}
#[cfg(not(skinning_ozz_rs))]
fn ozz_rs() -> Option<Engine> {
    None
}

fn thousands(n: usize) -> String {
    match n {
        n if n >= 1_000_000 && n % 1_000_000 == 0 => format!("{}M", n / 1_000_000),
        n if n >= 1_000 && n % 1_000 == 0 => format!("{}k", n / 1_000),
        n => n.to_string(),
    }
}

fn table(results: &[Results]) -> String {
    let mut s = String::new();
    let ozz = ozz_rs();
    let (ozz_head, ozz_rule) = if ozz.is_some() { (" × ozz_rs |", "---:|") } else { ("", "") };
    let _ = writeln!(
        s,
        "| configuration | engine | median M verts/s | min–max | × naive_glam |{ozz_head} % of bandwidth |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|{ozz_rule}---:|");
    for r in results {
        let glam = r.median(Engine::NaiveGlam);
        let bw = r.median(Engine::Bandwidth);
        let oz = ozz.and_then(|e| r.median(e));
        for ser in &r.series {
            let (med, lo, hi) = ser.rates(r.config.n);
            let x = glam.map_or("–".into(), |g| format!("{:.2}", med / g));
            let xo = match (ozz, oz) {
                (None, _) => String::new(),
                (Some(_), None) => " – |".into(),
                (Some(_), Some(o)) => format!(" {:.2} |", med / o),
            };
            let pct = match (ser.engine, bw) {
                (Engine::Bandwidth, _) | (_, None) => "–".into(),
                (_, Some(b)) => format!("{:.0} %", 100.0 * med / b),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {med:.1} | {lo:.1}–{hi:.1} | {x} |{xo} {pct} |",
                r.config.label(),
                ser.engine.name()
            );
        }
    }
    s
}

/// The goals of issue 4, evaluated on this run's numbers (the ozz ones against ozz_rs in
/// the same run, when it is built in; the C++ ozz is `benches/ozz-cpp`'s table).
fn goals(results: &[Results]) -> String {
    let find = |n, slots, streams, quantised| {
        results.iter().find(|r| {
            let c = r.config;
            c.n == n && c.slots == slots && c.streams == streams && c.quantised == quantised
        })
    };
    let mut s = String::from("| goal | measured | met |\n|---|---|---|\n");
    let mut row = |goal: String, measured: String, met: bool| {
        let _ = writeln!(s, "| {goal} | {measured} | {} |", if met { "yes" } else { "**no**" });
    };
    if let Some(r) = find(10_000, 4, Streams::Pn, false)
        && let (Some((e, best)), Some(g)) = (r.best_backend(), r.median(Engine::NaiveGlam))
    {
        let x = best / g;
        row(
            "10k, K=4, P+N: best backend ≥ 3× naive_glam".into(),
            format!("{} {best:.0} M/s = {x:.2}× naive_glam ({g:.0})", e.name()),
            x >= 3.0,
        );
    }
    for (n, need) in [(1_000_000usize, 0.95), (100_000, 0.90)] {
        if let Some(r) = find(n, 4, Streams::Pn, false)
            && let (Some((e, best)), Some(b)) = (r.best_backend(), r.median(Engine::Bandwidth))
        {
            row(
                format!("{}, K=4, P+N: ≥ {:.0} % of bandwidth", thousands(n), need * 100.0),
                format!("{} {best:.0} M/s = {:.0} % of {b:.0}", e.name(), 100.0 * best / b),
                best / b >= need,
            );
        }
    }
    // The same backend on page-aligned planes against the crate's staggered buffers.
    for n in [10_000usize, 100_000, 1_000_000] {
        let b = Backend::detect();
        if let Some(r) = find(n, 4, Streams::Pn, false)
            && let (Some(st), Some(al)) =
                (r.median(Engine::Crate(b)), r.median(Engine::PageAligned(b)))
        {
            row(
                format!("{}, K=4, P+N: page-aligned planes ≥ 0.95× staggered", thousands(n)),
                format!("{} {al:.0} vs {st:.0} M/s = {:.2}×", b.name(), al / st),
                al / st >= 0.95,
            );
        }
    }
    // Quantised influences move fewer bytes: at least level in cache, ahead out of it.
    for (n, need) in [(10_000usize, 1.0), (1_000_000, 1.15)] {
        if let (Some(f), Some(q)) = (find(n, 4, Streams::Pn, false), find(n, 4, Streams::Pn, true))
            && let (Some((_, bf)), Some((_, bq))) = (f.best_backend(), q.best_backend())
        {
            row(
                format!(
                    "{}, K=4, P+N: u8 joints + u16n weights ≥ {need:.2}× u16 + f32",
                    thousands(n)
                ),
                format!("{bq:.0} vs {bf:.0} M/s = {:.2}×", bq / bf),
                bq / bf >= need,
            );
        }
    }
    // Against ozz-animation-rs measured in this run (the C++ ozz: benches/ozz-cpp).
    if let Some(ozz) = ozz_rs() {
        let cells = [
            (10_000, 4, Streams::Pn),
            (100_000, 4, Streams::Pn),
            (1_000_000, 4, Streams::Pn),
            (10_000, 1, Streams::P),
            (10_000, 8, Streams::Pn),
        ];
        for (n, slots, streams) in cells {
            if let Some(r) = find(n, slots, streams, false)
                && let (Some((e, best)), Some(o)) = (r.best_backend(), r.median(ozz))
            {
                row(
                    format!("{}, K={slots}, {}: faster than ozz_rs", thousands(n), streams.label()),
                    format!("{} {best:.0} M/s = {:.2}× ozz_rs ({o:.0})", e.name(), best / o),
                    best > o,
                );
            }
        }
    }
    s
}

#[cfg(not(target_arch = "wasm32"))]
fn plot(results: &[Results], path: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    let curve: Vec<&Results> = results
        .iter()
        .filter(|r| r.config.slots == 4 && r.config.streams == Streams::Pn && !r.config.quantised)
        .collect();
    let engines: Vec<Engine> =
        curve.first().map(|r| r.series.iter().map(|s| s.engine).collect()).unwrap_or_default();
    let (mut lo, mut hi) = (f64::MAX, 0f64);
    for r in &curve {
        for s in &r.series {
            let (m, ..) = s.rates(r.config.n);
            lo = lo.min(m);
            hi = hi.max(m);
        }
    }
    let (nlo, nhi) = curve
        .iter()
        .fold((f64::MAX, 0f64), |(a, b), r| (a.min(r.config.n as f64), b.max(r.config.n as f64)));
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Skinning throughput, K = 4 influences, positions + normals", ("sans-serif", 20))
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(
            (nlo * 0.8..nhi * 1.25).log_scale(),
            (lo * 0.7..hi * 1.4).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc("vertices per call")
        .y_desc("M vertices / s (median)")
        .x_label_formatter(&|v| thousands(v.round() as usize))
        .draw()?;
    for (i, &e) in engines.iter().enumerate() {
        let pts: Vec<(f64, f64)> = curve
            .iter()
            .filter_map(|r| {
                r.series
                    .iter()
                    .find(|s| s.engine == e)
                    .map(|s| (r.config.n as f64, s.rates(r.config.n).0))
            })
            .collect();
        let color = Palette99::pick(i).to_rgba();
        let style = if matches!(e, Engine::Crate(_)) {
            color.stroke_width(3)
        } else {
            color.stroke_width(1)
        };
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), style))?
            .label(e.name())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(3)));
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// A real character's mesh and influences as stored, for the "real characters" section.
#[cfg(not(target_arch = "wasm32"))]
struct Character {
    name: String,
    pos: Vec<glam::Vec3>,
    nrm: Vec<glam::Vec3>,
    /// `slots` (joint, weight) pairs per vertex.
    infl: Vec<(u16, f32)>,
    slots: usize,
    joints: usize,
}

/// The demo's procedural character, and the first skinned primitive of every `.glb` in
/// `SKINNING_MODELS` (third-party models, never committed; absent: only the demo).
#[cfg(not(target_arch = "wasm32"))]
fn characters() -> Result<Vec<Character>, Box<dyn std::error::Error>> {
    let demo = character::build()?;
    let v = demo.influences.view();
    let n = v.len();
    let infl = (0..n)
        .flat_map(|i| (0..v.slots()).map(move |k| (i, k)))
        .map(|(i, k)| v.get(i, k).map(|(j, w)| (u16::from(j), w)).ok_or("in range"))
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = vec![Character {
        name: "demo character".into(),
        pos: demo.positions.to_vec3(),
        nrm: demo.normals.to_vec3(),
        infl,
        slots: v.slots(),
        joints: demo.parents.len(),
    }];
    let Some(dir) = std::env::var_os("SKINNING_MODELS") else {
        eprintln!("real characters: SKINNING_MODELS is not set, only the demo character");
        return Ok(out);
    };
    let mut files: Vec<_> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "glb"))
        .collect();
    files.sort();
    for path in files {
        let g = gltf::Gltf::from_slice(&std::fs::read(&path)?)?;
        let blob = g.blob.as_deref().ok_or("GLB without a BIN chunk")?;
        let joints = g.skins().next().map_or(0, |s| s.joints().count());
        for prim in g.meshes().flat_map(|m| m.primitives().collect::<Vec<_>>()) {
            let r = prim.reader(|_| Some(blob));
            let (Some(p), Some(j), Some(w)) =
                (r.read_positions(), r.read_joints(0), r.read_weights(0))
            else {
                continue;
            };
            let pos: Vec<glam::Vec3> = p.map(glam::Vec3::from).collect();
            let nrm: Vec<glam::Vec3> = match r.read_normals() {
                Some(n) => n.map(glam::Vec3::from).collect(),
                None => vec![glam::Vec3::Y; pos.len()],
            };
            // Scaled to sum to one as glTF requires (CesiumMan's stored sums are not),
            // which keeps every zero weight zero.
            let infl = j
                .into_u16()
                .zip(w.into_f32())
                .flat_map(|(j, w)| {
                    let sum: f32 = w.iter().sum();
                    (0..4).map(move |k| (j[k], if sum > 0.0 { w[k] / sum } else { w[k] }))
                })
                .collect();
            let name =
                path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            out.push(Character { name, pos, nrm, infl, slots: 4, joints });
            break;
        }
    }
    Ok(out)
}

/// Median over rounds of `a`'s rate ÷ `b`'s rate in the same round.
#[cfg(not(target_arch = "wasm32"))]
fn round_ratio(r: &Results, a: Engine, b: Engine) -> Option<f64> {
    let ta = &r.series.iter().find(|s| s.engine == a)?.times;
    let tb = &r.series.iter().find(|s| s.engine == b)?.times;
    let mut q: Vec<f64> = ta.iter().zip(tb).map(|(a, b)| b / a).collect();
    q.sort_by(f64::total_cmp);
    Some(q[q.len() / 2])
}

/// The "threads and bounds" section (issue 13): `skin` against `par_skin` (every core)
/// at 100k and 1M, and against `skin` with the box of the positions at 10k and 1M;
/// K = 4, P+N, the detected backend. `bandwidth` (the same bytes moved, no arithmetic,
/// one thread) is the memory bound the scaling model in BENCHMARKS.md starts from, and
/// `bandwidth, every core` the same split over every core: `par_skin`'s own ceiling.
#[cfg(not(target_arch = "wasm32"))]
fn threads_and_bounds(rounds: usize, quick: bool) -> String {
    let best = Backend::detect();
    let plain = Engine::Crate(best);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Backend {}; {cores} cores (rayon's pool); K=4, P+N. Median M vertices/s; ratios are medians \
         of per-round ratios. The last column is the engine's rate ÷ the rate of `bandwidth` on as many \
         threads (one for `skin`, every core for `par_skin`); `bandwidth, every core` ÷ `bandwidth` \
         is how far the memory system itself scales.\n\n| vertices | engine | M/s | ÷ `skin` (1 thread) | ÷ bandwidth (same threads) |\n|---:|---|---:|---:|---:|",
        best.name()
    );
    let sizes: &[(usize, bool)] = if quick {
        &[(10_000, true), (10_000, false)]
    } else {
        &[(10_000, true), (100_000, false), (1_000_000, false), (1_000_000, true), (10_000, false)]
    };
    for &(n, bounds) in sizes {
        let other = if bounds { Engine::Bounded(best) } else { Engine::Parallel(best) };
        let c = Config { n, slots: 4, streams: Streams::Pn, quantised: false };
        let (one, all) = (Engine::Bandwidth, Engine::ParallelBandwidth);
        let engines: &[Engine] =
            if bounds { &[plain, other, one] } else { &[plain, other, one, all] };
        let r = run_config(c, engines, rounds);
        let q = |a, b| round_ratio(&r, a, b).unwrap_or(f64::NAN);
        let rows: &[(Engine, Option<Engine>)] = if bounds {
            &[(plain, Some(one)), (other, None)]
        } else {
            &[(plain, Some(one)), (other, Some(all)), (all, Some(one))]
        };
        for &(e, against) in rows {
            let _ = writeln!(
                md,
                "| {} | {} | {:.1} | {} | {} |",
                thousands(n),
                e.name(),
                r.median(e).unwrap_or(f64::NAN),
                if e == all { String::new() } else { format!("**{:.3}**", q(e, plain)) },
                against.map_or(String::new(), |b| format!("{:.2}", q(e, b)))
            );
        }
    }
    // The fixed cost of one fork-join as `par_skin` does it from a thread outside the
    // pool (`rayon::join` there hands both halves to the pool's workers and blocks until
    // they are done), with nothing to do in either half.
    let mut t: Vec<f64> = (0..if quick { 51 } else { 1001 })
        .map(|_| {
            let s = Instant::now();
            rayon::join(|| std::hint::black_box(1), || std::hint::black_box(2));
            s.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    t.sort_by(f64::total_cmp);
    let _ = writeln!(
        md,
        "\nOne `rayon::join` of two empty closures from this (non-pool) thread, {} calls back to back: \
         median {:.1} µs, 90th percentile {:.1} µs.",
        t.len(),
        t[t.len() / 2],
        t[t.len() * 9 / 10]
    );
    md
}

/// The "values in and out" section (issue 14): the planar call against glam values in
/// and out (`skin_aos`) and planes in, an interleaved vertex buffer out
/// (`skin_vertex_buffer`), the detected backend, K = 4, P and P+N, 10k and 1M vertices.
#[cfg(not(target_arch = "wasm32"))]
fn values_in_and_out(rounds: usize, quick: bool) -> String {
    let best = Backend::detect();
    let plain = Engine::Crate(best);
    let (aos, vb) = (Engine::Aos(best), Engine::VertexBuffer(best));
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Backend {}; K=4. Median M vertices/s; ratios are medians of per-round ratios against the planar \
         `skin` in the same round; naive glam is the per-vertex glam loop (values in and out).\n\n| vertices | streams | `skin` (planes) | glam in/out | ÷ planes | vertex buffer out | ÷ planes | naive glam | glam in/out ÷ naive |\n|---:|---|---:|---:|---:|---:|---:|---:|---:|",
        best.name()
    );
    let sizes: &[usize] = if quick { &[10_000] } else { &[10_000, 1_000_000] };
    for &n in sizes {
        for streams in [Streams::P, Streams::Pn] {
            let c = Config { n, slots: 4, streams, quantised: false };
            let r = run_config(c, &[plain, aos, vb, Engine::NaiveGlam], rounds);
            let m = |e| r.median(e).unwrap_or(f64::NAN);
            let q = |e| round_ratio(&r, e, plain).unwrap_or(f64::NAN);
            let _ = writeln!(
                md,
                "| {} | {} | {:.1} | {:.1} | **{:.3}** | {:.1} | **{:.3}** | {:.1} | **{:.3}** |",
                thousands(n),
                if streams == Streams::P { "P" } else { "P+N" },
                m(plain),
                m(aos),
                q(aos),
                m(vb),
                q(vb),
                m(Engine::NaiveGlam),
                round_ratio(&r, aos, Engine::NaiveGlam).unwrap_or(f64::NAN)
            );
        }
    }
    md
}

/// The "dual quaternions" section (issue 15): DQS against LBS on the detected backend and
/// against the naive glam DQS loop, K = 1, 4, 8, P and P+N, 10k and 1M vertices.
#[cfg(not(target_arch = "wasm32"))]
fn dual_quaternions(rounds: usize, quick: bool) -> String {
    let best = Backend::detect();
    let (lbs, dqs) = (Engine::Crate(best), Engine::Dqs(best));
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Backend {}. Median M vertices/s; ratios are medians of per-round ratios (engines interleaved in each round).\n\n| vertices | K | streams | LBS | DQS | DQS ÷ LBS | naive glam DQS | DQS ÷ naive DQS | naive glam LBS |\n|---:|---:|---|---:|---:|---:|---:|---:|---:|",
        best.name()
    );
    let sizes: &[usize] = if quick { &[10_000] } else { &[10_000, 1_000_000] };
    let slots: &[usize] = if quick { &[4] } else { &[1, 4, 8] };
    for &n in sizes {
        for &k in slots {
            for streams in [Streams::P, Streams::Pn] {
                let c = Config { n, slots: k, streams, quantised: false };
                let engines = [lbs, dqs, Engine::NaiveGlamDqs, Engine::NaiveGlam];
                let r = run_config(c, &engines, rounds);
                let m = |e| r.median(e).unwrap_or(f64::NAN);
                let q = |a, b| round_ratio(&r, a, b).unwrap_or(f64::NAN);
                let _ = writeln!(
                    md,
                    "| {} | {k} | {} | {:.1} | {:.1} | **{:.3}** | {:.1} | **{:.2}** | {:.1} |",
                    thousands(n),
                    streams.label(),
                    m(lbs),
                    m(dqs),
                    q(dqs, lbs),
                    m(Engine::NaiveGlamDqs),
                    q(dqs, Engine::NaiveGlamDqs),
                    m(Engine::NaiveGlam),
                );
            }
        }
    }
    md
}

/// The "real characters" section: each character as stored (all slots), compacted,
/// compacted and reordered, naive glam (and ozz_rs when built in), P+N, at its own
/// size and repeated to about 100k vertices.
#[cfg(not(target_arch = "wasm32"))]
fn real_characters(rounds: usize) -> Result<String, Box<dyn std::error::Error>> {
    let best = Backend::detect();
    let plain = Engine::Crate(best);
    let (compact, sorted) = (Engine::Compact(best), Engine::CompactSorted(best));
    let mut engines = vec![plain, compact, sorted, Engine::NaiveGlam];
    if let Some(o) = ozz_rs() {
        engines.push(o);
    }
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Backend {}: (a) `skin`, all slots as stored; (b) `skin_compact`; (c) `skin_compact` on the mesh \\
         reordered by count; (d) naive glam, all slots{}. Positions + normals, the benchmarks' random rigid \\
         palette (64 joints), influences exactly as the file stores them. Median M vertices/s; ratios are \\
         medians of per-round ratios.\n",
        best.name(),
        if ozz_rs().is_some() { "; (e) ozz_rs, all slots" } else { "" }
    );
    let _ = writeln!(
        md,
        "| character | vertices | non-zero weights per vertex, 1/2/3/4 (mean) | blended per vertex (b) | (a) | (b) | (c) | (d) | (b)÷(a) | (c)÷(a) | (a)÷(d) |{}",
        if ozz_rs().is_some() { " (e) | (c)÷(e) |" } else { "" }
    );
    let _ = writeln!(
        md,
        "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|{}",
        if ozz_rs().is_some() { "---:|---:|" } else { "" }
    );
    let mut goals = String::new();
    for ch in characters()? {
        let m = ch.pos.len();
        for copies in [1, 100_000usize.div_ceil(m)] {
            eprintln!("  real: {} × {copies}", ch.name);
            let scene =
                common::scene_real(&ch.pos, &ch.nrm, &ch.infl, ch.slots, copies, 64.max(ch.joints));
            let config =
                Config { n: scene.n, slots: ch.slots, streams: Streams::Pn, quantised: false };
            let r = measure(config, &scene, &engines, rounds);
            let view = scene.compact.view();
            let h = view.histogram();
            let mean = (1..=8).map(|c| c * h[c]).sum::<usize>() as f64 / scene.n as f64;
            let hist = (1..=ch.slots).map(|c| thousands(h[c])).collect::<Vec<_>>().join(" / ");
            let rate = |e| r.median(e).map_or("–".into(), |v| format!("{v:.1}"));
            let ratio = |a, b| round_ratio(&r, a, b).map_or("–".into(), |v| format!("{v:.2}"));
            let _ = write!(
                md,
                "| {} | {} | {hist} ({mean:.2}) | {:.2} | {} | {} | {} | {} | **{}** | **{}** | {} |",
                ch.name,
                thousands(scene.n),
                view.blended_influences() as f64 / scene.n as f64,
                rate(plain),
                rate(compact),
                rate(sorted),
                rate(Engine::NaiveGlam),
                ratio(compact, plain),
                ratio(sorted, plain),
                ratio(plain, Engine::NaiveGlam),
            );
            if let Some(o) = ozz_rs() {
                let _ = write!(md, " {} | {} |", rate(o), ratio(sorted, o));
            }
            md.push('\n');
            if ch.name == "CesiumMan" && copies == 1 {
                let (b, c) = (round_ratio(&r, compact, plain), round_ratio(&r, sorted, plain));
                let mark = |v: Option<f64>, goal: f64| match v {
                    Some(v) if v >= goal => format!("{v:.2} ✓"),
                    Some(v) => format!("{v:.2} ✗"),
                    None => "–".into(),
                };
                let _ = writeln!(
                    goals,
                    "- CesiumMan P+N, {}: (c) ÷ (a) ≥ 1.6: {}",
                    best.name(),
                    mark(c, 1.6)
                );
                let _ = writeln!(
                    goals,
                    "- CesiumMan P+N, {}: (b) ÷ (a) ≥ 1.2: {}",
                    best.name(),
                    mark(b, 1.2)
                );
            }
        }
    }
    if !goals.is_empty() {
        md.push_str("\nGoals (issue 12):\n\n");
        md.push_str(&goals);
    }
    Ok(md)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut rounds = 15;
    let mut quick = false;
    let mut real_only = false;
    let mut threads_only = false;
    let mut values_only = false;
    let mut dqs_only = false;
    let mut out_dir = std::path::PathBuf::from("target/bench_report");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--quick" => quick = true,
            "--real" => real_only = true,
            "--threads" => threads_only = true,
            "--values" => values_only = true,
            "--dqs" => dqs_only = true,
            "--rounds" => rounds = args.next().and_then(|v| v.parse().ok()).ok_or("--rounds N")?,
            "--out" => out_dir = args.next().ok_or("--out DIR")?.into(),
            "-h" | "--help" => {
                println!(
                    "usage: bench_report [--quick] [--real] [--threads] [--values] [--dqs] [--rounds N] [--out DIR]"
                );
                return Ok(());
            }
            other => return Err(format!("unknown argument {other:?} (try --help)").into()),
        }
    }
    if quick {
        rounds = rounds.min(5);
    }
    let sizes: &[usize] =
        if quick { &[1_000, 10_000] } else { &[1_000, 10_000, 100_000, 1_000_000] };
    let only = real_only || threads_only || values_only || dqs_only;
    let sizes = if only { &[][..] } else { sizes };
    let mut configs: Vec<Config> = sizes
        .iter()
        .map(|&n| Config { n, slots: 4, streams: Streams::Pn, quantised: false })
        .collect();
    let at_10k = [
        (1, Streams::P),
        (1, Streams::Pn),
        (2, Streams::Pn),
        (4, Streams::P),
        (4, Streams::Pnt),
        (8, Streams::Pn),
    ];
    if !quick && !only {
        configs.extend(at_10k.map(|(slots, streams)| Config {
            n: 10_000,
            slots,
            streams,
            quantised: false,
        }));
        configs.extend([10_000, 1_000_000].map(|n| Config {
            n,
            slots: 4,
            streams: Streams::Pn,
            quantised: true,
        }));
    }

    let engines = Engine::all();
    let started = Instant::now();
    eprintln!(
        "engines: {}; {} configurations × {rounds} rounds",
        engines.iter().map(|e| e.name()).collect::<Vec<_>>().join(", "),
        configs.len()
    );
    let mut results = Vec::new();
    for c in configs {
        eprintln!("  {}", c.label());
        results.push(run_config(c, &engines, rounds));
    }

    let mut md = String::new();
    let _ = writeln!(
        md,
        "Backend chosen by `Backend::detect()`: {}. Rounds: {rounds}, engines interleaved within each round; \
         rates are per call, median over rounds (min–max = slowest–fastest round). Took {:.0} s.\n",
        Backend::detect().name(),
        started.elapsed().as_secs_f64()
    );
    md.push_str(&table(&results));
    md.push_str("\n### Goals (issue 4)\n\n");
    md.push_str(&goals(&results));
    #[cfg(not(target_arch = "wasm32"))]
    if threads_only || !only {
        md.push_str("\n### Threads and bounds\n\n");
        md.push_str(&threads_and_bounds(rounds, quick));
    }
    #[cfg(not(target_arch = "wasm32"))]
    if values_only || !only {
        md.push_str("\n### Values in and out\n\n");
        md.push_str(&values_in_and_out(rounds, quick));
    }
    #[cfg(not(target_arch = "wasm32"))]
    if dqs_only || !only {
        md.push_str("\n### Dual quaternions\n\n");
        md.push_str(&dual_quaternions(rounds, quick));
    }
    #[cfg(not(target_arch = "wasm32"))]
    if (!quick || real_only) && !threads_only && !values_only && !dqs_only {
        md.push_str("\n### Real characters\n\n");
        md.push_str(&real_characters(rounds)?);
    }
    println!("{md}");

    std::fs::create_dir_all(&out_dir)?;
    std::fs::write(out_dir.join("bench_report.md"), &md)?;
    #[cfg(not(target_arch = "wasm32"))]
    {
        let svg = out_dir.join("bench_report.svg");
        plot(&results, &svg)?;
        eprintln!("wrote {} and {}", out_dir.join("bench_report.md").display(), svg.display());
    }
    Ok(())
}
