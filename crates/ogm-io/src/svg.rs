//! SVG output: each mesh as one SVG 2 `<meshgradient>` in the form Inkscape 1.2 reads,
//! painting a path along the mesh outline, with a fallback colour for other viewers.
//!
//! ```xml
//! <meshgradient id="m0" gradientUnits="userSpaceOnUse" x="X0" y="Y0">  <!-- corner (0,0) -->
//!   <meshrow>
//!     <meshpatch>   <!-- first row, first patch: top, right, bottom, left (4 stops) -->
//!       <stop path="c dx1,dy1 dx2,dy2 dx3,dy3" stop-color="#rrggbb"/>  ...
//!     </meshpatch>
//!     <meshpatch> top, right, bottom (3 stops) </meshpatch>     <!-- rest of first row -->
//!   </meshrow>
//!   <meshrow>
//!     <meshpatch> right, bottom, left (3 stops) </meshpatch>    <!-- first patch, later rows -->
//!     <meshpatch> right, bottom (2 stops) </meshpatch>          <!-- all others -->
//!   </meshrow>
//! </meshgradient>
//! ```
//!
//! Each stop is one patch side starting at the corner whose colour it carries (top starts
//! top-left, right starts top-right, bottom starts bottom-right, left starts bottom-left);
//! `c` gives the side's Bézier handles and end point relative to that corner. No `type`
//! attribute: Inkscape's default ("coons") interpolates colour bilinearly, as PDF does.
//! SVG mesh patches are Coons patches, so where a sub-patch's interior Bézier points differ
//! from the Coons interior (ISO 32000-1, 8.7.4.5.7) they go into Inkscape's own
//! `tensor="dx,dy dx,dy dx,dy dx,dy"` attribute (interior points next to the top-left,
//! top-right, bottom-right, bottom-left corners, each relative to its corner).
//!
//! The mesh is split into one regular grid of sub-patches ([`split_grid`]) so that colour
//! stays within the tolerance. Colours are 8-bit hex, which adds up to half a level of
//! rounding on top of the split error. The painted element is a path along the mesh's
//! outer boundary; its fill is `url(#mK) #rrggbb`, the second colour (the mesh's mean
//! colour) being what viewers without mesh support (browsers, librsvg) paint.

use std::fmt::Write as _;
use std::path::Path;

use glam::{DVec2, DVec3};
use ogm_mesh::Artwork;

use crate::atomic::write_bytes;
use crate::pdf::num;
use crate::subdivide::{split_grid, MeshPatch, PatchGrid, SplitOptions, SplitReport};
use crate::IoError;

/// Decimals written for coordinates (1/1000 px).
const DIGITS: usize = 3;

/// The Coons interior points of a Bézier patch (`points[row][col]`), in the order
/// `(1,1) (1,2) (2,1) (2,2)` (ISO 32000-1, 8.7.4.5.7, shading type 6):
/// `p₁₁ = (−4p₀₀ + 6(p₀₁ + p₁₀) − 2(p₀₃ + p₃₀) + 3(p₃₁ + p₁₃) − p₃₃)/9` and likewise from
/// each corner.
pub(crate) fn coons_interior(p: &[[DVec2; 4]; 4]) -> [DVec2; 4] {
    let one = |r0: usize, c0: usize| -> DVec2 {
        let (r3, c3) = (3 - r0, 3 - c0);
        let dr: isize = if r0 == 0 { 1 } else { -1 };
        let dc: isize = if c0 == 0 { 1 } else { -1 };
        let rn = (r0 as isize + dr) as usize;
        let cn = (c0 as isize + dc) as usize;
        (p[r0][c0] * -4.0 + (p[rn][c0] + p[r0][cn]) * 6.0 - (p[r3][c0] + p[r0][c3]) * 2.0
            + (p[r3][cn] + p[rn][c3]) * 3.0
            - p[r3][c3])
            / 9.0
    };
    [one(0, 0), one(0, 3), one(3, 0), one(3, 3)]
}

/// `#rrggbb` of a colour (components clamped to `[0, 1]`, rounded to 8 bits).
pub(crate) fn hex(c: DVec3) -> String {
    let q = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    format!("#{:02x}{:02x}{:02x}", q(c.x), q(c.y), q(c.z))
}

/// Control points of side `s` of a patch: 0 top (left to right), 1 right (top to bottom),
/// 2 bottom (right to left), 3 left (bottom to top).
fn side(p: &[[DVec2; 4]; 4], s: usize) -> [DVec2; 4] {
    match s {
        0 => p[0],
        1 => [p[0][3], p[1][3], p[2][3], p[3][3]],
        2 => [p[3][3], p[3][2], p[3][1], p[3][0]],
        _ => [p[3][0], p[2][0], p[1][0], p[0][0]],
    }
}

fn pt(v: DVec2) -> String {
    format!("{},{}", num(v.x, DIGITS), num(v.y, DIGITS))
}

/// The `<meshgradient>` element of one grid.
fn mesh_xml(grid: &PatchGrid, id: &str, out: &mut String) {
    let p0 = grid.patches[0].points[0][0];
    let _ = writeln!(
        out,
        "<meshgradient id=\"{id}\" gradientUnits=\"userSpaceOnUse\" x=\"{}\" y=\"{}\">",
        num(p0.x, DIGITS),
        num(p0.y, DIGITS)
    );
    // Colour of the corner where side s starts, as (row, col) of MeshPatch::colors.
    const START: [(usize, usize); 4] = [(0, 0), (0, 1), (1, 1), (1, 0)];
    for r in 0..grid.rows {
        out.push_str("  <meshrow>\n");
        for c in 0..grid.cols {
            let patch: &MeshPatch = &grid.patches[r * grid.cols + c];
            let p = &patch.points;
            let coons = coons_interior(p);
            let interior = [p[1][1], p[1][2], p[2][1], p[2][2]];
            let needs_tensor = coons
                .iter()
                .zip(interior.iter())
                .any(|(a, b)| (*a - *b).length() > 0.5e-3);
            if needs_tensor {
                let t = [
                    p[1][1] - p[0][0],
                    p[1][2] - p[0][3],
                    p[2][2] - p[3][3],
                    p[2][1] - p[3][0],
                ];
                let _ = writeln!(
                    out,
                    "    <meshpatch tensor=\"{} {} {} {}\">",
                    pt(t[0]),
                    pt(t[1]),
                    pt(t[2]),
                    pt(t[3])
                );
            } else {
                out.push_str("    <meshpatch>\n");
            }
            let first = usize::from(r != 0);
            let last = if c == 0 { 4 } else { 3 };
            for s in first..last {
                let q = side(p, s);
                let (rc, cc) = START[s];
                let _ = writeln!(
                    out,
                    "      <stop path=\"c {} {} {}\" stop-color=\"{}\"/>",
                    pt(q[1] - q[0]),
                    pt(q[2] - q[0]),
                    pt(q[3] - q[0]),
                    hex(patch.colors[rc][cc])
                );
            }
            out.push_str("    </meshpatch>\n");
        }
        out.push_str("  </meshrow>\n");
    }
    out.push_str("</meshgradient>\n");
}

/// The path data of a grid's outer boundary: top row left to right, right column down,
/// bottom row right to left, left column up.
fn outline(grid: &PatchGrid) -> String {
    let at = |r: usize, c: usize| &grid.patches[r * grid.cols + c].points;
    let mut d = format!("M {}", pt(at(0, 0)[0][0]));
    let mut curve = |q: [DVec2; 4]| {
        let _ = write!(d, " C {} {} {}", pt(q[1]), pt(q[2]), pt(q[3]));
    };
    for c in 0..grid.cols {
        curve(side(at(0, c), 0));
    }
    for r in 0..grid.rows {
        curve(side(at(r, grid.cols - 1), 1));
    }
    for c in (0..grid.cols).rev() {
        curve(side(at(grid.rows - 1, c), 2));
    }
    for r in (0..grid.rows).rev() {
        curve(side(at(r, 0), 3));
    }
    d.push_str(" Z");
    d
}

/// The artwork as an SVG document (`width × height`, viewBox = canvas, y down).
pub fn to_svg(art: &Artwork, opts: &SplitOptions) -> (Vec<u8>, SplitReport) {
    let (w, h) = (art.width, art.height);
    let mut defs = String::new();
    let mut body = String::new();
    let mut report = SplitReport::default();
    for (k, mesh) in art.meshes.iter().enumerate() {
        let (grid, rep) = split_grid(mesh, opts);
        let id = format!("ogm-mesh-{k}");
        mesh_xml(&grid, &id, &mut defs);
        let n = grid.patches.len() as f64;
        let mean = grid
            .patches
            .iter()
            .map(|p| (p.colors[0][0] + p.colors[0][1] + p.colors[1][0] + p.colors[1][1]) / 4.0)
            .fold(DVec3::ZERO, |a, b| a + b)
            / n;
        let _ = writeln!(
            body,
            "<path d=\"{}\" fill=\"url(#{id}) {}\"/>",
            outline(&grid),
            hex(mean)
        );
        report.merge(&rep);
    }
    let s = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"2.0\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n<defs>\n{defs}</defs>\n{body}</svg>\n"
    );
    (s.into_bytes(), report)
}

/// Writes [`to_svg`] to `path`, atomically; returns the split report.
pub fn write_svg(
    path: impl AsRef<Path>,
    art: &Artwork,
    opts: &SplitOptions,
) -> Result<SplitReport, IoError> {
    crate::validate(art)?;
    let (bytes, report) = to_svg(art, opts);
    write_bytes(path.as_ref(), &bytes)?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ogm_geom::{Corner, FergusonPatch};

    #[test]
    fn coons_interior_of_a_bilinear_patch_is_its_own_interior() {
        // A bilinear (affine-per-side, zero-twist parallelogram) patch is a Coons patch.
        let c = |x: f64, y: f64| Corner {
            p: DVec2::new(x, y),
            du: DVec2::new(30.0, 5.0),
            dv: DVec2::new(-4.0, 20.0),
            twist: DVec2::ZERO,
        };
        let f = FergusonPatch::new([c(0.0, 0.0), c(30.0, 5.0), c(-4.0, 20.0), c(26.0, 25.0)]);
        let b = f.to_bezier().points;
        let coons = coons_interior(&b);
        let inner = [b[1][1], b[1][2], b[2][1], b[2][2]];
        for k in 0..4 {
            assert!((coons[k] - inner[k]).length() < 1e-9, "{k}");
        }
        // Moving an interior point is detected.
        let mut moved = b;
        moved[1][2] += DVec2::new(3.0, 0.0);
        assert!((coons_interior(&moved)[1] - moved[1][2]).length() > 1.0);
    }

    #[test]
    fn stop_counts_follow_the_grid_position() {
        let art = Artwork::single(64, 64, ogm_mesh::samples::curved(2, 2, 64.0));
        let (bytes, rep) = to_svg(&art, &SplitOptions::default());
        let text = String::from_utf8(bytes).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let rows: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("meshrow"))
            .collect();
        let cols = rows[0]
            .children()
            .filter(|n| n.has_tag_name("meshpatch"))
            .count();
        assert_eq!(rows.len() * cols, rep.subpatches);
        for (r, row) in rows.iter().enumerate() {
            for (c, patch) in row
                .children()
                .filter(|n| n.has_tag_name("meshpatch"))
                .enumerate()
            {
                let stops = patch.children().filter(|n| n.has_tag_name("stop")).count();
                let want = 2 + usize::from(r == 0) + usize::from(c == 0);
                assert_eq!(stops, want, "patch ({r}, {c})");
            }
        }
        assert!(!text.contains(" type="));
        assert!(text.contains("gradientUnits=\"userSpaceOnUse\""));
        assert!(text.contains("fill=\"url(#ogm-mesh-0) #"));
    }
}
