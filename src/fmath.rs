//! The few scalar float functions `core` lacks: `std`'s where it is on, libm's otherwise
//! (or always, with the `libm` feature). Every one used here is correctly rounded
//! (`sqrt`) or only feeds matrix construction (`sin`, `cos`), never the kernel's
//! bit-exact contract except through `sqrt`, which IEEE 754 fixes exactly.

#[cfg(all(feature = "std", not(feature = "libm")))]
mod imp {
    #[inline(always)]
    pub fn sqrt(x: f32) -> f32 {
        x.sqrt()
    }
    #[inline(always)]
    pub fn sin_cos(x: f32) -> (f32, f32) {
        x.sin_cos()
    }
}

#[cfg(not(all(feature = "std", not(feature = "libm"))))]
mod imp {
    #[inline(always)]
    pub fn sqrt(x: f32) -> f32 {
        libm::sqrtf(x)
    }
    #[inline(always)]
    pub fn sin_cos(x: f32) -> (f32, f32) {
        (libm::sinf(x), libm::cosf(x))
    }
}

pub(crate) use imp::*;
