//! Influences: the caller's joint and weight planes, validated once by the crate
//! (`skinning::Influences::new`) into caller-owned storage (`skinning_influences`).

use core::ffi::{CStr, c_void};

use skinning::{
    AnyInfluences, Influences, MAX_INFLUENCES, SUM_TOLERANCE, Unorm8, Unorm16, WeightSumPolicy,
};

use crate::raw::{enum_value, slice};
use crate::status::{Failure, Fault, entry, skinning_error_info, skinning_status};

/// The type of every joint plane: `SKINNING_JOINT_U8` or `SKINNING_JOINT_U16`.
pub type skinning_joint_type = i32;
/// `uint8_t` joint indices (up to 256 joints).
pub const SKINNING_JOINT_U8: i32 = 1;
/// `uint16_t` joint indices (up to 65536 joints).
pub const SKINNING_JOINT_U16: i32 = 2;

/// The type of every weight plane, one of glTF's three `WEIGHTS_n` component types:
/// `SKINNING_WEIGHT_F32`, `SKINNING_WEIGHT_UNORM8` or `SKINNING_WEIGHT_UNORM16`.
pub type skinning_weight_type = i32;
/// `float` weights.
pub const SKINNING_WEIGHT_F32: i32 = 1;
/// `uint8_t` weights normalised to `q / 255`.
pub const SKINNING_WEIGHT_UNORM8: i32 = 2;
/// `uint16_t` weights normalised to `q / 65535`.
pub const SKINNING_WEIGHT_UNORM16: i32 = 3;

/// How `skinning_influences_init` checks each vertex's weight sum, one of the
/// `SKINNING_WEIGHT_SUMS_*` constants (weights are always checked to be finite and
/// non-negative).
pub type skinning_weight_sums = i32;
/// `|Σw − 1| ≤ SKINNING_SUM_TOLERANCE`, and no vertex with all weights zero (the
/// crate's default; 0, so a zeroed descriptor gets it).
pub const SKINNING_WEIGHT_SUMS_DEFAULT: i32 = 0;
/// `|Σw − 1| ≤ tolerance` (the descriptor's), and no vertex with all weights zero.
pub const SKINNING_WEIGHT_SUMS_NEAR_ONE: i32 = 1;
/// Sums are not checked (a sum other than 1 scales the vertex).
pub const SKINNING_WEIGHT_SUMS_UNCHECKED: i32 = 2;

/// The default weight-sum tolerance, 2·10⁻³: above float rounding and three-decimal
/// exporters, below one step of a `u8` weight (1/255), so quantised weights whose
/// integers do not add up are reported.
pub const SKINNING_SUM_TOLERANCE: f32 = 2e-3;

/// The most influence slots a vertex can have.
pub const SKINNING_MAX_INFLUENCES: usize = 8;

// The header needs literals; these are the crate's values.
const _: () = assert!(SKINNING_MAX_INFLUENCES == MAX_INFLUENCES);
const _: () = assert!(SKINNING_SUM_TOLERANCE == SUM_TOLERANCE);

/// What `skinning_influences_init` validates: `slots` joint planes and `slots` weight
/// planes of `vertex_count` elements each, slot `k` being `joints[k]` and `weights[k]`
/// (glTF's `JOINTS_0`/`WEIGHTS_0` are slots 0–3, `JOINTS_1`/`WEIGHTS_1` slots 4–7).
/// Entries past `slots` are not read. Zero-initialise it and set the fields: a zero
/// `weight_sums` is the default check.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct skinning_influences_desc {
    /// `SKINNING_JOINT_U8` or `SKINNING_JOINT_U16`.
    pub joint_type: skinning_joint_type,
    /// `SKINNING_WEIGHT_F32`, `SKINNING_WEIGHT_UNORM8` or `SKINNING_WEIGHT_UNORM16`.
    pub weight_type: skinning_weight_type,
    /// Slots per vertex, 1 to `SKINNING_MAX_INFLUENCES`.
    pub slots: usize,
    /// Vertices: the length of every plane.
    pub vertex_count: usize,
    /// The skeleton's joint count: every joint index must be below it.
    pub joint_count: usize,
    /// The weight-sum check.
    pub weight_sums: skinning_weight_sums,
    /// The tolerance of `SKINNING_WEIGHT_SUMS_NEAR_ONE` (ignored otherwise).
    pub tolerance: f32,
    /// Slot `k`'s joint plane (`uint8_t` or `uint16_t` elements).
    pub joints: [*const c_void; SKINNING_MAX_INFLUENCES],
    /// Slot `k`'s weight plane (`float`, `uint8_t` or `uint16_t` elements).
    pub weights: [*const c_void; SKINNING_MAX_INFLUENCES],
}

/// Validated influences, in storage the caller owns (a local, a field of its mesh):
/// opaque, filled by `skinning_influences_init`, read by the skinning calls.
///
/// It holds pointers to the caller's planes, so those must stay alive and unchanged
/// while it is used; it owns nothing, needs no freeing, and may be copied with
/// `memcpy` or assignment. Skinning calls refuse one that no successful init filled
/// (`SKINNING_ERROR_UNINITIALIZED`), as far as its token can tell.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct skinning_influences {
    /// Private: a token and the validated view. Do not read or write.
    pub opaque: [u64; 40],
}

/// "SKININF1": the token of a filled `skinning_influences`.
const TOKEN: u64 = u64::from_le_bytes(*b"SKININF1");

/// The validated view stored after the token.
type Stored = AnyInfluences<'static>;

const _: () = assert!(size_of::<Stored>() + 8 <= size_of::<skinning_influences>());

impl skinning_influences {
    /// The validated view this struct holds, or `None` if no successful init filled it.
    ///
    /// # Safety
    /// If it was filled, the planes it was filled from must still be alive and
    /// unmodified for `'a`.
    pub(crate) unsafe fn view<'a>(&self) -> Option<AnyInfluences<'a>> {
        if self.opaque[0] != TOKEN {
            return None;
        }
        let at = self.opaque[1..].as_ptr() as *const Stored;
        // The caller keeps the planes it points to valid, as the shorter lifetime claims.
        // SAFETY: the token says `skinning_influences_init` wrote a `Stored` there
        // (unaligned reads need no alignment).
        Some(unsafe { at.read_unaligned() })
    }

    /// Fills the struct with a validated view (the bytes the view does not use zeroed).
    fn store(&mut self, view: Stored) {
        self.opaque = [0; 40];
        let at = self.opaque[1..].as_mut_ptr() as *mut Stored;
        // SAFETY: the storage is large enough (asserted at compile time) and owned by
        // `self`; unaligned writes need no alignment. `Stored` is `Copy`: nothing to drop.
        unsafe { at.write_unaligned(view) };
        self.opaque[0] = TOKEN;
    }
}

/// Validates influence planes once (the crate's `Influences::new`) and stores the
/// validated view in `*influences`: afterwards every skinning call checks only that the
/// palette covers the largest joint. O(vertices × slots), no allocation.
///
/// Errors, in the order checked: `SKINNING_ERROR_NULL_POINTER` (`influences`, `desc`, a
/// plane of a non-empty mesh), `SKINNING_ERROR_INVALID_ENUM` (a type or `weight_sums`),
/// `SKINNING_ERROR_INFLUENCE_COUNT` (`slots` not in 1..=8),
/// `SKINNING_ERROR_MISALIGNED` / `SKINNING_ERROR_SIZE_OVERFLOW` (a plane), then per
/// vertex in order `SKINNING_ERROR_JOINT_OUT_OF_RANGE`,
/// `SKINNING_ERROR_WEIGHT_NOT_FINITE`, `SKINNING_ERROR_WEIGHT_NEGATIVE`, and with sums
/// checked `SKINNING_ERROR_ZERO_WEIGHTS`, `SKINNING_ERROR_WEIGHT_SUM`. On error
/// `*influences` is left as it was.
///
/// # Safety
/// `influences` is NULL or points to writable storage for a `skinning_influences`;
/// `desc` is NULL or points to a descriptor whose first `slots` plane pointers each
/// point to `vertex_count` elements of the declared type (or anything when
/// `vertex_count` is 0); `info` is NULL or points to a writable `skinning_error_info`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skinning_influences_init(
    influences: *mut skinning_influences,
    desc: *const skinning_influences_desc,
    info: *mut skinning_error_info,
) -> skinning_status {
    entry(info, || {
        // SAFETY: NULL or a descriptor the caller owns (this function's contract).
        let desc = unsafe { desc.as_ref() }.ok_or(Fault::Null { argument: c"desc" })?;
        if influences.is_null() {
            return Err(Fault::Null { argument: c"influences" }.into());
        }
        let joint_type = enum_value(
            desc.joint_type,
            &[SKINNING_JOINT_U8, SKINNING_JOINT_U16],
            c"desc.joint_type",
        )?;
        let weight_type = enum_value(
            desc.weight_type,
            &[SKINNING_WEIGHT_F32, SKINNING_WEIGHT_UNORM8, SKINNING_WEIGHT_UNORM16],
            c"desc.weight_type",
        )?;
        let policy = match desc.weight_sums {
            SKINNING_WEIGHT_SUMS_DEFAULT => WeightSumPolicy::DEFAULT,
            SKINNING_WEIGHT_SUMS_NEAR_ONE => WeightSumPolicy::NearOne { tolerance: desc.tolerance },
            SKINNING_WEIGHT_SUMS_UNCHECKED => WeightSumPolicy::Unchecked,
            v => {
                return Err(
                    Fault::InvalidEnum { argument: c"desc.weight_sums", value: v as u32 }.into()
                );
            }
        };
        // SAFETY: the planes are as the descriptor declares (this function's contract).
        let view = unsafe { validate(desc, joint_type, weight_type, policy) }?;
        // SAFETY: `influences` is not NULL (checked) and points to writable storage.
        unsafe { &mut *influences }.store(view);
        Ok(())
    })
}

/// The planes of `desc` as slices of their types, validated by the crate.
///
/// # Safety
/// As `skinning_influences_init`'s planes.
unsafe fn validate(
    desc: &skinning_influences_desc,
    joint_type: skinning_joint_type,
    weight_type: skinning_weight_type,
    policy: WeightSumPolicy,
) -> Result<Stored, Failure> {
    macro_rules! typed {
        ($j:ty, $w:ty) => {{
            // SAFETY: the caller's contract: planes of `vertex_count` of these types.
            let (joints, weights) = unsafe { planes::<$j, $w>(desc) }?;
            let slots = desc.slots;
            let view: Influences<'static, $j, $w> =
                Influences::new(&joints[..slots], &weights[..slots], desc.joint_count, policy)?;
            Ok(AnyInfluences::from(view))
        }};
    }
    match (joint_type, weight_type) {
        (SKINNING_JOINT_U8, SKINNING_WEIGHT_F32) => typed!(u8, f32),
        (SKINNING_JOINT_U8, SKINNING_WEIGHT_UNORM8) => typed!(u8, Unorm8),
        (SKINNING_JOINT_U8, _) => typed!(u8, Unorm16),
        (_, SKINNING_WEIGHT_F32) => typed!(u16, f32),
        (_, SKINNING_WEIGHT_UNORM8) => typed!(u16, Unorm8),
        _ => typed!(u16, Unorm16),
    }
}

/// The names of the plane arguments, for error details.
const JOINT_NAMES: [&CStr; MAX_INFLUENCES] = [
    c"desc.joints[0]",
    c"desc.joints[1]",
    c"desc.joints[2]",
    c"desc.joints[3]",
    c"desc.joints[4]",
    c"desc.joints[5]",
    c"desc.joints[6]",
    c"desc.joints[7]",
];
const WEIGHT_NAMES: [&CStr; MAX_INFLUENCES] = [
    c"desc.weights[0]",
    c"desc.weights[1]",
    c"desc.weights[2]",
    c"desc.weights[3]",
    c"desc.weights[4]",
    c"desc.weights[5]",
    c"desc.weights[6]",
    c"desc.weights[7]",
];

/// The first `slots` planes of each kind as slices ('static: the view's lifetime is the
/// caller's contract, see [`skinning_influences::view`]).
///
/// # Safety
/// As `skinning_influences_init`'s planes.
#[allow(clippy::type_complexity)]
unsafe fn planes<J, W>(
    desc: &skinning_influences_desc,
) -> Result<([&'static [J]; MAX_INFLUENCES], [&'static [W]; MAX_INFLUENCES]), Failure> {
    let slots = desc.slots;
    if slots == 0 || slots > MAX_INFLUENCES {
        return Err(skinning::Error::InfluenceCount { found: slots }.into());
    }
    let n = desc.vertex_count;
    let mut joints: [&[J]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
    let mut weights: [&[W]; MAX_INFLUENCES] = [&[]; MAX_INFLUENCES];
    for k in 0..slots {
        // SAFETY: plane `k < slots` holds `n` elements of its type (the contract).
        joints[k] = unsafe { slice(desc.joints[k] as *const J, n, JOINT_NAMES[k]) }?;
        // SAFETY: as above.
        weights[k] = unsafe { slice(desc.weights[k] as *const W, n, WEIGHT_NAMES[k]) }?;
    }
    Ok((joints, weights))
}

/// The number of vertices of filled influences (0 for NULL or an unfilled struct).
///
/// # Safety
/// `influences` is NULL or points to a `skinning_influences` whose planes are alive.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skinning_influences_vertex_count(
    influences: *const skinning_influences,
) -> usize {
    // SAFETY: NULL or a valid struct (the contract); `view` checks the token.
    unsafe { influences.as_ref().and_then(|i| i.view()) }.map_or(0, |v| v.len())
}

/// Slots per vertex of filled influences (0 for NULL or an unfilled struct).
///
/// # Safety
/// As `skinning_influences_vertex_count`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skinning_influences_slots(
    influences: *const skinning_influences,
) -> usize {
    // SAFETY: as in `skinning_influences_vertex_count`.
    unsafe { influences.as_ref().and_then(|i| i.view()) }.map_or(0, |v| v.slots())
}

/// The shortest palette these influences can be skinned with: the largest joint index
/// any vertex uses, plus one (0 without vertices, for NULL or an unfilled struct).
///
/// # Safety
/// As `skinning_influences_vertex_count`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skinning_influences_palette_len(
    influences: *const skinning_influences,
) -> usize {
    // SAFETY: as in `skinning_influences_vertex_count`.
    let view = unsafe { influences.as_ref().and_then(|i| i.view()) };
    view.and_then(|v| v.max_joint()).map_or(0, |j| j as usize + 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::status::*;

    fn desc(joints: &[u16], weights: &[f32]) -> skinning_influences_desc {
        let mut d = skinning_influences_desc {
            joint_type: SKINNING_JOINT_U16,
            weight_type: SKINNING_WEIGHT_F32,
            slots: 1,
            vertex_count: joints.len(),
            joint_count: 4,
            weight_sums: SKINNING_WEIGHT_SUMS_DEFAULT,
            tolerance: 0.0,
            joints: [core::ptr::null(); SKINNING_MAX_INFLUENCES],
            weights: [core::ptr::null(); SKINNING_MAX_INFLUENCES],
        };
        d.joints[0] = joints.as_ptr().cast();
        d.weights[0] = weights.as_ptr().cast();
        d
    }

    #[test]
    fn the_validated_view_fits_and_survives_a_copy() {
        // What the header reserves, and what the view takes (its size is this
        // crate's business; the assertion at compile time keeps it inside).
        assert_eq!(size_of::<skinning_influences>(), 320);
        assert!(size_of::<Stored>() + 8 <= 320, "{}", size_of::<Stored>());
        let (j, w) = ([0u16, 3, 2], [1.0f32; 3]);
        let mut infl = skinning_influences { opaque: [0xAB; 40] };
        // SAFETY: the descriptor points to live planes of 3 elements.
        let st =
            unsafe { skinning_influences_init(&mut infl, &desc(&j, &w), core::ptr::null_mut()) };
        assert_eq!(st, SKINNING_OK);
        let copy = infl;
        // SAFETY: the planes are alive.
        unsafe {
            assert_eq!(skinning_influences_vertex_count(&copy), 3);
            assert_eq!(skinning_influences_slots(&copy), 1);
            assert_eq!(skinning_influences_palette_len(&copy), 4);
            assert_eq!(skinning_influences_vertex_count(core::ptr::null()), 0);
            let garbage = skinning_influences { opaque: [0xAB; 40] };
            assert_eq!(skinning_influences_palette_len(&garbage), 0);
        }
    }

    #[test]
    fn a_failed_init_writes_nothing() {
        let (j, w) = ([0u16, 9], [1.0f32; 2]);
        let mut infl = skinning_influences { opaque: [7; 40] };
        let mut info = core::mem::MaybeUninit::<skinning_error_info>::uninit();
        // SAFETY: as above.
        let st = unsafe { skinning_influences_init(&mut infl, &desc(&j, &w), info.as_mut_ptr()) };
        assert_eq!(st, SKINNING_ERROR_JOINT_OUT_OF_RANGE);
        assert_eq!(infl.opaque, [7; 40]);
        // SAFETY: written on failure.
        let info = unsafe { info.assume_init() };
        assert_eq!((info.vertex, info.slot, info.joint, info.expected), (1, 0, 9, 4));
    }
}
