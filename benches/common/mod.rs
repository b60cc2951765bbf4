//! Inputs and baselines shared by the benchmarks (`benches/kernel.rs`, `benches/iai.rs`)
//! and the report (`examples/bench_report.rs`), so every number comes from the same
//! data and the same competing loops.
//!
//! A scene is fixed-seed: `bones` joints with random rigid motions (rotation up to 3
//! rad about a random axis, translation up to 10), random positions in the unit cube,
//! unit normals and tangents, and per vertex `slots` distinct-looking random joints
//! with random weights normalised to sum to one.
//!
//! ozz-animation (the C++ library, `benches/ozz-cpp`) and its Rust port ozz-animation-rs
//! (engine `ozz_rs`, built only with `--cfg skinning_ozz_rs`: see `benches/ozz-rs.sh`)
//! get the same scene in their own layout: AoS float3 vertices, per vertex K joint
//! indices and the first K − 1 weights (they restore the last as 1 − Σ), `Mat4` palette.
#![allow(dead_code)] // each bench uses a different part

use glam::{Affine3A, Mat4, Quat, Vec3, Vec4};
use skinning::{
    AosInput, AosOutput, Backend, CompactBuffer, DualQuat, InfluenceBuffer, JointIndex,
    JointMatrix, PlaneLayout, SkinInput, SkinOptions, SkinOutput, Unorm16, Vec3Buffer, Vec3Planes,
    Vec3PlanesMut, Vec4Buffer, Vec4Planes, Vec4PlanesMut, VertexBufferOutput, VertexLayout,
    VertexOrder, Weight, WeightSumPolicy,
};

/// xorshift64: small, fixed-seed, the same sequence everywhere.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// Uniform in [0, 1).
    pub fn f(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in [-1, 1)³.
    pub fn v(&mut self) -> Vec3 {
        Vec3::new(self.f() * 2.0 - 1.0, self.f() * 2.0 - 1.0, self.f() * 2.0 - 1.0)
    }
}

/// Which vertex streams are skinned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Streams {
    /// Positions only.
    P,
    /// Positions and normals.
    Pn,
    /// Positions, normals and tangents.
    Pnt,
}

impl Streams {
    pub const ALL: [Streams; 3] = [Streams::P, Streams::Pn, Streams::Pnt];

    pub fn name(self) -> &'static str {
        match self {
            Streams::P => "p",
            Streams::Pn => "pn",
            Streams::Pnt => "pnt",
        }
    }

    pub fn normals(self) -> bool {
        self != Streams::P
    }

    pub fn tangents(self) -> bool {
        self == Streams::Pnt
    }
}

/// One benchmark input: SoA streams for the crate, AoS copies for the glam baseline.
pub struct Scene<J, W> {
    pub n: usize,
    pub slots: usize,
    pub pos: Vec3Buffer,
    pub nrm: Vec3Buffer,
    pub tan: Vec4Buffer,
    pub influences: InfluenceBuffer<J, W>,
    pub palette: Vec<JointMatrix>,
    /// The same palette as dual quaternions (the scene's motions are rigid).
    pub dq_palette: Vec<DualQuat>,
    /// The same again as glam `Quat` pairs (real, dual), for the naive glam DQS loop.
    pub quats: Vec<(Quat, Quat)>,
    /// The same positions, normals and tangents in page-aligned planes.
    pub paged: PagePlanes,
    /// The influences compacted (`skinning::compact`), in the original vertex order.
    pub compact: CompactBuffer<J, W>,
    /// The mesh reordered by count, as an engine would store it after import.
    pub sorted: Sorted<J, W>,
    /// The glam baseline's inputs: AoS vertices, (joint, weight) pairs per vertex and
    /// the palette as `Mat4`.
    pub aos_pos: Vec<Vec3>,
    pub aos_nrm: Vec<Vec3>,
    pub aos_tan: Vec<Vec4>,
    pub jw: Vec<(u16, f32)>,
    pub mats: Vec<Mat4>,
    /// ozz's influences: K joints per vertex, then (separately) the first K − 1 weights
    /// per vertex (empty for K = 1), the same values as `jw`.
    pub ozz_joints: Vec<u16>,
    pub ozz_weights: Vec<f32>,
    /// The same palette and vertices as ozz-animation-rs's glam types.
    #[cfg(skinning_ozz_rs)]
    pub ozz_rs: OzzRsScene,
}

/// A scene's mesh with its vertices sorted by compaction count.
pub struct Sorted<J, W> {
    pub order: VertexOrder,
    pub compact: CompactBuffer<J, W>,
    pub pos: Vec3Buffer,
    pub nrm: Vec3Buffer,
    pub tan: Vec4Buffer,
}

/// ozz-animation-rs's inputs (its glam is 0.30, not the crate's).
#[cfg(skinning_ozz_rs)]
pub struct OzzRsScene {
    pub mats: Vec<glam_ozz::Mat4>,
    pub pos: Vec<glam_ozz::Vec3>,
    pub nrm: Vec<glam_ozz::Vec3>,
}

/// The common case: u16 joints, f32 weights.
pub fn scene(n: usize, slots: usize, bones: usize) -> Scene<u16, f32> {
    build(n, slots, bones, |j| j as u16, |w| w)
}

/// The quantised case: u8 joints, normalised u16 weights (re-normalised so each vertex
/// sums to exactly 65535).
pub fn scene_quantised(n: usize, slots: usize, bones: usize) -> Scene<u8, Unorm16> {
    assert!(bones <= 256);
    let mut s = build(n, slots, bones, |j| j as u8, |w| Unorm16((w * 65535.0).round() as u16));
    s.influences.normalize();
    s
}

fn build<J: JointIndex, W: Weight>(
    n: usize,
    slots: usize,
    bones: usize,
    joint: impl Fn(usize) -> J,
    weight: impl Fn(f32) -> W,
) -> Scene<J, W> {
    let mut r = Rng(0x9e37_79b9_7f4a_7c15);
    let aos_pos: Vec<Vec3> = (0..n).map(|_| r.v()).collect();
    let aos_nrm: Vec<Vec3> = (0..n).map(|_| r.v().normalize_or(Vec3::Y)).collect();
    let aos_tan: Vec<Vec4> = (0..n).map(|_| r.v().normalize_or(Vec3::X).extend(1.0)).collect();
    let palette: Vec<JointMatrix> = (0..bones)
        .map(|_| {
            let q = Quat::from_scaled_axis(r.v() * 3.0);
            JointMatrix::from(Affine3A::from_rotation_translation(q, r.v() * 10.0))
        })
        .collect();
    let mut r = Rng(12345);
    let mut raw = vec![(0usize, 0f32); n * slots];
    for v in 0..n {
        let ws: Vec<f32> = (0..slots).map(|_| r.f() + 0.05).collect();
        let sum: f32 = ws.iter().sum();
        for (k, w) in ws.iter().enumerate() {
            raw[k * n + v] = ((r.next() % bones as u64) as usize, w / sum);
        }
    }
    assemble(aos_pos, aos_nrm, aos_tan, palette, &raw, slots, joint, weight)
}

/// A real character's mesh (positions, normals, per-vertex `slots` (joint, weight) pairs
/// as stored) repeated `copies` times, as a crowd, on the random rigid palette of
/// [`scene`] with `bones` joints (at least the character's joint count).
pub fn scene_real(
    positions: &[Vec3],
    normals: &[Vec3],
    influences: &[(u16, f32)],
    slots: usize,
    copies: usize,
    bones: usize,
) -> Scene<u16, f32> {
    let m = positions.len();
    let n = m * copies;
    let mut r = Rng(0x9e37_79b9_7f4a_7c15);
    let palette: Vec<JointMatrix> = (0..bones)
        .map(|_| {
            let q = Quat::from_scaled_axis(r.v() * 3.0);
            JointMatrix::from(Affine3A::from_rotation_translation(q, r.v() * 10.0))
        })
        .collect();
    let aos_pos: Vec<Vec3> = (0..n).map(|v| positions[v % m]).collect();
    let aos_nrm: Vec<Vec3> = (0..n).map(|v| normals[v % m]).collect();
    let aos_tan: Vec<Vec4> =
        (0..n).map(|v| normals[v % m].any_orthonormal_vector().extend(1.0)).collect();
    let mut raw = vec![(0usize, 0f32); n * slots];
    for v in 0..n {
        for k in 0..slots {
            let (j, w) = influences[(v % m) * slots + k];
            raw[k * n + v] = (usize::from(j), w);
        }
    }
    assemble(aos_pos, aos_nrm, aos_tan, palette, &raw, slots, |j| j as u16, |w| w)
}

#[allow(clippy::too_many_arguments)]
fn assemble<J: JointIndex, W: Weight>(
    aos_pos: Vec<Vec3>,
    aos_nrm: Vec<Vec3>,
    aos_tan: Vec<Vec4>,
    palette: Vec<JointMatrix>,
    raw: &[(usize, f32)],
    slots: usize,
    joint: impl Fn(usize) -> J,
    weight: impl Fn(f32) -> W,
) -> Scene<J, W> {
    let n = aos_pos.len();
    let bones = palette.len();
    let mut joints = Vec::with_capacity(n * slots);
    let mut weights = Vec::with_capacity(n * slots);
    for &(j, w) in raw {
        joints.push(joint(j));
        weights.push(weight(w));
    }
    let influences = InfluenceBuffer::from_planes(
        joints,
        weights,
        PlaneLayout { slots, vertices: n },
        bones,
        WeightSumPolicy::DEFAULT,
    )
    .expect("generated influences are valid");
    // The glam loop sees exactly the weights the kernel sees.
    let view = influences.view();
    let jw = (0..n)
        .flat_map(|v| (0..slots).map(move |k| (v, k)))
        .map(|(v, k)| {
            let (j, w) = view.get(v, k).expect("in range");
            (j.index() as u16, w.to_f32())
        })
        .collect::<Vec<_>>();
    let mats: Vec<Mat4> = palette.iter().map(|&m| Mat4::from(m)).collect();
    let mut dq_palette = vec![DualQuat::IDENTITY; bones];
    skinning::dual_quats_from_matrices(&palette, &mut dq_palette)
        .expect("the scene's motions are rigid");
    let quats =
        dq_palette.iter().map(|q| (Quat::from_array(q.real), Quat::from_array(q.dual))).collect();
    let ozz_joints = jw.iter().map(|&(j, _)| j).collect();
    let ozz_weights =
        jw.chunks_exact(slots).flat_map(|v| v[..slots - 1].iter().map(|&(_, w)| w)).collect();
    #[cfg(skinning_ozz_rs)]
    let ozz_rs = OzzRsScene {
        mats: mats.iter().map(|m| glam_ozz::Mat4::from_cols_array(&m.to_cols_array())).collect(),
        pos: aos_pos.iter().map(|p| glam_ozz::Vec3::from_array(p.to_array())).collect(),
        nrm: aos_nrm.iter().map(|p| glam_ozz::Vec3::from_array(p.to_array())).collect(),
    };
    let mut paged = PagePlanes::zeroed(PAGE_PLANES, n);
    for (v, ((p, q), t)) in aos_pos.iter().zip(&aos_nrm).zip(&aos_tan).enumerate() {
        let values = [p.x, p.y, p.z, q.x, q.y, q.z, t.x, t.y, t.z, t.w];
        for (plane, value) in values.into_iter().enumerate() {
            paged.plane_mut(plane)[v] = value;
        }
    }
    let pos = Vec3Buffer::from_vec3(&aos_pos);
    let nrm = Vec3Buffer::from_vec3(&aos_nrm);
    let tan =
        Vec4Buffer::from_interleaved(&aos_tan.iter().map(|t| t.to_array()).collect::<Vec<_>>());
    let compact = CompactBuffer::new(&influences.view());
    let order = VertexOrder::by_count(compact.counts()).expect("compaction counts are valid");
    let sorted = Sorted {
        compact: compact.reordered(&order).expect("one entry per vertex"),
        pos: order.apply_vec3(&pos.planes()).expect("one entry per vertex"),
        nrm: order.apply_vec3(&nrm.planes()).expect("one entry per vertex"),
        tan: order.apply_vec4(&tan.planes()).expect("one entry per vertex"),
        order,
    };
    Scene {
        n,
        slots,
        paged,
        compact,
        sorted,
        pos,
        nrm,
        tan,
        influences,
        palette,
        dq_palette,
        quats,
        aos_pos,
        aos_nrm,
        aos_tan,
        jw,
        mats,
        ozz_joints,
        ozz_weights,
        #[cfg(skinning_ozz_rs)]
        ozz_rs,
    }
}

/// Vertex planes laid out the way separate large allocations often are: every plane at
/// the same offset within a 4 KiB page (here offset 0: one allocation, planes a multiple
/// of 4 KiB apart). The crate's own buffers stagger their planes instead; this is the
/// layout a user who brings page-aligned planes gets (ARCHITECTURE.md, "Memory layout
/// sensitivity").
pub struct PagePlanes {
    buf: Vec<f32>,
    start: usize,
    stride: usize,
    n: usize,
}

impl PagePlanes {
    /// `planes` planes of `n` floats each, zeroed.
    pub fn zeroed(planes: usize, n: usize) -> Self {
        let page = 1024; // floats
        let stride = n.div_ceil(page).max(1) * page;
        let buf = vec![0.0f32; planes * stride + page];
        let misalign = (buf.as_ptr() as usize / 4) % page;
        let start = (page - misalign) % page;
        PagePlanes { buf, start, stride, n }
    }

    fn range(&self, p: usize) -> std::ops::Range<usize> {
        let at = self.start + p * self.stride;
        at..at + self.n
    }

    pub fn plane(&self, p: usize) -> &[f32] {
        &self.buf[self.range(p)]
    }

    pub fn plane_mut(&mut self, p: usize) -> &mut [f32] {
        let r = self.range(p);
        &mut self.buf[r]
    }

    /// All ten planes of a [`PAGE_PLANES`] buffer, mutably.
    pub fn planes_mut(&mut self) -> [&mut [f32]; PAGE_PLANES] {
        let n = self.n;
        let planes: Vec<&mut [f32]> = self.buf[self.start..]
            .chunks_mut(self.stride)
            .take(PAGE_PLANES)
            .map(|c| &mut c[..n])
            .collect();
        planes.try_into().expect("the buffer holds PAGE_PLANES planes")
    }
}

/// Planes of a [`PagePlanes`] with positions in 0–2, normals in 3–5, tangents in 6–9.
pub const PAGE_PLANES: usize = 10;

/// Output buffers for one engine (SoA for the crate and `bandwidth`, AoS for glam).
pub struct Outputs {
    /// Outputs of [`Engine::PageAligned`]: planes as in [`Scene::paged`].
    pub paged: PagePlanes,
    pub pos: Vec3Buffer,
    pub nrm: Vec3Buffer,
    pub tan: Vec4Buffer,
    pub aos_pos: Vec<Vec3>,
    pub aos_nrm: Vec<Vec3>,
    pub aos_tan: Vec<Vec4>,
    /// [`Engine::VertexBuffer`]'s buffer: room for 40 bytes a vertex.
    pub vertex_buffer: Vec<u8>,
    #[cfg(skinning_ozz_rs)]
    pub ozz_rs_pos: Vec<glam_ozz::Vec3>,
    #[cfg(skinning_ozz_rs)]
    pub ozz_rs_nrm: Vec<glam_ozz::Vec3>,
}

impl Outputs {
    pub fn new(n: usize) -> Self {
        Outputs {
            paged: PagePlanes::zeroed(PAGE_PLANES, n),
            pos: Vec3Buffer::zeroed(n),
            nrm: Vec3Buffer::zeroed(n),
            tan: Vec4Buffer::zeroed(n),
            aos_pos: vec![Vec3::ZERO; n],
            aos_nrm: vec![Vec3::ZERO; n],
            aos_tan: vec![Vec4::ZERO; n],
            vertex_buffer: vec![0; 40 * n],
            #[cfg(skinning_ozz_rs)]
            ozz_rs_pos: vec![glam_ozz::Vec3::ZERO; n],
            #[cfg(skinning_ozz_rs)]
            ozz_rs_nrm: vec![glam_ozz::Vec3::ZERO; n],
        }
    }
}

/// What competes in a benchmark group.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Engine {
    /// One of this crate's backends.
    Crate(Backend),
    /// One of this crate's backends with every vertex plane, input and output, at the
    /// same offset within a 4 KiB page ([`PagePlanes`]) instead of the crate's
    /// staggered buffers.
    PageAligned(Backend),
    /// One of this crate's backends on the compacted influences
    /// (`skinning::skin_compact`), vertices in their original order.
    Compact(Backend),
    /// The same on the mesh reordered by count ([`Sorted`]).
    CompactSorted(Backend),
    /// One of this crate's backends, also computing the box of the skinned positions
    /// (`SkinOutput::with_bounds`).
    Bounded(Backend),
    /// One of this crate's backends on every core: `Backend::par_skin` (rayon pool,
    /// default chunk).
    #[cfg(not(target_arch = "wasm32"))]
    Parallel(Backend),
    /// One of this crate's backends, glam values in and out (`Backend::skin_aos` on
    /// the scene's `Vec3`/`Vec4` slices).
    Aos(Backend),
    /// One of this crate's backends, planes in, an interleaved vertex buffer out
    /// (`Backend::skin_vertex_buffer`, the packed 12/24/40-byte layout).
    VertexBuffer(Backend),
    /// One of this crate's backends, dual quaternion skinning (the scene's palette as
    /// [`DualQuat`]s).
    Dqs(Backend),
    /// The per-vertex loop a Rust user would write with glam.
    NaiveGlam,
    /// The per-vertex DQS loop a Rust user would write with glam: blend `Quat` pairs
    /// (antipodality against the first), normalise, rotate and translate.
    NaiveGlamDqs,
    /// The memory-traffic bound: the same bytes read and written, no arithmetic.
    Bandwidth,
    /// `Bandwidth` split over every core ([`Scene::par_bandwidth`]).
    #[cfg(not(target_arch = "wasm32"))]
    ParallelBandwidth,
    /// ozz-animation-rs's `SkinningJob` (positions and normals only: its tangents are
    /// three floats, the crate's four).
    #[cfg(skinning_ozz_rs)]
    OzzRs,
}

impl Engine {
    pub fn name(self) -> &'static str {
        match self {
            Engine::Crate(b) => b.name(),
            Engine::PageAligned(b) => match b {
                Backend::Avx512 => "avx512 (page-aligned planes)",
                Backend::Avx2 => "avx2 (page-aligned planes)",
                Backend::Sse2 => "sse2 (page-aligned planes)",
                _ => "scalar (page-aligned planes)",
            },
            Engine::Compact(b) => match b {
                Backend::Avx512 => "avx512 compacted",
                Backend::Avx2 => "avx2 compacted",
                Backend::Sse2 => "sse2 compacted",
                Backend::Neon => "neon compacted",
                Backend::Simd128 => "simd128 compacted",
                _ => "scalar compacted",
            },
            Engine::CompactSorted(b) => match b {
                Backend::Avx512 => "avx512 compacted+reordered",
                Backend::Avx2 => "avx2 compacted+reordered",
                Backend::Sse2 => "sse2 compacted+reordered",
                Backend::Neon => "neon compacted+reordered",
                Backend::Simd128 => "simd128 compacted+reordered",
                _ => "scalar compacted+reordered",
            },
            Engine::Bounded(b) => match b {
                Backend::Avx512 => "avx512 with bounds",
                Backend::Avx2 => "avx2 with bounds",
                Backend::Sse2 => "sse2 with bounds",
                _ => "scalar with bounds",
            },
            #[cfg(not(target_arch = "wasm32"))]
            Engine::Parallel(b) => match b {
                Backend::Avx512 => "avx512 par_skin",
                Backend::Avx2 => "avx2 par_skin",
                Backend::Sse2 => "sse2 par_skin",
                _ => "scalar par_skin",
            },
            Engine::Aos(b) => match b {
                Backend::Avx512 => "avx512 glam in/out",
                Backend::Avx2 => "avx2 glam in/out",
                Backend::Sse2 => "sse2 glam in/out",
                _ => "scalar glam in/out",
            },
            Engine::VertexBuffer(b) => match b {
                Backend::Avx512 => "avx512 vertex buffer out",
                Backend::Avx2 => "avx2 vertex buffer out",
                Backend::Sse2 => "sse2 vertex buffer out",
                _ => "scalar vertex buffer out",
            },
            Engine::Dqs(b) => match b {
                Backend::Avx512 => "avx512 DQS",
                Backend::Avx2 => "avx2 DQS",
                Backend::Sse2 => "sse2 DQS",
                Backend::Neon => "neon DQS",
                Backend::Simd128 => "simd128 DQS",
                _ => "scalar DQS",
            },
            Engine::NaiveGlam => "naive_glam",
            Engine::NaiveGlamDqs => "naive_glam DQS",
            Engine::Bandwidth => "bandwidth",
            #[cfg(not(target_arch = "wasm32"))]
            Engine::ParallelBandwidth => "bandwidth, every core",
            #[cfg(skinning_ozz_rs)]
            Engine::OzzRs => "ozz_rs",
        }
    }

    /// Whether the engine runs the quantised scenes (u8 joints, u16n weights): the
    /// crate's backends and `bandwidth`; the f32-only baselines do not.
    pub fn takes_quantised(self) -> bool {
        matches!(
            self,
            Engine::Crate(_)
                | Engine::Dqs(_)
                | Engine::Bounded(_)
                | Engine::PageAligned(_)
                | Engine::Compact(_)
                | Engine::CompactSorted(_)
                | Engine::Bandwidth
        )
    }

    /// Whether the engine runs `streams` (ozz_rs: not tangents).
    pub fn supports(self, streams: Streams) -> bool {
        match self {
            #[cfg(skinning_ozz_rs)]
            Engine::OzzRs => !streams.tangents(),
            _ => {
                let _ = streams;
                true
            }
        }
    }

    /// Every backend this machine runs, the detected one again on page-aligned planes,
    /// then the baselines (`ozz_rs` when built in).
    pub fn all() -> Vec<Engine> {
        Backend::available()
            .map(Engine::Crate)
            .chain([
                Engine::PageAligned(Backend::detect()),
                Engine::NaiveGlam,
                #[cfg(skinning_ozz_rs)]
                Engine::OzzRs,
                Engine::Bandwidth,
            ])
            .collect()
    }
}

impl<J: JointIndex, W: Weight> Scene<J, W> {
    /// Runs `engine` once over the whole scene.
    pub fn run(&self, engine: Engine, streams: Streams, out: &mut Outputs) {
        match engine {
            Engine::Crate(b) => self.skin(b, streams, out),
            Engine::PageAligned(b) => self.skin_paged(b, streams, out),
            Engine::Compact(b) => self.skin_compact(b, false, streams, out),
            Engine::CompactSorted(b) => self.skin_compact(b, true, streams, out),
            Engine::Bounded(b) => self.skin_with(b, streams, out, true, false),
            #[cfg(not(target_arch = "wasm32"))]
            Engine::Parallel(b) => self.skin_with(b, streams, out, false, true),
            Engine::Aos(b) => self.skin_aos(b, streams, out),
            Engine::VertexBuffer(b) => self.skin_vertex_buffer(b, streams, out),
            Engine::Dqs(b) => self.skin_dq(b, streams, out),
            Engine::NaiveGlam => self.naive_glam(streams, out),
            Engine::NaiveGlamDqs => self.naive_glam_dq(streams, out),
            Engine::Bandwidth => self.bandwidth(streams, out),
            #[cfg(not(target_arch = "wasm32"))]
            Engine::ParallelBandwidth => self.par_bandwidth(streams, out),
            #[cfg(skinning_ozz_rs)]
            Engine::OzzRs => self.ozz_rs(streams, out),
        }
    }

    /// The scene's planes in and `out`'s planes out, for `streams`.
    fn io<'a>(&'a self, streams: Streams, out: &'a mut Outputs) -> (SkinInput<'a>, SkinOutput<'a>) {
        let mut input = SkinInput::new(self.pos.planes());
        let mut output = SkinOutput::new(out.pos.planes_mut());
        if streams.normals() {
            input = input.with_normals(self.nrm.planes());
            output = output.with_normals(out.nrm.planes_mut());
        }
        if streams.tangents() {
            input = input.with_tangents(self.tan.planes());
            output = output.with_tangents(out.tan.planes_mut());
        }
        (input, output)
    }

    /// This crate's DQS kernel on backend `b`.
    pub fn skin_dq(&self, b: Backend, streams: Streams, out: &mut Outputs) {
        let (input, mut output) = self.io(streams, out);
        b.skin(
            &self.dq_palette,
            &self.influences.view(),
            &input,
            &mut output,
            SkinOptions::default(),
        )
        .expect("benchmark inputs are valid");
    }

    /// The DQS loop a Rust user would write with glam: AoS in and out; per vertex the
    /// `Quat` pairs blended (a weight negated when its real part points away from the
    /// first's), divided by the real part's length, then `r·p + t` with
    /// `t = 2·vec(d·r*)`.
    pub fn naive_glam_dq(&self, streams: Streams, out: &mut Outputs) {
        let k = self.slots;
        for v in 0..self.n {
            let jw = &self.jw[v * k..(v + 1) * k];
            let (r0, _) = self.quats[usize::from(jw[0].0)];
            let (mut r, mut d) =
                (Quat::from_xyzw(0.0, 0.0, 0.0, 0.0), Quat::from_xyzw(0.0, 0.0, 0.0, 0.0));
            for &(j, w) in jw {
                let (rj, dj) = self.quats[usize::from(j)];
                let w = if r0.dot(rj) < 0.0 { -w } else { w };
                r += rj * w;
                d += dj * w;
            }
            let len = r.length();
            let (r, d) = (r / len, d / len);
            let t = d * r.conjugate();
            let t = Vec3::new(t.x, t.y, t.z) * 2.0;
            out.aos_pos[v] = r * self.aos_pos[v] + t;
            if streams.normals() {
                out.aos_nrm[v] = r * self.aos_nrm[v];
            }
            if streams.tangents() {
                let tv = self.aos_tan[v];
                out.aos_tan[v] = (r * tv.truncate()).extend(tv.w);
            }
        }
    }

    /// ozz-animation-rs's `SkinningJob` over the same scene in its layout (AoS `Vec3`,
    /// K joints and K − 1 weights per vertex). The job borrows the output, so it is set
    /// up per call, as a caller would.
    #[cfg(skinning_ozz_rs)]
    pub fn ozz_rs(&self, streams: Streams, out: &mut Outputs) {
        assert!(!streams.tangents(), "ozz_rs skins positions and normals only");
        let o = &self.ozz_rs;
        let mut job = ozz_animation_rs::SkinningJobRef::default();
        job.set_vertex_count(self.n);
        job.set_influences_count(self.slots);
        job.set_joint_matrices(&o.mats);
        job.set_joint_indices(&self.ozz_joints);
        job.set_joint_weights(&self.ozz_weights);
        job.set_in_positions(&o.pos);
        job.set_out_positions(&mut out.ozz_rs_pos);
        if streams.normals() {
            job.set_in_normals(&o.nrm);
            job.set_out_normals(&mut out.ozz_rs_nrm);
        }
        job.run().expect("ozz_rs job is valid");
    }

    /// This crate's kernel on backend `b`, with the box of the positions (`bounds`) or
    /// on every core (`parallel`).
    pub fn skin_with(
        &self,
        b: Backend,
        streams: Streams,
        out: &mut Outputs,
        bounds: bool,
        parallel: bool,
    ) {
        let (input, mut output) = self.io(streams, out);
        let mut aabb = skinning::Aabb::EMPTY;
        if bounds {
            output = output.with_bounds(&mut aabb);
        }
        let (infl, opts) = (self.influences.view(), SkinOptions::default());
        #[cfg(not(target_arch = "wasm32"))]
        if parallel {
            b.par_skin(&self.palette, &infl, &input, &mut output, opts, None)
                .expect("benchmark inputs are valid");
            return;
        }
        let _ = parallel;
        b.skin(&self.palette, &infl, &input, &mut output, opts)
            .expect("benchmark inputs are valid");
        std::hint::black_box(aabb);
    }

    /// This crate's kernel on backend `b`.
    pub fn skin(&self, b: Backend, streams: Streams, out: &mut Outputs) {
        self.skin_with(b, streams, out, false, false);
    }

    /// `skinning::skin_compact` on backend `b`: the compacted influences in the original
    /// vertex order, or (`sorted`) the mesh reordered by count, whose outputs stay in
    /// that order (as an engine's reordered mesh would).
    pub fn skin_compact(&self, b: Backend, sorted: bool, streams: Streams, out: &mut Outputs) {
        let (compact, pos, nrm, tan) = if sorted {
            let s = &self.sorted;
            (&s.compact, &s.pos, &s.nrm, &s.tan)
        } else {
            (&self.compact, &self.pos, &self.nrm, &self.tan)
        };
        let mut input = SkinInput::new(pos.planes());
        let mut output = SkinOutput::new(out.pos.planes_mut());
        if streams.normals() {
            input = input.with_normals(nrm.planes());
            output = output.with_normals(out.nrm.planes_mut());
        }
        if streams.tangents() {
            input = input.with_tangents(tan.planes());
            output = output.with_tangents(out.tan.planes_mut());
        }
        b.skin_compact(&self.palette, &compact.view(), &input, &mut output, SkinOptions::default())
            .expect("benchmark inputs are valid");
    }

    /// [`Scene::skin`] from and to page-aligned planes ([`PagePlanes`]).
    pub fn skin_paged(&self, b: Backend, streams: Streams, out: &mut Outputs) {
        let p = &self.paged;
        let v3 = |at: usize| Vec3Planes::new(p.plane(at), p.plane(at + 1), p.plane(at + 2));
        let planes = "page-aligned planes have n floats";
        let mut input = SkinInput::new(v3(0).expect(planes));
        if streams.normals() {
            input = input.with_normals(v3(3).expect(planes));
        }
        if streams.tangents() {
            let t = Vec4Planes::new(p.plane(6), p.plane(7), p.plane(8), p.plane(9));
            input = input.with_tangents(t.expect(planes));
        }
        let [ox, oy, oz, nx, ny, nz, tx, ty, tz, tw] = out.paged.planes_mut();
        let mut output = SkinOutput::new(Vec3PlanesMut::new(ox, oy, oz).expect(planes));
        if streams.normals() {
            output = output.with_normals(Vec3PlanesMut::new(nx, ny, nz).expect(planes));
        }
        if streams.tangents() {
            output = output.with_tangents(Vec4PlanesMut::new(tx, ty, tz, tw).expect(planes));
        }
        b.skin(&self.palette, &self.influences.view(), &input, &mut output, SkinOptions::default())
            .expect("benchmark inputs are valid");
    }

    /// [`Engine::Aos`]: the scene's glam values in, `out.aos_*` out.
    pub fn skin_aos(&self, b: Backend, streams: Streams, out: &mut Outputs) {
        let mut input = AosInput::new(&self.aos_pos);
        let mut output = AosOutput::new(&mut out.aos_pos);
        if streams.normals() {
            input = input.with_normals(&self.aos_nrm);
            output = output.with_normals(&mut out.aos_nrm);
        }
        if streams.tangents() {
            input = input.with_tangents(&self.aos_tan);
            output = output.with_tangents(&mut out.aos_tan);
        }
        b.skin_aos(
            &self.palette,
            &self.influences.view(),
            &input,
            &mut output,
            SkinOptions::default(),
        )
        .expect("benchmark inputs are valid");
    }

    /// [`Engine::VertexBuffer`]: the scene's planes in, `out.vertex_buffer` out.
    pub fn skin_vertex_buffer(&self, b: Backend, streams: Streams, out: &mut Outputs) {
        let layout = VertexLayout::packed(streams.normals(), streams.tangents());
        let mut input = SkinInput::new(self.pos.planes());
        if streams.normals() {
            input = input.with_normals(self.nrm.planes());
        }
        if streams.tangents() {
            input = input.with_tangents(self.tan.planes());
        }
        let bytes = &mut out.vertex_buffer[..self.n * layout.stride];
        let mut output = VertexBufferOutput::new(bytes, layout);
        b.skin_vertex_buffer(
            &self.palette,
            &self.influences.view(),
            &input,
            &mut output,
            SkinOptions::default(),
        )
        .expect("benchmark inputs are valid");
    }

    /// The loop a Rust user would write: AoS in and out, `Σ w·Mat4`, then transform.
    pub fn naive_glam(&self, streams: Streams, out: &mut Outputs) {
        let k = self.slots;
        for v in 0..self.n {
            let mut m = Mat4::ZERO;
            for &(j, w) in &self.jw[v * k..(v + 1) * k] {
                m += self.mats[usize::from(j)] * w;
            }
            out.aos_pos[v] = m.transform_point3(self.aos_pos[v]);
            if streams.normals() {
                out.aos_nrm[v] = m.transform_vector3(self.aos_nrm[v]);
            }
            if streams.tangents() {
                let t = self.aos_tan[v];
                out.aos_tan[v] = m.transform_vector3(t.truncate()).extend(t.w);
            }
        }
    }

    /// Reads every input byte the kernel reads (vertex planes, joint and weight planes)
    /// and writes every output byte it writes, with nothing else: vertex planes are
    /// copied to the output planes, influence planes folded with XOR.
    pub fn bandwidth(&self, streams: Streams, out: &mut Outputs) {
        copy3(&self.pos, &mut out.pos);
        if streams.normals() {
            copy3(&self.nrm, &mut out.nrm);
        }
        if streams.tangents() {
            let src = self.tan.planes();
            let [sx, sy, sz] = src.xyz().planes();
            let mut dst = out.tan.planes_mut();
            for (d, s) in dst.planes_mut().into_iter().zip([sx, sy, sz, src.w()]) {
                d.copy_from_slice(s);
            }
        }
        let fold = xor_fold(bytemuck::cast_slice(self.influences.joints()))
            ^ xor_fold(bytemuck::cast_slice(self.influences.weights()));
        std::hint::black_box(fold);
    }

    /// [`Scene::bandwidth`] on every core: the vertices cut into one piece per thread
    /// (`std::thread::scope`), each thread copying its piece of every vertex plane and
    /// folding its share of the influence bytes. What the memory system gives all cores
    /// together, `par_skin`'s ceiling, plus the cost of starting and joining a thread
    /// per core on every call (large on a VM whose idle vCPUs sleep: BENCHMARKS.md).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn par_bandwidth(&self, streams: Streams, out: &mut Outputs) {
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        let chunk = self.n.div_ceil(threads).max(1);
        let tan = self.tan.planes();
        let [tx, ty, tz] = tan.xyz().planes();
        let mut src: Vec<&[f32]> = self.pos.planes().planes().to_vec();
        let (mut dpos, mut dnrm, mut dtan) =
            (out.pos.planes_mut(), out.nrm.planes_mut(), out.tan.planes_mut());
        let mut dst: Vec<&mut [f32]> = dpos.planes_mut().into_iter().collect();
        if streams.normals() {
            src.extend(self.nrm.planes().planes());
            dst.extend(dnrm.planes_mut());
        }
        if streams.tangents() {
            src.extend([tx, ty, tz, tan.w()]);
            dst.extend(dtan.planes_mut());
        }
        // Per thread: its piece of each plane, and its share of the influence bytes.
        let mut pieces: Vec<Vec<(&[f32], &mut [f32])>> = (0..threads).map(|_| Vec::new()).collect();
        for (s, d) in src.into_iter().zip(dst) {
            for (p, sd) in pieces.iter_mut().zip(s.chunks(chunk).zip(d.chunks_mut(chunk))) {
                p.push(sd);
            }
        }
        let joints: &[u8] = bytemuck::cast_slice(self.influences.joints());
        let weights: &[u8] = bytemuck::cast_slice(self.influences.weights());
        let (jc, wc) =
            (joints.len().div_ceil(threads).max(1), weights.len().div_ceil(threads).max(1));
        std::thread::scope(|sc| {
            for ((p, j), w) in pieces.into_iter().zip(joints.chunks(jc)).zip(weights.chunks(wc)) {
                sc.spawn(move || {
                    for (s, d) in p {
                        d.copy_from_slice(s);
                    }
                    std::hint::black_box(xor_fold(j) ^ xor_fold(w));
                });
            }
        });
    }

    /// Runs `engine` and checks its output against the scalar backend: bit for bit for
    /// the crate's backends, to 1e-3 for glam (other op order), exact copies for
    /// `bandwidth`. A benchmark that computes garbage fails here instead of reporting.
    pub fn check(&self, engine: Engine, streams: Streams) {
        let mut want = Outputs::new(self.n);
        if matches!(engine, Engine::Dqs(_) | Engine::NaiveGlamDqs) {
            self.skin_dq(Backend::Scalar, streams, &mut want);
        } else {
            self.skin(Backend::Scalar, streams, &mut want);
        }
        let mut got = Outputs::new(self.n);
        self.run(engine, streams, &mut got);
        let name = engine.name();
        match engine {
            #[cfg(not(target_arch = "wasm32"))]
            Engine::Parallel(_) => {
                assert!(bits_eq3(&got.pos, &want.pos), "{name} positions differ from scalar");
                assert!(bits_eq3(&got.nrm, &want.nrm), "{name} normals differ from scalar");
            }
            Engine::Crate(_) | Engine::Bounded(_) | Engine::Dqs(_) => {
                assert!(bits_eq3(&got.pos, &want.pos), "{name} positions differ from scalar");
                if streams.normals() {
                    assert!(bits_eq3(&got.nrm, &want.nrm), "{name} normals differ from scalar");
                }
                if streams.tangents() {
                    let (g, w) = (&got.tan, &want.tan);
                    let eq =
                        [(&g.x(), &w.x()), (&g.y(), &w.y()), (&g.z(), &w.z()), (&g.w(), &w.w())]
                            .iter()
                            .all(|(a, b)| bits_eq(a, b));
                    assert!(eq, "{name} tangents differ from scalar");
                }
            }
            Engine::PageAligned(_) => {
                let (g, w) = (&got.paged, &want);
                let mut planes = vec![(0, w.pos.x()), (1, w.pos.y()), (2, w.pos.z())];
                if streams.normals() {
                    planes.extend([(3, w.nrm.x()), (4, w.nrm.y()), (5, w.nrm.z())]);
                }
                if streams.tangents() {
                    let t = &w.tan;
                    planes.extend([(6, t.x()), (7, t.y()), (8, t.z()), (9, t.w())]);
                }
                for (p, want) in planes {
                    assert!(bits_eq(g.plane(p), want), "{name}: plane {p} differs from scalar");
                }
            }
            Engine::Compact(_) | Engine::CompactSorted(_) => {
                // The compaction contract: `==` (not bits: the sign of a zero may differ)
                // to the plain call, vertex by vertex in the original order.
                let sorted = matches!(engine, Engine::CompactSorted(_));
                let back = |b: &[f32]| -> Vec<f32> {
                    if !sorted {
                        return b.to_vec();
                    }
                    let mut d = vec![0.0; b.len()];
                    self.sorted.order.restore_into(b, &mut d).expect("one entry per vertex");
                    d
                };
                let mut pairs = vec![(got.pos.x(), want.pos.x()), (got.pos.y(), want.pos.y())];
                pairs.push((got.pos.z(), want.pos.z()));
                if streams.normals() {
                    pairs.extend([(got.nrm.x(), want.nrm.x()), (got.nrm.y(), want.nrm.y())]);
                    pairs.push((got.nrm.z(), want.nrm.z()));
                }
                if streams.tangents() {
                    pairs.extend([(got.tan.x(), want.tan.x()), (got.tan.y(), want.tan.y())]);
                    pairs.extend([(got.tan.z(), want.tan.z()), (got.tan.w(), want.tan.w())]);
                }
                for (g, w) in pairs {
                    assert!(back(g) == w, "{name} differs from the plain scalar call");
                }
            }
            Engine::Aos(_) | Engine::VertexBuffer(_) => {
                // Both keep the planar call's bits: compare vertex by vertex.
                let layout = VertexLayout::packed(streams.normals(), streams.tangents());
                let f = |v: usize, at: usize| {
                    let o = v * layout.stride + at;
                    f32::from_ne_bytes(got.vertex_buffer[o..o + 4].try_into().expect("4 bytes"))
                };
                let vb = matches!(engine, Engine::VertexBuffer(_));
                let get3 = |aos: &[Vec3], v: usize, at: Option<usize>| match (vb, at) {
                    (true, Some(at)) => [f(v, at), f(v, at + 4), f(v, at + 8)],
                    _ => aos[v].to_array(),
                };
                let planes = |b: &Vec3Buffer, v: usize| [b.x()[v], b.y()[v], b.z()[v]];
                for v in 0..self.n {
                    let bits = |a: [f32; 3]| a.map(f32::to_bits);
                    let p = get3(&got.aos_pos, v, Some(layout.position));
                    assert_eq!(bits(p), bits(planes(&want.pos, v)), "{name} position {v}");
                    if streams.normals() {
                        let q = get3(&got.aos_nrm, v, layout.normal);
                        assert_eq!(bits(q), bits(planes(&want.nrm, v)), "{name} normal {v}");
                    }
                }
            }
            Engine::NaiveGlam | Engine::NaiveGlamDqs => {
                for v in 0..self.n {
                    let p = Vec3::new(want.pos.x()[v], want.pos.y()[v], want.pos.z()[v]);
                    assert!((got.aos_pos[v] - p).length() < 1e-3, "{name} wrong at vertex {v}");
                    if streams.normals() {
                        let q = Vec3::new(want.nrm.x()[v], want.nrm.y()[v], want.nrm.z()[v]);
                        assert!((got.aos_nrm[v] - q).length() < 1e-3, "{name} normal {v}");
                    }
                }
            }
            Engine::Bandwidth => {
                assert!(bits_eq3(&got.pos, &self.pos), "{name} did not copy the positions");
            }
            #[cfg(not(target_arch = "wasm32"))]
            Engine::ParallelBandwidth => {
                assert!(bits_eq3(&got.pos, &self.pos), "{name} did not copy the positions");
                if streams.normals() {
                    assert!(bits_eq3(&got.nrm, &self.nrm), "{name} did not copy the normals");
                }
            }
            #[cfg(skinning_ozz_rs)]
            Engine::OzzRs => {
                let aos = |v: &[glam_ozz::Vec3]| v.iter().map(|p| p.to_array()).collect::<Vec<_>>();
                let nrm = streams.normals().then(|| aos(&got.ozz_rs_nrm));
                check_aos(name, &aos(&got.ozz_rs_pos), nrm.as_deref(), &want);
            }
        }
    }

    /// Bytes one call moves: vertex planes in and out, influence planes in.
    pub fn bytes(&self, streams: Streams) -> usize {
        let planes = match streams {
            Streams::P => 3,
            Streams::Pn => 6,
            Streams::Pnt => 10,
        };
        let infl = std::mem::size_of::<J>() + std::mem::size_of::<W>();
        self.n * (2 * 4 * planes + self.slots * infl)
    }
}

/// Relative tolerance for engines outside the crate with another operation order
/// (ozz's): |got − want| ≤ `OZZ_REL` · max(|want|, 1) per component, i.e. 1e-5 relative
/// with an absolute floor of 1e-5 below magnitude 1. Positions reach |12| and sum K terms
/// of that size, so components near zero carry absolute rounding error of a few 1e-7
/// (and ozz restores the last weight as 1 − Σ others): relative error alone would fail
/// there for no fault.
pub const OZZ_REL: f32 = 1e-5;

/// Checks AoS float3 outputs against `want` (the scalar backend's output) to
/// [`OZZ_REL`], panicking with the first offending vertex.
pub fn check_aos(name: &str, pos: &[[f32; 3]], nrm: Option<&[[f32; 3]]>, want: &Outputs) {
    let close = |g: f32, w: f32| (g - w).abs() <= OZZ_REL * w.abs().max(1.0);
    let planes = |b: &Vec3Buffer, v: usize| [b.x()[v], b.y()[v], b.z()[v]];
    let mut streams = vec![("position", pos, &want.pos)];
    if let Some(n) = nrm {
        streams.push(("normal", n, &want.nrm));
    }
    for (what, got, want) in streams {
        assert_eq!(got.len(), want.x().len(), "{name}: {what} count");
        for (v, g) in got.iter().enumerate() {
            let w = planes(want, v);
            assert!(
                g.iter().zip(&w).all(|(&g, &w)| close(g, w)),
                "{name}: {what} {v} is {g:?}, scalar says {w:?} (tolerance {OZZ_REL} relative)"
            );
        }
    }
}

fn copy3(src: &Vec3Buffer, dst: &mut Vec3Buffer) {
    let mut d = dst.planes_mut();
    for (d, s) in d.planes_mut().into_iter().zip(src.planes().planes()) {
        d.copy_from_slice(s);
    }
}

/// XOR of all 8-byte words (and the unaligned ends' bytes): streams through memory and
/// vectorises, so it costs what reading the bytes costs.
fn xor_fold(bytes: &[u8]) -> u64 {
    let (head, words, tail) = bytemuck::pod_align_to::<u8, u64>(bytes);
    let mut acc = [0u64; 8];
    let mut chunks = words.chunks_exact(8);
    for c in &mut chunks {
        for (a, w) in acc.iter_mut().zip(c) {
            *a ^= w;
        }
    }
    let ends = head.iter().chain(tail).fold(0, |a, &b| a ^ u64::from(b));
    let rest = chunks.remainder().iter().fold(ends, |a, w| a ^ w);
    acc.iter().fold(rest, |a, w| a ^ w)
}

fn bits_eq(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

fn bits_eq3(a: &Vec3Buffer, b: &Vec3Buffer) -> bool {
    bits_eq(a.x(), b.x()) && bits_eq(a.y(), b.y()) && bits_eq(a.z(), b.z())
}
