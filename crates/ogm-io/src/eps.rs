//! EPS output: the same shadings as the PDF writer, painted with PostScript LanguageLevel 3
//! `shfill` (PLRM 3rd ed., 4.9.3, shading types 6 and 7).
//!
//! Each shading is the PDF's ([`crate::shading`]: the same runs of Coons and tensor-product
//! sub-patches, 12-bit tiles, edge flags, coordinate bits and `/Decode` box), its vertex
//! stream deflated (zlib, as PDF's `/FlateDecode`) and written as an ASCII85 string
//! (`<~ … ~>`, LanguageLevel 2) that a `/FlateDecode filter` (LanguageLevel 3) reads as the
//! `/DataSource`:
//!
//! ```text
//! << /ShadingType 6 /ColorSpace /DeviceRGB /BitsPerCoordinate 12 … /Decode [ … ]
//!    /DataSource <~ …ASCII85… ~> /FlateDecode filter >> shfill
//! ```
//!
//! The PLRM limits a string to 65 535 bytes, so a shading whose deflated stream is longer is
//! painted by several `shfill` calls over consecutive parts of its sub-patches, each at most
//! [`MAX_SHFILL_DATA`] bytes and on the shading's own `/Decode` box (so the parts round the
//! points they share alike); later calls paint over earlier ones, the paint order of one
//! big shading. No line of the ASCII85 text starts with `%` (a DSC reader would take `%%…`
//! for a comment): such a line starts with a space, which ASCII85 ignores.
//! `[1 0 0 −1 0 H] concat` makes the user space y-down.
//!
//! Before (session 14 and earlier) each `/DataSource` was an array of decimal numbers, 45 a
//! patch: the fitted 16×16 coffee meshes took 3.3 and 5.1 MB as EPS against 0.2 and 0.3 MB
//! as PDF (`docs/formats.md`, *EPS*).

use std::fmt::Write as _;
use std::path::Path;

use ogm_mesh::Artwork;

use crate::atomic::write_bytes;
use crate::shading::{mesh_shadings, shading_in, Shading};
use crate::subdivide::{split_patches_where, visibility, MeshPatch, SplitOptions, SplitReport};
use crate::IoError;

/// Most bytes of deflated data in one `shfill`'s string (the PLRM's 65 535-byte string limit,
/// less a margin).
pub const MAX_SHFILL_DATA: usize = 65_000;

/// ASCII85 (PLRM 3.13.3) of `data`, lines of at most 75 characters, with the `~>` end: every
/// 4 bytes `b` (big-endian, the last group padded with zeros) become 5 digits of base 85
/// plus 33 (`!` … `u`), or `z` for four zero bytes; a last group of `n < 4` bytes writes its
/// first `n + 1` digits. A line that would start with `%` starts with a space.
fn ascii85(data: &[u8], out: &mut String) {
    let mut line = 0;
    let mut put = |out: &mut String, c: char| {
        if line == 75 {
            out.push('\n');
            line = 0;
        }
        if line == 0 && c == '%' {
            out.push(' ');
        }
        out.push(c);
        line += 1;
    };
    for group in data.chunks(4) {
        let mut b = [0u8; 4];
        b[..group.len()].copy_from_slice(group);
        let mut v = u32::from_be_bytes(b);
        if group.len() == 4 && v == 0 {
            put(out, 'z');
            continue;
        }
        let mut digits = [0u8; 5];
        for d in digits.iter_mut().rev() {
            *d = (v % 85) as u8 + b'!';
            v /= 85;
        }
        for &d in &digits[..group.len() + 1] {
            put(out, char::from(d));
        }
    }
    out.push_str("~>");
}

/// The shadings of a mesh's sub-patches as `shfill` calls: [`mesh_shadings`], a shading
/// over [`MAX_SHFILL_DATA`] bytes cut into consecutive parts that are not (halving until
/// each fits), each on the shading's box.
fn shfill_pieces(patches: &[MeshPatch]) -> Vec<Shading> {
    let mut out = Vec::new();
    let mut todo: Vec<Shading> = mesh_shadings(patches);
    todo.reverse();
    while let Some(s) = todo.pop() {
        if s.data.len() <= MAX_SHFILL_DATA || s.range.len() < 2 {
            out.push(s);
            continue;
        }
        let mid = s.range.start + s.range.len() / 2;
        // The second half first onto the stack, so the first is painted first.
        todo.push(shading_in(patches, mid..s.range.end, s.kind, s.bounds));
        todo.push(shading_in(patches, s.range.start..mid, s.kind, s.bounds));
    }
    out
}

/// The artwork as an Encapsulated PostScript file (bounding box = canvas): the PDF's shadings
/// (each mesh split by [`split_patches_where`] where it shows, [`visibility`]).
pub fn to_eps(art: &Artwork, opts: &SplitOptions) -> (Vec<u8>, SplitReport) {
    let (w, h) = (art.width, art.height);
    let mut s = String::new();
    s.push_str("%!PS-Adobe-3.0 EPSF-3.0\n");
    let _ = writeln!(s, "%%BoundingBox: 0 0 {w} {h}");
    let _ = writeln!(s, "%%HiResBoundingBox: 0 0 {w} {h}");
    s.push_str("%%Creator: ogm\n%%LanguageLevel: 3\n%%Pages: 0\n%%EndComments\n");
    let _ = writeln!(s, "gsave [1 0 0 -1 0 {h}] concat");
    let mut report = SplitReport::default();
    let vis = visibility(art, opts);
    for (k, mesh) in art.meshes.iter().enumerate() {
        let (patches, rep) = split_patches_where(mesh, opts, vis.as_ref().and_then(|v| v.mesh(k)));
        for piece in shfill_pieces(&patches) {
            let _ = writeln!(s, "<< {} /DataSource <~", piece.dict);
            ascii85(&piece.data, &mut s);
            s.push_str("\n/FlateDecode filter >> shfill\n");
        }
        report.merge(&rep);
    }
    s.push_str("grestore\n%%EOF\n");
    (s.into_bytes(), report)
}

/// Writes [`to_eps`] to `path`, atomically; returns the split report.
pub fn write_eps(
    path: impl AsRef<Path>,
    art: &Artwork,
    opts: &SplitOptions,
) -> Result<SplitReport, IoError> {
    crate::validate(art)?;
    let (bytes, report) = to_eps(art, opts);
    write_bytes(path.as_ref(), &bytes)?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::inflate;
    use crate::subdivide::split_patches;

    /// Reads ASCII85 back (the inverse of [`ascii85`]), whitespace ignored.
    fn un_ascii85(text: &str) -> Vec<u8> {
        let body = text.trim_end_matches("~>");
        let mut out = Vec::new();
        let mut group: Vec<u32> = Vec::new();
        for c in body.chars().filter(|c| !c.is_whitespace()) {
            if c == 'z' {
                out.extend_from_slice(&[0; 4]);
                continue;
            }
            group.push(u32::from(c as u8 - b'!'));
            if group.len() == 5 {
                let v = group.iter().fold(0u32, |a, &d| a * 85 + d);
                out.extend_from_slice(&v.to_be_bytes());
                group.clear();
            }
        }
        if !group.is_empty() {
            let n = group.len() - 1;
            group.resize(5, 84);
            let v = group.iter().fold(0u32, |a, &d| a * 85 + d);
            out.extend_from_slice(&v.to_be_bytes()[..n]);
        }
        out
    }

    #[test]
    fn ascii85_round_trips_every_group_length() {
        // The PLRM's example bytes.
        let mut s = String::new();
        ascii85(b"Man ", &mut s);
        assert_eq!(s, "9jqo^~>");
        // Zero groups (`z`) at several places, partial last groups of every length, and
        // lines to wrap.
        for n in (0..12).chain([299, 300, 301, 302, 303]) {
            let data: Vec<u8> = (0..n)
                .map(|i| {
                    if (i / 4) % 5 == 1 {
                        0
                    } else {
                        (i * 37 % 251) as u8
                    }
                })
                .collect();
            let mut s = String::new();
            ascii85(&data, &mut s);
            assert_eq!(un_ascii85(&s), data, "{n} bytes");
            let lines: Vec<&str> = s.lines().collect();
            for l in &lines[..lines.len() - 1] {
                assert_eq!(l.trim_start().len(), 75, "{l}");
            }
            assert!(lines.iter().all(|l| l.len() <= 78 && !l.starts_with('%')));
            if n >= 8 {
                assert!(s.contains('z'));
            }
        }
        // A zero partial group is digits, not `z`.
        let mut s = String::new();
        ascii85(&[0, 0], &mut s);
        assert_eq!(s, "!!!~>");
        // A line that would begin with `%` begins with a space: groups whose five digits are
        // all `%` (digit 4: 4 · (85⁴ + 85³ + 85² + 85 + 1)).
        let v: u32 = 4 * (85u32.pow(4) + 85u32.pow(3) + 85 * 85 + 85 + 1);
        let data: Vec<u8> = (0..40).flat_map(|_| v.to_be_bytes()).collect();
        let mut s = String::new();
        ascii85(&data, &mut s);
        assert!(s.lines().count() > 1);
        assert!(s.lines().all(|l| !l.starts_with('%')), "{s}");
        assert_eq!(un_ascii85(&s), data);
    }

    #[test]
    fn shfills_carry_the_pdf_shadings_within_the_string_limit() {
        // 12x12 patches of a curved 240 px mesh (one tile) split very finely: a shading far
        // over the string limit.
        let m = ogm_mesh::samples::curved(12, 12, 240.0);
        let art = Artwork::single(240, 240, m.clone());
        let opts = SplitOptions {
            tolerance: 0.01 / 255.0,
            min_size: 0.5,
            ..SplitOptions::default()
        };
        let (bytes, rep) = to_eps(&art, &opts);
        let text = String::from_utf8(bytes).unwrap();
        let (patches, _) = split_patches(&m, &opts);
        let pieces = shfill_pieces(&patches);
        assert_eq!(text.matches("shfill").count(), pieces.len());
        assert!(
            pieces.len() > mesh_shadings(&patches).len(),
            "some shading was cut"
        );
        // The pieces cover the sub-patches in order, each within the string limit.
        let mut next = 0;
        for p in &pieces {
            assert_eq!(p.range.start, next);
            next = p.range.end;
            assert!(p.data.len() <= MAX_SHFILL_DATA);
        }
        assert_eq!(next, rep.subpatches);
        // The file holds each part's dictionary and data; the parts of a cut shading keep
        // its dictionary (bits and /Decode box), so they round shared points alike.
        let shadings = mesh_shadings(&patches);
        let calls: Vec<&str> = text.split("<< ").skip(1).collect();
        assert_eq!(calls.len(), pieces.len());
        let mut raw_len = 0;
        for (call, p) in calls.iter().zip(&pieces) {
            assert!(call.starts_with(&format!("{} /DataSource <~\n", p.dict)));
            let body = &call[call.find("<~").unwrap() + 2..];
            let deflated = un_ascii85(&body[..body.find("~>").unwrap() + 2]);
            assert_eq!(deflated, p.data);
            let parent = shadings
                .iter()
                .find(|s| s.range.start <= p.range.start && p.range.end <= s.range.end)
                .expect("each part lies in one shading");
            assert_eq!(p.dict, parent.dict);
            let raw = inflate(&deflated);
            assert_eq!(raw[0], 0, "a part starts with an unflagged patch");
            raw_len += raw.len();
        }
        // A cut costs only the restarted edge flags: one full record more a part (an
        // unflagged record is oriented so that the next one chains on).
        let whole: usize = shadings.iter().map(|s| inflate(&s.data).len()).sum();
        assert!(
            raw_len >= whole && raw_len <= whole + 30 * pieces.len(),
            "{raw_len} bytes in {} parts, {whole} uncut",
            pieces.len()
        );
        assert!(text.lines().all(|l| l.len() <= 255));
        // Under the limit the EPS carries exactly the PDF writer's shadings.
        let (small, _) = split_patches(&m, &SplitOptions::default());
        let eps = shfill_pieces(&small);
        let pdf = mesh_shadings(&small);
        assert_eq!(eps.len(), pdf.len());
        for (a, b) in eps.iter().zip(&pdf) {
            assert_eq!((&a.dict, &a.data, &a.range), (&b.dict, &b.data, &b.range));
        }
    }
}
