//! The entropy coding of the binary format: residuals as zigzag LEB128 varints, the whole
//! payload deflated in a zlib stream (RFC 1950, with its Adler-32 checksum).

use std::io::Read;
#[cfg(test)]
use std::io::Write;

use crate::IoError;

/// Longest varint of a 64-bit value: `⌈64 / 7⌉` bytes.
pub(crate) const MAX_VARINT_BYTES: usize = 10;

/// (Version 1's writer: kept for the tests that check version-1 files still read.)
/// Appends `r` as a zigzag LEB128 varint: `z = (r << 1) ^ (r >> 63)` (0, −1, 1, −2, … →
/// 0, 1, 2, 3, …), then 7 bits a byte, low bits first, the high bit set on all but the
/// last byte.
#[cfg(test)]
pub(crate) fn put_varint(out: &mut Vec<u8>, r: i64) {
    let mut z = ((r << 1) ^ (r >> 63)) as u64;
    while z >= 0x80 {
        out.push((z as u8) | 0x80);
        z >>= 7;
    }
    out.push(z as u8);
}

/// Reads varints from a byte slice.
pub(crate) struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Cursor<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }

    /// The next varint, or `None` if it is cut off by the end or longer than
    /// [`MAX_VARINT_BYTES`].
    pub(crate) fn varint(&mut self) -> Option<i64> {
        let mut z = 0u64;
        for k in 0..MAX_VARINT_BYTES {
            let b = *self.bytes.get(self.at)?;
            self.at += 1;
            z |= ((b & 0x7f) as u64) << (7 * k);
            if b & 0x80 == 0 {
                return Some(((z >> 1) as i64) ^ -((z & 1) as i64));
            }
        }
        None
    }

    pub(crate) fn at_end(&self) -> bool {
        self.at == self.bytes.len()
    }

    pub(crate) fn left(&self) -> usize {
        self.bytes.len() - self.at
    }
}

/// `raw` in a zlib stream at the highest compression level (version 1's writer).
#[cfg(test)]
pub(crate) fn deflate(raw: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::best());
    e.write_all(raw).expect("writing to memory");
    e.finish().expect("writing to memory")
}

/// Inflates the zlib stream `packed`, which must hold exactly `len` bytes: inflating stops
/// one byte past `len`, so a stream that claims little and expands much costs no more.
pub(crate) fn inflate(packed: &[u8], len: usize) -> Result<Vec<u8>, IoError> {
    let mut out = Vec::with_capacity(len);
    let mut d = flate2::read::ZlibDecoder::new(packed).take(len as u64 + 1);
    d.read_to_end(&mut out)
        .map_err(|e| IoError::invalid("payload", format!("corrupt: {e}")))?;
    if out.len() != len {
        return Err(IoError::invalid(
            "payload",
            format!(
                "inflates to {}{} bytes, the header states {len}",
                if out.len() > len { "more than " } else { "" },
                out.len().min(len)
            ),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varints_round_trip() {
        let values = [0i64, 1, -1, 63, -64, 64, 1 << 40, i64::MIN, i64::MAX];
        let mut out = Vec::new();
        for &v in &values {
            put_varint(&mut out, v);
        }
        assert_eq!(&out[..3], &[0, 2, 1]);
        let mut c = Cursor::new(&out);
        for &v in &values {
            assert_eq!(c.varint(), Some(v));
        }
        assert!(c.at_end());
        assert_eq!(Cursor::new(&[0x80]).varint(), None);
        assert_eq!(Cursor::new(&[0xff; 11]).varint(), None);
    }

    #[test]
    fn inflate_checks_the_length() {
        let p = deflate(b"hello hello hello");
        assert_eq!(inflate(&p, 17).unwrap(), b"hello hello hello");
        assert!(inflate(&p, 16).is_err());
        assert!(inflate(&p, 18).is_err());
        assert!(inflate(&p[..p.len() - 1], 17).is_err());
    }
}
