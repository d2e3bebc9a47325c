//! SVG input: Inkscape-style SVG 2 mesh gradients read into ogm's mesh model.
//!
//! **What is read.** Every element whose `fill` (attribute or `style`) is `url(#id)` of a
//! `<meshgradient>` becomes one mesh, in document (= paint) order. The gradient's rows and
//! patches are read the way Inkscape's `SPMeshNodeArray::read` does (see `svg.rs` for the
//! layout): `x`/`y` give the first corner, each stop one side (`c`/`C` cubic, `l`/`L`
//! straight: handles at thirds) starting at the corner whose colour it carries; stops on
//! shared sides must be present but their colour and geometry come from the neighbour.
//! Inkscape's `tensor` attribute sets interior points; without it they are the Coons
//! interior. `xlink:href`/`href` chains, `gradientTransform` and the `transform`s of the
//! painted element and its ancestors are applied (affine maps keep Bézier patches exact).
//! `gradientUnits` must be `userSpaceOnUse` (what Inkscape writes); the canvas is the
//! `viewBox` size (else `width`/`height`). `stop-opacity` is ignored (ogm meshes are
//! opaque). Malformed input is an [`IoError::Svg`] naming the element.
//!
//! **How close.** SVG patches are cubic Bézier patches with bilinear colour; an ogm mesh is
//! a grid of Ferguson patches whose points carry *one* tangent per direction, the other
//! side scaled by `α` (G1), one twist (other quadrants scaled by `α`), and colour
//! derivatives tied to the same `α`. The conversion is:
//!
//! - position and colour: exact (shared corners);
//! - `m_u = M₊` (the tangent of the side on the `+u` side, `3(b₁ − b₀)`),
//!   `α_u = ⟨M₋, M₊⟩/|M₊|²` (exact when the two sides are parallel, i.e. the mesh is smooth
//!   there; a corner loses the perpendicular part of `M₋`); at the last column `m_u = M₋`,
//!   `α_u = 1`; likewise `v`;
//! - the twist: least squares over the (up to) four quadrants,
//!   `m_uv = Σ s_q T_q / Σ s_q²` with scales `s_q ∈ {1, α_u, α_v, α_u α_v}`;
//! - colour derivatives: a bilinear patch has `∂f/∂u` = the colour difference along its
//!   side, so `c_u = (C₊ + α_u C₋)/(1 + α_u²)` (least squares between the two sides'
//!   differences), and the colour twist `c₁₁ − c₁₀ − c₀₁ + c₀₀` by the same least squares.
//!
//! A mesh written by [`crate::write_svg`] comes back with geometry exact to the written
//! precision; its colour differs from the bilinear patches by the disagreement of the
//! neighbouring differences. [`ImportReport`] measures both on a sample grid of every patch.

use std::path::Path;

use glam::{DAffine2, DVec2, DVec3};
use ogm_geom::{BezierPatch, Corner, FergusonPatch};
use ogm_mesh::svg_syntax::{numbers, parse_transform};
use ogm_mesh::{Artwork, ControlPoint, GradientMesh};
use roxmltree::{Document, Node};

use crate::svg::coons_interior;
use crate::IoError;

/// Largest accepted SVG document, bytes (a resource limit, like the JSON reader's).
const MAX_BYTES: u64 = 256 << 20;
/// Largest accepted mesh side, patches.
const MAX_GRID: usize = 4096;
/// Longest `href` chain followed.
const MAX_HREF: usize = 16;

/// How closely the imported meshes reproduce the SVG's patches.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImportReport {
    /// Meshes read.
    pub meshes: usize,
    /// Patches read.
    pub patches: usize,
    /// Largest distance between an SVG patch and its ogm patch at the same `(u, v)`,
    /// canvas units (px), on a 9 × 9 grid per patch.
    pub max_geometry_error: f64,
    /// Largest per-channel colour difference at the same `(u, v)` (components in `[0, 1]`).
    pub max_color_error: f64,
}

/// The result of reading an SVG: the artwork and how close it is.
#[derive(Clone, Debug, PartialEq)]
pub struct SvgImport {
    /// The meshes on their canvas.
    pub artwork: Artwork,
    /// How closely they reproduce the file.
    pub report: ImportReport,
}

/// Reads an SVG file's mesh gradients.
pub fn read_svg(path: impl AsRef<Path>) -> Result<SvgImport, IoError> {
    from_svg_str(&crate::atomic::read_text_limited(path.as_ref(), MAX_BYTES)?)
}

/// One SVG patch: Bézier points `[row][col]` and corner colours `[row][col]`.
#[derive(Clone, Copy, Debug, Default)]
struct SvgPatch {
    points: [[DVec2; 4]; 4],
    colors: [[DVec3; 2]; 2],
}

/// Parses SVG text and converts its mesh gradients.
pub fn from_svg_str(text: &str) -> Result<SvgImport, IoError> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let doc = Document::parse_with_options(text, opts)?;
    let root = doc.root_element();
    if root.tag_name().name() != "svg" {
        return Err(IoError::svg(
            root.tag_name().name(),
            "the root element is not <svg>",
        ));
    }
    let (width, height) = canvas(root)?;
    let mut meshes = Vec::new();
    let mut report = ImportReport::default();
    for node in doc.descendants().filter(|n| n.is_element()) {
        if node.tag_name().name() == "meshgradient" || has_ancestor(node, "defs") {
            continue;
        }
        let Some(id) = fill_url(node) else { continue };
        let Some(grad) = doc.descendants().find(|n| {
            n.is_element() && n.tag_name().name() == "meshgradient" && n.attribute("id") == Some(id)
        }) else {
            continue; // a linear/radial gradient or a dangling reference: not a mesh
        };
        let xf = element_transform(node)?;
        let (cols, rows, patches) = read_mesh(&doc, grad, xf)?;
        let (mesh, geo, col) =
            to_mesh(cols, rows, &patches).map_err(|m| IoError::svg(label(grad), m))?;
        report.meshes += 1;
        report.patches += patches.len();
        report.max_geometry_error = report.max_geometry_error.max(geo);
        report.max_color_error = report.max_color_error.max(col);
        meshes.push(mesh);
    }
    if meshes.is_empty() {
        return Err(IoError::svg(
            "svg",
            "no element is painted with a <meshgradient>",
        ));
    }
    Ok(SvgImport {
        artwork: Artwork {
            width,
            height,
            meshes,
        },
        report,
    })
}

fn has_ancestor(node: Node, name: &str) -> bool {
    node.ancestors()
        .skip(1)
        .any(|a| a.tag_name().name() == name)
}

fn label(node: Node) -> String {
    match node.attribute("id") {
        Some(id) => format!("{}#{id}", node.tag_name().name()),
        None => node.tag_name().name().to_string(),
    }
}

/// The canvas size: the `viewBox` size, else `width`/`height`, rounded up to whole units.
fn canvas(svg: Node) -> Result<(u32, u32), IoError> {
    let size = |w: f64, h: f64| -> Result<(u32, u32), IoError> {
        if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0 && w <= 1e6 && h <= 1e6) {
            return Err(IoError::svg(
                "svg",
                format!("canvas {w} x {h} is not usable"),
            ));
        }
        Ok((w.ceil() as u32, h.ceil() as u32))
    };
    if let Some(vb) = svg.attribute("viewBox") {
        let v = numbers(vb).map_err(|m| IoError::svg("svg viewBox", m))?;
        if v.len() != 4 {
            return Err(IoError::svg("svg viewBox", "expected 4 numbers"));
        }
        if v[0] != 0.0 || v[1] != 0.0 {
            return Err(IoError::svg(
                "svg viewBox",
                "a viewBox not starting at 0 0 is not supported",
            ));
        }
        return size(v[2], v[3]);
    }
    let len = |name: &str| -> Result<f64, IoError> {
        let a = svg
            .attribute(name)
            .ok_or_else(|| IoError::svg("svg", format!("no viewBox and no {name}")))?;
        let t = a.trim().trim_end_matches("px");
        t.parse::<f64>().map_err(|_| {
            IoError::svg(
                format!("svg {name}"),
                format!("'{a}' is not a length in px"),
            )
        })
    };
    size(len("width")?, len("height")?)
}

/// The `id` in a `fill` of `url(#id)` (attribute or `style` property).
fn fill_url<'a>(node: Node<'a, 'a>) -> Option<&'a str> {
    let from_style = node.attribute("style").and_then(|s| {
        s.split(';').find_map(|d| {
            let (k, v) = d.split_once(':')?;
            (k.trim() == "fill").then_some(v.trim())
        })
    });
    let fill = from_style.or_else(|| node.attribute("fill"))?;
    let rest = fill.trim().strip_prefix("url(")?;
    let inner = &rest[..rest.find(')')?];
    inner.trim().trim_matches(['"', '\'']).strip_prefix('#')
}

/// The product of the `transform`s of `node` and its ancestors (outermost first).
fn element_transform(node: Node) -> Result<DAffine2, IoError> {
    let mut m = DAffine2::IDENTITY;
    for n in node.ancestors().filter(|n| n.is_element()) {
        if let Some(t) = n.attribute("transform") {
            m = parse_transform(t)
                .map_err(|e| IoError::svg(format!("{} transform", label(n)), e))?
                * m;
        }
    }
    Ok(m)
}

/// A colour: `#rgb`, `#rrggbb`, `rgb(r, g, b)` (0–255 or percentages) or a basic name.
fn parse_color(s: &str) -> Result<DVec3, String> {
    let s = s.trim();
    let bad = || format!("'{s}' is not a colour this reader knows");
    if let Some(h) = s.strip_prefix('#') {
        let d = |c: &str| u8::from_str_radix(c, 16).map_err(|_| bad());
        return match h.len() {
            3 => {
                let v: Vec<f64> = (0..3)
                    .map(|i| d(&h[i..=i]).map(|x| (x * 17) as f64 / 255.0))
                    .collect::<Result<_, _>>()?;
                Ok(DVec3::new(v[0], v[1], v[2]))
            }
            6 => {
                let v: Vec<f64> = (0..3)
                    .map(|i| d(&h[2 * i..2 * i + 2]).map(|x| x as f64 / 255.0))
                    .collect::<Result<_, _>>()?;
                Ok(DVec3::new(v[0], v[1], v[2]))
            }
            _ => Err(bad()),
        };
    }
    if let Some(inner) = s.strip_prefix("rgb(").and_then(|r| r.strip_suffix(')')) {
        let parts: Vec<&str> = inner.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(bad());
        }
        let mut v = [0.0; 3];
        for (k, p) in parts.iter().enumerate() {
            v[k] = match p.strip_suffix('%') {
                Some(q) => q.trim().parse::<f64>().map_err(|_| bad())? / 100.0,
                None => p.parse::<f64>().map_err(|_| bad())? / 255.0,
            }
            .clamp(0.0, 1.0);
        }
        return Ok(DVec3::from_array(v));
    }
    let named = match s.to_ascii_lowercase().as_str() {
        "black" => [0, 0, 0],
        "white" => [255, 255, 255],
        "red" => [255, 0, 0],
        "lime" => [0, 255, 0],
        "green" => [0, 128, 0],
        "blue" => [0, 0, 255],
        "yellow" => [255, 255, 0],
        "cyan" | "aqua" => [0, 255, 255],
        "magenta" | "fuchsia" => [255, 0, 255],
        "gray" | "grey" => [128, 128, 128],
        _ => return Err(bad()),
    };
    Ok(DVec3::new(named[0] as f64, named[1] as f64, named[2] as f64) / 255.0)
}

/// An attribute of `node`, or of the gradients its `href` chain names.
fn inherited<'a>(doc: &'a Document, node: Node<'a, 'a>, name: &str) -> Option<&'a str> {
    chain(doc, node).into_iter().find_map(|n| n.attribute(name))
}

fn href<'a>(node: Node<'a, 'a>) -> Option<&'a str> {
    node.attribute(("http://www.w3.org/1999/xlink", "href"))
        .or_else(|| node.attribute("href"))
        .and_then(|h| h.trim().strip_prefix('#'))
}

/// `node` and the gradients its `href` chain names (at most [`MAX_HREF`]).
fn chain<'a>(doc: &'a Document, node: Node<'a, 'a>) -> Vec<Node<'a, 'a>> {
    let mut out = vec![node];
    let mut cur = node;
    while out.len() <= MAX_HREF {
        let Some(id) = href(cur) else { break };
        let Some(next) = doc
            .descendants()
            .find(|n| n.is_element() && n.attribute("id") == Some(id))
        else {
            break;
        };
        out.push(next);
        cur = next;
    }
    out
}

/// The stop colour of a `<stop>`: `style` property first, then the attribute.
fn stop_color<'a>(stop: Node<'a, 'a>) -> Option<&'a str> {
    stop.attribute("style")
        .and_then(|s| {
            s.split(';').find_map(|d| {
                let (k, v) = d.split_once(':')?;
                (k.trim() == "stop-color").then_some(v.trim())
            })
        })
        .or_else(|| stop.attribute("stop-color"))
}

/// One side's Bézier points from its start `p0` and a stop `path` (`c`, `C`, `l`, `L`).
fn parse_side(p0: DVec2, path: &str) -> Result<[DVec2; 4], String> {
    let path = path.trim();
    let cmd = path.chars().next().ok_or("empty path")?;
    let v = numbers(&path[cmd.len_utf8()..])?;
    let rel = |k: usize| DVec2::new(v[2 * k], v[2 * k + 1]);
    match (cmd, v.len()) {
        ('c', 6) => Ok([p0, p0 + rel(0), p0 + rel(1), p0 + rel(2)]),
        ('C', 6) => Ok([p0, rel(0), rel(1), rel(2)]),
        ('l', 2) | ('L', 2) => {
            let p3 = if cmd == 'l' { p0 + rel(0) } else { rel(0) };
            Ok([p0, p0.lerp(p3, 1.0 / 3.0), p0.lerp(p3, 2.0 / 3.0), p3])
        }
        ('c' | 'C' | 'l' | 'L', n) => {
            Err(format!("'{cmd}' with {n} numbers (one segment expected)"))
        }
        _ => Err(format!(
            "path command '{cmd}' is not supported (c, C, l or L)"
        )),
    }
}

/// Reads one `<meshgradient>` into a row-major grid of patches (transformed by `xf`).
fn read_mesh<'a>(
    doc: &'a Document,
    grad: Node<'a, 'a>,
    xf: DAffine2,
) -> Result<(usize, usize, Vec<SvgPatch>), IoError> {
    let gl = label(grad);
    let units = inherited(doc, grad, "gradientUnits").unwrap_or("objectBoundingBox");
    if units != "userSpaceOnUse" {
        return Err(IoError::svg(
            &gl,
            format!("gradientUnits=\"{units}\" is not supported (only userSpaceOnUse, which Inkscape writes)"),
        ));
    }
    if let Some(t) = inherited(doc, grad, "type") {
        if t != "coons" && t != "bilinear" {
            return Err(IoError::svg(
                &gl,
                format!("type=\"{t}\" is not supported (Coons patches with bilinear colour only)"),
            ));
        }
    }
    let gxf = match inherited(doc, grad, "gradientTransform") {
        Some(t) => {
            parse_transform(t).map_err(|e| IoError::svg(format!("{gl} gradientTransform"), e))?
        }
        None => DAffine2::IDENTITY,
    };
    let coord = |name: &str| -> Result<f64, IoError> {
        let a = inherited(doc, grad, name)
            .ok_or_else(|| IoError::svg(&gl, format!("missing {name}")))?;
        a.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| IoError::svg(format!("{gl} {name}"), format!("'{a}' is not a number")))
    };
    let start = DVec2::new(coord("x")?, coord("y")?);
    let rows_node = chain(doc, grad)
        .into_iter()
        .find(|n| n.children().any(|c| c.tag_name().name() == "meshrow"))
        .ok_or_else(|| IoError::svg(&gl, "has no <meshrow>"))?;
    let rows: Vec<Node> = rows_node
        .children()
        .filter(|c| c.tag_name().name() == "meshrow")
        .collect();
    let nrows = rows.len();
    let mut ncols = 0;
    let mut patches: Vec<SvgPatch> = Vec::new();
    for (r, row) in rows.iter().enumerate() {
        let cells: Vec<Node> = row
            .children()
            .filter(|c| c.tag_name().name() == "meshpatch")
            .collect();
        if r == 0 {
            ncols = cells.len();
            if ncols == 0 {
                return Err(IoError::svg(
                    format!("{gl} meshrow[0]"),
                    "has no <meshpatch>",
                ));
            }
        } else if cells.len() != ncols {
            return Err(IoError::svg(
                format!("{gl} meshrow[{r}]"),
                format!("has {} patches, the first row {ncols}", cells.len()),
            ));
        }
        if ncols > MAX_GRID || nrows > MAX_GRID {
            return Err(IoError::svg(
                &gl,
                format!("more than {MAX_GRID} patches on a side"),
            ));
        }
        for (c, cell) in cells.iter().enumerate() {
            let here = format!("{gl} meshrow[{r}] meshpatch[{c}]");
            let stops: Vec<Node> = cell
                .children()
                .filter(|n| n.tag_name().name() == "stop")
                .collect();
            let first = usize::from(r != 0);
            let last = if c == 0 { 4 } else { 3 };
            if stops.len() != last - first {
                return Err(IoError::svg(
                    &here,
                    format!(
                        "has {} stops; a patch in this place has {} (sides {})",
                        stops.len(),
                        last - first,
                        ["top", "right", "bottom", "left"][first..last].join(", ")
                    ),
                ));
            }
            let up = (r > 0).then(|| patches[(r - 1) * ncols + c]);
            let left = (c > 0).then(|| patches[r * ncols + c - 1]);
            let mut sides = [[DVec2::ZERO; 4]; 4];
            let mut colors = [DVec3::ZERO; 4]; // TL, TR, BR, BL
            let tl = match (up, left) {
                (Some(u), _) => u.points[3][0],
                (None, Some(l)) => l.points[0][3],
                (None, None) => start,
            };
            if let Some(u) = up {
                sides[0] = u.points[3];
                colors[0] = u.colors[1][0];
                colors[1] = u.colors[1][1];
            } else if let Some(l) = left {
                colors[0] = l.colors[0][1];
            }
            if let Some(l) = left {
                let lp = l.points;
                sides[3] = [lp[3][3], lp[2][3], lp[1][3], lp[0][3]];
                colors[3] = l.colors[1][1];
            }
            // The first stop read starts at the top-left corner, or, below the first row,
            // at the top-right one (the top side came from the patch above).
            let mut cur = if up.is_some() { sides[0][3] } else { tl };
            for (k, s) in (first..last).enumerate() {
                let stop = stops[k];
                let sl = format!("{here} stop[{k}]");
                let path = stop
                    .attribute("path")
                    .ok_or_else(|| IoError::svg(&sl, "missing path"))?;
                let mut q = parse_side(cur, path).map_err(|m| IoError::svg(&sl, m))?;
                let shared_start = (s == 0 && c > 0) || (s == 1 && r > 0);
                if !shared_start {
                    let col =
                        stop_color(stop).ok_or_else(|| IoError::svg(&sl, "missing stop-color"))?;
                    colors[s] = parse_color(col).map_err(|m| IoError::svg(&sl, m))?;
                }
                // Ends that are shared nodes come from the neighbour or the start.
                if s == 2 && c > 0 {
                    q[3] = sides[3][0];
                }
                if s == 3 {
                    q[3] = tl;
                }
                sides[s] = q;
                cur = q[3];
            }
            let [top, right, bottom, leftside] = sides;
            let mut p = [[DVec2::ZERO; 4]; 4];
            p[0] = top;
            for i in 0..4 {
                p[i][3] = right[i];
                p[3][3 - i] = bottom[i];
                p[3 - i][0] = leftside[i];
            }
            let interior = match cell.attribute("tensor") {
                Some(t) => {
                    let v = numbers(t).map_err(|m| IoError::svg(format!("{here} tensor"), m))?;
                    if v.len() != 8 {
                        return Err(IoError::svg(format!("{here} tensor"), "expected 4 points"));
                    }
                    let d = |k: usize| DVec2::new(v[2 * k], v[2 * k + 1]);
                    [
                        p[0][0] + d(0),
                        p[0][3] + d(1),
                        p[3][0] + d(3),
                        p[3][3] + d(2),
                    ]
                }
                None => coons_interior(&p),
            };
            (p[1][1], p[1][2], p[2][1], p[2][2]) =
                (interior[0], interior[1], interior[2], interior[3]);
            patches.push(SvgPatch {
                points: p,
                colors: [[colors[0], colors[1]], [colors[3], colors[2]]],
            });
        }
    }
    let m = xf * gxf;
    for patch in &mut patches {
        for row in &mut patch.points {
            for q in row {
                *q = m.transform_point2(*q);
            }
        }
    }
    Ok((ncols, nrows, patches))
}

/// Least-squares scalar `t` for `s_q t ≈ T_q`: `Σ s_q T_q / Σ s_q²`.
fn least_squares<T: ogm_geom::Vector>(terms: &[(f64, T)]) -> T {
    let den: f64 = terms.iter().map(|(s, _)| s * s).sum();
    if den == 0.0 {
        return T::default();
    }
    terms.iter().fold(T::default(), |a, &(s, t)| a + t * s) * (1.0 / den)
}

/// The `α` and tangent for a point with tangents `minus` (from the `−` side) and `plus`.
fn tangent(minus: Option<DVec2>, plus: Option<DVec2>) -> (DVec2, f64) {
    match (minus, plus) {
        (Some(m), Some(p)) => {
            let pp = p.length_squared();
            let a = if pp > 0.0 { m.dot(p) / pp } else { 0.0 };
            if a > 1e-9 {
                (p, a)
            } else if pp > 0.0 {
                (p, (m.length() / pp.sqrt()).max(1e-9))
            } else {
                (m, 1.0) // degenerate +side: keep the −side tangent
            }
        }
        (Some(m), None) => (m, 1.0),
        (None, Some(p)) => (p, 1.0),
        (None, None) => (DVec2::ZERO, 1.0),
    }
}

/// Converts a grid of SVG patches into a gradient mesh (module docs) and measures how
/// closely it reproduces them: `(mesh, max geometry error, max colour error)`.
fn to_mesh(
    cols: usize,
    rows: usize,
    patches: &[SvgPatch],
) -> Result<(GradientMesh, f64, f64), String> {
    let geo: Vec<FergusonPatch<DVec2>> = patches
        .iter()
        .map(|p| FergusonPatch::from_bezier(&BezierPatch { points: p.points }))
        .collect();
    let at = |c: usize, r: usize| r * cols + c;
    let node_color = |i: usize, j: usize| -> DVec3 {
        let (c, a) = if i < cols { (i, 0) } else { (i - 1, 1) };
        let (r, b) = if j < rows { (j, 0) } else { (j - 1, 1) };
        patches[at(c, r)].colors[b][a]
    };
    let mut points = Vec::with_capacity((cols + 1) * (rows + 1));
    for j in 0..=rows {
        for i in 0..=cols {
            // Adjacent patches: (patch col, patch row, corner index a + 2b).
            let quad = |dc: isize, dr: isize| -> Option<(usize, usize)> {
                let c = i as isize + dc;
                let r = j as isize + dr;
                (c >= 0 && r >= 0 && (c as usize) < cols && (r as usize) < rows)
                    .then_some((c as usize, r as usize))
            };
            let corner = |dc: isize, dr: isize| -> Option<Corner<DVec2>> {
                let (c, r) = quad(dc, dr)?;
                let k = usize::from(dc < 0) + 2 * usize::from(dr < 0);
                Some(geo[at(c, r)].corners[k])
            };
            let any = |a: Option<Corner<DVec2>>, b: Option<Corner<DVec2>>| a.or(b);
            // u tangents: +u side patches (0, 0) or (0, −1); −u side (−1, 0) or (−1, −1).
            let mu_plus = any(corner(0, 0), corner(0, -1)).map(|k| k.du);
            let mu_minus = any(corner(-1, 0), corner(-1, -1)).map(|k| k.du);
            let mv_plus = any(corner(0, 0), corner(-1, 0)).map(|k| k.dv);
            let mv_minus = any(corner(0, -1), corner(-1, -1)).map(|k| k.dv);
            let (m_u, alpha_u) = tangent(mu_minus, mu_plus);
            let (m_v, alpha_v) = tangent(mv_minus, mv_plus);
            let scales = [
                (0, 0, 1.0),
                (-1, 0, alpha_u),
                (0, -1, alpha_v),
                (-1, -1, alpha_u * alpha_v),
            ];
            let tw: Vec<(f64, DVec2)> = scales
                .iter()
                .filter_map(|&(dc, dr, s)| corner(dc, dr).map(|k| (s, k.twist)))
                .collect();
            let color = node_color(i, j);
            let du_plus = (i < cols).then(|| node_color(i + 1, j) - color);
            let du_minus = (i > 0).then(|| color - node_color(i - 1, j));
            let dv_plus = (j < rows).then(|| node_color(i, j + 1) - color);
            let dv_minus = (j > 0).then(|| color - node_color(i, j - 1));
            let deriv = |plus: Option<DVec3>, minus: Option<DVec3>, a: f64| {
                least_squares(
                    &[plus.map(|d| (1.0, d)), minus.map(|d| (a, d))]
                        .into_iter()
                        .flatten()
                        .collect::<Vec<_>>(),
                )
            };
            let ctw: Vec<(f64, DVec3)> = scales
                .iter()
                .filter_map(|&(dc, dr, s)| {
                    let (c, r) = quad(dc, dr)?;
                    let k = &patches[at(c, r)].colors;
                    Some((s, k[1][1] - k[1][0] - k[0][1] + k[0][0]))
                })
                .collect();
            points.push(ControlPoint {
                pos: any(
                    corner(0, 0),
                    any(corner(-1, 0), any(corner(0, -1), corner(-1, -1))),
                )
                .map(|k| k.p)
                .unwrap_or_default(),
                m_u,
                m_v,
                alpha_u,
                alpha_v,
                color,
                c_u: deriv(du_plus, du_minus, alpha_u),
                c_v: deriv(dv_plus, dv_minus, alpha_v),
                m_uv: least_squares(&tw),
                c_uv: least_squares(&ctw),
            });
        }
    }
    let mesh = GradientMesh::try_new(cols, rows, points).map_err(|e| e.to_string())?;
    let (mut ge, mut ce) = (0.0f64, 0.0f64);
    for r in 0..rows {
        for c in 0..cols {
            let g = mesh.patch_geometry(c, r);
            let f = mesh.patch_color(c, r);
            let p = &patches[at(c, r)];
            let b = BezierPatch { points: p.points };
            for t in 0..=8 {
                for s in 0..=8 {
                    let (u, v) = (s as f64 / 8.0, t as f64 / 8.0);
                    ge = ge.max((g.eval(u, v) - b.eval(u, v)).length());
                    let k = &p.colors;
                    let bl = (k[0][0] * (1.0 - u) + k[0][1] * u) * (1.0 - v)
                        + (k[1][0] * (1.0 - u) + k[1][1] * u) * v;
                    ce = ce.max((f.eval(u, v) - bl).abs().max_element());
                }
            }
        }
    }
    Ok((mesh, ge, ce))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_parse() {
        assert_eq!(parse_color("#ff0000").unwrap(), DVec3::new(1.0, 0.0, 0.0));
        assert_eq!(parse_color("#0f0").unwrap(), DVec3::new(0.0, 1.0, 0.0));
        assert_eq!(
            parse_color("rgb(0, 51, 100%)").unwrap(),
            DVec3::new(0.0, 0.2, 1.0)
        );
        assert_eq!(parse_color("Blue").unwrap(), DVec3::new(0.0, 0.0, 1.0));
        assert!(parse_color("#12").is_err());
        assert!(parse_color("hsl(1,2,3)").is_err());
    }

    #[test]
    fn tangents_from_parallel_sides_are_exact() {
        let (m, a) = tangent(Some(DVec2::new(2.0, 1.0)), Some(DVec2::new(4.0, 2.0)));
        assert_eq!(m, DVec2::new(4.0, 2.0));
        assert!((a - 0.5).abs() < 1e-15);
        let (m, a) = tangent(Some(DVec2::new(3.0, 0.0)), None);
        assert_eq!((m, a), (DVec2::new(3.0, 0.0), 1.0));
    }
}
