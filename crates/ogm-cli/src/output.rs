//! Output files: checked before any work (writable directory, not an input, no two
//! outputs the same file), written only once every byte of every output is made.

use std::path::{Path, PathBuf};

use crate::{same_file, CliError};

/// The directory a file is written in (`.` for a bare file name).
fn dir_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Checks every output before the run starts: it is not one of the `inputs`, no two
/// outputs are the same file, it is not a directory, and its directory exists and takes
/// a new file (a temporary file is made there and removed at once).
pub(crate) fn check(inputs: &[&PathBuf], outputs: &[&PathBuf]) -> Result<(), CliError> {
    for (k, out) in outputs.iter().enumerate() {
        if let Some(input) = inputs.iter().find(|i| same_file(i, out)) {
            return Err(CliError(format!(
                "refusing to overwrite the input {}",
                input.display()
            )));
        }
        if let Some(other) = outputs[..k].iter().find(|o| same_file(o, out)) {
            return Err(CliError(format!(
                "two outputs would be the same file {}",
                other.display()
            )));
        }
        if out.is_dir() {
            return Err(CliError(format!("{}: is a directory", out.display())));
        }
        let dir = dir_of(out);
        if !dir.is_dir() {
            return Err(CliError(format!(
                "{}: the directory {} does not exist",
                out.display(),
                dir.display()
            )));
        }
        tempfile::Builder::new()
            .prefix(".ogm-")
            .suffix(".tmp")
            .tempfile_in(dir)
            .map_err(|e| {
                CliError(format!(
                    "{}: cannot write in {}: {e}",
                    out.display(),
                    dir.display()
                ))
            })?;
    }
    Ok(())
}

/// Writes every file, each atomically ([`ogm_io::write_atomic`]): a failed write leaves
/// its target as it was.
pub(crate) fn write_all(files: &[(PathBuf, Vec<u8>)]) -> Result<(), CliError> {
    for (path, bytes) in files {
        ogm_io::write_atomic(path, |w| {
            w.write_all(bytes).map_err(|source| ogm_io::IoError::Io {
                path: path.clone(),
                source,
            })
        })?;
    }
    Ok(())
}
