//! PDF output: each mesh as a tensor-product patch mesh shading (ShadingType 7) painted
//! through a shading pattern, one page of the canvas size (1 pt = 1 px, y down).
//!
//! Layout (ISO 32000-1, 8.7.4.5.8): the vertex stream holds per patch an 8-bit flag (always
//! 0: every patch carries its own 16 points and 4 colours; PDFium mis-clips flagged patches),
//! the 16 control points as 32-bit unsigned integers mapped by `/Decode` onto the mesh's
//! bounding box, then 4 RGB colours as 16-bit integers mapped onto `[0, 1]`. Every patch is
//! thus a whole number of bytes (153), which sidesteps the renderers' disagreement on
//! byte alignment between patches. The 16 points go in the order, as `(row, col)` of
//! ogm's `points[row][col]` (row along `v`, column along `u`):
//! `(0,0) (1,0) (2,0) (3,0) (3,1) (3,2) (3,3) (2,3) (1,3) (0,3) (0,2) (0,1)` (the boundary
//! loop, down the `u = 0` side first), then the interior `(1,1) (2,1) (2,2) (1,2)`; colours
//! at `(0,0) (3,0) (3,3) (0,3)`. This is the order the spec's `p00 p01 … p21` names with
//! `p_ij = points[j][i]`, verified against poppler, MuPDF, Ghostscript and PDFium with
//! asymmetric patches (`shared/tools/render-check/verify_order.py`). Folded patches are
//! not a case to rely on: MuPDF paints them in stripes.
//!
//! The pattern's `/Matrix [1 0 0 −1 0 H]` maps ogm's y-down canvas onto PDF's y-up page.

use std::io::Write;
use std::path::Path;

use flate2::write::ZlibEncoder;
use flate2::Compression;
use glam::DVec2;
use ogm_mesh::Artwork;

use crate::atomic::write_bytes;
use crate::subdivide::{split_patches, MeshPatch, SplitOptions, SplitReport};
use crate::IoError;

/// Stream order of the 16 points, as `(row, col)` of [`MeshPatch::points`].
pub(crate) const STREAM_ORDER: [(usize, usize); 16] = [
    (0, 0),
    (1, 0),
    (2, 0),
    (3, 0),
    (3, 1),
    (3, 2),
    (3, 3),
    (2, 3),
    (1, 3),
    (0, 3),
    (0, 2),
    (0, 1),
    (1, 1),
    (2, 1),
    (2, 2),
    (1, 2),
];
/// Stream order of the 4 corner colours, as `(row, col)` of [`MeshPatch::colors`].
pub(crate) const COLOR_ORDER: [(usize, usize); 4] = [(0, 0), (1, 0), (1, 1), (0, 1)];

/// A number for PDF/PostScript text: at most `digits` decimals, no trailing zeros, no `-0`.
pub(crate) fn num(x: f64, digits: usize) -> String {
    let s = format!("{x:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// The `/Decode` box of a set of patches: their control points' bounds, widened by 1 % (at
/// least one unit) and rounded out to integers.
fn decode_box(patches: &[MeshPatch]) -> (DVec2, DVec2) {
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for p in patches {
        for row in &p.points {
            for &q in row {
                lo = lo.min(q);
                hi = hi.max(q);
            }
        }
    }
    let margin = ((hi - lo) * 0.01).max(DVec2::ONE);
    ((lo - margin).floor(), (hi + margin).ceil())
}

/// The vertex stream of one shading (uncompressed) and its decode box.
fn vertex_stream(patches: &[MeshPatch]) -> (Vec<u8>, (DVec2, DVec2)) {
    let (lo, hi) = decode_box(patches);
    let span = hi - lo;
    let cmax = u32::MAX as f64;
    let mut out = Vec::with_capacity(patches.len() * 153);
    for p in patches {
        out.push(0u8);
        for &(r, c) in &STREAM_ORDER {
            let q = (p.points[r][c] - lo) / span;
            for t in [q.x, q.y] {
                let raw = (t.clamp(0.0, 1.0) * cmax).round() as u32;
                out.extend_from_slice(&raw.to_be_bytes());
            }
        }
        for &(r, c) in &COLOR_ORDER {
            for v in p.colors[r][c].to_array() {
                let raw = (v.clamp(0.0, 1.0) * 65535.0).round() as u16;
                out.extend_from_slice(&raw.to_be_bytes());
            }
        }
    }
    (out, (lo, hi))
}

fn deflate(data: &[u8]) -> Vec<u8> {
    let mut z = ZlibEncoder::new(Vec::new(), Compression::best());
    z.write_all(data).expect("writing to a Vec cannot fail");
    z.finish().expect("writing to a Vec cannot fail")
}

/// The artwork as a one-page PDF document: every mesh split by [`split_patches`] and
/// painted, in order, as its own type-7 shading.
pub fn to_pdf(art: &Artwork, opts: &SplitOptions) -> (Vec<u8>, SplitReport) {
    let (w, h) = (art.width as f64, art.height as f64);
    let mut report = SplitReport::default();
    let mut objs: Vec<Vec<u8>> = Vec::new();
    let n = art.meshes.len();
    // 1 catalog, 2 pages, 3 page, 4 content, then shading 5 + 2k and pattern 6 + 2k.
    objs.push(b"<< /Type /Catalog /Pages 2 0 R >>".to_vec());
    objs.push(b"<< /Type /Pages /Kids [3 0 R] /Count 1 >>".to_vec());
    let pats: String = (0..n)
        .map(|k| format!(" /P{k} {} 0 R", 6 + 2 * k))
        .collect();
    objs.push(
        format!(
            "<< /Type /Page /Parent 2 0 R /MediaBox [0 0 {} {}] /Resources << /Pattern <<{pats} >> >> /Contents 4 0 R >>",
            num(w, 4),
            num(h, 4)
        )
        .into_bytes(),
    );
    let mut content = String::new();
    for k in 0..n {
        content.push_str(&format!(
            "/Pattern cs /P{k} scn 0 0 {} {} re f\n",
            num(w, 4),
            num(h, 4)
        ));
    }
    objs.push(stream(
        "",
        content.as_bytes(),
        // Content streams this small do not gain from compression.
        false,
    ));
    for mesh in &art.meshes {
        let (patches, rep) = split_patches(mesh, opts);
        let (data, (lo, hi)) = vertex_stream(&patches);
        let dict = format!(
            "/ShadingType 7 /ColorSpace /DeviceRGB /BitsPerCoordinate 32 /BitsPerComponent 16 /BitsPerFlag 8 /Decode [{} {} {} {} 0 1 0 1 0 1]",
            num(lo.x, 4),
            num(hi.x, 4),
            num(lo.y, 4),
            num(hi.y, 4)
        );
        objs.push(stream(&dict, &data, true));
        // The shading just pushed is object number objs.len() (numbers start at 1).
        objs.push(
            format!(
                "<< /PatternType 2 /Shading {} 0 R /Matrix [1 0 0 -1 0 {}] >>",
                objs.len(),
                num(h, 4)
            )
            .into_bytes(),
        );
        report.merge(&rep);
    }
    let mut buf = b"%PDF-1.4\n%\xe2\xe3\xcf\xd3\n".to_vec();
    let mut offsets = Vec::with_capacity(objs.len());
    for (i, o) in objs.iter().enumerate() {
        offsets.push(buf.len());
        buf.extend_from_slice(format!("{} 0 obj\n", i + 1).as_bytes());
        buf.extend_from_slice(o);
        buf.extend_from_slice(b"\nendobj\n");
    }
    let xref = buf.len();
    buf.extend_from_slice(format!("xref\n0 {}\n0000000000 65535 f \n", objs.len() + 1).as_bytes());
    for o in offsets {
        buf.extend_from_slice(format!("{o:010} 00000 n \n").as_bytes());
    }
    buf.extend_from_slice(
        format!(
            "trailer\n<< /Size {} /Root 1 0 R >>\nstartxref\n{xref}\n%%EOF\n",
            objs.len() + 1
        )
        .as_bytes(),
    );
    (buf, report)
}

/// A stream object with extra dictionary entries `dict`.
fn stream(dict: &str, data: &[u8], compress: bool) -> Vec<u8> {
    let (data, filter) = if compress {
        (deflate(data), " /Filter /FlateDecode")
    } else {
        (data.to_vec(), "")
    };
    let mut o = format!("<< {dict}{filter} /Length {} >>\nstream\n", data.len()).into_bytes();
    o.extend_from_slice(&data);
    o.extend_from_slice(b"\nendstream");
    o
}

/// Writes [`to_pdf`] to `path`, atomically; returns the split report.
pub fn write_pdf(
    path: impl AsRef<Path>,
    art: &Artwork,
    opts: &SplitOptions,
) -> Result<SplitReport, IoError> {
    crate::validate(art)?;
    let (bytes, report) = to_pdf(art, opts);
    write_bytes(path.as_ref(), &bytes)?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_never_negative_zero() {
        assert_eq!(num(1.5, 4), "1.5");
        assert_eq!(num(-0.00001, 4), "0");
        assert_eq!(num(256.0, 4), "256");
        assert_eq!(num(-3.25, 4), "-3.25");
        assert_eq!(num(100.0, 0), "100");
    }

    #[test]
    fn stream_order_visits_every_point_once() {
        let mut seen = [[false; 4]; 4];
        for (r, c) in STREAM_ORDER {
            assert!(!seen[r][c]);
            seen[r][c] = true;
        }
        // Boundary first (12, a closed loop of neighbours), interior last.
        for w in STREAM_ORDER[..12].windows(2) {
            let d = w[0].0.abs_diff(w[1].0) + w[0].1.abs_diff(w[1].1);
            assert_eq!(d, 1);
        }
        assert!(STREAM_ORDER[12..]
            .iter()
            .all(|&(r, c)| (1..3).contains(&r) && (1..3).contains(&c)));
    }

    #[test]
    fn every_patch_is_153_bytes_and_decodes_back() {
        let m = ogm_mesh::samples::curved(2, 1, 64.0);
        let (patches, _) = split_patches(&m, &SplitOptions::default());
        let (data, (lo, hi)) = vertex_stream(&patches);
        assert_eq!(data.len(), patches.len() * 153);
        // Decode the first patch's third stream point, (row 2, col 0).
        let off = 1 + 2 * 4 * 2;
        let rd = |o: usize| u32::from_be_bytes(data[o..o + 4].try_into().unwrap()) as f64;
        let x = lo.x + rd(off) / u32::MAX as f64 * (hi.x - lo.x);
        let y = lo.y + rd(off + 4) / u32::MAX as f64 * (hi.y - lo.y);
        assert!((DVec2::new(x, y) - patches[0].points[2][0]).length() < 1e-6);
    }
}
