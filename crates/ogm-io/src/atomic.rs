//! Writing a file all at once or not at all, and reading a text file within a size limit.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::IoError;

/// Temporary files being written by [`write_atomic_file`], for
/// [`remove_pending_temporaries`].
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes the temporary files of writes under way and returns how many there were: what
/// an interrupt handler calls before the process exits (a rename is atomic, so every
/// target is then the old file or the whole new one, and nothing else is left).
pub fn remove_pending_temporaries() -> usize {
    let pending = match PENDING.lock() {
        Ok(p) => p.clone(),
        Err(p) => p.into_inner().clone(),
    };
    for p in &pending {
        let _ = std::fs::remove_file(p);
    }
    pending.len()
}

/// Writes `path` through `fill`, which writes (and flushes) a handle of a temporary file
/// in the same directory; the file is then synced, given the permissions of the file it
/// replaces (or `rw-r--r--`) and renamed over `path`. On any error the target is untouched
/// and the temporary file is removed; while it exists it is listed for
/// [`remove_pending_temporaries`].
pub fn write_atomic_file<E: From<IoError>>(
    path: impl AsRef<Path>,
    fill: impl FnOnce(std::fs::File) -> Result<(), E>,
) -> Result<(), E> {
    let path = path.as_ref();
    let io = |source| IoError::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let tmp = tempfile::Builder::new()
        .prefix(".ogm-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(io)?;
    let tmp_path = tmp.path().to_path_buf();
    if let Ok(mut p) = PENDING.lock() {
        p.push(tmp_path.clone());
    }
    let result = (|| {
        fill(tmp.as_file().try_clone().map_err(io)?)?;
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
    })();
    if let Ok(mut p) = PENDING.lock() {
        p.retain(|q| q != &tmp_path);
    }
    result
}

/// Writes `path` through `fill` ([`write_atomic_file`], buffered): the bytes go to a
/// temporary file in the same directory, which is flushed and renamed over `path` only if
/// `fill` succeeds. On any error the target is untouched and the temporary file is
/// removed.
pub fn write_atomic(
    path: impl AsRef<Path>,
    fill: impl FnOnce(&mut dyn Write) -> Result<(), IoError>,
) -> Result<(), IoError> {
    let path = path.as_ref();
    write_atomic_file(path, |file| {
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        w.flush().map_err(|source| IoError::Io {
            path: path.to_path_buf(),
            source,
        })
    })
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
    let bytes = read_limited(path, max_bytes)?;
    String::from_utf8(bytes).map_err(|e| IoError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidData, e),
    })
}

/// Reads a whole file, refusing one larger than `max_bytes` (as [`read_text_limited`]).
pub(crate) fn read_limited(path: &Path, max_bytes: u64) -> Result<Vec<u8>, IoError> {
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
    std::fs::read(path).map_err(io)
}
