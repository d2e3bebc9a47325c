//! The error type of ogm-io.

use std::path::PathBuf;

use serde_json::error::Category;

/// A JSON error with the path of the field where it happened (`meshes[0].points[3].m_u`).
pub type JsonError = serde_path_to_error::Error<serde_json::Error>;

/// Everything that can go wrong reading or writing files.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The operating system refused a read or write.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// The bytes are not valid JSON (`not valid JSON: …`), or valid JSON of the wrong shape:
    /// a missing or unknown field, a wrong type or array length (`field.path: …`).
    #[error("{}", json_message(.source))]
    Json {
        /// The parser's error, with the path of the field it happened in.
        #[source]
        source: JsonError,
    },
    /// The JSON has the right shape but is not a valid ogm document; names the offending
    /// field.
    #[error("{}", invalid_text(.field, .message))]
    Invalid {
        /// Where, as a path such as `meshes[0].points[3].m_u`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// An image has a channel count PNG cannot hold here (2).
    #[error("{0}-channel images have no PNG form here")]
    Channels(usize),
    /// An image could not be encoded.
    #[error("cannot encode image: {0}")]
    Encode(#[from] image::ImageError),
    /// A raster operation (PNG encoding) failed.
    #[error("{0}")]
    Raster(#[from] ogm_raster::RasterError),
    /// The bytes are not well-formed XML.
    #[error("not well-formed XML: {}", clean(&.0.to_string()))]
    Xml(#[from] roxmltree::Error),
    /// An SVG attribute (or `style` property) does not parse as what it must be.
    #[error("{}: {name}=\"{}\" is not {expected} ({})", clean(.element), clean(.value), clean(&.source.to_string()))]
    Attribute {
        /// Where, such as `meshgradient#m0` or `<circle id="c1"> (line 3)`.
        element: String,
        /// The attribute or property.
        name: &'static str,
        /// Its text.
        value: String,
        /// What it must be, such as `a number`, `a colour`, `a transform list`.
        expected: &'static str,
        /// What the SVG syntax parser said.
        #[source]
        source: Box<svgtypes::Error>,
    },
    /// The XML is well-formed but its mesh gradients cannot be read; names the element.
    #[error("{}: {}", clean(.element), clean(.message))]
    Svg {
        /// Where, such as `meshgradient#m0 meshrow[1] meshpatch[0] stop[2]`.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A guide file (SVG or JSON) is well-formed but its guides cannot be read; names the
    /// element (`<circle id="c7"> (line 12)`) or the JSON field (`clicks[0]`).
    #[error("{}: {}", clean(.element), clean(.message))]
    Guides {
        /// Where.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// What was read is not a valid mesh model value (a mesh grid, guides).
    #[error("{}: {}", clean(.context), clean(&.source.to_string()))]
    Mesh {
        /// What was being built, such as `meshgradient#m0` or `guides`.
        context: String,
        /// What the model said.
        #[source]
        source: ogm_mesh::MeshError,
    },
    /// What was read is not valid geometry (a spline, a Coons patch).
    #[error("{}: {}", clean(.context), clean(&.source.to_string()))]
    Geometry {
        /// What was being built, such as `patches`.
        context: String,
        /// What the geometry said.
        #[source]
        source: ogm_geom::GeomError,
    },
    /// An error in a named file (for errors that do not carry the path themselves).
    #[error("{path}: {source}")]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong in it.
        #[source]
        source: Box<IoError>,
    },
}

/// Longest piece of an error message (a field path, an element, a quoted value, a
/// parser's message): longer ones keep their start and end around ` … `, so that an error
/// about a megabyte of input is still one readable line.
pub(crate) const MAX_PIECE: usize = 200;

/// An [`IoError::Invalid`]'s line: `field: message`, or the message alone for the whole
/// file (field `(file)`: `photo.png: a PNG image, not a mesh file`, not `photo.png: (file):
/// …` once the file is named).
fn invalid_text(field: &str, message: &str) -> String {
    match field {
        "(file)" => clean(message),
        _ => format!("{}: {}", clean(field), clean(message)),
    }
}

/// `s` fit for a one-line message: control characters (a newline in an attribute value,
/// a NUL quoted by a parser) escaped as `\n`, `\u{0}`, and clipped to [`MAX_PIECE`]
/// characters.
pub(crate) fn clean(s: &str) -> String {
    let escaped: String = if s.chars().any(char::is_control) {
        s.chars()
            .flat_map(|c| {
                let e: Vec<char> = if c.is_control() {
                    c.escape_default().collect()
                } else {
                    vec![c]
                };
                e
            })
            .collect()
    } else {
        s.to_string()
    };
    let n = escaped.chars().count();
    if n <= MAX_PIECE {
        return escaped;
    }
    let head: String = escaped.chars().take(MAX_PIECE - 60).collect();
    let tail: String = escaped.chars().skip(n - 50).collect();
    format!("{head} … {tail}")
}

/// `not valid JSON: …` for syntax errors, `field.path: …` (`(document)` at the top) for
/// JSON of the wrong shape.
fn json_message(e: &JsonError) -> String {
    match e.inner().classify() {
        Category::Data => {
            let path = e.path().to_string();
            let path = if path == "." { "(document)" } else { &path };
            format!("{}: {}", clean(path), clean(&e.inner().to_string()))
        }
        Category::Io | Category::Syntax | Category::Eof => {
            format!("not valid JSON: {}", clean(&e.inner().to_string()))
        }
    }
}

impl IoError {
    pub(crate) fn svg(element: impl Into<String>, message: impl Into<String>) -> Self {
        IoError::Svg {
            element: element.into(),
            message: message.into(),
        }
    }

    pub(crate) fn guides(element: impl Into<String>, message: impl Into<String>) -> Self {
        IoError::Guides {
            element: element.into(),
            message: message.into(),
        }
    }

    pub(crate) fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        IoError::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }

    /// Puts `path` in front of an error that does not name its file already.
    pub fn in_file(self, path: &std::path::Path) -> Self {
        match self {
            e @ (IoError::Io { .. } | IoError::File { .. }) => e,
            e => IoError::File {
                path: path.to_path_buf(),
                source: Box::new(e),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pieces_are_one_short_line() {
        assert_eq!(clean("meshes[0].pos"), "meshes[0].pos");
        assert_eq!(clean("a\nb\0c\u{7f}"), "a\\nb\\u{0}c\\u{7f}");
        let long = format!("start{}end", "x".repeat(10_000));
        let c = clean(&long);
        assert!(c.starts_with("startxx") && c.ends_with("xxend"), "{c}");
        assert!(c.contains(" … "));
        assert!(c.chars().count() <= MAX_PIECE + 3, "{}", c.chars().count());
    }
}
