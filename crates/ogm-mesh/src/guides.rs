//! [`Guides`]: what a user draws over the image to steer the initial mesh (paper Sec. 4.2,
//! 4.3), read from an SVG (drawn in Inkscape, say) or from the same content as JSON.
//!
//! SVG: coordinates are user units = image pixels (make the document the image's size;
//! `transform`s on elements and groups are applied). Recognised elements, by `class`:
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
//! Other elements (`svg`, `g`, `image`, `defs`, `title`, Inkscape metadata, …) are ignored;
//! a `<circle>` or `<path>` without a recognised class, and malformed geometry, are errors
//! that name the element (tag, `id`, line). JSON holds the same:
//! `{"corners": [[x, y], ×4], "clicks": [{"at": [x, y], "lines": "u"|"v"|"uv"}],
//! "u_lines": [[[x, y], …]], "v_lines": […], "boundary": [[x, y], …]}`, every key optional.

use glam::DVec2;
use kurbo::{Affine, BezPath, CubicBez, PathEl, Point};
use ogm_geom::{from_point, BezierSpline};

use crate::MeshError;

/// Files larger than this are refused (a hand-drawn guide is a few kilobytes).
pub const MAX_GUIDES_BYTES: usize = 8 << 20;

/// Which mesh lines a click adds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineKind {
    /// A line in the `u` direction: `v` fixed at the click's `v`.
    U,
    /// A line in the `v` direction: `u` fixed at the click's `u`.
    V,
    /// Both.
    UV,
}

/// A click: a point in the object through which mesh lines are added; its `(u, v)` is found
/// by inverting the Coons patch (Sec. 4.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Click {
    /// The point, in image pixels.
    pub at: DVec2,
    /// The lines to add.
    pub kind: LineKind,
}

/// User guidance for one object.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Guides {
    /// The four boundary corners (any order: they are put in boundary order, the one with
    /// the smallest `x + y` becoming top-left), or `None` for the automatic rule.
    pub corners: Option<[DVec2; 4]>,
    /// Mesh-line clicks.
    pub clicks: Vec<Click>,
    /// Vector lines for the `u` direction (Sec. 4.2), for the fit's `E''` term.
    pub u_lines: Vec<BezierSpline>,
    /// Vector lines for the `v` direction.
    pub v_lines: Vec<BezierSpline>,
    /// The object's boundary as a closed polygon (flattened to 0.1 px), instead of a mask.
    pub boundary: Option<Vec<DVec2>>,
}

impl Guides {
    /// Parses an SVG or JSON guide file, told apart by its first non-blank character (`{`
    /// is JSON).
    pub fn parse(text: &str) -> Result<Self, MeshError> {
        if text.len() > MAX_GUIDES_BYTES {
            return Err(MeshError::Guides(format!(
                "file of {} bytes is larger than the limit of {MAX_GUIDES_BYTES}",
                text.len()
            )));
        }
        if text.trim_start().starts_with('{') {
            Self::from_json(text)
        } else {
            Self::from_svg(text)
        }
    }

    /// Reads and parses a guide file ([`Guides::parse`]).
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self, MeshError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| MeshError::Guides(format!("cannot read {}: {e}", path.display())))?;
        Self::parse(&text).map_err(|e| match e {
            MeshError::Guides(m) => MeshError::Guides(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// Parses the SVG form (see the module docs).
    pub fn from_svg(text: &str) -> Result<Self, MeshError> {
        let opts = roxmltree::ParsingOptions {
            allow_dtd: true,
            nodes_limit: 1_000_000,
            ..roxmltree::ParsingOptions::default()
        };
        let doc = roxmltree::Document::parse_with_options(text, opts)
            .map_err(|e| MeshError::Guides(format!("not well-formed XML: {e}")))?;
        let root = doc.root_element();
        if root.tag_name().name() != "svg" {
            return Err(MeshError::Guides(format!(
                "the root element is <{}>, not <svg>",
                root.tag_name().name()
            )));
        }
        let mut g = Guides::default();
        let mut corners = Vec::new();
        for node in root.descendants().filter(|n| n.is_element()) {
            let tag = node.tag_name().name();
            if tag != "circle" && tag != "path" {
                continue;
            }
            let name = describe(&doc, node);
            let class = node.attribute("class").unwrap_or("");
            let classes: Vec<&str> = class.split_whitespace().collect();
            let known: &[&str] = if tag == "circle" {
                &["corner", "uline", "vline", "uvline"]
            } else {
                &["u", "v", "boundary"]
            };
            let hits: Vec<&str> = classes
                .iter()
                .copied()
                .filter(|c| known.contains(c))
                .collect();
            let kind = match hits.as_slice() {
                [k] => *k,
                [] => {
                    return Err(MeshError::Guides(format!(
                        "{name}: class \"{class}\" is none of {}",
                        known.join(", ")
                    )))
                }
                _ => {
                    return Err(MeshError::Guides(format!(
                        "{name}: class \"{class}\" names more than one role"
                    )))
                }
            };
            let transform = node_transform(node).map_err(|m| {
                MeshError::Guides(format!("{name} (or an ancestor): bad transform: {m}"))
            })?;
            if tag == "circle" {
                let coord = |a: &str| -> Result<f64, MeshError> {
                    let s = node.attribute(a).unwrap_or("0");
                    parse_length(s).ok_or_else(|| {
                        MeshError::Guides(format!("{name}: attribute {a}=\"{s}\" is not a number"))
                    })
                };
                if node.attribute("cx").is_none() || node.attribute("cy").is_none() {
                    return Err(MeshError::Guides(format!("{name}: needs cx and cy")));
                }
                let p = transform * Point::new(coord("cx")?, coord("cy")?);
                let at = from_point(p);
                match kind {
                    "corner" => corners.push(at),
                    "uline" => g.clicks.push(Click {
                        at,
                        kind: LineKind::U,
                    }),
                    "vline" => g.clicks.push(Click {
                        at,
                        kind: LineKind::V,
                    }),
                    _ => g.clicks.push(Click {
                        at,
                        kind: LineKind::UV,
                    }),
                }
            } else {
                let d = node
                    .attribute("d")
                    .ok_or_else(|| MeshError::Guides(format!("{name}: no d attribute")))?;
                let path = BezPath::from_svg(d)
                    .map_err(|e| MeshError::Guides(format!("{name}: bad path data: {e}")))?;
                let path = transform * path;
                match kind {
                    "boundary" => g.boundary = Some(closed_polygon(&path, &name)?),
                    "u" => g.u_lines.push(open_spline(&path, &name)?),
                    _ => g.v_lines.push(open_spline(&path, &name)?),
                }
            }
        }
        g.corners = four_corners(corners, "SVG")?;
        g.check()?;
        Ok(g)
    }

    /// Parses the JSON form (see the module docs); unknown keys are errors.
    pub fn from_json(text: &str) -> Result<Self, MeshError> {
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct JClick {
            at: [f64; 2],
            lines: String,
        }
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct J {
            #[serde(default)]
            corners: Option<Vec<[f64; 2]>>,
            #[serde(default)]
            clicks: Vec<JClick>,
            #[serde(default)]
            u_lines: Vec<Vec<[f64; 2]>>,
            #[serde(default)]
            v_lines: Vec<Vec<[f64; 2]>>,
            #[serde(default)]
            boundary: Option<Vec<[f64; 2]>>,
        }
        let j: J =
            serde_json::from_str(text).map_err(|e| MeshError::Guides(format!("JSON: {e}")))?;
        let pt = |p: [f64; 2]| DVec2::new(p[0], p[1]);
        let mut g = Guides::default();
        if let Some(c) = j.corners {
            g.corners = four_corners(c.into_iter().map(pt).collect(), "JSON \"corners\"")?;
        }
        for (k, c) in j.clicks.into_iter().enumerate() {
            let kind = match c.lines.as_str() {
                "u" => LineKind::U,
                "v" => LineKind::V,
                "uv" => LineKind::UV,
                other => {
                    return Err(MeshError::Guides(format!(
                        "JSON \"clicks\"[{k}]: \"lines\" is \"{other}\", not \"u\", \"v\" or \"uv\""
                    )))
                }
            };
            g.clicks.push(Click { at: pt(c.at), kind });
        }
        let polyline = |pts: Vec<[f64; 2]>, name: String| -> Result<BezierSpline, MeshError> {
            if pts.len() < 2 {
                return Err(MeshError::Guides(format!(
                    "{name}: needs at least 2 points"
                )));
            }
            let pts: Vec<DVec2> = pts.into_iter().map(pt).collect();
            spline_through(&pts).ok_or_else(|| MeshError::Guides(format!("{name}: bad points")))
        };
        for (k, l) in j.u_lines.into_iter().enumerate() {
            g.u_lines
                .push(polyline(l, format!("JSON \"u_lines\"[{k}]"))?);
        }
        for (k, l) in j.v_lines.into_iter().enumerate() {
            g.v_lines
                .push(polyline(l, format!("JSON \"v_lines\"[{k}]"))?);
        }
        if let Some(b) = j.boundary {
            if b.len() < 3 {
                return Err(MeshError::Guides(
                    "JSON \"boundary\": needs at least 3 points".into(),
                ));
            }
            g.boundary = Some(b.into_iter().map(pt).collect());
        }
        g.check()?;
        Ok(g)
    }

    /// Every coordinate finite; a boundary encloses area.
    fn check(&self) -> Result<(), MeshError> {
        let finite = self.corners.iter().flatten().all(|p| p.is_finite())
            && self.clicks.iter().all(|c| c.at.is_finite())
            && self.boundary.iter().flatten().all(|p| p.is_finite());
        if !finite {
            return Err(MeshError::Guides("a coordinate is not finite".into()));
        }
        if let Some(b) = &self.boundary {
            if crate::signed_area(b).abs() < 1e-9 {
                return Err(MeshError::Guides("the boundary encloses no area".into()));
            }
        }
        Ok(())
    }
}

/// `<tag id="…"> (line L)` for messages.
fn describe(doc: &roxmltree::Document<'_>, node: roxmltree::Node<'_, '_>) -> String {
    let pos = doc.text_pos_at(node.range().start);
    match node.attribute("id") {
        Some(id) => format!(
            "<{} id=\"{id}\"> (line {})",
            node.tag_name().name(),
            pos.row
        ),
        None => format!("<{}> (line {})", node.tag_name().name(), pos.row),
    }
}

/// Zero or exactly four corners.
fn four_corners(c: Vec<DVec2>, what: &str) -> Result<Option<[DVec2; 4]>, MeshError> {
    match c.len() {
        0 => Ok(None),
        4 => Ok(Some([c[0], c[1], c[2], c[3]])),
        n => Err(MeshError::Guides(format!(
            "{what}: {n} corners given, need exactly 4"
        ))),
    }
}

/// A number with an optional `px` unit.
fn parse_length(s: &str) -> Option<f64> {
    let s = s.trim();
    let s = s.strip_suffix("px").unwrap_or(s);
    s.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// The product of the `transform`s of `node` and its ancestors (outermost first).
fn node_transform(node: roxmltree::Node<'_, '_>) -> Result<Affine, String> {
    let mut t = Affine::IDENTITY;
    for n in node.ancestors().filter(|n| n.is_element()) {
        if let Some(s) = n.attribute("transform") {
            let m = crate::svg_syntax::parse_transform(s)?;
            t = Affine::new(m.to_cols_array()) * t;
        }
    }
    Ok(t)
}

/// One open sub-path as a spline (lines and quadratics raised to cubics).
fn open_spline(path: &BezPath, name: &str) -> Result<BezierSpline, MeshError> {
    let mut segs = Vec::new();
    let mut cur: Option<Point> = None;
    let mut start = None;
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(p) => {
                if cur.is_some() && !segs.is_empty() {
                    return Err(MeshError::Guides(format!(
                        "{name}: a vector line must be one sub-path"
                    )));
                }
                cur = Some(p);
                start = Some(p);
            }
            PathEl::LineTo(p) => {
                let a = cur.ok_or_else(|| no_start(name))?;
                segs.push(CubicBez::new(
                    a,
                    a.lerp(p, 1.0 / 3.0),
                    a.lerp(p, 2.0 / 3.0),
                    p,
                ));
                cur = Some(p);
            }
            PathEl::QuadTo(q, p) => {
                let a = cur.ok_or_else(|| no_start(name))?;
                segs.push(CubicBez::new(
                    a,
                    a + (q - a) * (2.0 / 3.0),
                    p + (q - p) * (2.0 / 3.0),
                    p,
                ));
                cur = Some(p);
            }
            PathEl::CurveTo(q1, q2, p) => {
                let a = cur.ok_or_else(|| no_start(name))?;
                segs.push(CubicBez::new(a, q1, q2, p));
                cur = Some(p);
            }
            PathEl::ClosePath => {
                if let (Some(a), Some(s)) = (cur, start) {
                    if a != s {
                        segs.push(CubicBez::new(
                            a,
                            a.lerp(s, 1.0 / 3.0),
                            a.lerp(s, 2.0 / 3.0),
                            s,
                        ));
                    }
                    cur = Some(s);
                }
            }
        }
    }
    if segs.is_empty() {
        return Err(MeshError::Guides(format!(
            "{name}: the path has no segment"
        )));
    }
    BezierSpline::try_new(segs).map_err(|e| MeshError::Guides(format!("{name}: {e}")))
}

fn no_start(name: &str) -> MeshError {
    MeshError::Guides(format!("{name}: path data does not start with a move-to"))
}

/// The polygon of one closed sub-path, flattened to 0.1 px.
fn closed_polygon(path: &BezPath, name: &str) -> Result<Vec<DVec2>, MeshError> {
    let moves = path
        .elements()
        .iter()
        .filter(|e| matches!(e, PathEl::MoveTo(_)))
        .count();
    if moves != 1 {
        return Err(MeshError::Guides(format!(
            "{name}: a boundary must be one closed sub-path (found {moves} sub-paths)"
        )));
    }
    let mut pts = Vec::new();
    kurbo::flatten(path.elements().iter().copied(), 0.1, |el| match el {
        PathEl::MoveTo(p) | PathEl::LineTo(p) => pts.push(from_point(p)),
        _ => {}
    });
    if pts.len() > 1 && pts[0].distance(pts[pts.len() - 1]) < 1e-9 {
        pts.pop();
    }
    if pts.len() < 3 {
        return Err(MeshError::Guides(format!(
            "{name}: a boundary needs at least 3 points"
        )));
    }
    if crate::signed_area(&pts).abs() < 1e-9 {
        return Err(MeshError::Guides(format!(
            "{name}: the boundary encloses no area"
        )));
    }
    Ok(pts)
}

/// The polyline through `pts` as a spline of straight segments.
fn spline_through(pts: &[DVec2]) -> Option<BezierSpline> {
    let segs = pts
        .windows(2)
        .map(|w| {
            let (a, b) = (ogm_geom::to_point(w[0]), ogm_geom::to_point(w[1]));
            CubicBez::new(a, a.lerp(b, 1.0 / 3.0), a.lerp(b, 2.0 / 3.0), b)
        })
        .collect();
    BezierSpline::try_new(segs).ok()
}
