//! EPS output: the same type-7 patch meshes as the PDF writer, painted with PostScript
//! LanguageLevel 3 `shfill` (PLRM 3rd ed., 4.9.3, "Type 7 shadings").
//!
//! Each shading's `/DataSource` is an array of plain numbers per patch: the flag (0), the 16
//! points in PDF stream order (x y each, in ogm's y-down canvas units), then the 4 RGB
//! colours; with an array no `/BitsPer…` or `/Decode` entries are needed. The PLRM limits
//! arrays to 65 535 elements, so a mesh is painted by several `shfill` calls of at most
//! [`PATCHES_PER_SHFILL`] patches (45 numbers each); later calls paint over earlier ones,
//! which is the same paint order as one big shading. `[1 0 0 −1 0 H] concat` makes the
//! user space y-down.

use std::fmt::Write as _;
use std::path::Path;

use ogm_mesh::Artwork;

use crate::atomic::write_bytes;
use crate::pdf::{num, COLOR_ORDER, STREAM_ORDER};
use crate::subdivide::{split_patches, SplitOptions, SplitReport};
use crate::IoError;

/// Most patches in one `shfill` (45 numbers each, under the 65 535-element array limit).
pub const PATCHES_PER_SHFILL: usize = 1000;

/// The artwork as an Encapsulated PostScript file (bounding box = canvas).
pub fn to_eps(art: &Artwork, opts: &SplitOptions) -> (Vec<u8>, SplitReport) {
    let (w, h) = (art.width, art.height);
    let mut s = String::new();
    s.push_str("%!PS-Adobe-3.0 EPSF-3.0\n");
    let _ = writeln!(s, "%%BoundingBox: 0 0 {w} {h}");
    let _ = writeln!(s, "%%HiResBoundingBox: 0 0 {w} {h}");
    s.push_str("%%Creator: ogm\n%%LanguageLevel: 3\n%%Pages: 0\n%%EndComments\n");
    let _ = writeln!(s, "gsave [1 0 0 -1 0 {h}] concat");
    let mut report = SplitReport::default();
    for mesh in &art.meshes {
        let (patches, rep) = split_patches(mesh, opts);
        for chunk in patches.chunks(PATCHES_PER_SHFILL) {
            s.push_str("<< /ShadingType 7 /ColorSpace /DeviceRGB /DataSource [\n");
            for p in chunk {
                s.push('0');
                for &(r, c) in &STREAM_ORDER {
                    let q = p.points[r][c];
                    let _ = write!(s, " {} {}", num(q.x, 2), num(q.y, 2));
                }
                for &(r, c) in &COLOR_ORDER {
                    for v in p.colors[r][c].to_array() {
                        let _ = write!(s, " {}", num(v, 3));
                    }
                }
                s.push('\n');
            }
            s.push_str("] >> shfill\n");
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

    #[test]
    fn big_meshes_are_split_into_several_shfills() {
        // 12x12 patches of a curved mesh at a tight tolerance: well over 1000 sub-patches.
        let m = ogm_mesh::samples::curved(12, 12, 512.0);
        let art = Artwork::single(512, 512, m);
        let opts = SplitOptions {
            tolerance: 0.2 / 255.0,
            ..SplitOptions::default()
        };
        let (bytes, rep) = to_eps(&art, &opts);
        let text = String::from_utf8(bytes).unwrap();
        let calls = text.matches("shfill").count();
        assert!(rep.subpatches > PATCHES_PER_SHFILL);
        assert_eq!(calls, rep.subpatches.div_ceil(PATCHES_PER_SHFILL));
        // Every array holds at most 65 535 numbers.
        for body in text.split("/DataSource [").skip(1) {
            let arr = &body[..body.find(']').unwrap()];
            assert!(arr.split_whitespace().count() <= 65_535);
            assert_eq!(arr.split_whitespace().count() % 45, 0);
        }
    }
}
