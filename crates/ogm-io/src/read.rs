//! Reading a native mesh file of either form, `*.ogm` or `*.ogm.json`, by its name and its
//! content, with a clear error for an image given where a mesh is wanted.

use std::path::Path;

use ogm_mesh::Artwork;

use crate::ogm::{is_ogm_path, read_ogm, OGM_MAGIC};
use crate::IoError;

/// Reads a native mesh file of either form: `*.ogm` (binary, [`read_ogm`]) by its
/// extension or its magic number, anything else as `*.ogm.json` ([`crate::read_json`]).
///
/// # Errors
/// What the reader of the form refuses; [`IoError::Invalid`] naming the format of an
/// image file given instead of a mesh (`x.png`: a PNG image, not a mesh file), or of a
/// file that is neither form.
pub fn read_artwork(path: impl AsRef<Path>) -> Result<Artwork, IoError> {
    let path = path.as_ref();
    let mut head = [0u8; 12];
    let n = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read(&mut f, &mut head))
        .map_err(|source| IoError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    let head = &head[..n];
    if is_ogm_path(path) || head.starts_with(&OGM_MAGIC) {
        return read_ogm(path);
    }
    if let Some(kind) = image_kind(head) {
        return Err(IoError::invalid(
            "(file)",
            format!("a {kind} image, not a mesh file (`ogm vectorize` makes one of it)"),
        ));
    }
    if crate::is_gzip(head) {
        return Err(IoError::invalid(
            "(file)",
            "gzip-compressed (an .svgz?), not a mesh file: `ogm export` reads an .svgz",
        ));
    }
    if head.is_empty() {
        return Err(IoError::invalid(
            "(file)",
            "the file is empty: not a mesh file",
        ));
    }
    // JSON text starts with `{` (after blanks and a byte-order mark): other text is not a
    // mesh file either, and a parser's "expected value at line 1" would not say so.
    let text = head.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(head);
    let first = text.iter().find(|b| !b.is_ascii_whitespace());
    if first == Some(&b'<') {
        return Err(IoError::invalid(
            "(file)",
            "XML text (an SVG?), not a mesh file: `ogm export X.svg -o X.ogm.json` reads an \
             SVG mesh gradient",
        ));
    }
    if first.is_some_and(|&b| b != b'{') {
        return Err(IoError::invalid(
            "(file)",
            "not a mesh file: neither .ogm nor .ogm.json text (which starts with `{`)",
        ));
    }
    crate::read_json(path).map_err(|e| match e {
        IoError::Io { source, .. } if source.kind() == std::io::ErrorKind::InvalidData => {
            IoError::invalid("(file)", "not a mesh file: neither .ogm nor .ogm.json text")
        }
        e => e,
    })
}

/// The image format whose signature `head` (a file's first bytes) starts with, if any.
fn image_kind(head: &[u8]) -> Option<&'static str> {
    if head.starts_with(b"RIFF") && head.get(8..12) == Some(b"WEBP") {
        return Some("WebP");
    }
    let kinds: [(&[u8], &str); 6] = [
        (b"\x89PNG", "PNG"),
        (b"\xFF\xD8\xFF", "JPEG"),
        (b"GIF8", "GIF"),
        (b"II*\0", "TIFF"),
        (b"MM\0*", "TIFF"),
        (b"BM", "BMP"),
    ];
    kinds
        .iter()
        .find(|(sig, _)| head.starts_with(sig))
        .map(|&(_, kind)| kind)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{to_ogm, Quantization};

    #[test]
    fn read_artwork_knows_a_mesh_by_its_magic_and_names_an_image_given_instead() {
        let dir = tempfile::tempdir().expect("temp dir");
        let art = Artwork::single(64, 48, ogm_mesh::samples::curved(3, 3, 60.0));
        // A .ogm file under another name reads as what it is.
        let renamed = dir.path().join("mesh.bin");
        std::fs::write(
            &renamed,
            to_ogm(&art, &Quantization::DEFAULT).expect("encodes"),
        )
        .expect("writes");
        let back = read_artwork(&renamed).expect("reads by its magic number");
        assert_eq!(back.meshes.len(), 1);
        // An image given where a mesh is wanted says what it is.
        let png = dir.path().join("photo.png");
        std::fs::write(&png, b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR").expect("writes");
        let e = read_artwork(&png).expect_err("an image is not a mesh");
        assert!(
            e.to_string().contains("a PNG image, not a mesh file"),
            "{e}"
        );
        // UTF-8 text with a byte-order mark is read as without.
        let json = crate::to_json_string(&art);
        let bom = dir.path().join("bom.ogm.json");
        std::fs::write(&bom, format!("\u{feff}{json}")).expect("writes");
        assert_eq!(read_artwork(&bom).expect("reads").meshes, art.meshes);
        // An SVG is named.
        let svg = dir.path().join("art.ogm.json");
        std::fs::write(&svg, b"<?xml version=\"1.0\"?><svg/>").expect("writes");
        let e = read_artwork(&svg).expect_err("an SVG is not a mesh file");
        assert!(e.to_string().contains("`ogm export X.svg"), "{e}");
        // An empty file.
        let empty = dir.path().join("empty.ogm.json");
        std::fs::write(&empty, b"").expect("writes");
        let e = read_artwork(&empty).expect_err("empty");
        assert!(e.to_string().contains("the file is empty"), "{e}");
        // Text that is not JSON.
        let text = dir.path().join("notes.png");
        std::fs::write(&text, b"  hello").expect("writes");
        let e = read_artwork(&text).expect_err("text is not a mesh");
        assert!(e.to_string().contains("not a mesh file"), "{e}");
        // Not UTF-8 after a `{`: the reader's "invalid data", said as for junk.
        let broken = dir.path().join("broken.ogm.json");
        std::fs::write(&broken, b"{\xff\xfe}").expect("writes");
        let e = read_artwork(&broken).expect_err("not UTF-8");
        assert!(e.to_string().contains("not a mesh file"), "{e}");
        // Binary that is neither form.
        let junk = dir.path().join("junk.dat");
        std::fs::write(&junk, [0xC3u8, 0x28, 0xFF, 0xFE]).expect("writes");
        let e = read_artwork(&junk).expect_err("junk");
        assert!(e.to_string().contains("not a mesh file"), "{e}");
    }
}
