//! Output files, checked before the work that fills them: a path that cannot be written, or a
//! format that is not supported, is refused before a long run rather than after it.

use std::fs::{File, OpenOptions};
use std::path::{Path, PathBuf};

use crate::{Error, Result};

/// A file that will be written later (by a plot library that opens the path itself), made
/// sure of now: its extension is one that is written and it can be opened for writing. It is
/// not truncated until it is written; [`Reserved::discard`] removes it again when it did not
/// exist before, so a failed run leaves nothing behind.
#[derive(Debug)]
pub struct Reserved {
    path: PathBuf,
    created: bool,
}

impl Reserved {
    /// Checks `path` (named `flag` in errors) for one of `extensions` (lower case, no dot)
    /// and opens it for writing without truncating it.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] naming `flag` for another extension; [`Error::Write`] naming
    /// the file when it cannot be opened for writing (a missing folder, no permission, a
    /// directory).
    pub fn new(path: &Path, flag: &str, extensions: &[&str]) -> Result<Reserved> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if !extension
            .as_deref()
            .is_some_and(|e| extensions.contains(&e))
        {
            return Err(Error::invalid(
                flag,
                format!(
                    "{}: only {} files are written",
                    path.display(),
                    extensions
                        .iter()
                        .map(|e| format!(".{e}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        }
        let existed = path.exists();
        OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| Error::write(path, e))?;
        Ok(Reserved {
            path: path.to_path_buf(),
            created: !existed,
        })
    }

    /// The path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Gives the file up: removes it if [`Reserved::new`] created it (an existing file is left
    /// as it was).
    pub fn discard(self) {
        if self.created {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Creates (or truncates) an output file now.
///
/// # Errors
/// [`Error::Write`] naming the file.
pub fn create(path: &Path) -> Result<File> {
    File::create(path).map_err(|e| Error::write(path, e))
}
