//! From C pointers to Rust slices: the checks every pointer + length pair goes through
//! (NULL, alignment, size overflow), and the overlap check of a call's outputs against
//! everything else it touches.

use core::ffi::CStr;

use crate::status::Fault;

/// Checks what `core::slice::from_raw_parts` needs and the C side can get wrong: a
/// non-NULL pointer unless `len` is 0 (then anything goes), aligned for `T`, and
/// `len × size_of::<T>()` bytes that fit in `isize` and do not wrap around the address
/// space. Makes no reference: outputs are checked before the overlap check, and a
/// sub-range call must not even read-borrow the parts of a buffer other threads write.
pub(crate) fn check<T>(ptr: *const T, len: usize, argument: &'static CStr) -> Result<(), Fault> {
    if len == 0 {
        return Ok(());
    }
    if ptr.is_null() {
        return Err(Fault::Null { argument });
    }
    let address = ptr as usize;
    if !ptr.is_aligned() {
        return Err(Fault::Misaligned { argument, align: align_of::<T>(), address });
    }
    let fits = len
        .checked_mul(size_of::<T>())
        .filter(|&bytes| bytes <= isize::MAX as usize)
        .and_then(|bytes| address.checked_add(bytes))
        .is_some();
    if fits { Ok(()) } else { Err(Fault::Overflow { argument, count: len }) }
}

/// `len` elements at `ptr` as a slice; NULL (or anything) is accepted for `len == 0`.
///
/// # Safety
/// If `len > 0` and the checks pass, `ptr` must point to `len` initialised `T` that stay
/// valid and are not written through any other pointer for `'a`.
pub(crate) unsafe fn slice<'a, T>(
    ptr: *const T,
    len: usize,
    argument: &'static CStr,
) -> Result<&'a [T], Fault> {
    if len == 0 {
        return Ok(&[]);
    }
    check(ptr, len, argument)?;
    // SAFETY: non-NULL, aligned, `len × size` fits `isize` and the address space
    // (checked above); validity for `'a` is the caller's contract.
    Ok(unsafe { core::slice::from_raw_parts(ptr, len) })
}

/// `len` elements at `ptr` as a mutable slice; NULL (or anything) for `len == 0`.
///
/// # Safety
/// As [`slice`], and no other reference to those elements may exist for `'a` (the
/// callers check their outputs against every other buffer of the call with
/// [`Regions`] before making any slice).
pub(crate) unsafe fn slice_mut<'a, T>(
    ptr: *mut T,
    len: usize,
    argument: &'static CStr,
) -> Result<&'a mut [T], Fault> {
    if len == 0 {
        return Ok(&mut []);
    }
    check(ptr, len, argument)?;
    // SAFETY: as in `slice`; exclusivity is the caller's contract.
    Ok(unsafe { core::slice::from_raw_parts_mut(ptr, len) })
}

/// The byte ranges one call writes, to prove before any `&mut` slice exists that they
/// overlap nothing else the call touches: record every output (each checked against the
/// outputs before it), then check every input against them. At most 12 outputs (a
/// skinning call has 10 planes and a box).
pub(crate) struct Outputs {
    items: [(usize, usize, &'static CStr); 12],
    n: usize,
}

/// The byte range of `len` elements of `T` at `ptr` (`None` if empty: it overlaps
/// nothing). Called after the pointer checks passed, so the end cannot wrap.
fn range<T>(ptr: *const T, len: usize) -> Option<(usize, usize)> {
    let bytes = len.saturating_mul(size_of::<T>());
    let start = ptr as usize;
    (bytes != 0 && !ptr.is_null()).then(|| (start, start.saturating_add(bytes)))
}

impl Outputs {
    pub(crate) fn new() -> Self {
        Self { items: [(0, 0, c""); 12], n: 0 }
    }

    /// Records an output; an error if it overlaps one recorded before.
    pub(crate) fn add<T>(
        &mut self,
        ptr: *const T,
        len: usize,
        name: &'static CStr,
    ) -> Result<(), Fault> {
        let Some((start, end)) = range(ptr, len) else { return Ok(()) };
        self.check_range(start, end, name)?;
        if let Some(slot) = self.items.get_mut(self.n) {
            *slot = (start, end, name);
            self.n += 1;
        }
        Ok(())
    }

    /// An error if `len` elements of `T` at `ptr` (an input) overlap a recorded output.
    pub(crate) fn check<T>(
        &self,
        ptr: *const T,
        len: usize,
        name: &'static CStr,
    ) -> Result<(), Fault> {
        match range(ptr, len) {
            Some((start, end)) => self.check_range(start, end, name),
            None => Ok(()),
        }
    }

    fn check_range(&self, start: usize, end: usize, other: &'static CStr) -> Result<(), Fault> {
        for &(s, e, output) in &self.items[..self.n] {
            if start < e && s < end {
                return Err(Fault::Overlap { output, other });
            }
        }
        Ok(())
    }
}

/// The value of an enum argument, if it is one of `defined`.
pub(crate) fn enum_value(
    value: i32,
    defined: &[i32],
    argument: &'static CStr,
) -> Result<i32, Fault> {
    if defined.contains(&value) {
        Ok(value)
    } else {
        Err(Fault::InvalidEnum { argument, value: value as u32 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pointer_checks() {
        let v = [1.0f32, 2.0, 3.0];
        // SAFETY: `v` outlives the slices; the pointers below are only checked.
        unsafe {
            assert_eq!(slice(v.as_ptr(), 3, c"v").unwrap(), &v);
            assert!(slice::<f32>(core::ptr::null(), 0, c"v").unwrap().is_empty());
            assert_eq!(
                slice::<f32>(core::ptr::null(), 1, c"v"),
                Err(Fault::Null { argument: c"v" })
            );
            let odd = (v.as_ptr() as *const u8).add(1) as *const f32;
            assert!(matches!(slice(odd, 1, c"v"), Err(Fault::Misaligned { align: 4, .. })));
            assert_eq!(
                slice(v.as_ptr(), usize::MAX / 2, c"v"),
                Err(Fault::Overflow { argument: c"v", count: usize::MAX / 2 })
            );
            let high = (usize::MAX - 7) as *const f32;
            assert!(matches!(slice(high, 4, c"v"), Err(Fault::Overflow { .. })));
        }
        assert_eq!(enum_value(2, &[1, 2], c"e"), Ok(2));
        assert_eq!(
            enum_value(-1, &[1, 2], c"e"),
            Err(Fault::InvalidEnum { argument: c"e", value: u32::MAX })
        );
    }

    #[test]
    fn outputs_may_not_overlap_anything_inputs_may_overlap_each_other() {
        let buf = [0.0f32; 16];
        let p = buf.as_ptr();
        let mut o = Outputs::new();
        assert_eq!(o.add(p.wrapping_add(8), 4, c"out.a"), Ok(()));
        assert_eq!(o.add(p.wrapping_add(12), 0, c"out.empty"), Ok(()));
        assert_eq!(o.add(p.wrapping_add(12), 4, c"out.b"), Ok(()));
        // Inputs may share memory with each other, not with an output.
        assert_eq!(o.check(p, 8, c"in.a"), Ok(()));
        assert_eq!(o.check(p, 8, c"in.b"), Ok(()));
        assert_eq!(
            o.check(p, 9, c"in.c"),
            Err(Fault::Overlap { output: c"out.a", other: c"in.c" })
        );
        assert_eq!(
            o.add(p.wrapping_add(11), 2, c"out.c"),
            Err(Fault::Overlap { output: c"out.a", other: c"out.c" })
        );
    }
}
