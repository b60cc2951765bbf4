//! Interleaved (glTF-style) per-vertex groups to slot planes.

use crate::error::{Error, Stream, check_len};

/// Splits interleaved per-vertex groups (glTF `JOINTS_n`/`WEIGHTS_n` are `[T; 4]`) into
/// planes: `out[k * n + v] = src[v][k]`, so `out.chunks(n)` are the slot planes.
///
/// # Errors
/// [`Error::LengthMismatch`] if `out.len() != N * src.len()`; nothing is written then.
pub fn deinterleave_slots<T: Copy, const N: usize>(
    src: &[[T; N]],
    out: &mut [T],
) -> Result<(), Error> {
    let n = src.len();
    let total = n.checked_mul(N).ok_or(Error::SizeOverflow { vertices: n, influences: N })?;
    check_len(Stream::Interleaved, total, out.len())?;
    if n == 0 {
        return Ok(());
    }
    for (k, plane) in out.chunks_exact_mut(n).enumerate() {
        for (d, s) in plane.iter_mut().zip(src) {
            *d = s[k];
        }
    }
    Ok(())
}

/// One glTF influence set: `(JOINTS_n, WEIGHTS_n)`, four per vertex.
pub type GltfSet<'a, J, W> = (&'a [[J; 4]], &'a [[W; 4]]);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deinterleave_is_plane_major() {
        let src = [[1u8, 2, 3, 4], [5, 6, 7, 8]];
        let mut out = [0u8; 8];
        deinterleave_slots(&src, &mut out).unwrap();
        assert_eq!(out, [1, 5, 2, 6, 3, 7, 4, 8]);
    }
}
