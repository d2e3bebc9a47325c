//! PDF output: each mesh as patch mesh shadings (ShadingType 6 and 7, `crate::shading`)
//! painted through shading patterns, one page of the canvas size (1 pt = 1 px, y down).
//! Painting through a pattern, not `sh`, keeps PDFium from mis-clipping flagged patches.
//!
//! The pattern's `/Matrix [1 0 0 −1 0 H]` maps ogm's y-down canvas onto PDF's y-up page.

use std::path::Path;

use ogm_mesh::Artwork;

use crate::atomic::write_bytes;
use crate::number::num;
use crate::shading::mesh_shadings;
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
    let mut objs: Vec<Vec<u8>> = Vec::new();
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
        Deflated::No,
    ));
    for (dict, data) in &shadings {
        objs.push(stream(dict, data, Deflated::Yes));
        // The shading just pushed is object number objs.len() (numbers start at 1).
        objs.push(
            format!(
                "<< /PatternType 2 /Shading {} 0 R /Matrix [1 0 0 -1 0 {}] >>",
                objs.len(),
                num(h, 4)
            )
            .into_bytes(),
        );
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

/// Whether a stream's bytes are Flate-compressed.
#[derive(Clone, Copy, PartialEq)]
enum Deflated {
    Yes,
    No,
}

/// A stream object with extra dictionary entries `dict` and the bytes `data` (already
/// deflated or not).
fn stream(dict: &str, data: &[u8], deflated: Deflated) -> Vec<u8> {
    let filter = if deflated == Deflated::Yes {
        " /Filter /FlateDecode"
    } else {
        ""
    };
    let mut o = format!("<< {dict}{filter} /Length {} >>\nstream\n", data.len()).into_bytes();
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
}
