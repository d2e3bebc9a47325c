//! Reading one `<meshgradient>` (Inkscape's layout, `svg.rs`) into a row-major grid of
//! cubic Bézier patches with corner colours: `href` chains, `gradientUnits`,
//! `gradientTransform`, rows, patches, stops (`c C l L` side paths, `stop-color`) and
//! Inkscape's `tensor` interior points.

use glam::{DAffine2, DVec2, DVec3};
use roxmltree::Node;

use super::{label, Ids, MAX_GRID};
use crate::svg::coons_interior;
use crate::svg_doc::{self, MAX_COORD};
use crate::IoError;

/// Longest `href` chain followed.
const MAX_HREF: usize = 16;

/// One SVG patch: Bézier points `[row][col]` and corner colours `[row][col]`.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct SvgPatch {
    pub(super) points: [[DVec2; 4]; 4],
    pub(super) colors: [[DVec3; 2]; 2],
}

/// An attribute of `node`, or of the gradients its `href` chain names.
fn inherited<'a>(ids: &Ids<'a>, node: Node<'a, 'a>, name: &str) -> Option<&'a str> {
    chain(ids, node).into_iter().find_map(|n| n.attribute(name))
}

/// The `id` a gradient's `xlink:href` (or SVG 2 `href`) of `#id` names.
fn href<'a>(node: Node<'a, 'a>) -> Option<&'a str> {
    let h = node
        .attribute(("http://www.w3.org/1999/xlink", "href"))
        .or_else(|| node.attribute("href"))?;
    svgtypes::IRI::from_str(h.trim()).ok().map(|iri| iri.0)
}

/// `node` and the gradients its `href` chain names (at most [`MAX_HREF`]).
fn chain<'a>(ids: &Ids<'a>, node: Node<'a, 'a>) -> Vec<Node<'a, 'a>> {
    let mut out = vec![node];
    let mut cur = node;
    while out.len() <= MAX_HREF {
        let Some(id) = href(cur) else { break };
        let Some(&next) = ids.any.get(id) else {
            break;
        };
        out.push(next);
        cur = next;
    }
    out
}

/// Refuses an `href` chain that comes back to a gradient already on it, or that is longer
/// than [`MAX_HREF`], naming the chain (instead of reading on as if its end were missing).
fn check_chain<'a>(ids: &Ids<'a>, node: Node<'a, 'a>, element: &str) -> Result<(), IoError> {
    let mut seen = vec![node];
    let mut names: Vec<String> = vec![node.attribute("id").unwrap_or("?").to_string()];
    let mut cur = node;
    while let Some(id) = href(cur) {
        names.push(id.to_string());
        let Some(&next) = ids.any.get(id) else {
            return Ok(());
        };
        if seen.contains(&next) {
            return Err(IoError::svg(
                element,
                format!("its href chain #{} is a cycle", names.join(" → #")),
            ));
        }
        if seen.len() > MAX_HREF {
            return Err(IoError::svg(
                element,
                format!("its href chain is longer than {MAX_HREF} gradients"),
            ));
        }
        seen.push(next);
        cur = next;
    }
    Ok(())
}

/// One side's Bézier points from its start `p0` and a stop `path` holding one segment
/// (`c`/`C` cubic, `l`/`L` straight: handles at thirds); `element` names the stop.
fn parse_side(p0: DVec2, path: &str, element: &str) -> Result<[DVec2; 4], IoError> {
    // Stop paths start without a move-to; the segment is read after a neutral `M 0 0`.
    let text = format!("M 0 0 {path}");
    let segments = svgtypes::PathParser::from(text.as_str())
        .skip(1)
        .collect::<Result<Vec<_>, _>>()
        .map_err(|source| IoError::Attribute {
            element: element.to_string(),
            name: "path",
            value: path.to_string(),
            expected: "path data",
            source: Box::new(source),
        })?;
    let at = |abs: bool, x: f64, y: f64| {
        let p = DVec2::new(x, y);
        if abs {
            p
        } else {
            p0 + p
        }
    };
    let side = match segments.as_slice() {
        [svgtypes::PathSegment::CurveTo {
            abs,
            x1,
            y1,
            x2,
            y2,
            x,
            y,
        }] => [p0, at(*abs, *x1, *y1), at(*abs, *x2, *y2), at(*abs, *x, *y)],
        [svgtypes::PathSegment::LineTo { abs, x, y }] => {
            let p3 = at(*abs, *x, *y);
            [p0, p0.lerp(p3, 1.0 / 3.0), p0.lerp(p3, 2.0 / 3.0), p3]
        }
        [] => return Err(IoError::svg(element, "empty path")),
        [_] => {
            return Err(IoError::svg(
                element,
                format!("path=\"{path}\": this segment type is not supported (c, C, l or L)"),
            ))
        }
        more => {
            return Err(IoError::svg(
                element,
                format!("path=\"{path}\" has {} segments (one expected)", more.len()),
            ))
        }
    };
    if side.iter().all(|p| p.is_finite()) {
        Ok(side)
    } else {
        Err(IoError::svg(
            element,
            format!("path=\"{path}\": a number is not finite"),
        ))
    }
}

/// Reads one `<meshgradient>` into a row-major grid of patches (transformed by `xf`).
pub(super) fn read_mesh<'a>(
    ids: &Ids<'a>,
    grad: Node<'a, 'a>,
    xf: DAffine2,
) -> Result<(usize, usize, Vec<SvgPatch>), IoError> {
    let gl = label(grad);
    check_chain(ids, grad, &gl)?;
    let units = inherited(ids, grad, "gradientUnits").unwrap_or("objectBoundingBox");
    if units != "userSpaceOnUse" {
        return Err(IoError::svg(
            &gl,
            format!("gradientUnits=\"{units}\" is not supported (only userSpaceOnUse, which Inkscape writes)"),
        ));
    }
    if let Some(t) = inherited(ids, grad, "type") {
        if t != "coons" && t != "bilinear" {
            return Err(IoError::svg(
                &gl,
                format!("type=\"{t}\" is not supported (Coons patches with bilinear colour only)"),
            ));
        }
    }
    let gxf = match inherited(ids, grad, "gradientTransform") {
        Some(t) => {
            svg_doc::to_daffine(svg_doc::transform(t).map_err(|source| IoError::Attribute {
                element: gl.clone(),
                name: "gradientTransform",
                value: t.into(),
                expected: "a transform list",
                source: Box::new(source),
            })?)
        }
        None => DAffine2::IDENTITY,
    };
    let coord = |name: &'static str| -> Result<f64, IoError> {
        let a = inherited(ids, grad, name)
            .ok_or_else(|| IoError::svg(&gl, format!("missing {name}")))?;
        svg_doc::user_length(a).map_err(|e| e.at(gl.clone(), name, a, "a number", false))
    };
    let start = DVec2::new(coord("x")?, coord("y")?);
    let rows_node = chain(ids, grad)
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
                let mut q = parse_side(cur, path, &sl)?;
                let shared_start = (s == 0 && c > 0) || (s == 1 && r > 0);
                if !shared_start {
                    let col = svg_doc::property(stop, "stop-color")
                        .ok_or_else(|| IoError::svg(&sl, "missing stop-color"))?;
                    colors[s] = svg_doc::color(col)
                        .map_err(|e| e.at(sl.clone(), "stop-color", col, "a colour", false))?;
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
                    let v = svg_doc::number_list(t)
                        .map_err(|e| e.at(here.clone(), "tensor", t, "a list of numbers", false))?;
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
                if !(q.x.abs() <= MAX_COORD && q.y.abs() <= MAX_COORD) {
                    return Err(IoError::svg(
                        &gl,
                        format!(
                            "a point is at ({:e}, {:e}) after transforms, outside the accepted \
                             ±{MAX_COORD:e} px",
                            q.x, q.y
                        ),
                    ));
                }
            }
        }
    }
    Ok((ncols, nrows, patches))
}
