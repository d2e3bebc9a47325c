//! File formats for gradient meshes: the native `*.ogm.json` format ([`read_json`],
//! [`write_json`]), its compact binary form `*.ogm` ([`to_ogm`], [`from_ogm_bytes`],
//! [`read_ogm`], [`write_ogm`], [`Quantization`]; [`read_artwork`] reads either), PNG output ([`write_png`]), the formats real vector tools open — PDF
//! and EPS mesh shadings ([`write_pdf`], [`write_eps`]) and SVG 2 mesh gradients
//! ([`write_svg`], read back by [`read_svg`]; compressed as `*.svgz`, [`to_svgz`]) — guide files for object initialisation
//! ([`read_guides`], [`guides_from_str`]: SVG or JSON into [`ogm_mesh::Guides`]), and atomic
//! file writing ([`write_atomic`]).
//!
//! Readers are strict and name what is wrong: the JSON readers go through `serde` derive
//! with field paths ([`IoError::Json`]), the SVG readers through `roxmltree`, `svgtypes` and
//! `simplecss` with the element named ([`IoError::Svg`], [`IoError::Guides`],
//! [`IoError::Attribute`]); an error from a parser keeps the parser's error as its `source`.
//!
//! PDF, EPS and SVG interpolate colour bilinearly per patch; ogm's colour is bicubic, so
//! those writers split every patch into sub-patches until the colour error is within
//! [`SplitOptions::tolerance`] ([`split_patches`], [`split_grid`]) and report what they
//! achieved ([`SplitReport`]). `docs/formats.md` describes every format.
//!
//! Every writer here writes to a temporary file beside the target and renames it into
//! place, so a failed write never leaves a half-written file.
//!
//! ```
//! use ogm_io::{to_pdf, SplitOptions};
//! use ogm_mesh::{samples, Artwork};
//! let art = Artwork::single(64, 64, samples::curved(2, 2, 64.0));
//! let opts = SplitOptions::default();
//! let (pdf, report) = to_pdf(&art, &opts);
//! assert!(pdf.starts_with(b"%PDF-1.5"));
//! // Over the tolerance only where sub-patches reached the default min size (6 px).
//! assert_eq!(report.over_tolerance, report.size_limited);
//! ```

mod atomic;
mod eps;
mod error;
mod guides;
mod json;
mod number;
mod ogm;
mod paint_order;
mod pdf;
mod png;
mod read;
mod scene;
mod shading;
mod subdivide;
mod svg;
mod svg_colors;
mod svg_doc;
mod svg_import;
mod svgz;
mod validate;
mod visibility;

pub use crate::atomic::{remove_pending_temporaries, write_atomic, write_atomic_file};
pub use crate::eps::{to_eps, write_eps, MAX_SHFILL_DATA};
pub use crate::error::{IoError, JsonError};
pub use crate::guides::{
    guides_from_str, guides_from_str_over, read_guides, read_guides_over, MAX_GUIDES_BYTES,
};
pub use crate::json::{
    from_json_str, read_json, to_json_string, write_json, FORMAT_NAME, FORMAT_VERSION,
};
pub use crate::ogm::{
    coarsest_within, from_ogm_bytes, is_ogm_path, mean_level_difference, read_ogm, to_ogm,
    write_ogm, Chosen, LossBound, Quantization, MAX_EXPONENT, MAX_OGM_BYTES, MAX_OGM_MESHES,
    MAX_OGM_POINTS, MAX_REFINE, MIN_EXPONENT, OGM_MAGIC, OGM_VERSION,
};
pub use crate::pdf::{to_pdf, write_pdf};
pub use crate::png::{encode_png, write_png};
pub use crate::read::read_artwork;
pub use crate::scene::{read_scene_boundary, scene_boundary};
pub use crate::subdivide::{
    choose_split, control_extent, least_squares_nodes, split_artwork, split_error,
    split_error_with, split_grid, split_limits, split_patch, split_patch_where, split_patches,
    split_patches_where, visibility, MeshPatch, PatchGrid, SplitOptions, SplitReport,
};
pub use crate::svg::{
    to_svg, to_svg_editable, write_svg, write_svg_editable, EditableInterpolation, EditableOptions,
    EditableReport, EXACT_SVG_WARN_SUBPATCHES,
};
pub use crate::svg_import::{from_svg_str, read_svg, ImportReport, SvgImport};
pub use crate::svgz::{is_gzip, is_svgz_path, to_svgz, GZIP_MAGIC};
pub use crate::validate::{validate, MAX_ALPHA, MAX_COLOR, MAX_COORDINATE};
pub use crate::visibility::{ShownMap, Visibility, MARGIN as VISIBILITY_MARGIN};
