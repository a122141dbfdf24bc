//! The error every mesh parser reports. It lives below both the dispatcher (`load`) and the
//! parsers (`load_obj`, `load_stl`), so the parsers depend on neither `load` nor each other.

use std::path::Path;

use crate::Error;

/// Builds the [`Error::MeshFormat`] every parser reports.
pub(super) fn format_error(path: &Path, line: Option<usize>, reason: impl Into<String>) -> Error {
    Error::MeshFormat {
        path: path.to_path_buf(),
        line,
        reason: reason.into(),
    }
}
