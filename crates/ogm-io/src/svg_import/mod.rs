//! SVG input: Inkscape-style SVG 2 mesh gradients read into ogm's mesh model — the public
//! entry points and the document walk (which elements are painted with which gradient, the
//! canvas). Reading a gradient is in `meshgradient.rs`, the conversion to Ferguson patches
//! and its accuracy in `ferguson.rs`, shared SVG plumbing in `svg_doc.rs`.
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
//! The conversion is exact for positions and corner colours and a least-squares fit for
//! tangents, twists and colour derivatives; [`ImportReport`] measures how close it is on a
//! sample grid of every patch.

mod ferguson;
mod meshgradient;

use std::collections::HashMap;
use std::path::Path;

use ogm_mesh::Artwork;
use roxmltree::Node;

use crate::svg_doc;
use crate::IoError;

/// Largest accepted SVG document, bytes (a resource limit, like the JSON reader's).
const MAX_BYTES: u64 = 256 << 20;
/// Largest accepted mesh side, patches.
const MAX_GRID: usize = 4096;
/// Most patches accepted in all meshes together (one gradient painted on many elements
/// is read once per element).
const MAX_PATCHES: usize = 1 << 20;

/// The elements of a document by `id`, the first of each in document order: looked up
/// once per painted element and `href`, so a map (a scan each time was quadratic).
pub(crate) struct Ids<'a> {
    /// Any element.
    any: HashMap<&'a str, Node<'a, 'a>>,
    /// `<meshgradient>` elements.
    meshes: HashMap<&'a str, Node<'a, 'a>>,
}

impl<'a> Ids<'a> {
    fn new(doc: &'a roxmltree::Document<'a>) -> Self {
        let mut ids = Ids {
            any: HashMap::new(),
            meshes: HashMap::new(),
        };
        for n in doc.descendants().filter(|n| n.is_element()) {
            if let Some(id) = n.attribute("id") {
                ids.any.entry(id).or_insert(n);
                if n.tag_name().name() == "meshgradient" {
                    ids.meshes.entry(id).or_insert(n);
                }
            }
        }
        ids
    }
}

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
    from_svg_str(&crate::svgz::read_svg_text(path.as_ref(), MAX_BYTES)?)
}

/// Parses SVG text and converts its mesh gradients.
pub fn from_svg_str(text: &str) -> Result<SvgImport, IoError> {
    let doc = svg_doc::parse_document(text, u32::MAX)?;
    svg_doc::check_depth(&doc).map_err(|m| IoError::svg("svg", m))?;
    let root = doc.root_element();
    if root.tag_name().name() != "svg" {
        return Err(IoError::svg(
            root.tag_name().name(),
            "the root element is not <svg>",
        ));
    }
    let (width, height) = canvas(root)?;
    let ids = Ids::new(&doc);
    let mut meshes = Vec::new();
    let mut report = ImportReport::default();
    // Elements inside a <defs> are not painted: marked on the way (document order visits
    // a parent first), not searched for from each element.
    let mut in_defs = vec![false; doc.descendants().count() + 1];
    for node in doc.descendants() {
        if let Some(p) = node.parent() {
            in_defs[node.id().get_usize()] =
                in_defs[p.id().get_usize()] || p.tag_name().name() == "defs";
        }
        if !node.is_element()
            || node.tag_name().name() == "meshgradient"
            || in_defs[node.id().get_usize()]
        {
            continue;
        }
        let Some(id) = fill_url(node) else { continue };
        let Some(&grad) = ids.meshes.get(id) else {
            continue; // a linear/radial gradient or a dangling reference: not a mesh
        };
        let xf = svg_doc::ancestor_transform(node).map_err(|e| IoError::Attribute {
            element: label(e.node),
            name: "transform",
            value: e.value.into(),
            expected: "a transform list",
            source: Box::new(e.source),
        })?;
        let (cols, rows, patches) = meshgradient::read_mesh(&ids, grad, svg_doc::to_daffine(xf))?;
        if report.patches + patches.len() > MAX_PATCHES {
            return Err(IoError::svg(
                label(node),
                format!("more than {MAX_PATCHES} mesh patches in all (too many painted elements or too large meshes)"),
            ));
        }
        let (mesh, geo, col) =
            ferguson::to_mesh(cols, rows, &patches).map_err(|source| IoError::Mesh {
                context: label(grad),
                source,
            })?;
        if !(mesh.is_finite() && geo.is_finite() && col.is_finite()) {
            return Err(IoError::svg(
                label(grad),
                "its patches are too degenerate to convert (the tangents overflow)",
            ));
        }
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

/// `tag#id` (or `tag`): an element as the importer's messages name it.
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
        let v = svg_doc::number_list(vb)
            .map_err(|e| e.at("svg".into(), "viewBox", vb, "a list of numbers", false))?;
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
    let len = |name: &'static str| -> Result<f64, IoError> {
        let a = svg
            .attribute(name)
            .ok_or_else(|| IoError::svg("svg", format!("no viewBox and no {name}")))?;
        svg_doc::user_length(a).map_err(|e| e.at("svg".into(), name, a, "a length in px", false))
    };
    size(len("width")?, len("height")?)
}

/// The `id` in a `fill` of `url(#id)`, with or without a fallback colour (attribute or
/// `style` property); `None` for any other paint.
fn fill_url<'a>(node: Node<'a, '_>) -> Option<&'a str> {
    let fill = svg_doc::property(node, "fill")?;
    match svgtypes::Paint::from_str(fill).ok()? {
        svgtypes::Paint::FuncIRI(id, _) => Some(id),
        _ => None,
    }
}
