//! Compressed SVG, `*.svgz`: an SVG document as one gzip member (RFC 1952, DEFLATE level 9),
//! the form Inkscape, Illustrator and browsers open as SVG. A mesh gradient's stops and
//! paths repeat the same few attribute names, so it shrinks 3–6× (`docs/formats.md`, SVG).
//! Writers pick it by the file name ([`is_svgz_path`]); readers by the content (gzip's magic
//! `1f 8b`, [`is_gzip`]), so a compressed file under a `.svg` name reads too.

use std::io::{Read, Write};
use std::path::Path;

use flate2::write::GzEncoder;
use flate2::Compression;

use crate::IoError;

/// The two bytes every gzip member starts with (RFC 1952, 2.3.1).
pub const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];

/// Whether `path` names a compressed SVG (`.svgz`, any case).
pub fn is_svgz_path(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svgz"))
}

/// Whether `bytes` start as a gzip member does.
pub fn is_gzip(bytes: &[u8]) -> bool {
    bytes.starts_with(&GZIP_MAGIC)
}

/// `svg` as one gzip member: no file name, modification time 0 (so the same SVG gives the
/// same bytes), DEFLATE at level 9.
pub fn to_svgz(svg: &[u8]) -> Vec<u8> {
    let mut e = GzEncoder::new(Vec::with_capacity(svg.len() / 3), Compression::best());
    e.write_all(svg).expect("writing to memory");
    e.finish().expect("writing to memory")
}

/// `bytes` as written to a file named `path`: compressed ([`to_svgz`]) if it names a
/// `.svgz`, else as they are.
pub(crate) fn for_path(path: &Path, bytes: Vec<u8>) -> Vec<u8> {
    match is_svgz_path(path) {
        true => to_svgz(&bytes),
        false => bytes,
    }
}

/// The SVG text of the file at `path`, plain or compressed ([`svg_text`]): a file, or the
/// text it inflates to, over `max_bytes` is refused.
pub(crate) fn read_svg_text(path: &Path, max_bytes: u64) -> Result<String, IoError> {
    svg_text(crate::atomic::read_limited(path, max_bytes)?, max_bytes)
}

/// The SVG text of `bytes`, inflated if they are gzip ([`is_gzip`]): at most `max_bytes`
/// of text (a compressed file is refused as soon as it inflates past them), UTF-8. Errors
/// are on the field `(file)`.
pub(crate) fn svg_text(bytes: Vec<u8>, max_bytes: u64) -> Result<String, IoError> {
    let text = match is_gzip(&bytes) {
        false => bytes,
        true => {
            let mut text = Vec::with_capacity(bytes.len().saturating_mul(4));
            flate2::read::MultiGzDecoder::new(&bytes[..])
                .take(max_bytes + 1)
                .read_to_end(&mut text)
                .map_err(|e| {
                    IoError::invalid("(file)", format!("corrupt compressed SVG (gzip): {e}"))
                })?;
            if text.len() as u64 > max_bytes {
                return Err(IoError::invalid(
                    "(file)",
                    format!("the compressed SVG inflates past the {max_bytes} bytes accepted"),
                ));
            }
            text
        }
    };
    String::from_utf8(text).map_err(|_| IoError::invalid("(file)", "the text is not UTF-8"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_compressed_svg_reads_back_to_the_same_text_and_the_same_svg_to_the_same_bytes() {
        let svg = "<svg xmlns=\"http://www.w3.org/2000/svg\"/>".repeat(50);
        let z = to_svgz(svg.as_bytes());
        assert!(is_gzip(&z));
        assert!(z.len() < svg.len() / 5, "{} of {}", z.len(), svg.len());
        assert_eq!(z, to_svgz(svg.as_bytes()), "deterministic");
        assert_eq!(svg_text(z.clone(), 1 << 20).expect("inflates"), svg);
        // Plain text passes through.
        assert_eq!(
            svg_text(svg.clone().into_bytes(), 1 << 20).expect("plain"),
            svg
        );
        // Past the limit, truncated, or not UTF-8: one-line errors.
        let big = svg_text(z.clone(), 100).expect_err("over the limit");
        assert!(
            big.to_string().contains("inflates past the 100 bytes"),
            "{big}"
        );
        let cut = svg_text(z[..z.len() / 2].to_vec(), 1 << 20).expect_err("truncated");
        assert!(cut.to_string().contains("corrupt compressed SVG"), "{cut}");
        let latin = svg_text(to_svgz(&[0x3c, 0xe9, 0xff]), 1 << 20).expect_err("not UTF-8");
        assert!(latin.to_string().contains("not UTF-8"), "{latin}");
    }

    #[test]
    fn the_file_name_picks_compression() {
        assert!(is_svgz_path(Path::new("a/b.SVGZ")));
        assert!(!is_svgz_path(Path::new("b.svg")));
        assert_eq!(for_path(Path::new("b.svg"), b"<svg/>".to_vec()), b"<svg/>");
        assert!(is_gzip(&for_path(Path::new("b.svgz"), b"<svg/>".to_vec())));
    }
}
