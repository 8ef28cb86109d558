//! Atomic file writing: a temporary file in the destination's directory, then a rename.

use std::io::Write;
use std::path::Path;

use crate::error::DataError;

/// Writes `path` atomically: `fill` writes into a temporary file created in the same directory
/// (so the rename cannot cross file systems), which is flushed, synced and renamed over `path`.
/// On any error the temporary file is removed and `path` is left as it was.
pub(crate) fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), DataError> {
    let io = |source| DataError::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(io)?;
    {
        let mut buf = std::io::BufWriter::new(tmp.as_file_mut());
        fill(&mut buf).map_err(io)?;
        buf.flush().map_err(io)?;
    }
    tmp.as_file().sync_all().map_err(io)?;
    tmp.persist(path).map_err(|e| io(e.error))?;
    Ok(())
}

/// Writes `text` to `path` atomically (a temporary file in the same directory, flushed, synced
/// and renamed over `path`): a reader never sees a half-written file, and on any error `path`
/// is left as it was.
///
/// # Errors
/// [`DataError::Io`] naming `path` when the directory is not writable or the rename fails.
pub fn write_text_atomic(path: impl AsRef<Path>, text: &str) -> Result<(), DataError> {
    write_atomic(path.as_ref(), |w| w.write_all(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_written_whole_and_replaces_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.csv");
        write_text_atomic(&path, "old\n").unwrap();
        write_text_atomic(&path, "x,y\n1,2\n").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "x,y\n1,2\n");
        // Only the file itself is left in the directory (no temporary file).
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        // A missing directory is an I/O error naming the path.
        let bad = dir.path().join("missing").join("b.csv");
        let e = write_text_atomic(&bad, "x").unwrap_err();
        assert!(e.to_string().contains("missing"), "{e}");
    }
}
