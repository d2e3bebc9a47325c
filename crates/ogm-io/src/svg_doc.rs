//! SVG document plumbing shared by the mesh-gradient importer and the guide reader: parsing
//! the XML, naming elements in messages, presentation attributes and `style` properties,
//! lengths, number lists and colours, and the one walk that composes the `transform`s of an
//! element and its ancestors. Value syntax is `svgtypes`' (the parser resvg uses); `style`
//! declarations are `simplecss`'.

use std::str::FromStr;

use glam::{DAffine2, DVec3};
use kurbo::{Affine, BezPath};
use roxmltree::{Document, Node};
use svgtypes::SimplePathSegment;

use crate::IoError;

/// Parses SVG text as XML (DTDs allowed: Inkscape and Illustrator write them) with at most
/// `nodes_limit` nodes; the root element must be `<svg>`.
pub(crate) fn parse_document(text: &str, nodes_limit: u32) -> Result<Document<'_>, IoError> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        nodes_limit,
        ..roxmltree::ParsingOptions::default()
    };
    Ok(Document::parse_with_options(text, opts)?)
}

/// Deepest element nesting accepted. Real drawings nest groups a few levels (Inkscape
/// layers, groups, clones); the readers walk each element's ancestors, so without a limit
/// 100 000 nested `<g>` (300 kB) took minutes.
pub(crate) const MAX_DEPTH: usize = 256;

/// `Err` with a message if elements of `doc` nest deeper than [`MAX_DEPTH`].
pub(crate) fn check_depth(doc: &Document<'_>) -> Result<(), String> {
    // Document order visits a parent before its children: one pass, depth by node id.
    let mut depth = vec![0usize; doc.descendants().count() + 1];
    for n in doc.descendants() {
        let d = n.parent().map_or(0, |p| depth[p.id().get_usize()] + 1);
        depth[n.id().get_usize()] = d;
        // The root node is depth 0, the root element 1.
        if n.is_element() && d > MAX_DEPTH {
            let row = doc.text_pos_at(n.range().start).row;
            return Err(format!(
                "elements nest more than {MAX_DEPTH} deep (line {row})"
            ));
        }
    }
    Ok(())
}

/// Line numbers of byte offsets, for naming many elements in document order in linear
/// time ([`describe`] counts from the start of the text each time).
pub(crate) struct Rows<'t> {
    text: &'t str,
    offset: usize,
    row: u32,
}

impl<'t> Rows<'t> {
    /// Line numbers in `doc`'s text.
    pub(crate) fn new(doc: &Document<'t>) -> Self {
        Rows {
            text: doc.input_text(),
            offset: 0,
            row: 1,
        }
    }

    /// The 1-based line of byte `offset` (fast when offsets only grow).
    pub(crate) fn row(&mut self, offset: usize) -> u32 {
        let offset = offset.min(self.text.len());
        if offset < self.offset {
            (self.offset, self.row) = (0, 1);
        }
        let newlines = self.text.as_bytes()[self.offset..offset]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        self.row += newlines as u32;
        self.offset = offset;
        self.row
    }

    /// [`describe`] of `node`.
    pub(crate) fn describe(&mut self, node: Node<'_, '_>) -> String {
        let row = self.row(node.range().start);
        describe_row(node, row)
    }
}

/// `<tag id="…"> (line L)`: an element as the guide reader's messages name it.
pub(crate) fn describe(node: Node<'_, '_>) -> String {
    let row = node.document().text_pos_at(node.range().start).row;
    describe_row(node, row)
}

fn describe_row(node: Node<'_, '_>, row: u32) -> String {
    let tag = node.tag_name().name();
    match node.attribute("id") {
        Some(id) => format!("<{tag} id=\"{id}\"> (line {row})"),
        None => format!("<{tag}> (line {row})"),
    }
}

/// A presentation property: the last `name` declaration in the `style` attribute, else the
/// attribute `name` (CSS declarations take precedence over presentation attributes).
pub(crate) fn property<'a>(node: Node<'a, '_>, name: &str) -> Option<&'a str> {
    let from_style = node.attribute("style").and_then(|s| {
        simplecss::DeclarationTokenizer::from(s)
            .filter(|d| d.name == name)
            .last()
            .map(|d| d.value)
    });
    from_style.or_else(|| node.attribute(name))
}

/// Why a value was refused: its syntax (`svgtypes`' error) or what it means.
#[derive(Debug)]
pub(crate) enum ValueError {
    /// The text does not parse.
    Syntax(svgtypes::Error),
    /// It parses but cannot be used, and why.
    Unusable(&'static str),
}

impl ValueError {
    /// The error for attribute `name="value"` of `element` (`expected`: "a number", …);
    /// unusable values become [`IoError::Guides`] if `guides`, else [`IoError::Svg`].
    pub(crate) fn at(
        self,
        element: String,
        name: &'static str,
        value: &str,
        expected: &'static str,
        guides: bool,
    ) -> IoError {
        match self {
            ValueError::Syntax(source) => IoError::Attribute {
                element,
                name,
                value: value.to_string(),
                expected,
                source: Box::new(source),
            },
            ValueError::Unusable(why) => {
                let message = format!("{name}=\"{value}\" is not {expected}: {why}");
                if guides {
                    IoError::guides(element, message)
                } else {
                    IoError::svg(element, message)
                }
            }
        }
    }
}

/// A length in user units (= pixels): an SVG number, optionally with the unit `px`.
pub(crate) fn user_length(value: &str) -> Result<f64, ValueError> {
    let l = svgtypes::Length::from_str(value.trim()).map_err(ValueError::Syntax)?;
    match l.unit {
        svgtypes::LengthUnit::None | svgtypes::LengthUnit::Px if l.number.is_finite() => {
            Ok(l.number)
        }
        svgtypes::LengthUnit::None | svgtypes::LengthUnit::Px => {
            Err(ValueError::Unusable("it is not finite"))
        }
        _ => Err(ValueError::Unusable("only user units (px) are supported")),
    }
}

/// A list of SVG numbers separated by commas and/or whitespace (`1,2 -3e1 .5.5`).
pub(crate) fn number_list(value: &str) -> Result<Vec<f64>, ValueError> {
    let v = svgtypes::NumberListParser::from(value)
        .collect::<Result<Vec<f64>, _>>()
        .map_err(ValueError::Syntax)?;
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(ValueError::Unusable("a number is not finite"))
    }
}

/// A CSS colour (`#rgb`, `#rrggbb`, `rgb()`, `hsl()`, names, …) as RGB in `[0, 1]`; the
/// alpha component is dropped (ogm meshes are opaque).
pub(crate) fn color(value: &str) -> Result<DVec3, ValueError> {
    let c = svgtypes::Color::from_str(value.trim()).map_err(ValueError::Syntax)?;
    Ok(DVec3::new(c.red as f64, c.green as f64, c.blue as f64) / 255.0)
}

/// An SVG transform list, composed left to right as written (so applied right to left).
pub(crate) fn transform(value: &str) -> Result<Affine, svgtypes::Error> {
    let t = svgtypes::Transform::from_str(value)?;
    Ok(Affine::new([t.a, t.b, t.c, t.d, t.e, t.f]))
}

/// Largest coordinate magnitude accepted in SVG geometry, px (after transforms, for the
/// importer; in path data, for the guide reader): ten times the largest SVG canvas. Beyond
/// it tangents and errors overflow, and arcs and flattening make millions of segments.
pub(crate) const MAX_COORD: f64 = 1e7;

/// SVG path data as a kurbo path, through `svgtypes`' simplifying parser: coordinates made
/// absolute, `H`/`V` as lines, smooth segments made explicit, arcs as cubics. A point or an
/// arc radius beyond ±[`MAX_COORD`] is refused before arcs are converted.
pub(crate) fn path_data(d: &str) -> Result<BezPath, ValueError> {
    check_path_range(d)?;
    let mut path = BezPath::new();
    for seg in svgtypes::SimplifyingPathParser::from(d) {
        match seg.map_err(ValueError::Syntax)? {
            SimplePathSegment::MoveTo { x, y } => path.move_to((x, y)),
            SimplePathSegment::LineTo { x, y } => path.line_to((x, y)),
            SimplePathSegment::CurveTo {
                x1,
                y1,
                x2,
                y2,
                x,
                y,
            } => path.curve_to((x1, y1), (x2, y2), (x, y)),
            SimplePathSegment::Quadratic { x1, y1, x, y } => path.quad_to((x1, y1), (x, y)),
            SimplePathSegment::ClosePath => path.close_path(),
        }
    }
    Ok(path)
}

/// Every absolute point, control point and arc radius of path data `d` within
/// ±[`MAX_COORD`] (syntax errors are left to the simplifying parser).
fn check_path_range(d: &str) -> Result<(), ValueError> {
    use svgtypes::PathSegment as S;
    let (mut cur, mut start) = ((0.0f64, 0.0f64), (0.0f64, 0.0f64));
    let ok = |v: f64| v.abs() <= MAX_COORD;
    for seg in svgtypes::PathParser::from(d) {
        let Ok(seg) = seg else { return Ok(()) };
        let at = |abs: bool, x: f64, y: f64| if abs { (x, y) } else { (cur.0 + x, cur.1 + y) };
        let (end, extra): ((f64, f64), Vec<f64>) = match seg {
            S::MoveTo { abs, x, y } => {
                let p = at(abs, x, y);
                start = p;
                (p, vec![])
            }
            S::LineTo { abs, x, y } | S::SmoothQuadratic { abs, x, y } => (at(abs, x, y), vec![]),
            S::HorizontalLineTo { abs, x } => ((if abs { x } else { cur.0 + x }, cur.1), vec![]),
            S::VerticalLineTo { abs, y } => ((cur.0, if abs { y } else { cur.1 + y }), vec![]),
            S::CurveTo {
                abs,
                x1,
                y1,
                x2,
                y2,
                x,
                y,
            } => {
                let (a, b) = (at(abs, x1, y1), at(abs, x2, y2));
                (at(abs, x, y), vec![a.0, a.1, b.0, b.1])
            }
            S::SmoothCurveTo { abs, x2, y2, x, y }
            | S::Quadratic {
                abs,
                x1: x2,
                y1: y2,
                x,
                y,
            } => {
                let b = at(abs, x2, y2);
                (at(abs, x, y), vec![b.0, b.1])
            }
            S::EllipticalArc {
                abs, rx, ry, x, y, ..
            } => (at(abs, x, y), vec![rx, ry]),
            S::ClosePath { .. } => (start, vec![]),
        };
        if !(ok(end.0) && ok(end.1) && extra.into_iter().all(ok)) {
            return Err(ValueError::Unusable(
                "a coordinate is outside the accepted ±1e7 px",
            ));
        }
        cur = end;
    }
    Ok(())
}

/// The same map as a glam affine.
pub(crate) fn to_daffine(a: Affine) -> DAffine2 {
    DAffine2::from_cols_array(&a.as_coeffs())
}

/// A `transform` attribute that does not parse, and the element holding it.
pub(crate) struct BadTransform<'a, 'input> {
    /// The element whose `transform` it is (the node asked about or an ancestor).
    pub(crate) node: Node<'a, 'input>,
    /// The attribute's text.
    pub(crate) value: &'a str,
    /// What `svgtypes` said.
    pub(crate) source: svgtypes::Error,
}

/// The map from `node`'s user space to the document's: the product of the `transform`s of
/// the root … `node`'s parent, `node` (outermost first, so the innermost applies first).
pub(crate) fn ancestor_transform<'a, 'input>(
    node: Node<'a, 'input>,
) -> Result<Affine, BadTransform<'a, 'input>> {
    let mut t = Affine::IDENTITY;
    for n in node.ancestors().filter(|n| n.is_element()) {
        if let Some(value) = n.attribute("transform") {
            let m = transform(value).map_err(|source| BadTransform {
                node: n,
                value,
                source,
            })?;
            t = m * t;
        }
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    #[test]
    fn transforms_compose_as_written() {
        let doc = parse_document(
            r#"<svg><g transform="translate(10,20)"><g id="in" transform="scale(2)"/></g></svg>"#,
            1000,
        )
        .unwrap();
        let inner = doc
            .descendants()
            .find(|n| n.attribute("id") == Some("in"))
            .unwrap();
        let m = to_daffine(ancestor_transform(inner).ok().unwrap());
        assert_eq!(
            m.transform_point2(DVec2::new(1.0, 1.0)),
            DVec2::new(12.0, 22.0)
        );
        let r = to_daffine(transform("rotate(90 10 0)").unwrap());
        assert!(
            (r.transform_point2(DVec2::new(11.0, 0.0)) - DVec2::new(10.0, 1.0)).length() < 1e-12
        );
        assert!(transform("perspective(3)").is_err());
        assert!(transform("translate(10,5").is_err());
    }

    #[test]
    fn path_data_is_made_absolute() {
        let p = path_data("m 1 2 h 3 v 4 q 1 1 2 0 z").unwrap();
        let els = p.elements();
        assert_eq!(els.len(), 5);
        assert_eq!(els[1], kurbo::PathEl::LineTo((4.0, 2.0).into()));
        assert_eq!(els[2], kurbo::PathEl::LineTo((4.0, 6.0).into()));
        assert_eq!(
            els[3],
            kurbo::PathEl::QuadTo((5.0, 7.0).into(), (6.0, 6.0).into())
        );
        assert!(path_data("M 0 0 L 5").is_err());
        assert!(path_data("L 5 5").is_err());
        // Far points and huge arcs are refused before the arc is converted (found by
        // fuzzing: this arc took 24 s), relative ones by where they end up.
        let far = |d: &str| matches!(path_data(d), Err(ValueError::Unusable(_)));
        assert!(far(
            "M 100 10 A 30 20 0 0 1 120 99999999999999999999999999999999"
        ));
        assert!(far("M 0 0 A 1e30 1e30 0 1 1 5 5"));
        assert!(far("M 9e6 0 l 2e6 0"));
        assert!(far("M 0 0 C 0 0 1e8 0 5 5"));
        assert!(!far("M 9e6 0 l -2e6 0 z h -1e7"));
    }

    #[test]
    fn values_parse_or_say_why_not() {
        assert_eq!(
            number_list("1,2 -3.5e1 .5.5").unwrap(),
            vec![1.0, 2.0, -35.0, 0.5, 0.5]
        );
        assert!(matches!(number_list("1 x"), Err(ValueError::Syntax(_))));
        assert_eq!(user_length(" 12.5px").unwrap(), 12.5);
        assert!(matches!(user_length("3cm"), Err(ValueError::Unusable(_))));
        assert!(matches!(user_length("abc"), Err(ValueError::Syntax(_))));
        assert_eq!(color("#ff0000").unwrap(), DVec3::new(1.0, 0.0, 0.0));
        assert_eq!(color("#0f0").unwrap(), DVec3::new(0.0, 1.0, 0.0));
        assert_eq!(color("rgb(0, 51, 255)").unwrap(), DVec3::new(0.0, 0.2, 1.0));
        assert_eq!(
            color("rgb(0%, 20%, 100%)").unwrap(),
            DVec3::new(0.0, 0.2, 1.0)
        );
        assert_eq!(color("hsl(120, 100%, 50%)").unwrap(), DVec3::Y);
        // CSS does not mix integers and percentages in one rgb().
        assert!(color("rgb(0, 51, 100%)").is_err());
        assert_eq!(color("Blue").unwrap(), DVec3::new(0.0, 0.0, 1.0));
        assert!(color("#12").is_err());
        assert!(color("bluish").is_err());
    }

    #[test]
    fn style_declarations_win_over_attributes() {
        let doc = parse_document(
            r#"<svg><path fill="red" style="stroke: blue; fill : url(#m) ; fill: url(#n)"/><path fill="red"/></svg>"#,
            1000,
        )
        .unwrap();
        let paths: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("path"))
            .collect();
        assert_eq!(property(paths[0], "fill"), Some("url(#n)"));
        assert_eq!(property(paths[1], "fill"), Some("red"));
        assert_eq!(property(paths[1], "stroke"), None);
    }
}
