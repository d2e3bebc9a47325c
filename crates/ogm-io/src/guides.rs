//! Guide files: [`Guides`] (what a user draws over the image to steer the initial mesh,
//! paper Sec. 4.2, 4.3) read from an SVG (drawn in Inkscape, say) or from the same content
//! as JSON; [`guides_from_str`] tells them apart by the first non-blank character (`{` is
//! JSON).
//!
//! SVG: coordinates are user units = image pixels (make the document the image's size;
//! `transform`s on elements and groups are applied); read for an image
//! ([`read_guides_over`], as `ogm vectorize --guides` does), they are mapped from the box of
//! the photo's `<image>` onto its pixels instead, so a document at any scale or in any
//! units lines up. Recognised elements, by `class`:
//!
//! | element | class | meaning |
//! |---|---|---|
//! | `<circle>` | `corner` | one of the four corners of the object's boundary (`cx`, `cy`) |
//! | `<circle>` | `uline` | a click: a mesh line in the `u` direction (constant `v`) through it |
//! | `<circle>` | `vline` | a click: a mesh line in the `v` direction (constant `u`) through it |
//! | `<circle>` | `uvline` | a click: both |
//! | `<path>` | `u` / `v` | a vector line guiding the `u` / `v` mesh lines (Sec. 4.2) |
//! | `<path>` | `boundary` | the object's boundary (one closed sub-path), instead of a mask |
//!
//! Other elements (`svg`, `g`, `image` but for that mapping, `defs`, `title`, Inkscape
//! metadata, …) are ignored;
//! a `<circle>` or `<path>` without a recognised class, and malformed geometry, are errors
//! that name the element (tag, `id`, line). JSON holds the same:
//! `{"corners": [[x, y], ×4], "clicks": [{"at": [x, y], "lines": "u"|"v"|"uv"}],
//! "u_lines": [[[x, y], …]], "v_lines": […], "boundary": [[x, y], …]}`, every key optional;
//! its errors name the field (`clicks[0].lines: unknown variant …`).

use std::path::Path;

use glam::DVec2;
use kurbo::{Affine, BezPath, CubicBez, ParamCurve, PathEl, Point};
use ogm_geom::{from_point, to_point, BezierSpline};
use ogm_mesh::{signed_area, Click, Guides, LineKind};
use roxmltree::Node;
use serde::Deserialize;

use crate::json::{Numbers, Object};
use crate::svg_doc::{self, describe, MAX_COORD};
use crate::IoError;

/// Guide files larger than this are refused (a hand-drawn guide is a few kilobytes).
pub const MAX_GUIDES_BYTES: usize = 8 << 20;
/// Most points a flattened boundary may have.
const MAX_BOUNDARY_POINTS: usize = 1 << 20;

/// Reads a guide file, SVG or JSON ([`guides_from_str`]); errors name the file.
pub fn read_guides(path: impl AsRef<Path>) -> Result<Guides, IoError> {
    let path = path.as_ref();
    let text =
        crate::svgz::read_svg_text(path, MAX_GUIDES_BYTES as u64).map_err(|e| e.in_file(path))?;
    guides_from_str(&text).map_err(|e| e.in_file(path))
}

/// Reads a guide file drawn over an image of `width × height` pixels: as [`read_guides`],
/// and if the SVG holds an `<image>` of that aspect ratio (within 1 %; the first such) — the
/// photo the guides were drawn on — every guide is mapped from that image's box (its `x`,
/// `y`, `width`, `height` and the transforms above it) onto the image's pixels, so a
/// document in other units (A4 in mm), at another scale, or with the photo placed at its
/// 300 dpi size still lines up. Without such an image, user units are pixels.
pub fn read_guides_over(
    path: impl AsRef<Path>,
    width: usize,
    height: usize,
) -> Result<Guides, IoError> {
    let path = path.as_ref();
    let text =
        crate::svgz::read_svg_text(path, MAX_GUIDES_BYTES as u64).map_err(|e| e.in_file(path))?;
    guides_over(&text, Some((width, height))).map_err(|e| e.in_file(path))
}

/// Parses the SVG or the JSON form of a guide file (module docs), told apart by the first
/// non-blank character (`{` is JSON), and checks the result ([`Guides::check`]).
pub fn guides_from_str(text: &str) -> Result<Guides, IoError> {
    guides_over(text, None)
}

/// [`guides_from_str`], mapped onto an image of `frame` pixels as [`read_guides_over`] does.
pub fn guides_from_str_over(text: &str, width: usize, height: usize) -> Result<Guides, IoError> {
    guides_over(text, Some((width, height)))
}

fn guides_over(text: &str, frame: Option<(usize, usize)>) -> Result<Guides, IoError> {
    if text.len() > MAX_GUIDES_BYTES {
        return Err(IoError::guides(
            "(file)",
            format!(
                "{} bytes is more than the {MAX_GUIDES_BYTES} accepted",
                text.len()
            ),
        ));
    }
    let body = text.trim_start_matches('\u{feff}').trim_start();
    if body.is_empty() {
        return Err(IoError::invalid("(file)", "the file is empty: no guides"));
    }
    // JSON is an object; an array (or other JSON) is a JSON mistake, not bad XML.
    let g = if body.starts_with('{') || body.starts_with('[') {
        guides_from_json(body)?
    } else {
        guides_from_svg(text, frame)?
    };
    g.check().map_err(|source| match source {
        // Its message already says "guides: ".
        ogm_mesh::MeshError::Guides(message) => IoError::guides("guides", message),
        source => IoError::Mesh {
            context: "guides".into(),
            source,
        },
    })?;
    in_range(&g)?;
    if let (Some((w, h)), Some(b)) = (frame, &g.boundary) {
        within_frame(b, w, h)?;
    }
    Ok(g)
}

/// The message of a boundary of no signed area.
const NO_AREA: &str = "the boundary encloses no area (or crosses itself so that its parts \
                       cancel, as a figure eight's do: draw it without crossing)";

/// How far a boundary point may lie outside the image, px (an outline traced along the
/// image's edge).
const FRAME_SLACK: f64 = 1.0;

/// A boundary guide is the object's outline, and the object is part of the image: a
/// boundary around `[−100, 1000]²` on a 300×200 image made a mesh reaching far off the
/// canvas (15 dB, with a warning that its boundary followed the image edge).
fn within_frame(boundary: &[DVec2], w: usize, h: usize) -> Result<(), IoError> {
    let (w, h) = (w as f64, h as f64);
    let outside = |p: &&DVec2| {
        p.x < -FRAME_SLACK || p.y < -FRAME_SLACK || p.x > w + FRAME_SLACK || p.y > h + FRAME_SLACK
    };
    match boundary.iter().find(outside) {
        Some(p) => Err(IoError::guides(
            "boundary",
            format!(
                "the point ({:.1}, {:.1}) is outside the {w}x{h} image; an object's boundary \
                 lies within the image",
                p.x, p.y
            ),
        )),
        None => Ok(()),
    }
}

fn coord_ok(p: DVec2) -> bool {
    p.x.abs() <= MAX_COORD && p.y.abs() <= MAX_COORD
}

/// Every coordinate within ±[`MAX_COORD`].
fn in_range(g: &Guides) -> Result<(), IoError> {
    let out = |what: &str, p: DVec2| {
        IoError::guides(
            what,
            format!(
                "a point is at ({:e}, {:e}), outside the accepted ±{MAX_COORD:e} px",
                p.x, p.y
            ),
        )
    };
    for p in g.corners.iter().flatten() {
        if !coord_ok(*p) {
            return Err(out("corners", *p));
        }
    }
    for c in &g.clicks {
        if !coord_ok(c.at) {
            return Err(out("clicks", c.at));
        }
    }
    for (what, lines) in [("u lines", &g.u_lines), ("v lines", &g.v_lines)] {
        for c in lines.iter().flat_map(|s| s.segments()) {
            for p in [c.p0, c.p1, c.p2, c.p3] {
                if !coord_ok(from_point(p)) {
                    return Err(out(what, from_point(p)));
                }
            }
        }
    }
    for p in g.boundary.iter().flatten() {
        if !coord_ok(*p) {
            return Err(out("boundary", *p));
        }
    }
    Ok(())
}

/// The map from the document's user space to the pixels of an image of `frame` pixels,
/// through the first `<image>` of its aspect ratio (within 1 %): the inverse of the image's
/// placement `T · translate(x, y) · scale(width / w, height / h)` (`T` its transforms).
fn photo_placement(root: Node<'_, '_>, (w, h): (usize, usize)) -> Option<Affine> {
    let aspect = w as f64 / h.max(1) as f64;
    root.descendants()
        .filter(|n| n.is_element() && n.tag_name().name() == "image")
        .find_map(|img| {
            let length = |a: &str, default: Option<f64>| match img.attribute(a) {
                Some(v) => svg_doc::user_length(v).ok(),
                None => default,
            };
            let (x, y) = (length("x", Some(0.0))?, length("y", Some(0.0))?);
            let (iw, ih) = (length("width", None)?, length("height", None)?);
            if !(iw > 0.0 && ih > 0.0) || ((iw / ih) / aspect - 1.0).abs() > 0.01 {
                return None;
            }
            let t = svg_doc::ancestor_transform(img).ok()?;
            let place = t
                * Affine::translate((x, y))
                * Affine::scale_non_uniform(iw / w as f64, ih / h as f64);
            (place.determinant().abs() > 1e-12).then(|| place.inverse())
        })
}

/// The SVG form; with `frame`, mapped onto the pixels through the photo's `<image>`
/// ([`photo_placement`]).
fn guides_from_svg(text: &str, frame: Option<(usize, usize)>) -> Result<Guides, IoError> {
    let doc = svg_doc::parse_document(text, 1_000_000)?;
    svg_doc::check_depth(&doc).map_err(|m| IoError::guides("svg", m))?;
    let root = doc.root_element();
    if root.tag_name().name() != "svg" {
        return Err(IoError::guides(
            describe(root),
            "the root element is not <svg>",
        ));
    }
    let to_pixels = frame
        .and_then(|f| photo_placement(root, f))
        .unwrap_or(Affine::IDENTITY);
    let mut g = Guides::default();
    let mut corners = Vec::new();
    let mut rows = svg_doc::Rows::new(&doc);
    for node in root.descendants().filter(|n| n.is_element()) {
        let tag = node.tag_name().name();
        if tag != "circle" && tag != "path" {
            continue;
        }
        let name = rows.describe(node);
        let kind = role(node, &name)?;
        let transform = to_pixels
            * svg_doc::ancestor_transform(node).map_err(|e| {
                let element = if e.node == node {
                    name.clone()
                } else {
                    format!("{name} in {}", describe(e.node))
                };
                IoError::Attribute {
                    element,
                    name: "transform",
                    value: e.value.into(),
                    expected: "a transform list",
                    source: Box::new(e.source),
                }
            })?;
        if tag == "circle" {
            let coord = |a: &'static str| -> Result<f64, IoError> {
                let s = node
                    .attribute(a)
                    .ok_or_else(|| IoError::guides(&name, "needs cx and cy"))?;
                svg_doc::user_length(s).map_err(|e| e.at(name.clone(), a, s, "a number", true))
            };
            let at = from_point(transform * Point::new(coord("cx")?, coord("cy")?));
            let line = |kind| Click { at, kind };
            match kind {
                "corner" => corners.push(at),
                "uline" => g.clicks.push(line(LineKind::U)),
                "vline" => g.clicks.push(line(LineKind::V)),
                _ => g.clicks.push(line(LineKind::UV)),
            }
        } else {
            let d = node
                .attribute("d")
                .ok_or_else(|| IoError::guides(&name, "no d attribute"))?;
            let path =
                svg_doc::path_data(d).map_err(|e| e.at(name.clone(), "d", d, "path data", true))?;
            let path = transform * path;
            match kind {
                "boundary" => g.boundary = Some(closed_polygon(&path, &name)?),
                "u" => g.u_lines.push(open_spline(&path, &name)?),
                _ => g.v_lines.push(open_spline(&path, &name)?),
            }
        }
    }
    g.corners = four_corners(corners, &describe(root))?;
    Ok(g)
}

/// The one recognised role among a `<circle>`'s or `<path>`'s classes.
fn role(node: Node<'_, '_>, name: &str) -> Result<&'static str, IoError> {
    let known: &[&'static str] = if node.tag_name().name() == "circle" {
        &["corner", "uline", "vline", "uvline"]
    } else {
        &["u", "v", "boundary"]
    };
    let class = node.attribute("class").unwrap_or("");
    let hits: Vec<&'static str> = known
        .iter()
        .copied()
        .filter(|k| class.split_whitespace().any(|c| c == *k))
        .collect();
    match hits.as_slice() {
        [k] => Ok(k),
        [] => Err(IoError::guides(
            name,
            format!("class \"{class}\" is none of {}", known.join(", ")),
        )),
        _ => Err(IoError::guides(
            name,
            format!("class \"{class}\" names more than one role"),
        )),
    }
}

/// The JSON form as read; unknown keys are errors.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an object")]
struct GuidesIn {
    #[serde(default)]
    corners: Option<Vec<Numbers<2>>>,
    #[serde(default)]
    clicks: Vec<Object<ClickIn>>,
    #[serde(default)]
    u_lines: Vec<Vec<Numbers<2>>>,
    #[serde(default)]
    v_lines: Vec<Vec<Numbers<2>>>,
    #[serde(default)]
    boundary: Option<Vec<Numbers<2>>>,
}

/// One click as read.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an object")]
struct ClickIn {
    at: Numbers<2>,
    lines: LinesIn,
}

/// The `lines` of a click.
#[derive(Deserialize)]
enum LinesIn {
    #[serde(rename = "u")]
    U,
    #[serde(rename = "v")]
    V,
    #[serde(rename = "uv")]
    UV,
}

/// The JSON form.
fn guides_from_json(text: &str) -> Result<Guides, IoError> {
    let Object::<GuidesIn>(j) = crate::json::parse_json(text)?;
    let pt = |p: Numbers<2>| DVec2::from_array(p.0);
    let mut g = Guides::default();
    if let Some(c) = j.corners {
        g.corners = four_corners(c.into_iter().map(pt).collect(), "corners")?;
    }
    for Object(c) in j.clicks {
        let kind = match c.lines {
            LinesIn::U => LineKind::U,
            LinesIn::V => LineKind::V,
            LinesIn::UV => LineKind::UV,
        };
        g.clicks.push(Click { at: pt(c.at), kind });
    }
    let polyline = |pts: Vec<Numbers<2>>, name: String| -> Result<BezierSpline, IoError> {
        if pts.len() < 2 {
            return Err(IoError::guides(name, "needs at least 2 points"));
        }
        let pts: Vec<DVec2> = pts.into_iter().map(pt).collect();
        spline_through(&pts).ok_or_else(|| IoError::guides(name, "bad points"))
    };
    for (k, l) in j.u_lines.into_iter().enumerate() {
        g.u_lines.push(polyline(l, format!("u_lines[{k}]"))?);
    }
    for (k, l) in j.v_lines.into_iter().enumerate() {
        g.v_lines.push(polyline(l, format!("v_lines[{k}]"))?);
    }
    if let Some(b) = j.boundary {
        if b.len() < 3 {
            return Err(IoError::guides("boundary", "needs at least 3 points"));
        }
        g.boundary = Some(b.into_iter().map(pt).collect());
    }
    Ok(g)
}

/// Zero or exactly four corners.
fn four_corners(c: Vec<DVec2>, what: &str) -> Result<Option<[DVec2; 4]>, IoError> {
    match c.len() {
        0 => Ok(None),
        4 => Ok(Some([c[0], c[1], c[2], c[3]])),
        n => Err(IoError::guides(
            what,
            format!("{n} corners given, need exactly 4"),
        )),
    }
}

/// The cubic of the straight segment `a → b` (handles at thirds).
fn line(a: Point, b: Point) -> CubicBez {
    CubicBez::new(a, a.lerp(b, 1.0 / 3.0), a.lerp(b, 2.0 / 3.0), b)
}

/// One open sub-path as a spline (lines and quadratics raised to cubics, exactly).
fn open_spline(path: &BezPath, name: &str) -> Result<BezierSpline, IoError> {
    let no_start = || IoError::guides(name, "path data does not start with a move-to");
    let mut segs = Vec::new();
    let mut cur: Option<Point> = None;
    let mut start = None;
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(p) => {
                if cur.is_some() && !segs.is_empty() {
                    return Err(IoError::guides(name, "a vector line must be one sub-path"));
                }
                cur = Some(p);
                start = Some(p);
            }
            PathEl::LineTo(p) => {
                segs.push(line(cur.ok_or_else(no_start)?, p));
                cur = Some(p);
            }
            PathEl::QuadTo(q, p) => {
                let a = cur.ok_or_else(no_start)?;
                segs.push(CubicBez::new(
                    a,
                    a + (q - a) * (2.0 / 3.0),
                    p + (q - p) * (2.0 / 3.0),
                    p,
                ));
                cur = Some(p);
            }
            PathEl::CurveTo(q1, q2, p) => {
                segs.push(CubicBez::new(cur.ok_or_else(no_start)?, q1, q2, p));
                cur = Some(p);
            }
            PathEl::ClosePath => {
                if let (Some(a), Some(s)) = (cur, start) {
                    if a != s {
                        segs.push(line(a, s));
                    }
                    cur = Some(s);
                }
            }
        }
    }
    if segs.is_empty() {
        return Err(IoError::guides(name, "the path has no segment"));
    }
    BezierSpline::try_new(segs).map_err(|source| IoError::Geometry {
        context: name.to_string(),
        source,
    })
}

/// The polygon of one closed sub-path, flattened to 0.1 px.
fn closed_polygon(path: &BezPath, name: &str) -> Result<Vec<DVec2>, IoError> {
    let moves = path
        .elements()
        .iter()
        .filter(|e| matches!(e, PathEl::MoveTo(_)))
        .count();
    if moves != 1 {
        return Err(IoError::guides(
            name,
            format!("a boundary must be one closed sub-path (found {moves} sub-paths)"),
        ));
    }
    let far = path.elements().iter().find_map(|e| {
        let pts: &[Point] = match e {
            PathEl::MoveTo(p) | PathEl::LineTo(p) => std::slice::from_ref(p),
            PathEl::QuadTo(a, b) => &[*a, *b],
            PathEl::CurveTo(a, b, c) => &[*a, *b, *c],
            PathEl::ClosePath => &[],
        };
        pts.iter().map(|&p| from_point(p)).find(|&p| !coord_ok(p))
    });
    if let Some(p) = far {
        return Err(IoError::guides(
            name,
            format!(
                "a point is at ({:e}, {:e}), outside the accepted ±{MAX_COORD:e} px",
                p.x, p.y
            ),
        ));
    }
    // Flattened segment by segment, so that a boundary too detailed to keep is refused
    // before it is all computed.
    let mut pts = vec![from_point(
        path.elements()[0].end_point().unwrap_or_default(),
    )];
    for seg in path.segments() {
        kurbo::flatten([PathEl::MoveTo(seg.start()), seg.as_path_el()], 0.1, |el| {
            if let PathEl::LineTo(p) = el {
                pts.push(from_point(p));
            }
        });
        if pts.len() > MAX_BOUNDARY_POINTS {
            return Err(IoError::guides(
                name,
                format!(
                    "the boundary flattens to more than {MAX_BOUNDARY_POINTS} points (at 0.1 px)"
                ),
            ));
        }
    }
    if pts.len() > 1 && pts[0].distance(pts[pts.len() - 1]) < 1e-9 {
        pts.pop();
    }
    if pts.len() < 3 {
        return Err(IoError::guides(name, "a boundary needs at least 3 points"));
    }
    if signed_area(&pts).abs() < 1e-9 {
        return Err(IoError::guides(name, NO_AREA));
    }
    Ok(pts)
}

/// The polyline through `pts` as a spline of straight segments.
fn spline_through(pts: &[DVec2]) -> Option<BezierSpline> {
    let segs = pts
        .windows(2)
        .map(|w| line(to_point(w[0]), to_point(w[1])))
        .collect();
    BezierSpline::try_new(segs).ok()
}
