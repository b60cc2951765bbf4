//! The benchmark mesh: the benches' random scene (`benches/common/mod.rs`, `scene(n, 4,
//! 64)`), written again here with a seed.
//!
//! With the default seed it is that scene bit for bit (`tests/scene.rs` checks it against
//! the benches' own code): `n` random positions in [−1, 1)³ and unit normals, 64 joints
//! with random rigid motions (rotation up to 3 rad about a random axis, translation up to
//! 10), and per vertex four random joints with random weights normalised to sum to one,
//! as u16 joints and f32 weights.

use skinning::glam::{Affine3A, Quat, Vec3};
use skinning::{
    Backend, Error, InfluenceBuffer, JointMatrix, PlaneLayout, SkinInput, SkinOptions, SkinOutput,
    Vec3Buffer, WeightSumPolicy,
};

/// The benches' geometry seed; [`BenchScene::new`] with it builds their scene exactly.
pub const BENCH_SEED: u64 = 0x9e37_79b9_7f4a_7c15;
/// The benches' influence seed, used with [`BENCH_SEED`].
const BENCH_INFLUENCE_SEED: u64 = 12345;
/// Joints in the palette.
pub const JOINTS: usize = 64;
/// Influences per vertex.
pub const SLOTS: usize = 4;

/// xorshift64, the benches' generator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// Uniform in [0, 1).
    fn f(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in [−1, 1)³.
    fn v(&mut self) -> Vec3 {
        Vec3::new(self.f() * 2.0 - 1.0, self.f() * 2.0 - 1.0, self.f() * 2.0 - 1.0)
    }
}

/// The random mesh, its palette and its output buffers (positions and normals).
pub struct BenchScene {
    positions: Vec3Buffer,
    normals: Vec3Buffer,
    influences: InfluenceBuffer<u16, f32>,
    palette: Vec<JointMatrix>,
    out_positions: Vec3Buffer,
    out_normals: Vec3Buffer,
}

impl BenchScene {
    /// `vertices` random vertices from `seed`: the geometry and palette from
    /// xorshift64(`seed`), the influences from xorshift64(`seed ^ BENCH_SEED ^ 12345`), so
    /// [`BENCH_SEED`] gives the benches' scene. Seed 0 (xorshift's fixed point) means
    /// [`BENCH_SEED`].
    ///
    /// # Errors
    /// None in practice: the influences it generates are valid.
    pub fn new(vertices: usize, seed: u64) -> Result<BenchScene, Error> {
        let seed = if seed == 0 { BENCH_SEED } else { seed };
        let n = vertices;
        let mut r = Rng(seed);
        let positions: Vec<Vec3> = (0..n).map(|_| r.v()).collect();
        let normals: Vec<Vec3> = (0..n).map(|_| r.v().normalize_or(Vec3::Y)).collect();
        // The benches draw a tangent per vertex next: drawn and dropped here, so the
        // palette that follows is theirs.
        for _ in 0..n {
            r.v();
        }
        let palette = (0..JOINTS)
            .map(|_| {
                let q = Quat::from_scaled_axis(r.v() * 3.0);
                JointMatrix::from(Affine3A::from_rotation_translation(q, r.v() * 10.0))
            })
            .collect();
        let mut r = Rng(seed ^ BENCH_SEED ^ BENCH_INFLUENCE_SEED);
        let (mut joints, mut weights) = (vec![0u16; n * SLOTS], vec![0.0f32; n * SLOTS]);
        for v in 0..n {
            let ws: Vec<f32> = (0..SLOTS).map(|_| r.f() + 0.05).collect();
            let sum: f32 = ws.iter().sum();
            for (k, w) in ws.iter().enumerate() {
                joints[k * n + v] = (r.next() % JOINTS as u64) as u16;
                weights[k * n + v] = w / sum;
            }
        }
        let layout = PlaneLayout { slots: SLOTS, vertices: n };
        let influences = InfluenceBuffer::from_planes(
            joints,
            weights,
            layout,
            JOINTS,
            WeightSumPolicy::DEFAULT,
        )?;
        Ok(BenchScene {
            positions: Vec3Buffer::from_vec3(&positions),
            normals: Vec3Buffer::from_vec3(&normals),
            influences,
            palette,
            out_positions: Vec3Buffer::zeroed(n),
            out_normals: Vec3Buffer::zeroed(n),
        })
    }

    /// Skins positions and normals once ([`skinning::skin`], or `backend`'s).
    ///
    /// # Errors
    /// [`Error::BackendUnavailable`] for a forced backend this CPU lacks.
    pub fn skin(&mut self, backend: Option<Backend>) -> Result<(), Error> {
        let input = SkinInput::new(self.positions.planes()).with_normals(self.normals.planes());
        let mut output = SkinOutput::new(self.out_positions.planes_mut())
            .with_normals(self.out_normals.planes_mut());
        let (palette, influences) = (&self.palette[..], self.influences.view());
        let options = SkinOptions::default();
        match backend {
            Some(b) => b.skin(palette, &influences, &input, &mut output, options),
            None => skinning::skin(palette, &influences, &input, &mut output, options),
        }
    }

    /// [`checksum`](crate::checksum) of the last skinned output.
    pub fn checksum(&self) -> u64 {
        crate::checksum(self.out_positions.planes(), self.out_normals.planes())
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the scene has no vertices.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The bind-pose positions and normals, influences and palette (for the test that
    /// compares them with the benches' scene).
    pub fn inputs(&self) -> (&Vec3Buffer, &Vec3Buffer, &InfluenceBuffer<u16, f32>, &[JointMatrix]) {
        (&self.positions, &self.normals, &self.influences, &self.palette)
    }
}
