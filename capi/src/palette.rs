//! Palettes: computing one from a skeleton and local transforms, converting matrices
//! into the kernel's layout, and matrices into dual quaternions.

use skinning::glam::{Affine3A, Mat4};
use skinning::skeleton::{MAX_JOINTS, Skeleton};
use skinning::{DualQuat, Error, JointMatrix, Stream};

use crate::raw::{Outputs, check, enum_value, slice, slice_mut};
use crate::skin::{skinning_dual_quat, skinning_joint_matrix};
use crate::status::{Failure, Fault, entry, skinning_error_info, skinning_status};

/// How the floats of one matrix are laid out in memory: `SKINNING_LAYOUT_ROWS_3X4` or
/// `SKINNING_LAYOUT_COLUMNS_4X4`.
pub type skinning_matrix_layout = i32;
/// 12 floats, three rows `[m0, m1, m2, t]`: the rows of a `skinning_joint_matrix`,
/// without its bottom row.
pub const SKINNING_LAYOUT_ROWS_3X4: i32 = 1;
/// 16 floats, four columns (glTF, OpenGL, glam `Mat4`): `m00 m10 m20 m30, m01 ...,
/// t0 t1 t2 1`. Read: the bottom row is ignored (an affine matrix's is `0 0 0 1`).
/// Written: the bottom row is `0 0 0 1`.
pub const SKINNING_LAYOUT_COLUMNS_4X4: i32 = 2;

/// The parent entry of a root joint.
pub const SKINNING_NO_PARENT: u16 = 0xFFFF;

/// `count` matrices of `layout` at `data` (12 or 16 floats each), read.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct skinning_matrices {
    /// The first float of the first matrix.
    pub data: *const f32,
    /// Matrices (not floats).
    pub count: usize,
    /// `SKINNING_LAYOUT_ROWS_3X4` or `SKINNING_LAYOUT_COLUMNS_4X4`.
    pub layout: skinning_matrix_layout,
}

/// `count` matrices of `layout` at `data`, written.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct skinning_matrices_mut {
    /// The first float of the first matrix.
    pub data: *mut f32,
    /// Matrices (not floats).
    pub count: usize,
    /// `SKINNING_LAYOUT_ROWS_3X4` or `SKINNING_LAYOUT_COLUMNS_4X4`.
    pub layout: skinning_matrix_layout,
}

/// A checked matrix layout: floats per matrix.
#[derive(Clone, Copy, PartialEq)]
enum Layout {
    Rows,
    Columns,
}

impl Layout {
    fn of(
        value: skinning_matrix_layout,
        argument: &'static core::ffi::CStr,
    ) -> Result<Self, Fault> {
        let v =
            enum_value(value, &[SKINNING_LAYOUT_ROWS_3X4, SKINNING_LAYOUT_COLUMNS_4X4], argument)?;
        Ok(if v == SKINNING_LAYOUT_ROWS_3X4 { Layout::Rows } else { Layout::Columns })
    }

    fn floats(self) -> usize {
        match self {
            Layout::Rows => 12,
            Layout::Columns => 16,
        }
    }

    /// Matrix `i` of `data` as the affine map it stands for (exactly: a permutation of
    /// its floats; glam's padding lanes take no part in the result's x, y, z).
    fn read(self, data: &[f32], i: usize) -> Affine3A {
        let n = self.floats();
        let m = &data[i * n..i * n + n];
        match self {
            Layout::Rows => {
                let r = |k: usize| [m[4 * k], m[4 * k + 1], m[4 * k + 2], m[4 * k + 3]];
                Affine3A::from(JointMatrix::from_rows([r(0), r(1), r(2)]))
            }
            Layout::Columns => Affine3A::from_mat4(Mat4::from_cols_slice(m)),
        }
    }

    /// Writes `a` as matrix `i` of `data`.
    fn write(self, data: &mut [f32], i: usize, a: Affine3A) {
        let n = self.floats();
        let m = &mut data[i * n..i * n + n];
        match self {
            Layout::Rows => m.copy_from_slice(&JointMatrix::from(a).to_array()),
            Layout::Columns => m.copy_from_slice(&Mat4::from(a).to_cols_array()),
        }
    }
}

/// The layout and floats of a `skinning_matrices`, checked.
///
/// # Safety
/// `m.data` points to `m.count` matrices of `m.layout` (or anything if `count` is 0).
unsafe fn floats<'a>(
    m: &skinning_matrices,
    data: &'static core::ffi::CStr,
    layout: &'static core::ffi::CStr,
) -> Result<(Layout, &'a [f32]), Fault> {
    let l = Layout::of(m.layout, layout)?;
    let n = m
        .count
        .checked_mul(l.floats())
        .ok_or(Fault::Overflow { argument: data, count: m.count })?;
    // SAFETY: `count` matrices of `floats()` floats each (the caller's contract).
    Ok((l, unsafe { slice(m.data, n, data) }?))
}

/// Computes one frame's model-space joint transforms and skinning palette (the crate's
/// `Skeleton::compute_palette`, bit for bit):
///
/// ```text
/// world[i]   = root · locals[i]               (parents[i] == SKINNING_NO_PARENT)
/// world[i]   = world[parents[i]] · locals[i]  (everyone else)
/// palette[i] = world[i] · inverse_binds[i]
/// ```
///
/// `parents` has `joint_count` entries, each `SKINNING_NO_PARENT` or a joint before it
/// (parents come first: one forward pass). Each matrix argument has its own layout;
/// `root` is NULL (identity) or one matrix in `locals.layout`. `world` is an output and
/// the pass's working storage, so no allocation is needed. No allocation; on error
/// nothing is written.
///
/// Errors, in the order checked: `SKINNING_ERROR_INVALID_ENUM` (a layout),
/// `SKINNING_ERROR_NULL_POINTER` / `SKINNING_ERROR_MISALIGNED` /
/// `SKINNING_ERROR_SIZE_OVERFLOW` (each buffer), `SKINNING_ERROR_OVERLAP` (`world` or
/// `palette`), `SKINNING_ERROR_TOO_MANY_JOINTS`, per joint
/// `SKINNING_ERROR_PARENT_OUT_OF_RANGE` and `SKINNING_ERROR_PARENT_ORDER`, then
/// `SKINNING_ERROR_LENGTH_MISMATCH` unless `inverse_binds`, `locals`, `world` and
/// `palette` (in that order) all have `joint_count` entries.
///
/// # Safety
/// Each pointer is NULL or points to its count of elements (matrices of its layout for
/// the `skinning_matrices`), the outputs writable; `root` NULL or one matrix; `info`
/// NULL or writable. None is written by another thread during the call.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn skinning_palette_compute(
    parents: *const u16,
    joint_count: usize,
    inverse_binds: skinning_matrices,
    locals: skinning_matrices,
    root: *const f32,
    world: skinning_matrices_mut,
    palette: *mut skinning_joint_matrix,
    palette_len: usize,
    info: *mut skinning_error_info,
) -> skinning_status {
    entry(info, || {
        let ib_layout = Layout::of(inverse_binds.layout, c"inverse_binds.layout")?;
        let local_layout = Layout::of(locals.layout, c"locals.layout")?;
        let world_layout = Layout::of(world.layout, c"world.layout")?;
        // SAFETY: each pointer holds its count of elements (this function's contract);
        // outputs are only checked here and sliced after the overlap check.
        let parents = unsafe { slice(parents, joint_count, c"parents") }?;
        // SAFETY: as above.
        let (_, ib) =
            unsafe { floats(&inverse_binds, c"inverse_binds.data", c"inverse_binds.layout") }?;
        // SAFETY: as above.
        let (_, lc) = unsafe { floats(&locals, c"locals.data", c"locals.layout") }?;
        let root_floats = if root.is_null() {
            &[][..]
        } else {
            // SAFETY: one matrix of the locals' layout (the contract).
            unsafe { slice(root, local_layout.floats(), c"root") }?
        };
        let world_floats = world
            .count
            .checked_mul(world_layout.floats())
            .ok_or(Fault::Overflow { argument: c"world.data", count: world.count })?;
        check(world.data as *const f32, world_floats, c"world.data")?;
        check(palette as *const skinning_joint_matrix, palette_len, c"palette")?;
        let mut outputs = Outputs::new();
        outputs.add(world.data, world_floats, c"world.data")?;
        outputs.add(palette, palette_len, c"palette")?;
        outputs.check(parents.as_ptr(), parents.len(), c"parents")?;
        outputs.check(ib.as_ptr(), ib.len(), c"inverse_binds.data")?;
        outputs.check(lc.as_ptr(), lc.len(), c"locals.data")?;
        outputs.check(root_floats.as_ptr(), root_floats.len(), c"root")?;
        let root =
            if root.is_null() { Affine3A::IDENTITY } else { local_layout.read(root_floats, 0) };

        // The crate's checks, in `Skeleton::new` then `compute_palette` order.
        check_parents(parents)?;
        check_len(Stream::InverseBinds, joint_count, inverse_binds.count)?;
        check_len(Stream::LocalTransforms, joint_count, locals.count)?;
        check_len(Stream::WorldTransforms, joint_count, world.count)?;
        check_len(Stream::Palette, joint_count, palette_len)?;

        // SAFETY: checked above, and disjoint from every other buffer of the call.
        let world_out = unsafe { slice_mut(world.data, world_floats, c"world.data") }?;
        // SAFETY: as above.
        let palette = unsafe { slice_mut(palette, palette_len, c"palette") }?;
        let palette: &mut [JointMatrix] =
            bytemuck::try_cast_slice_mut(palette).map_err(|_| Failure::Panic)?;
        for (i, &parent) in parents.iter().enumerate() {
            let base = match parent {
                SKINNING_NO_PARENT => root,
                p => world_layout.read(world_out, usize::from(p)),
            };
            // Joint `i` is a one-joint skeleton rooted at its parent's model transform:
            // the crate's `compute_palette` does the arithmetic (the same two products
            // in the same order as for the whole skeleton), and the caller's `world`
            // holds the parents' transforms (a lossless copy) instead of scratch memory.
            let ib = [ib_layout.read(ib, i)];
            let local = [local_layout.read(lc, i)];
            let mut w = [Affine3A::IDENTITY];
            let one = Skeleton::new(&[None], &ib)?;
            one.compute_palette(&local, base, &mut w, core::slice::from_mut(&mut palette[i]))?;
            world_layout.write(world_out, i, w[0]);
        }
        Ok(())
    })
}

/// `Error::LengthMismatch` unless `found == expected`.
fn check_len(stream: Stream, expected: usize, found: usize) -> Result<(), Error> {
    if found == expected { Ok(()) } else { Err(Error::LengthMismatch { stream, expected, found }) }
}

/// The crate's `validate_parents`, for `uint16_t` parents with `SKINNING_NO_PARENT`
/// roots (the crate takes `Option<u16>`, which C cannot lay out): the same rule, the
/// same errors, in the same order (a test compares the two on every small hierarchy).
fn check_parents(parents: &[u16]) -> Result<(), Error> {
    let joint_count = parents.len();
    if joint_count > MAX_JOINTS {
        return Err(Error::TooManyJoints { count: joint_count, max: MAX_JOINTS });
    }
    for (joint, &parent) in parents.iter().enumerate() {
        if parent == SKINNING_NO_PARENT {
            continue;
        }
        let parent = usize::from(parent);
        if parent >= joint_count {
            return Err(Error::ParentOutOfRange { joint, parent, joint_count });
        }
        if parent >= joint {
            return Err(Error::ParentOrder { joint, parent });
        }
    }
    Ok(())
}

/// Converts `src.count` matrices of either layout into the kernel's palette layout, for
/// engines that compute their own skinning matrices (a 4×4 column-major palette, say):
/// `out[i]` is matrix `i`. No allocation; on error nothing is written.
///
/// Errors: `SKINNING_ERROR_INVALID_ENUM` (`src.layout`), `SKINNING_ERROR_NULL_POINTER` /
/// `SKINNING_ERROR_MISALIGNED` / `SKINNING_ERROR_SIZE_OVERFLOW`, `SKINNING_ERROR_OVERLAP`,
/// `SKINNING_ERROR_LENGTH_MISMATCH` (`SKINNING_STREAM_PALETTE`) unless `out_len ==
/// src.count`.
///
/// # Safety
/// `src.data` points to `src.count` matrices; `out` to `out_len` writable entries;
/// `info` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skinning_palette_from_matrices(
    src: skinning_matrices,
    out: *mut skinning_joint_matrix,
    out_len: usize,
    info: *mut skinning_error_info,
) -> skinning_status {
    entry(info, || {
        // SAFETY: as the contract says.
        let (layout, m) = unsafe { floats(&src, c"src.data", c"src.layout") }?;
        check(out as *const skinning_joint_matrix, out_len, c"out")?;
        let mut outputs = Outputs::new();
        outputs.add(out, out_len, c"out")?;
        outputs.check(m.as_ptr(), m.len(), c"src.data")?;
        check_len(Stream::Palette, src.count, out_len)?;
        // SAFETY: checked above and disjoint from `src`.
        let out = unsafe { slice_mut(out, out_len, c"out") }?;
        for (i, o) in out.iter_mut().enumerate() {
            *o = bytemuck::cast(JointMatrix::from(layout.read(m, i)));
        }
        Ok(())
    })
}

/// Converts an LBS palette into a DQS one, once per frame (the crate's
/// `dual_quats_from_matrices`): `out[i]` is the dual quaternion of `matrices[i]`. A
/// matrix that scales, shears, mirrors or is not finite (more than 1e-4 from a
/// rotation) has none. No allocation; on error nothing is written.
///
/// Errors: `SKINNING_ERROR_NULL_POINTER` / `SKINNING_ERROR_MISALIGNED` /
/// `SKINNING_ERROR_SIZE_OVERFLOW`, `SKINNING_ERROR_OVERLAP`,
/// `SKINNING_ERROR_LENGTH_MISMATCH` (`SKINNING_STREAM_PALETTE`) unless `out_len ==
/// count`, `SKINNING_ERROR_NOT_RIGID` (`joint`, `value` = its deviation) for the first
/// matrix that is not a rotation and translation.
///
/// # Safety
/// `matrices` points to `count` entries, `out` to `out_len` writable ones; `info` NULL
/// or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skinning_dual_quats_from_matrices(
    matrices: *const skinning_joint_matrix,
    count: usize,
    out: *mut skinning_dual_quat,
    out_len: usize,
    info: *mut skinning_error_info,
) -> skinning_status {
    entry(info, || {
        // SAFETY: as the contract says.
        let m = unsafe { slice(matrices, count, c"matrices") }?;
        check(out as *const skinning_dual_quat, out_len, c"out")?;
        let mut outputs = Outputs::new();
        outputs.add(out, out_len, c"out")?;
        outputs.check(matrices, count, c"matrices")?;
        // SAFETY: checked above and disjoint from `matrices`.
        let out = unsafe { slice_mut(out, out_len, c"out") }?;
        let m: &[JointMatrix] = bytemuck::try_cast_slice(m).map_err(|_| Failure::Panic)?;
        let out: &mut [DualQuat] = bytemuck::try_cast_slice_mut(out).map_err(|_| Failure::Panic)?;
        Ok(skinning::dual_quats_from_matrices(m, out)?)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use skinning::skeleton::validate_parents;

    /// Every hierarchy of up to 5 joints whose parents are roots or joints 0..=5: the
    /// C-layout check says exactly what the crate's `validate_parents` says.
    #[test]
    fn parent_check_is_the_crates() {
        let choices = [SKINNING_NO_PARENT, 0, 1, 2, 3, 4, 5];
        for n in 0..=5usize {
            let total = choices.len().pow(n as u32);
            for mut code in 0..total {
                let mut c = [0u16; 5];
                let mut r = [None; 5];
                for j in 0..n {
                    let p = choices[code % choices.len()];
                    code /= choices.len();
                    c[j] = p;
                    r[j] = (p != SKINNING_NO_PARENT).then_some(p);
                }
                assert_eq!(check_parents(&c[..n]), validate_parents(&r[..n]), "{:?}", &c[..n]);
            }
        }
        let many = [SKINNING_NO_PARENT; MAX_JOINTS + 1];
        let none = [None; MAX_JOINTS + 1];
        assert_eq!(check_parents(&many), validate_parents(&none));
        assert_eq!(check_parents(&many[..MAX_JOINTS]), Ok(()));
    }

    #[test]
    fn layouts_round_trip_exactly() {
        let a = Affine3A::from_cols_array(&[
            0.1,
            0.2,
            0.3,
            0.4,
            0.5,
            0.6,
            0.7,
            0.8,
            0.9,
            -1.0,
            f32::MIN_POSITIVE,
            1e30,
        ]);
        for layout in [Layout::Rows, Layout::Columns] {
            let mut buf = [7.0f32; 32];
            layout.write(&mut buf, 1, a);
            assert_eq!(layout.read(&buf, 1), a);
            assert_eq!(buf[..layout.floats()], [7.0; 16][..layout.floats()]);
        }
        let mut buf = [7.0f32; 16];
        Layout::Columns.write(&mut buf, 0, a);
        assert_eq!([buf[3], buf[7], buf[11], buf[15]], [0.0, 0.0, 0.0, 1.0]);
    }
}
