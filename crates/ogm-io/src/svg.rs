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
//! `c` gives the side's Bézier handles and end point relative to that corner (no space
//! after the letter: `c.2,1 -.4,-3 …`), and the elements of a mesh gradient follow one
//! another without line breaks, a row per line (shown spread out above). No `type`
//! attribute: Inkscape's default ("coons") interpolates colour bilinearly, as PDF does.
//! SVG mesh patches are Coons patches, so where a sub-patch's interior Bézier points differ
//! from the Coons interior (ISO 32000-1, 8.7.4.5.7) by more than the PDF writer's type-6
//! tolerance (`shading::COONS_TOLERANCE`, 0.05 px: the surface then moves by at most 0.03 px)
//! they go into Inkscape's own `tensor="dx,dy dx,dy dx,dy dx,dy"` attribute (interior
//! points next to the top-left, top-right, bottom-right, bottom-left corners, each relative
//! to its corner).
//!
//! The mesh is split into one regular grid of sub-patches ([`split_grid`]) so that colour
//! stays within the tolerance. Colours are 8-bit hex, which adds up to half a level of
//! rounding on top of the split error. The painted element is a path along the mesh's
//! outer boundary; its fill is `url(#mK) #rrggbb`, the second colour (the mesh's mean
//! colour) being what viewers without mesh support (browsers, librsvg) paint.

use std::fmt::Write as _;
use std::path::Path;

use glam::{DVec2, DVec3};
use ogm_mesh::{Artwork, GradientMesh};

use crate::atomic::write_bytes;
use crate::number::num;
use crate::shading::is_coons;
use crate::subdivide::{
    split_grid, split_patch_where, visibility, MeshPatch, PatchGrid, SplitOptions, SplitReport,
};
use crate::IoError;

/// Decimals written for coordinates of the editable SVG: 1/100 px, the file a designer edits
/// and that reads back as the same grid. Every relative number is the difference of two
/// absolute positions rounded to the step ([`snap`]), so the rounding never adds up along a
/// row of stops (Inkscape finds each corner by summing the stops' relative paths): every
/// point is within half a step of its place.
const EDITABLE_DIGITS: usize = 2;

/// Decimals written for coordinates of the exact (subdivided) SVG: 1/10 px. Measured in
/// Inkscape 1.2.2 on the renderer test's four meshes (`docs/formats.md`, *SVG numbers*): its
/// means move by 0.001–0.014 level against 1/100 px, for 8 % fewer bytes.
const EXACT_DIGITS: usize = 1;

/// `p` rounded to `digits` decimals.
fn snap(p: DVec2, digits: usize) -> DVec2 {
    let s = 10f64.powi(digits as i32);
    (p * s).round() / s
}

/// A box `(lo, hi)` rounded outwards to `digits` decimals, so that it still holds what it
/// held (a rounded patch box or fold box never cuts into its patch).
fn outward((lo, hi): (DVec2, DVec2), digits: usize) -> (DVec2, DVec2) {
    let s = 10f64.powi(digits as i32);
    ((lo * s).floor() / s, (hi * s).ceil() / s)
}

/// [`num`] at `digits` decimals without a leading zero (`.25`, `-.5`: SVG's number grammar
/// and C's `strtod`, which Inkscape reads `tensor` with, both accept it).
fn short(x: f64, digits: usize) -> String {
    let s = num(x, digits);
    if let Some(rest) = s.strip_prefix("0.") {
        format!(".{rest}")
    } else if let Some(rest) = s.strip_prefix("-0.") {
        format!("-.{rest}")
    } else {
        s
    }
}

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

fn pt(v: DVec2, digits: usize) -> String {
    format!("{},{}", short(v.x, digits), short(v.y, digits))
}

/// `b − a` of the snapped points ([`snap`]), for relative coordinates.
fn rel(b: DVec2, a: DVec2, digits: usize) -> String {
    pt(snap(b, digits) - snap(a, digits), digits)
}

/// The path data `c x1,y1 x2,y2 x3,y3` of points relative to a side's start (no space
/// after the command letter: `c.2,1 -.4,-3 …`). Every two numbers keep a separator, as
/// Inkscape's mesh polyfill for browsers (saved into the files it writes) splits them on
/// spaces and commas.
fn curve_data(pts: [DVec2; 3], digits: usize) -> String {
    let pairs: Vec<String> = pts.iter().map(|&v| pt(v, digits)).collect();
    format!("c{}", pairs.join(" "))
}

/// The `<meshgradient>` element of one grid, with `type="{ty}"` when given, coordinates at
/// `digits` decimals.
fn mesh_xml(grid: &PatchGrid, id: &str, ty: Option<&str>, digits: usize, out: &mut String) {
    let d = digits;
    let p0 = snap(grid.patches[0].points[0][0], d);
    let ty = ty.map_or(String::new(), |t| format!(" type=\"{t}\""));
    let _ = writeln!(
        out,
        "<meshgradient id=\"{id}\" gradientUnits=\"userSpaceOnUse\"{ty} x=\"{}\" y=\"{}\">",
        short(p0.x, d),
        short(p0.y, d)
    );
    // Colour of the corner where side s starts, as (row, col) of MeshPatch::colors.
    const START: [(usize, usize); 4] = [(0, 0), (0, 1), (1, 1), (1, 0)];
    for r in 0..grid.rows {
        out.push_str("<meshrow>");
        for c in 0..grid.cols {
            let patch: &MeshPatch = &grid.patches[r * grid.cols + c];
            let p = &patch.points;
            // As PDF's type-6 patches: interior points within `COONS_TOLERANCE` of the
            // Coons interior move the surface by at most 0.03 px.
            if !is_coons(patch) {
                let _ = write!(
                    out,
                    "<meshpatch tensor=\"{} {} {} {}\">",
                    rel(p[1][1], p[0][0], d),
                    rel(p[1][2], p[0][3], d),
                    rel(p[2][2], p[3][3], d),
                    rel(p[2][1], p[3][0], d)
                );
            } else {
                out.push_str("<meshpatch>");
            }
            let first = usize::from(r != 0);
            let last = if c == 0 { 4 } else { 3 };
            for s in first..last {
                let q = side(p, s);
                let (rc, cc) = START[s];
                let o = snap(q[0], d);
                let rel3 = [snap(q[1], d) - o, snap(q[2], d) - o, snap(q[3], d) - o];
                let _ = write!(
                    out,
                    "<stop path=\"{}\" stop-color=\"{}\"/>",
                    curve_data(rel3, d),
                    hex(patch.colors[rc][cc])
                );
            }
            out.push_str("</meshpatch>");
        }
        out.push_str("</meshrow>\n");
    }
    out.push_str("</meshgradient>\n");
}

/// Whether a mesh (or a patch) runs with positive orientation: `det(∂S/∂u, ∂S/∂v) > 0` in
/// canvas coordinates (x right, y down), decided by the sum of the determinant over a
/// 9 × 9 sample grid of every patch.
fn positive_orientation(mesh: &GradientMesh) -> bool {
    let mut sum = 0.0;
    for r in 0..mesh.rows() {
        for c in 0..mesh.cols() {
            let g = mesh.patch_geometry(c, r);
            for_samples(|u, v| sum += g.deriv_u(u, v).perp_dot(g.deriv_v(u, v)));
        }
    }
    sum >= 0.0
}

/// Calls `f(u, v)` on a 9 × 9 grid over `[0, 1]²`, edges included.
fn for_samples(mut f: impl FnMut(f64, f64)) {
    const N: usize = 9;
    for j in 0..N {
        for i in 0..N {
            f(i as f64 / (N - 1) as f64, j as f64 / (N - 1) as f64);
        }
    }
}

/// Whether patch `(c, r)` folds: its Jacobian determinant `det(∂S/∂u, ∂S/∂v)` is zero or of
/// the opposite sign to the mesh's orientation somewhere on the 9 × 9 sample grid. A fold
/// can paint outside the mesh outline (ogm's renderer paints it; `docs/render.md`).
pub(crate) fn folds(mesh: &GradientMesh, c: usize, r: usize, positive: bool) -> bool {
    let g = mesh.patch_geometry(c, r);
    let mut folded = false;
    for_samples(|u, v| {
        let d = g.deriv_u(u, v).perp_dot(g.deriv_v(u, v));
        folded |= if positive { d <= 0.0 } else { d >= 0.0 };
    });
    folded
}

/// The bounding box of a Bézier patch's control points (it holds the whole patch).
pub(crate) fn control_box(p: &[[DVec2; 4]; 4]) -> (DVec2, DVec2) {
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for q in p.iter().flatten() {
        lo = lo.min(*q);
        hi = hi.max(*q);
    }
    (lo, hi)
}

/// The path data of what a mesh paints: its outer boundary (top row left to right, right
/// column down, bottom row right to left, left column up), plus the control-point box of
/// every folded patch drawn with the same orientation as the boundary, so that under the
/// nonzero rule the union is filled and the parts of folds outside the outline still paint.
fn paint_region(mesh: &GradientMesh, digits: usize) -> String {
    let pt = |v: DVec2| pt(v, digits);
    let (cols, rows) = (mesh.cols(), mesh.rows());
    let bez = |c: usize, r: usize| mesh.patch_geometry(c, r).to_bezier().points;
    let mut d = format!("M {}", pt(bez(0, 0)[0][0]));
    let mut curve = |q: [DVec2; 4]| {
        let _ = write!(d, " C {} {} {}", pt(q[1]), pt(q[2]), pt(q[3]));
    };
    for c in 0..cols {
        curve(side(&bez(c, 0), 0));
    }
    for r in 0..rows {
        curve(side(&bez(cols - 1, r), 1));
    }
    for c in (0..cols).rev() {
        curve(side(&bez(c, rows - 1), 2));
    }
    for r in (0..rows).rev() {
        curve(side(&bez(0, r), 3));
    }
    d.push_str(" Z");
    let positive = positive_orientation(mesh);
    for r in 0..rows {
        for c in 0..cols {
            if !folds(mesh, c, r, positive) {
                continue;
            }
            let (lo, hi) = outward(control_box(&bez(c, r)), digits);
            let (x0, y0, x1, y1) = (
                num(lo.x, digits),
                num(lo.y, digits),
                num(hi.x, digits),
                num(hi.y, digits),
            );
            // x right then y down is the boundary's sense when the mesh runs positively.
            if positive {
                let _ = write!(d, " M {x0},{y0} H {x1} V {y1} H {x0} Z");
            } else {
                let _ = write!(d, " M {x0},{y0} V {y1} H {x1} V {y0} Z");
            }
        }
    }
    d
}

/// The mean corner colour of some patches (the fallback paint of viewers without meshes).
fn mean_color(patches: &[MeshPatch]) -> DVec3 {
    let n = patches.len().max(1) as f64;
    patches
        .iter()
        .map(|p| (p.colors[0][0] + p.colors[0][1] + p.colors[1][0] + p.colors[1][1]) / 4.0)
        .fold(DVec3::ZERO, |a, b| a + b)
        / n
}

/// The SVG document around `defs` and `body`.
fn document(art: &Artwork, defs: &str, body: &str) -> Vec<u8> {
    let (w, h) = (art.width, art.height);
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"2.0\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n<defs>\n{defs}</defs>\n{body}</svg>\n"
    )
    .into_bytes()
}

/// Sub-patches above which `ogm export --exact` warns: Inkscape 1.2.2 opens about this many
/// sub-patches in 2 s on the project's machine (measured in `docs/formats.md`).
pub const EXACT_SVG_WARN_SUBPATCHES: usize = 20_000;

/// The artwork as an appearance-exact SVG document (`width × height`, viewBox = canvas,
/// y down): every mesh patch is split by [`split_patch_where`] (the same split as the PDF:
/// for colour only where the mesh shows, [`visibility`]) and
/// becomes a `<meshgradient>` of its own, painted in ogm's paint order (patches row-major,
/// sub-patches row-major within each), each on the control-point box of its patch (a mesh
/// gradient paints only inside its patches, so boxes leave no seams), all clipped to
/// what the mesh paints (`paint_region`). One gradient a patch, rather than one grid for
/// the whole mesh, keeps the fold rule across patches (a later patch over an earlier one)
/// and lets each patch have its own split.
pub fn to_svg(art: &Artwork, opts: &SplitOptions) -> (Vec<u8>, SplitReport) {
    let mut defs = String::new();
    let mut body = String::new();
    let mut report = SplitReport::default();
    let vis = visibility(art, opts);
    for (k, mesh) in art.meshes.iter().enumerate() {
        let shown = vis.as_ref().and_then(|v| v.mesh(k));
        let clip = format!("ogm-clip-{k}");
        let _ = writeln!(
            defs,
            "<clipPath id=\"{clip}\"><path d=\"{}\"/></clipPath>",
            paint_region(mesh, EXACT_DIGITS)
        );
        let _ = writeln!(body, "<g clip-path=\"url(#{clip})\">");
        for r in 0..mesh.rows() {
            for c in 0..mesh.cols() {
                let (grid, rep) = split_patch_where(mesh, c, r, opts, shown);
                let id = format!("ogm-mesh-{k}-{c}-{r}");
                mesh_xml(&grid, &id, None, EXACT_DIGITS, &mut defs);
                let (lo, hi) = outward(
                    control_box(&mesh.patch_geometry(c, r).to_bezier().points),
                    EXACT_DIGITS,
                );
                let _ = writeln!(
                    body,
                    "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"url(#{id}) {}\"/>",
                    num(lo.x, EXACT_DIGITS),
                    num(lo.y, EXACT_DIGITS),
                    num(hi.x - lo.x, EXACT_DIGITS),
                    num(hi.y - lo.y, EXACT_DIGITS),
                    hex(mean_color(&grid.patches))
                );
                report.merge(&rep);
            }
        }
        body.push_str("</g>\n");
    }
    (document(art, &defs, &body), report)
}

/// Writes [`to_svg`] to `path`, atomically, compressed if `path` names a `.svgz`
/// ([`to_svgz`](crate::to_svgz)); returns the split report.
pub fn write_svg(
    path: impl AsRef<Path>,
    art: &Artwork,
    opts: &SplitOptions,
) -> Result<SplitReport, IoError> {
    crate::validate(art)?;
    let (bytes, report) = to_svg(art, opts);
    let path = path.as_ref();
    write_bytes(path, &crate::svgz::for_path(path, bytes))?;
    Ok(report)
}

/// How the editable SVG's corner colours are interpolated by Inkscape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EditableInterpolation {
    /// No `type` attribute: Inkscape's default ("coons"), bilinear in `(u, v)` like PDF.
    Bilinear,
    /// `type="bicubic"`: Inkscape's own smoothing from the neighbouring corner colours.
    Bicubic,
}

/// How [`to_svg_editable`] writes colours.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EditableOptions {
    /// Inkscape's interpolation.
    pub interpolation: EditableInterpolation,
    /// Corner colours fitted by least squares to ogm's colour over each patch
    /// (`svg_colors.rs`) instead of the mesh points' own colours.
    pub fitted_colors: bool,
    /// With `fitted_colors`: fitted to what each mesh shows in the artwork (its pixels not
    /// covered by a later mesh, the visible layer of its folds), the hidden parts weighing
    /// little (`svg_colors.rs`), instead of over each patch's whole area.
    pub visible_colors: bool,
}

impl Default for EditableOptions {
    /// The measured best (`docs/formats.md`, *Editable SVG*).
    fn default() -> Self {
        Self {
            interpolation: EditableInterpolation::Bilinear,
            fitted_colors: true,
            visible_colors: true,
        }
    }
}

/// What [`to_svg_editable`] wrote.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EditableReport {
    /// Meshes written.
    pub meshes: usize,
    /// SVG mesh patches written (= the meshes' own patches).
    pub patches: usize,
    /// Patches that fold (their control-point boxes join the painted region).
    pub folded: usize,
}

/// The artwork as an editable SVG document: each mesh one `<meshgradient>` of its own grid
/// (one SVG mesh patch per mesh patch, its Bézier geometry exact, twists in Inkscape's
/// `tensor`), corner colours the mesh's point colours, interpolated as `interp` says; the
/// painted path is the mesh outline plus the boxes of folded patches (`paint_region`).
/// What this costs in colour is measured in `docs/formats.md`.
pub fn to_svg_editable(art: &Artwork, opts: &EditableOptions) -> (Vec<u8>, EditableReport) {
    let mut defs = String::new();
    let mut body = String::new();
    let mut report = EditableReport::default();
    let visible = (opts.fitted_colors && opts.visible_colors)
        .then(|| crate::svg_colors::visible_samples(art))
        .flatten();
    for (k, mesh) in art.meshes.iter().enumerate() {
        let no_split = SplitOptions {
            max_split: 1,
            ..SplitOptions::default()
        };
        let (mut grid, _) = split_grid(mesh, &no_split);
        if opts.fitted_colors {
            let seen = visible.as_ref().map(|(v, area)| (&v[k][..], *area));
            let fitted = crate::svg_colors::fit_corner_colors(mesh, seen);
            for r in 0..mesh.rows() {
                for c in 0..mesh.cols() {
                    let at = |i: usize, j: usize| fitted[mesh.index(i, j)];
                    grid.patches[r * mesh.cols() + c].colors =
                        [[at(c, r), at(c + 1, r)], [at(c, r + 1), at(c + 1, r + 1)]];
                }
            }
        }
        let id = format!("ogm-mesh-{k}");
        let ty = match opts.interpolation {
            EditableInterpolation::Bilinear => None,
            EditableInterpolation::Bicubic => Some("bicubic"),
        };
        mesh_xml(&grid, &id, ty, EDITABLE_DIGITS, &mut defs);
        let _ = writeln!(
            body,
            "<path d=\"{}\" fill=\"url(#{id}) {}\"/>",
            paint_region(mesh, EDITABLE_DIGITS),
            hex(mean_color(&grid.patches))
        );
        let positive = positive_orientation(mesh);
        report.meshes += 1;
        report.patches += grid.patches.len();
        report.folded += (0..mesh.rows())
            .flat_map(|r| (0..mesh.cols()).map(move |c| (c, r)))
            .filter(|&(c, r)| folds(mesh, c, r, positive))
            .count();
    }
    (document(art, &defs, &body), report)
}

/// Writes [`to_svg_editable`] to `path`, atomically, compressed if `path` names a `.svgz`
/// ([`to_svgz`](crate::to_svgz)).
pub fn write_svg_editable(
    path: impl AsRef<Path>,
    art: &Artwork,
    opts: &EditableOptions,
) -> Result<EditableReport, IoError> {
    crate::validate(art)?;
    let (bytes, report) = to_svg_editable(art, opts);
    let path = path.as_ref();
    write_bytes(path, &crate::svgz::for_path(path, bytes))?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::subdivide::split_patch;
    use ogm_geom::{Corner, FergusonPatch};

    #[test]
    fn stop_paths_keep_a_separator_between_every_two_numbers() {
        // No leading zeros, no space after `c`, and a space or comma between any two
        // numbers: what Inkscape's mesh polyfill (split on spaces and commas) reads back.
        let pts = [
            DVec2::new(0.5, -0.5),
            DVec2::new(1.0, 0.0),
            DVec2::new(-0.25, 12.004),
        ];
        let d = curve_data(pts, 2);
        assert_eq!(d, "c.5,-.5 1,0 -.25,12");
        let tenths = [pts[0], pts[1], DVec2::new(-0.26, 12.04)];
        assert_eq!(curve_data(tenths, 1), "c.5,-.5 1,0 -.3,12");
        let numbers: Vec<f64> = d[1..]
            .split([' ', ','])
            .map(|t| t.parse().unwrap())
            .collect();
        assert_eq!(numbers, [0.5, -0.5, 1.0, 0.0, -0.25, 12.0]);
        assert_eq!(short(-0.001, 2), "0");
        assert_eq!(short(-0.25, 2), "-.25");
    }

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

    /// `(rows, cols)` of every `<meshgradient>` in `text`, checking each patch's stop count
    /// against its grid position (4/3/3/2).
    fn gradient_grids(text: &str) -> Vec<(usize, usize)> {
        let doc = roxmltree::Document::parse(text).unwrap();
        let mut out = Vec::new();
        for g in doc.descendants().filter(|n| n.has_tag_name("meshgradient")) {
            let rows: Vec<_> = g.children().filter(|n| n.has_tag_name("meshrow")).collect();
            let cols = rows[0]
                .children()
                .filter(|n| n.has_tag_name("meshpatch"))
                .count();
            for (r, row) in rows.iter().enumerate() {
                let patches: Vec<_> = row
                    .children()
                    .filter(|n| n.has_tag_name("meshpatch"))
                    .collect();
                assert_eq!(patches.len(), cols);
                for (c, patch) in patches.iter().enumerate() {
                    let stops = patch.children().filter(|n| n.has_tag_name("stop")).count();
                    let want = 2 + usize::from(r == 0) + usize::from(c == 0);
                    assert_eq!(stops, want, "patch ({r}, {c})");
                }
            }
            out.push((rows.len(), cols));
        }
        out
    }

    #[test]
    fn exact_svg_has_one_gradient_a_patch_with_its_split() {
        let mesh = ogm_mesh::samples::curved(3, 2, 64.0);
        let art = Artwork::single(64, 64, mesh.clone());
        let opts = SplitOptions::default();
        let (bytes, rep) = to_svg(&art, &opts);
        let text = String::from_utf8(bytes).unwrap();
        let grids = gradient_grids(&text);
        assert_eq!(grids.len(), mesh.patch_count());
        // In paint order (row-major), each gradient the split of its own patch.
        let mut k = 0;
        for r in 0..mesh.rows() {
            for c in 0..mesh.cols() {
                let (g, _) = split_patch(&mesh, c, r, &opts);
                assert_eq!(grids[k], (g.rows, g.cols), "patch ({c}, {r})");
                k += 1;
            }
        }
        let total: usize = grids.iter().map(|(r, c)| r * c).sum();
        assert_eq!(total, rep.subpatches);
        assert!(!text.contains(" type="));
        assert!(text.contains("gradientUnits=\"userSpaceOnUse\""));
        assert!(text.contains("clip-path=\"url(#ogm-clip-0)\""));
        assert!(text.contains("fill=\"url(#ogm-mesh-0-0-0) #"));
    }

    #[test]
    fn editable_svg_is_the_mesh_grid() {
        let mesh = ogm_mesh::samples::curved(4, 3, 64.0);
        let art = Artwork::single(64, 64, mesh);
        let (bytes, rep) = to_svg_editable(&art, &EditableOptions::default());
        let text = String::from_utf8(bytes).unwrap();
        assert_eq!(gradient_grids(&text), vec![(3, 4)]);
        assert_eq!((rep.meshes, rep.patches, rep.folded), (1, 12, 0));
        assert!(!text.contains(" type="));
        let bicubic = EditableOptions {
            interpolation: EditableInterpolation::Bicubic,
            ..EditableOptions::default()
        };
        let text = String::from_utf8(to_svg_editable(&art, &bicubic).0).unwrap();
        assert!(text.contains(" type=\"bicubic\""));
    }

    /// The most decimals of any number in the `path="…"` attributes of `svg`.
    fn path_decimals(svg: &str) -> usize {
        svg.split("path=\"")
            .skip(1)
            .flat_map(|rest| {
                let d = &rest[1..rest.find('"').unwrap()];
                d.split([' ', ','])
                    .map(|t| t.find('.').map_or(0, |i| t.len() - i - 1))
            })
            .max()
            .unwrap()
    }

    #[test]
    fn the_exact_svg_writes_tenths_and_the_editable_hundredths() {
        let art = Artwork::single(100, 90, ogm_mesh::samples::curved(3, 2, 97.3));
        let exact = String::from_utf8(to_svg(&art, &SplitOptions::default()).0).unwrap();
        let editable =
            String::from_utf8(to_svg_editable(&art, &EditableOptions::default()).0).unwrap();
        assert_eq!(path_decimals(&exact), EXACT_DIGITS);
        assert_eq!(path_decimals(&editable), EDITABLE_DIGITS);
        // Each `<rect>` the exact file paints a patch on (row-major) holds the patch's
        // control box, as written to tenths.
        let attr = |tag: &str, name: &str| -> f64 {
            let at = tag.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
            tag[at..at + tag[at..].find('"').unwrap()].parse().unwrap()
        };
        let rects: Vec<&str> = exact.split("<rect").skip(1).collect();
        assert_eq!(rects.len(), 6);
        for (k, tag) in rects.iter().enumerate() {
            let g = art.meshes[0]
                .patch_geometry(k % 3, k / 3)
                .to_bezier()
                .points;
            let (lo, hi) = control_box(&g);
            let (x, y) = (attr(tag, "x"), attr(tag, "y"));
            let (w, h) = (attr(tag, "width"), attr(tag, "height"));
            let eps = 1e-9;
            assert!(
                x <= lo.x + eps && y <= lo.y + eps,
                "patch {k}: {x},{y} vs {lo}"
            );
            assert!(
                x + w >= hi.x - eps && y + h >= hi.y - eps,
                "patch {k}: {w}x{h} vs {hi}"
            );
        }
    }

    #[test]
    fn a_fold_adds_its_box_to_the_painted_region() {
        // samples::folded: one patch whose v tangents reverse, folding the lower part up.
        let mesh = ogm_mesh::samples::folded(64.0);
        assert!(folds(&mesh, 0, 0, positive_orientation(&mesh)));
        let d = paint_region(&mesh, 2);
        assert_eq!(d.matches('M').count(), 2, "{d}");
        let flat = ogm_mesh::samples::curved(2, 2, 64.0);
        assert_eq!(paint_region(&flat, 2).matches('M').count(), 1);
    }

    #[test]
    fn editable_svg_reads_back_as_the_same_grid() {
        let mesh = ogm_mesh::samples::curved(4, 3, 64.0);
        let art = Artwork::single(64, 64, mesh.clone());
        let (bytes, _) = to_svg_editable(&art, &EditableOptions::default());
        let back = crate::from_svg_str(std::str::from_utf8(&bytes).unwrap()).unwrap();
        assert_eq!(back.artwork.meshes.len(), 1);
        let m = &back.artwork.meshes[0];
        assert_eq!((m.cols(), m.rows()), (4, 3));
        for (a, b) in m.points().iter().zip(mesh.points()) {
            // Relative paths of positions rounded to EDITABLE_DIGITS (1/100 px): each point
            // within half a step in x and y, √2 · 0.005 px, however long the row.
            assert!(
                (a.pos - b.pos).length() < 0.005 * std::f64::consts::SQRT_2 + 1e-9,
                "{:?} {:?}",
                a.pos,
                b.pos
            );
        }
    }
}
