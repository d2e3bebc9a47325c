//! The error type of ogm-io.

use std::path::PathBuf;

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
    /// The bytes are not valid JSON.
    #[error("not valid JSON: {0}")]
    Json(String),
    /// The JSON is valid but is not a valid ogm document; names the offending field.
    #[error("{field}: {message}")]
    Invalid {
        /// Where, as a path such as `meshes[0].points[3].m_u`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// An image could not be encoded.
    #[error("cannot encode image: {0}")]
    Encode(String),
    /// The bytes are not well-formed XML.
    #[error("not well-formed XML: {0}")]
    Xml(String),
    /// The XML is well-formed but its mesh gradients cannot be read; names the element.
    #[error("{element}: {message}")]
    Svg {
        /// Where, such as `meshgradient#m0 meshrow[1] meshpatch[0] stop[2]`.
        element: String,
        /// What is wrong.
        message: String,
    },
}

impl IoError {
    pub(crate) fn svg(element: impl Into<String>, message: impl Into<String>) -> Self {
        IoError::Svg {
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
}
