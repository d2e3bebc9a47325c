//! Output files: checked before any work (writable directory, not an input, no two
//! outputs the same file), written only once every byte is made, each through a
//! temporary file renamed into place; an interrupt (Ctrl-C, SIGTERM) removes the
//! temporary files of writes under way.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::{same_file, CliError};

/// Temporary files being written, removed by the interrupt handler.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Exit status after an interrupt (128 + SIGINT, the shell's convention).
pub(crate) const INTERRUPTED: i32 = 130;

/// Installs the handler of SIGINT and SIGTERM: it removes the temporary files of writes
/// under way, says so, and exits with [`INTERRUPTED`]. Targets are untouched (a rename is
/// atomic, so each output is either the old file or the whole new one).
pub(crate) fn handle_interrupts() {
    // If a handler cannot be installed (one already is), outputs are still atomic.
    let _ = ctrlc::set_handler(|| {
        let pending = match PENDING.lock() {
            Ok(p) => p.clone(),
            Err(p) => p.into_inner().clone(),
        };
        for p in &pending {
            let _ = std::fs::remove_file(p);
        }
        #[allow(clippy::print_stderr)]
        {
            eprintln!("error: interrupted; no output was written or changed");
        }
        std::process::exit(INTERRUPTED);
    });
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
/// beside it (registered for the interrupt handler); the file is then synced and renamed
/// over `path`. On any error the temporary file is removed and `path` is untouched.
pub(crate) fn write_with(
    path: &Path,
    fill: impl FnOnce(std::fs::File) -> Result<(), CliError>,
) -> Result<(), CliError> {
    let io = |e: std::io::Error| CliError(format!("{}: {e}", path.display()));
    let tmp = temp_in(dir_of(path)).map_err(io)?;
    let tmp_path = tmp.path().to_path_buf();
    if let Ok(mut p) = PENDING.lock() {
        p.push(tmp_path.clone());
    }
    let result = (|| {
        fill(tmp.as_file().try_clone().map_err(io)?)?;
        tmp.as_file().sync_all().map_err(io)?;
        // Temporary files are created private (0600): give the result the permissions of
        // the file it replaces, or rw-r--r--.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let perms = std::fs::metadata(path)
                .map(|m| m.permissions())
                .unwrap_or_else(|_| std::fs::Permissions::from_mode(0o644));
            tmp.as_file().set_permissions(perms).map_err(io)?;
        }
        tmp.persist(path).map_err(|e| io(e.error))?;
        Ok(())
    })();
    if let Ok(mut p) = PENDING.lock() {
        p.retain(|q| q != &tmp_path);
    }
    result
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
