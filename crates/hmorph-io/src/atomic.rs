//! Atomic file output: every writer writes into a temporary file in the destination's directory
//! and renames it into place only once everything was written and flushed. On any error the
//! temporary file is removed (by `tempfile` on drop) and the destination is left as it was: either
//! absent or holding its previous content, never a partial file.

use crate::error::{ErrorKind, IoError};
use std::io::{BufWriter, Write};
use std::path::Path;

/// Runs `body` on a buffered writer to a temporary file next to `path`, then flushes, syncs and
/// renames it to `path`.
pub fn write_atomic<F>(path: &Path, body: F) -> Result<(), IoError>
where
    F: FnOnce(&mut dyn Write) -> Result<(), ErrorKind>,
{
    let err = |k: ErrorKind| IoError::new(path, k);
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".hmorph-").suffix(".tmp");
    #[cfg(unix)]
    {
        // tempfile's default 0600 would leak into the final file; use the usual 0644 (less umask).
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let mut tmp = builder.tempfile_in(dir).map_err(|e| err(ErrorKind::write(&e)))?;
    {
        let mut w = BufWriter::new(tmp.as_file_mut());
        body(&mut w).map_err(err)?;
        w.flush().map_err(|e| err(ErrorKind::write(&e)))?;
    }
    tmp.as_file().sync_all().map_err(|e| err(ErrorKind::write(&e)))?;
    tmp.persist(path).map_err(|e| err(ErrorKind::write(&e.error)))?;
    Ok(())
}
