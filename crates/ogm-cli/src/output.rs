//! Output files: checked before any work (writable directory, not an input, no two
//! outputs the same file), written only once every byte is made, each through a
//! temporary file renamed into place; an interrupt (Ctrl-C, SIGTERM) removes the
//! temporary files of writes under way.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::{same_file, CliError};

/// Exit status after an interrupt (128 + SIGINT, the shell's convention).
pub(crate) const INTERRUPTED: i32 = 130;

/// Installs the handler of SIGINT and SIGTERM: it removes the temporary files of writes
/// under way, says so, and exits with [`INTERRUPTED`]. Targets are untouched (a rename is
/// atomic, so each output is either the old file or the whole new one).
pub(crate) fn handle_interrupts() {
    // If a handler cannot be installed (one already is), outputs are still atomic.
    let _ = ctrlc::set_handler(|| {
        ogm_io::remove_pending_temporaries();
        #[allow(clippy::print_stderr)]
        {
            eprintln!("error: interrupted; no output was written or changed");
        }
        std::process::exit(INTERRUPTED);
    });
}

/// Checks that `path`, which `what` writes in the format `format`, is named with one of
/// its `extensions` (lower case, without the dot; compared case-insensitively): a render
/// asked for as `poster.jpg` would otherwise be a PNG under a JPEG's name.
pub(crate) fn check_extension(
    path: &Path,
    what: &str,
    format: &str,
    extensions: &[&str],
) -> Result<(), CliError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if ext.as_deref().is_some_and(|e| extensions.contains(&e)) {
        return Ok(());
    }
    Err(CliError(format!(
        "{}: {what} writes {format}; name the file .{}",
        path.display(),
        extensions[0]
    )))
}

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
        temp_in(dir).map_err(|e| {
            CliError(format!(
                "{}: cannot write in {}: {e}",
                out.display(),
                dir.display()
            ))
        })?;
    }
    Ok(())
}

fn temp_in(dir: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    tempfile::Builder::new()
        .prefix(".ogm-")
        .suffix(".tmp")
        .tempfile_in(dir)
}

/// Writes `path` through `fill`, which writes (and flushes) a handle of a temporary file
/// beside it ([`ogm_io::write_atomic_file`]: synced and renamed over `path`, removed on
/// error or interrupt). Every failure here is one during the work (exit status 1): the
/// output was checked before ([`check`]).
pub(crate) fn write_with(
    path: &Path,
    fill: impl FnOnce(std::fs::File) -> Result<(), CliError>,
) -> Result<(), CliError> {
    ogm_io::write_atomic_file(path, fill).map_err(CliError::into_work)
}

/// Writes every file (each with [`write_with`]).
pub(crate) fn write_all(files: &[(PathBuf, Vec<u8>)]) -> Result<(), CliError> {
    for (path, bytes) in files {
        write_with(path, |file| {
            let mut w = std::io::BufWriter::new(file);
            w.write_all(bytes)
                .and_then(|()| w.flush())
                .map_err(|e| CliError(format!("{}: {e}", path.display())))
        })?;
    }
    Ok(())
}
