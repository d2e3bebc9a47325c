//! PDF output: each mesh as patch mesh shadings (ShadingType 6 and 7, `crate::shading`)
//! painted through shading patterns, one page of the canvas size (1 pt = 1 px, y down).
//! Painting through a pattern, not `sh`, keeps PDFium from mis-clipping flagged patches.
//!
//! The pattern's `/Matrix [1 0 0 −1 0 H]` maps ogm's y-down canvas onto PDF's y-up page.

use std::path::Path;

use ogm_mesh::Artwork;

use crate::atomic::write_bytes;
use crate::number::num;
use crate::shading::{deflate, mesh_shadings};
use crate::subdivide::{split_patches_where, visibility, SplitOptions, SplitReport};
use crate::IoError;

/// The artwork as a one-page PDF document: every mesh split by [`split_patches_where`] where
/// it shows ([`visibility`], with [`SplitOptions::only_what_shows`]) and
/// painted, in order, as the shadings of `shading::mesh_shadings` (type 6 for long runs of Coons
/// sub-patches, type 7 otherwise, 12-bit tiles where they cost less), each through its own
/// pattern.
pub fn to_pdf(art: &Artwork, opts: &SplitOptions) -> (Vec<u8>, SplitReport) {
    let (w, h) = (art.width as f64, art.height as f64);
    let mut report = SplitReport::default();
    // (shading dictionary, deflated stream) in paint order.
    let mut shadings: Vec<(String, Vec<u8>)> = Vec::new();
    let vis = visibility(art, opts);
    for (k, mesh) in art.meshes.iter().enumerate() {
        let (patches, rep) = split_patches_where(mesh, opts, vis.as_ref().and_then(|v| v.mesh(k)));
        shadings.extend(
            mesh_shadings(&patches)
                .into_iter()
                .map(|s| (s.dict, s.data)),
        );
        report.merge(&rep);
    }
    let n = shadings.len();
    // Each shading is painted through a shading pattern (not `sh`: PDFium clips `sh` of
    // flagged patches, module docs), a direct dictionary in the page's resources.
    let pats: String = (0..n)
        .map(|k| {
            format!(
                " /P{k} << /PatternType 2 /Shading {} 0 R /Matrix [1 0 0 -1 0 {}] >>",
                FIRST_SHADING + k,
                num(h, 4)
            )
        })
        .collect();
    let page = format!(
        "<< /Type /Page /Parent 2 0 R /MediaBox [0 0 {} {}] /Resources << /Pattern <<{pats} >> >> /Contents 4 0 R >>",
        num(w, 4),
        num(h, 4)
    );
    let mut content = String::new();
    for k in 0..n {
        content.push_str(&format!(
            "/Pattern cs /P{k} scn 0 0 {} {} re f\n",
            num(w, 4),
            num(h, 4)
        ));
    }
    // Objects 1–3 (catalog, pages, page) go compressed in an object stream; 4 is the content,
    // then the shadings, the object stream and the cross-reference stream (PDF 1.5, ISO
    // 32000-1, 7.5.7–7.5.8).
    let compressed: [&[u8]; 3] = [
        b"<< /Type /Catalog /Pages 2 0 R >>",
        b"<< /Type /Pages /Kids [3 0 R] /Count 1 >>",
        page.as_bytes(),
    ];
    let mut buf = b"%PDF-1.5\n%\xe2\xe3\xcf\xd3\n".to_vec();
    let mut offsets = Vec::with_capacity(n + 3);
    let mut put = |buf: &mut Vec<u8>, body: &[u8]| {
        offsets.push(buf.len());
        let number = compressed.len() + offsets.len();
        buf.extend_from_slice(format!("{number} 0 obj\n").as_bytes());
        buf.extend_from_slice(body);
        buf.extend_from_slice(b"\nendobj\n");
    };
    put(&mut buf, &stream("", &deflate(content.as_bytes())));
    for (dict, data) in &shadings {
        put(&mut buf, &stream(dict, data));
    }
    let object_stream = FIRST_SHADING + n;
    put(&mut buf, &object_stream_of(&compressed));
    // The cross-reference stream lists objects 0 (free), 1–3 (in the object stream),
    // the others by offset, and itself.
    let xref = buf.len();
    let size = object_stream + 2;
    let mut rows: Vec<u8> = Vec::with_capacity(7 * size);
    let mut row = |kind: u8, field: usize, index: u16| {
        rows.push(kind);
        rows.extend_from_slice(&(field as u32).to_be_bytes());
        rows.extend_from_slice(&index.to_be_bytes());
    };
    row(0, 0, 0xffff);
    for k in 0..compressed.len() {
        row(2, object_stream, k as u16);
    }
    for &o in offsets.iter().chain([&xref]) {
        row(1, o, 0);
    }
    let body = stream(
        &format!("/Type /XRef /Size {size} /W [1 4 2] /Root 1 0 R"),
        &deflate(&rows),
    );
    buf.extend_from_slice(format!("{} 0 obj\n", size - 1).as_bytes());
    buf.extend_from_slice(&body);
    buf.extend_from_slice(format!("\nendobj\nstartxref\n{xref}\n%%EOF\n").as_bytes());
    (buf, report)
}

/// Object number of the first shading (after the catalog, pages, page and content).
const FIRST_SHADING: usize = 5;

/// An object stream (ISO 32000-1, 7.5.7) holding `objects` as objects 1, 2, …: pairs of
/// object number and offset, then the objects, deflated.
fn object_stream_of(objects: &[&[u8]]) -> Vec<u8> {
    let mut header = String::new();
    let mut body: Vec<u8> = Vec::new();
    for (k, o) in objects.iter().enumerate() {
        header.push_str(&format!("{} {} ", k + 1, body.len()));
        body.extend_from_slice(o);
        body.push(b'\n');
    }
    let mut data = header.into_bytes();
    let first = data.len();
    data.extend_from_slice(&body);
    stream(
        &format!("/Type /ObjStm /N {} /First {first}", objects.len()),
        &deflate(&data),
    )
}

/// A stream object with extra dictionary entries `dict` and the bytes `data`, already
/// deflated ([`deflate`]).
fn stream(dict: &str, data: &[u8]) -> Vec<u8> {
    let mut o = format!(
        "<< {dict} /Filter /FlateDecode /Length {} >>\nstream\n",
        data.len()
    )
    .into_bytes();
    o.extend_from_slice(data);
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
    use crate::shading::inflate;
    use crate::shading::shading_runs;
    use crate::subdivide::split_patches;

    #[test]
    fn every_run_within_a_tile_is_one_shading_in_paint_order() {
        // Whatever the mix of kinds, the runs cover the patches, and on a mesh within one
        // tile (64 px) each is one shading.
        let m = ogm_mesh::samples::curved(2, 1, 64.0);
        let (patches, _) = split_patches(&m, &SplitOptions::default());
        let runs = shading_runs(&patches);
        let six: usize = runs.iter().filter(|r| r.0 == 6).map(|r| r.1.len()).sum();
        let seven: usize = runs.iter().filter(|r| r.0 == 7).map(|r| r.1.len()).sum();
        assert_eq!(six + seven, patches.len());
        let art = Artwork {
            width: 128,
            height: 128,
            meshes: vec![m],
        };
        let (pdf, _) = to_pdf(&art, &SplitOptions::default());
        let text = String::from_utf8_lossy(&pdf);
        assert_eq!(
            text.matches("/ShadingType ").count(),
            runs.len(),
            "one shading per run"
        );
        assert_eq!(
            text.matches("/ShadingType 6").count(),
            runs.iter().filter(|r| r.0 == 6).count()
        );
    }

    /// The number after `key` in a dictionary's text.
    fn entry(dict: &str, key: &str) -> usize {
        (dict.split(key).nth(1))
            .and_then(|t| t.split_whitespace().next())
            .and_then(|t| t.parse().ok())
            .unwrap_or_else(|| panic!("{key} in {dict}"))
    }

    /// The stream of the object at byte `at`: its dictionary and its data, inflated.
    fn object_stream_at(pdf: &[u8], at: usize) -> (String, Vec<u8>) {
        let text = String::from_utf8_lossy(&pdf[at..]);
        let dict_end = text.find(">>\nstream\n").expect("a stream object");
        let dict = text[..dict_end].to_string();
        let length = entry(&dict, "/Length ");
        let start = at + dict_end + ">>\nstream\n".len();
        (dict, inflate(&pdf[start..start + length]))
    }

    #[test]
    fn the_cross_reference_stream_finds_every_object() {
        // Renderers repair a broken cross-reference table silently, so the test reads it: each
        // object by offset starts there, each compressed one is where the object stream says.
        let art = Artwork {
            width: 640,
            height: 480,
            meshes: vec![
                ogm_mesh::samples::curved(6, 3, 600.0),
                ogm_mesh::samples::curved(2, 2, 200.0),
            ],
        };
        let (pdf, _) = to_pdf(&art, &SplitOptions::default());
        let text = String::from_utf8_lossy(&pdf);
        let at: usize = text
            .rsplit("startxref\n")
            .next()
            .and_then(|t| t.lines().next())
            .and_then(|t| t.parse().ok())
            .expect("startxref");
        let (dict, rows) = object_stream_at(&pdf, at);
        assert!(dict.contains("/Type /XRef") && dict.contains("/W [1 4 2]"));
        let size = entry(&dict, "/Size ");
        assert_eq!(rows.len(), 7 * size);
        let row = |k: usize| {
            let r = &rows[7 * k..7 * k + 7];
            (
                r[0],
                u32::from_be_bytes([r[1], r[2], r[3], r[4]]) as usize,
                u16::from_be_bytes([r[5], r[6]]) as usize,
            )
        };
        assert_eq!(row(0).0, 0, "object 0 is free");
        let mut compressed = 0;
        for k in 1..size {
            match row(k) {
                (1, offset, 0) => {
                    assert!(
                        pdf[offset..].starts_with(format!("{k} 0 obj\n").as_bytes()),
                        "object {k}"
                    )
                }
                (2, holder, index) => {
                    let (1, offset, _) = row(holder) else {
                        panic!("object {k}: its object stream {holder} is not by offset")
                    };
                    let (dict, data) =
                        object_stream_at(&pdf, offset + format!("{holder} 0 obj\n").len());
                    assert!(dict.contains("/Type /ObjStm"));
                    let header = String::from_utf8_lossy(&data);
                    let pairs: Vec<usize> = header
                        .split_whitespace()
                        .map_while(|t| t.parse().ok())
                        .collect();
                    assert_eq!(pairs[2 * index], k, "object {k} at index {index}");
                    compressed += 1;
                }
                other => panic!("object {k}: row {other:?}"),
            }
        }
        assert_eq!(compressed, 3, "catalog, pages and page");
        assert!(text.contains(&format!("{} 0 obj\n<< /Type /XRef", size - 1)));
        assert_eq!(text.matches("/ShadingType ").count(), size - 7);
    }
}
