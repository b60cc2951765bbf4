//! glTF 2.0 inputs as they come out of a file's accessors, turned into this crate's
//! influence planes and skeletons. No glTF parser is involved: these are pure functions
//! over raw accessor data, so any loader can feed them.
//!
//! # Vertex attributes
//! `JOINTS_n` is `u8` or `u16` `[4]` per vertex and `WEIGHTS_n` is `f32`, normalised
//! `u8` ([`Unorm8`](crate::Unorm8)) or normalised `u16` ([`Unorm16`](crate::Unorm16))
//! `[4]` per vertex. A tightly packed accessor can be viewed in place with
//! [`cast_elements`] (zero-copy through `bytemuck`, `None` if the bytes are misaligned or
//! not a whole number of elements); a strided (interleaved) one is copied out with
//! [`copy_strided`]. The views are then exactly the `(JOINTS_n, WEIGHTS_n)` sets of
//! [`InfluenceBuffer::from_gltf`](crate::InfluenceBuffer::from_gltf): one set gives 4
//! influences, two sets (`JOINTS_1`/`WEIGHTS_1`) give 8.
//!
//! # Inverse bind matrices
//! glTF stores them as column-major `[f32; 16]`; [`inverse_bind_from_column_major`],
//! [`inverse_binds_from_column_major_into`] and (feature `alloc`)
//! [`inverse_binds_from_column_major`] keep the affine part.
//!
//! # Skeletons (feature `alloc`)
//! A glTF skin names its joints by node index (`skin.joints`), and `JOINTS_n` refers to
//! positions in that list. The nodes form a hierarchy in which a joint's parent need not
//! be a joint (a non-joint ancestor's transform still applies), the joint list need not
//! be parents-first, and the transform of the node carrying the skinned mesh does not
//! apply. [`GltfSkeleton::new`] takes every node's parent and the skin's joint list and
//! builds a crate [`Skeleton`] over the joints **and all their ancestors**, sorted
//! parents-first (by depth, then node index), with identity inverse binds for the
//! non-joint nodes. Each frame [`GltfSkeleton::compute_palette`] takes every node's local
//! transform, runs [`Skeleton::compute_palette`] with a root of identity (so each world
//! transform is `world(parent) · local`, accumulated root to leaf as glTF viewers do) and
//! gathers the joints' matrices back so that `palette[i]` is skin joint `i`'s
//! `world(joint_i) · IBM_i`, the matrix `JOINTS_n` value `i` selects.

#[cfg(feature = "alloc")]
use alloc::vec::Vec;
use core::fmt;
use glam::{Affine3A, Mat4};

use crate::error::{Error, Stream, check_at_least, check_len};
#[cfg(feature = "alloc")]
use crate::palette::JointMatrix;
#[cfg(feature = "alloc")]
use crate::skeleton::{LocalTransform, OwnedSkeleton, Skeleton};

/// Views tightly packed accessor bytes as elements, without copying: `[[u16; 4]]` for
/// `JOINTS_n` as `UNSIGNED_SHORT`, `[[Unorm8; 4]]` for normalised `UNSIGNED_BYTE`
/// weights, `[[f32; 16]]` for inverse bind matrices, and so on.
///
/// `None` if `bytes` is not aligned for `T` or its length is not a multiple of
/// `size_of::<T>()` (then copy with [`copy_strided`], stride `size_of::<T>()`).
/// glTF data is little-endian, so on a big-endian target use [`copy_strided`] and swap.
///
/// ```
/// use skinning::gltf::cast_elements;
/// let bytes: [u8; 4] = [0, 1, 2, 3];
/// let joints: &[[u8; 4]] = cast_elements(&bytes).unwrap();
/// assert_eq!(joints, &[[0, 1, 2, 3]]);
/// ```
pub fn cast_elements<T: bytemuck::Pod>(bytes: &[u8]) -> Option<&[T]> {
    bytemuck::try_cast_slice(bytes).ok()
}

/// Copies `out.len()` elements of an accessor whose elements start every `stride` bytes
/// (glTF `byteStride`; pass `size_of::<T>()` for a packed accessor). Any alignment.
///
/// # Errors
/// [`Error::LengthMismatch`] (stream [`Stream::Interleaved`], in bytes) if `bytes` is
/// too short for `out.len()` elements, or `stride` is smaller than an element (the
/// `expected` value is then `size_of::<T>()`). Nothing is written on error.
pub fn copy_strided<T: bytemuck::Pod>(
    bytes: &[u8],
    stride: usize,
    out: &mut [T],
) -> Result<(), Error> {
    let size = core::mem::size_of::<T>();
    check_at_least(Stream::Interleaved, size, stride)?;
    let needed = match out.len() {
        0 => 0,
        n => (n - 1).saturating_mul(stride).saturating_add(size),
    };
    check_at_least(Stream::Interleaved, needed, bytes.len())?;
    for (i, o) in out.iter_mut().enumerate() {
        let at = i * stride;
        *o = bytemuck::pod_read_unaligned(&bytes[at..at + size]);
    }
    Ok(())
}

/// One glTF inverse bind matrix (column-major `[f32; 16]`, the accessor's order) as an
/// affine map. The bottom row, `[0, 0, 0, 1]` in a valid file, is not looked at.
///
/// ```
/// use glam::{Affine3A, Vec3};
/// use skinning::gltf::inverse_bind_from_column_major;
/// let m = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 2.0, 3.0, 1.0];
/// assert_eq!(inverse_bind_from_column_major(&m), Affine3A::from_translation(Vec3::new(1.0, 2.0, 3.0)));
/// ```
#[inline]
pub fn inverse_bind_from_column_major(m: &[f32; 16]) -> Affine3A {
    Affine3A::from_mat4(Mat4::from_cols_array(m))
}

/// Converts column-major inverse bind matrices into `out`, one per joint, without
/// allocating.
///
/// # Errors
/// [`Error::LengthMismatch`] (stream [`Stream::InverseBinds`]) if the lengths differ;
/// nothing is written then.
pub fn inverse_binds_from_column_major_into(
    src: &[[f32; 16]],
    out: &mut [Affine3A],
) -> Result<(), Error> {
    check_len(Stream::InverseBinds, src.len(), out.len())?;
    for (o, m) in out.iter_mut().zip(src) {
        *o = inverse_bind_from_column_major(m);
    }
    Ok(())
}

/// Converts column-major inverse bind matrices, one per joint (feature `alloc`).
#[cfg(feature = "alloc")]
pub fn inverse_binds_from_column_major(src: &[[f32; 16]]) -> Vec<Affine3A> {
    src.iter().map(inverse_bind_from_column_major).collect()
}

/// What can go wrong building a [`GltfSkeleton`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum GltfError {
    /// A parent or joint names a node `>= node_count`.
    NodeOutOfRange {
        /// The offending node index.
        node: usize,
        /// The number of nodes.
        node_count: usize,
    },
    /// Following parents from `node` never reaches a root.
    Cycle {
        /// A node on or above the cycle.
        node: usize,
    },
    /// A node appears twice in the joint list.
    DuplicateJoint {
        /// The second position of the node in the joint list.
        joint: usize,
        /// The node.
        node: usize,
    },
    /// An error of the crate's skeleton or stream code (counts and lengths).
    Skinning(Error),
}

impl From<Error> for GltfError {
    fn from(e: Error) -> Self {
        GltfError::Skinning(e)
    }
}

impl fmt::Display for GltfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GltfError::NodeOutOfRange { node, node_count } => {
                write!(f, "node {node} out of range ({node_count} nodes)")
            }
            GltfError::Cycle { node } => write!(f, "node {node}: the node hierarchy has a cycle"),
            GltfError::DuplicateJoint { joint, node } => {
                write!(f, "joint {joint}: node {node} is listed twice")
            }
            GltfError::Skinning(e) => write!(f, "{e}"),
        }
    }
}

impl core::error::Error for GltfError {}

/// A glTF skin as a crate [`Skeleton`] (feature `alloc`): the skin's joints plus every
/// ancestor node, parents-first. See the [module docs](self).
#[cfg(feature = "alloc")]
#[derive(Clone, Debug, PartialEq)]
pub struct GltfSkeleton {
    /// Skeleton index → glTF node index.
    nodes: Vec<usize>,
    /// Parents and inverse binds over `nodes`, validated once.
    skeleton: OwnedSkeleton,
    /// Skin joint `i` → skeleton index.
    joint_slots: Vec<u16>,
}

/// Per-frame working storage for [`GltfSkeleton::compute_palette`] (feature `alloc`).
#[cfg(feature = "alloc")]
#[derive(Clone, Debug)]
pub struct GltfScratch {
    /// Local transforms in skeleton order.
    pub locals: Vec<Affine3A>,
    /// World transforms in skeleton order ([`GltfSkeleton::nodes`] names their nodes).
    pub world: Vec<Affine3A>,
    /// The palette over all skeleton nodes, before gathering the joints.
    pub full: Vec<JointMatrix>,
}

#[cfg(feature = "alloc")]
impl GltfSkeleton {
    /// Builds the skeleton of one skin.
    ///
    /// * `node_parents[n]`: the parent of glTF node `n` (`None` for a scene root), for
    ///   every node of the file;
    /// * `joints`: the skin's `joints` list (node indices), in file order;
    /// * `inverse_binds`: one per joint, in the same order (identity when the skin has
    ///   none, as glTF specifies).
    ///
    /// # Errors
    /// [`GltfError::NodeOutOfRange`], [`GltfError::DuplicateJoint`], [`GltfError::Cycle`],
    /// and as [`GltfError::Skinning`]: [`Error::LengthMismatch`] if `inverse_binds` does
    /// not match `joints`, [`Error::TooManyJoints`] if joints and ancestors exceed
    /// [`MAX_JOINTS`](crate::skeleton::MAX_JOINTS).
    pub fn new(
        node_parents: &[Option<usize>],
        joints: &[usize],
        inverse_binds: &[Affine3A],
    ) -> Result<Self, GltfError> {
        let node_count = node_parents.len();
        check_len(Stream::InverseBinds, joints.len(), inverse_binds.len())?;
        // Which nodes are in the skeleton, and each one's depth.
        let mut joint_of: Vec<Option<usize>> = alloc::vec![None; node_count];
        let mut member = alloc::vec![false; node_count];
        for (j, &node) in joints.iter().enumerate() {
            if node >= node_count {
                return Err(GltfError::NodeOutOfRange { node, node_count });
            }
            if joint_of[node].is_some() {
                return Err(GltfError::DuplicateJoint { joint: j, node });
            }
            joint_of[node] = Some(j);
            let mut at = node;
            let mut steps = 0usize;
            loop {
                member[at] = true;
                match node_parents[at] {
                    None => break,
                    Some(p) if p >= node_count => {
                        return Err(GltfError::NodeOutOfRange { node: p, node_count });
                    }
                    Some(p) => at = p,
                }
                steps += 1;
                if steps > node_count {
                    return Err(GltfError::Cycle { node });
                }
            }
        }
        let depth = |mut n: usize| {
            let mut d = 0usize;
            while let Some(p) = node_parents[n] {
                n = p;
                d += 1;
            }
            d
        };
        let mut nodes: Vec<(usize, usize)> =
            (0..node_count).filter(|&n| member[n]).map(|n| (depth(n), n)).collect();
        nodes.sort_unstable();
        let nodes: Vec<usize> = nodes.into_iter().map(|(_, n)| n).collect();
        if nodes.len() > crate::skeleton::MAX_JOINTS {
            return Err(Error::TooManyJoints {
                count: nodes.len(),
                max: crate::skeleton::MAX_JOINTS,
            }
            .into());
        }
        let mut slot_of = alloc::vec![u16::MAX; node_count];
        for (k, &n) in nodes.iter().enumerate() {
            // k < MAX_JOINTS = 65536, checked above.
            slot_of[n] = k as u16;
        }
        let parents: Vec<Option<u16>> =
            nodes.iter().map(|&n| node_parents[n].map(|p| slot_of[p])).collect();
        let inverse_binds: Vec<Affine3A> = nodes
            .iter()
            .map(|&n| joint_of[n].map_or(Affine3A::IDENTITY, |j| inverse_binds[j]))
            .collect();
        let joint_slots = joints.iter().map(|&n| slot_of[n]).collect();
        // Parents-first by construction (a parent is one level shallower); validated anyway.
        let skeleton = OwnedSkeleton::from_inverse_binds(parents, inverse_binds)?;
        Ok(Self { nodes, skeleton, joint_slots })
    }

    /// The crate skeleton over the joints and their ancestors, parents-first
    /// (skeleton index `k` is glTF node [`nodes()`](Self::nodes)`[k]`).
    pub fn skeleton(&self) -> Skeleton<'_> {
        self.skeleton.as_skeleton()
    }

    /// The glTF node of each skeleton index.
    pub fn nodes(&self) -> &[usize] {
        &self.nodes
    }

    /// The skeleton index of each skin joint (`joint_slots()[i]` for `JOINTS_n` value `i`).
    pub fn joint_slots(&self) -> &[u16] {
        &self.joint_slots
    }

    /// The number of skin joints (the palette length).
    pub fn joint_count(&self) -> usize {
        self.joint_slots.len()
    }

    /// Working storage sized for this skeleton.
    pub fn scratch(&self) -> GltfScratch {
        let n = self.nodes.len();
        GltfScratch {
            locals: alloc::vec![Affine3A::IDENTITY; n],
            world: alloc::vec![Affine3A::IDENTITY; n],
            full: alloc::vec![JointMatrix::IDENTITY; n],
        }
    }

    /// One frame's palette from every node's local transform (`node_locals[n]` for glTF
    /// node `n`; only the skeleton's nodes are read): `palette[i] = world(joint_i) ·
    /// IBM_i`, `world = world(parent) · local` from the scene root down, through
    /// [`Skeleton::compute_palette`]. The skinned mesh's node transform plays no part.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`]: [`Stream::LocalTransforms`] if `node_locals` is
    /// shorter than the largest skeleton node + 1, [`Stream::Palette`] unless
    /// `palette.len() == joint_count()`, and those of [`Skeleton::compute_palette`] if
    /// `scratch` was not made by [`scratch`](Self::scratch).
    pub fn compute_palette<L: LocalTransform>(
        &self,
        node_locals: &[L],
        scratch: &mut GltfScratch,
        palette: &mut [JointMatrix],
    ) -> Result<(), Error> {
        let needed = self.nodes.iter().max().map_or(0, |&n| n + 1);
        check_at_least(Stream::LocalTransforms, needed, node_locals.len())?;
        check_len(Stream::Palette, self.joint_count(), palette.len())?;
        check_len(Stream::LocalTransforms, self.nodes.len(), scratch.locals.len())?;
        for (l, &n) in scratch.locals.iter_mut().zip(&self.nodes) {
            *l = node_locals[n].to_affine();
        }
        self.skeleton().compute_palette(
            &scratch.locals,
            Affine3A::IDENTITY,
            &mut scratch.world,
            &mut scratch.full,
        )?;
        for (p, &k) in palette.iter_mut().zip(&self.joint_slots) {
            *p = scratch.full[usize::from(k)];
        }
        Ok(())
    }
}

#[cfg(all(test, feature = "alloc"))]
mod tests {
    use super::*;
    use crate::Unorm8;
    use crate::skeleton::Trs;
    use glam::{Quat, Vec3, Vec3A};

    #[test]
    fn casts_and_copies() {
        let words: [u16; 8] = [0, 1, 2, 3, 4, 5, 6, 7];
        let bytes: &[u8] = bytemuck::cast_slice(&words);
        let j: &[[u16; 4]] = cast_elements(bytes).unwrap();
        assert_eq!(j, &[[0, 1, 2, 3], [4, 5, 6, 7]]);
        assert!(cast_elements::<[u16; 4]>(&bytes[1..9]).is_none());
        let mut out = [[0u16; 4]; 2];
        copy_strided(&bytes[..16], 8, &mut out).unwrap();
        assert_eq!(out, [[0, 1, 2, 3], [4, 5, 6, 7]]);
        let w: &[[Unorm8; 4]] = cast_elements(&[255u8, 0, 0, 0]).unwrap();
        assert_eq!(w[0][0], Unorm8(255));
        assert!(copy_strided(&bytes[..15], 8, &mut out).is_err());
        assert!(copy_strided(&bytes[..16], 4, &mut out).is_err());
    }

    /// Nodes: 0 = scene root (not a joint, translated), 1 = joint B (child of 3),
    /// 2 = mesh node, 3 = joint A (child of 0), 4 = non-joint between 3 and 5,
    /// 5 = joint C. Joint list [C, B, A]: not parents-first.
    #[test]
    fn hierarchy_with_non_joint_ancestors_and_unsorted_joints() {
        let parents = [None, Some(3), None, Some(0), Some(3), Some(4)];
        let joints = [5, 1, 3];
        let ibm = [
            Affine3A::from_translation(Vec3::new(0.0, -3.0, 0.0)),
            Affine3A::from_translation(Vec3::new(-1.0, 0.0, 0.0)),
            Affine3A::IDENTITY,
        ];
        let s = GltfSkeleton::new(&parents, &joints, &ibm).unwrap();
        assert_eq!(s.nodes(), &[0, 3, 1, 4, 5]);
        assert_eq!(s.joint_slots(), &[4, 2, 1]);
        let mut locals = [Trs::IDENTITY; 6];
        locals[0].translation = Vec3::new(10.0, 0.0, 0.0);
        locals[1].translation = Vec3::X;
        locals[2].translation = Vec3::splat(100.0); // mesh node: must not apply
        locals[3].rotation = Quat::from_rotation_z(core::f32::consts::FRAC_PI_2);
        locals[4].translation = Vec3::Y;
        locals[5].translation = Vec3::new(0.0, 2.0, 0.0);
        let mut scratch = s.scratch();
        let mut palette = [JointMatrix::IDENTITY; 3];
        s.compute_palette(&locals, &mut scratch, &mut palette).unwrap();
        // Independent computation: world matrices by walking the parents.
        let world = |mut n: usize| {
            let mut m = locals[n].to_affine();
            while let Some(p) = parents[n] {
                m = locals[p].to_affine() * m;
                n = p;
            }
            m
        };
        for (i, &n) in joints.iter().enumerate() {
            let want = JointMatrix::from(world(n) * ibm[i]);
            for r in 0..3 {
                for c in 0..4 {
                    assert!((palette[i].rows[r][c] - want.rows[r][c]).abs() < 1e-5, "joint {i}");
                }
            }
        }
        // Joint C, bound at (0, 3, 0): non-joint node 4 lifts it, the root moves it by 10,
        // joint A turns it a quarter about z: (0,3,0) -> (-3,0,0) + (10,0,0).
        let p = palette[0].transform_point(Vec3A::new(0.0, 3.0, 0.0));
        assert!((p - Vec3A::new(7.0, 0.0, 0.0)).abs().max_element() < 1e-5, "{p:?}");
    }

    #[test]
    fn hierarchy_errors() {
        let id = [Affine3A::IDENTITY];
        assert_eq!(
            GltfSkeleton::new(&[None], &[3], &id),
            Err(GltfError::NodeOutOfRange { node: 3, node_count: 1 })
        );
        assert_eq!(
            GltfSkeleton::new(&[Some(1), Some(0)], &[0], &id),
            Err(GltfError::Cycle { node: 0 })
        );
        assert_eq!(
            GltfSkeleton::new(&[None], &[0, 0], &[Affine3A::IDENTITY; 2]),
            Err(GltfError::DuplicateJoint { joint: 1, node: 0 })
        );
        assert!(matches!(
            GltfSkeleton::new(&[None], &[0], &[]),
            Err(GltfError::Skinning(Error::LengthMismatch { .. }))
        ));
    }

    #[test]
    fn inverse_binds_column_major() {
        let mut m = [0.0f32; 16];
        for (i, v) in m.iter_mut().enumerate() {
            *v = i as f32;
        }
        let a = inverse_bind_from_column_major(&m);
        assert_eq!(a.matrix3.x_axis.to_array(), [0.0, 1.0, 2.0]);
        assert_eq!(a.translation.to_array(), [12.0, 13.0, 14.0]);
        let v = inverse_binds_from_column_major(&[m, m]);
        assert_eq!(v, [a, a]);
        let mut out = [Affine3A::IDENTITY; 1];
        assert!(inverse_binds_from_column_major_into(&[m, m], &mut out).is_err());
    }
}
