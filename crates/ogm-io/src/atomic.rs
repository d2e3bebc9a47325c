//! Writing a file all at once or not at all, and reading a text file within a size limit.

use std::io::Write;
use std::path::Path;

use crate::IoError;

/// Writes `path` through `fill`: the bytes go to a temporary file in the same directory,
/// which is flushed and renamed over `path` only if `fill` succeeds. On any error the target
/// is untouched and the temporary file is removed.
pub fn write_atomic(
    path: impl AsRef<Path>,
    fill: impl FnOnce(&mut dyn Write) -> Result<(), IoError>,
) -> Result<(), IoError> {
    let path = path.as_ref();
    let io = |source| IoError::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(".ogm-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(io)?;
    {
        let mut w = std::io::BufWriter::new(tmp.as_file_mut());
        fill(&mut w)?;
        w.flush().map_err(io)?;
    }
    tmp.as_file().sync_all().map_err(io)?;
    // Temporary files are created private (0600); give the result ordinary permissions:
    // those of the file it replaces, or rw-r--r--.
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
}

/// Writes `bytes` to `path` atomically.
pub(crate) fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    write_atomic(path, |w| {
        w.write_all(bytes).map_err(|source| IoError::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// Reads a whole text file, refusing one larger than `max_bytes` (a resource limit on
/// readers) with an error on the field `(file)`.
pub(crate) fn read_text_limited(path: &Path, max_bytes: u64) -> Result<String, IoError> {
    let io = |source| IoError::Io {
        path: path.to_path_buf(),
        source,
    };
    let len = std::fs::metadata(path).map_err(io)?.len();
    if len > max_bytes {
        return Err(IoError::invalid(
            "(file)",
            format!("{len} bytes is more than the {max_bytes} accepted"),
        ));
    }
    std::fs::read_to_string(path).map_err(io)
}
