//! File formats for gradient meshes: the native `*.ogm.json` format ([`read_json`],
//! [`write_json`]), PNG output ([`write_png`]) and atomic file writing ([`write_atomic`]).
//!
//! Every writer here writes to a temporary file beside the target and renames it into
//! place, so a failed write never leaves a half-written file.

mod atomic;
mod error;
mod json;
mod png;

pub use crate::atomic::write_atomic;
pub use crate::error::IoError;
pub use crate::json::{
    from_json_str, read_json, to_json_string, write_json, FORMAT_NAME, FORMAT_VERSION,
};
pub use crate::png::{encode_png, write_png};
