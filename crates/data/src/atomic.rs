//! Atomic file writing: a temporary file in the destination's directory, then a rename.

use std::io::Write;
use std::path::Path;

use crate::error::DataError;

/// Checks that `path` may be replaced by a written file: it does not exist, or it is a regular
/// file (not a symbolic link, directory or device, which a rename would replace or could not
/// hold a table) that is not read-only. The error names `path` and says what it is.
pub fn check_output_path(path: &Path) -> Result<(), DataError> {
    let refuse = |what: &str| DataError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("refusing to write the output here: {what}"),
        ),
    };
    match std::fs::symlink_metadata(path) {
        Err(_) => Ok(()),
        Ok(m) if m.file_type().is_symlink() => Err(refuse(
            "it is a symbolic link (give the path of the file it points to)",
        )),
        Ok(m) if m.is_dir() => Err(refuse("it is a directory")),
        Ok(m) if !m.is_file() => Err(refuse(
            "it is not a regular file (a device, pipe or socket)",
        )),
        Ok(m) if m.permissions().readonly() => Err(refuse("the existing file is read-only")),
        Ok(_) => Ok(()),
    }
}

/// Writes `path` atomically: `fill` writes into a temporary file created in the same directory
/// (so the rename cannot cross file systems), which is flushed, synced and renamed over `path`.
/// On any error the temporary file is removed and `path` is left as it was. The file gets the
/// permissions of a newly created file (`0666` less the umask on Unix), and `path` must pass
/// [`check_output_path`].
///
/// # Errors
/// [`DataError::Io`] naming `path` (never the temporary file).
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), DataError> {
    check_output_path(path)?;
    let io = |source| DataError::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir).map_err(io)?;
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
