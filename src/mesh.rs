//! An owned skinned mesh (`alloc` feature): bind-pose streams in staggered planes and
//! validated influences of any type pair, checked once when built, so every view is
//! infallible and a frame's call can only fail on the palette.
//!
//! ```
//! use skinning::glam::{Affine3A, Vec3};
//! use skinning::*;
//! let (j, w) = ([[0u8, 1, 0, 0]; 2], [[0.5f32, 0.5, 0.0, 0.0]; 2]);
//! let infl = AnyInfluenceBuffer::from_gltf(
//!     &[(JointSet::U8(&j), WeightSet::F32(&w))],
//!     2,
//!     WeightSumPolicy::DEFAULT,
//! )?;
//! let mesh = Mesh::new(&[Vec3::ZERO, Vec3::X], infl)?.with_normals(&[Vec3::Z; 2])?;
//! let mut posed = mesh.output();
//! let palette = [JointMatrix::IDENTITY, JointMatrix::from(Affine3A::from_translation(Vec3::Y * 2.0))];
//! mesh.skin(&palette, &mut posed, SkinOptions::default())?;
//! assert_eq!(posed.positions().to_vec3(), [Vec3::Y, Vec3::new(1.0, 1.0, 0.0)]);
//! assert_eq!(posed.bounds().max, Vec3::new(1.0, 1.0, 0.0));
//! # Ok::<(), skinning::Error>(())
//! ```

use crate::bounds::Aabb;
use crate::dispatch::{Backend, SkinInput, SkinOptions, SkinOutput};
use crate::error::{Error, Stream, check_len};
use crate::palette::PaletteEntry;
use crate::streams::{AnyInfluenceBuffer, AnyInfluences, Vec3Buffer, Vec4Buffer};
use crate::vertices::{Vec3Like, Vec4Like, VertexBufferOutput};

/// Bind-pose vertices and their influences, owned and validated together.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    positions: Vec3Buffer,
    normals: Option<Vec3Buffer>,
    tangents: Option<Vec4Buffer>,
    influences: AnyInfluenceBuffer,
}

fn buffer3<V: Vec3Like>(src: &[V]) -> Vec3Buffer {
    let mut b = Vec3Buffer::zeroed(src.len());
    let mut planes = b.planes_mut();
    let [x, y, z] = planes.planes_mut();
    for (i, v) in src.iter().enumerate() {
        [x[i], y[i], z[i]] = v.components();
    }
    b
}

impl Mesh {
    /// A mesh from positions ([`glam::Vec3`] or `[f32; 3]` values) and influences
    /// (an [`AnyInfluenceBuffer`] or a typed [`crate::InfluenceBuffer`]).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] ([`Stream::Positions`]) unless there is one position per
    /// influenced vertex.
    pub fn new<V: Vec3Like>(
        positions: &[V],
        influences: impl Into<AnyInfluenceBuffer>,
    ) -> Result<Self, Error> {
        let influences = influences.into();
        check_len(Stream::Positions, influences.len(), positions.len())?;
        Ok(Self { positions: buffer3(positions), normals: None, tangents: None, influences })
    }

    /// Adds normals.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] ([`Stream::Normals`]) unless one per vertex.
    pub fn with_normals<V: Vec3Like>(mut self, normals: &[V]) -> Result<Self, Error> {
        check_len(Stream::Normals, self.len(), normals.len())?;
        self.normals = Some(buffer3(normals));
        Ok(self)
    }

    /// Adds tangents (xyz and the handedness w: [`glam::Vec4`] or `[f32; 4]`).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] ([`Stream::Tangents`]) unless one per vertex.
    pub fn with_tangents<V: Vec4Like>(mut self, tangents: &[V]) -> Result<Self, Error> {
        check_len(Stream::Tangents, self.len(), tangents.len())?;
        let mut b = Vec4Buffer::zeroed(tangents.len());
        let mut planes = b.planes_mut();
        let [x, y, z, w] = planes.planes_mut();
        for (i, v) in tangents.iter().enumerate() {
            [x[i], y[i], z[i], w[i]] = v.components();
        }
        self.tangents = Some(b);
        Ok(self)
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the mesh has no vertices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The bind-pose streams, as [`crate::skin`] takes them.
    pub fn input(&self) -> SkinInput<'_> {
        SkinInput {
            positions: self.positions.planes(),
            normals: self.normals.as_ref().map(Vec3Buffer::planes),
            tangents: self.tangents.as_ref().map(Vec4Buffer::planes),
        }
    }

    /// The influences.
    pub fn influences(&self) -> AnyInfluences<'_> {
        self.influences.view()
    }

    /// Output buffers for every stream this mesh has.
    pub fn output(&self) -> SkinnedVertices {
        SkinnedVertices {
            positions: Vec3Buffer::zeroed(self.len()),
            normals: self.normals.as_ref().map(|_| Vec3Buffer::zeroed(self.len())),
            tangents: self.tangents.as_ref().map(|_| Vec4Buffer::zeroed(self.len())),
            bounds: Aabb::EMPTY,
        }
    }

    /// Skins every stream `out` has room for with the fastest backend, and records the
    /// box of the positions in `out`.
    ///
    /// # Errors
    /// [`Error::PaletteTooShort`]; [`Error::LengthMismatch`] or [`Error::MissingInput`]
    /// only when `out` was made for another mesh. Nothing is written on error.
    pub fn skin<P: PaletteEntry>(
        &self,
        palette: &[P],
        out: &mut SkinnedVertices,
        options: SkinOptions,
    ) -> Result<(), Error> {
        self.skin_with(Backend::detect(), palette, out, options)
    }

    /// [`Mesh::skin`] with a chosen backend.
    ///
    /// # Errors
    /// As [`Mesh::skin`], plus [`Error::BackendUnavailable`].
    pub fn skin_with<P: PaletteEntry>(
        &self,
        backend: Backend,
        palette: &[P],
        out: &mut SkinnedVertices,
        options: SkinOptions,
    ) -> Result<(), Error> {
        let SkinnedVertices { positions, normals, tangents, bounds } = out;
        let mut output = SkinOutput {
            positions: positions.planes_mut(),
            normals: normals.as_mut().map(Vec3Buffer::planes_mut),
            tangents: tangents.as_mut().map(Vec4Buffer::planes_mut),
            bounds: Some(bounds),
        };
        backend.skin_any(palette, &self.influences(), &self.input(), &mut output, options)
    }

    /// Skins into an interleaved GPU vertex buffer ([`crate::skin_vertex_buffer`]).
    ///
    /// # Errors
    /// As [`crate::skin_vertex_buffer`].
    pub fn skin_vertex_buffer<P: PaletteEntry>(
        &self,
        palette: &[P],
        out: &mut VertexBufferOutput<'_>,
        options: SkinOptions,
    ) -> Result<(), Error> {
        crate::skin_vertex_buffer(palette, &self.influences(), &self.input(), out, options)
    }
}

/// Skinned streams of a [`Mesh`] ([`Mesh::output`]) and the box of their positions.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinnedVertices {
    positions: Vec3Buffer,
    normals: Option<Vec3Buffer>,
    tangents: Option<Vec4Buffer>,
    bounds: Aabb,
}

impl SkinnedVertices {
    /// Skinned positions.
    pub fn positions(&self) -> &Vec3Buffer {
        &self.positions
    }

    /// Skinned normals, if the mesh has normals.
    pub fn normals(&self) -> Option<&Vec3Buffer> {
        self.normals.as_ref()
    }

    /// Skinned tangents, if the mesh has tangents.
    pub fn tangents(&self) -> Option<&Vec4Buffer> {
        self.tangents.as_ref()
    }

    /// The box of the positions of the last [`Mesh::skin`] call (empty before one).
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }
}
