//! `##DZ` content (ASAM MDF 4.1.1 section 6.25): zlib-wrapped deflate (RFC 1950/1951), and
//! the byte transposition of zip type 1: for records of `cols` bytes, the first
//! `rows = len / cols` records are stored column-major (byte 0 of every record, then byte 1,
//! ...), and the `len - rows · cols` trailing bytes follow unchanged. Transposition groups the
//! slowly varying bytes of each value (sign, exponent) so that deflate finds long runs.

use flate2::Compression;
use flate2::write::ZlibEncoder;
use std::io::Write;

/// Undoes the transposition of `src` (records of `cols` bytes) into `dst` (same length).
pub(super) fn untranspose(src: &[u8], dst: &mut [u8], cols: usize) -> Result<(), String> {
    if src.len() != dst.len() {
        return Err(format!(
            "transposition: {} bytes into {}",
            src.len(),
            dst.len()
        ));
    }
    if cols == 0 {
        return Err("transposed block with a record size of 0".into());
    }
    let rows = src.len() / cols;
    let body = rows * cols;
    let (src_body, src_tail) = src.split_at(body);
    let (dst_body, dst_tail) = dst.split_at_mut(body);
    if rows > 0 {
        for (c, column) in src_body.chunks_exact(rows).enumerate() {
            for (r, &b) in column.iter().enumerate() {
                if let Some(d) = dst_body.get_mut(r * cols + c) {
                    *d = b;
                }
            }
        }
    }
    dst_tail.copy_from_slice(src_tail);
    Ok(())
}

/// Transposes `src` (records of `cols` bytes) into `dst`, which is cleared first.
pub(super) fn transpose(src: &[u8], dst: &mut Vec<u8>, cols: usize) {
    dst.clear();
    let cols = cols.max(1);
    let rows = src.len() / cols;
    let body = rows * cols;
    dst.reserve(src.len());
    for c in 0..cols {
        dst.extend(
            src.get(..body)
                .unwrap_or_default()
                .iter()
                .skip(c)
                .step_by(cols),
        );
    }
    dst.extend_from_slice(src.get(body..).unwrap_or_default());
}

/// The zlib stream of `src` (deflate, default level).
pub(super) fn deflate(src: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut e = ZlibEncoder::new(
        Vec::with_capacity(src.len() / 2 + 64),
        Compression::default(),
    );
    e.write_all(src)?;
    e.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transposition_is_column_major_with_an_untouched_tail_and_inverts() {
        // Three records of two bytes and one trailing byte.
        let src = [1u8, 2, 3, 4, 5, 6, 7];
        let mut t = Vec::new();
        transpose(&src, &mut t, 2);
        assert_eq!(t, [1, 3, 5, 2, 4, 6, 7]);
        let mut back = [0u8; 7];
        untranspose(&t, &mut back, 2).unwrap();
        assert_eq!(back, src);
        assert!(untranspose(&t, &mut back, 0).is_err());
        // Fewer bytes than one record: all tail.
        let mut one = [0u8; 1];
        untranspose(&[9], &mut one, 4).unwrap();
        assert_eq!(one, [9]);
    }
}
