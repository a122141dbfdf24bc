//! Resolution of URDF `<mesh filename>` values to files.
//!
//! - `package://NAME/rest`: for each of `HandOptions::package_paths` `P`, try `P/NAME/rest`
//!   then `P/rest`; then every ancestor folder `A` of the URDF's folder whose name is `NAME`
//!   (`A/rest`), nearest first. No environment variable is read, so loading is reproducible.
//! - `file://path`: the path after the prefix, then as below.
//! - an absolute path as is; a relative path relative to the URDF's folder.
//!
//! A file that is not found is an [`Error::MissingFile`] listing every candidate tried.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The existing file a mesh `filename` names, or `MissingFile` naming `referenced_by` and
/// listing what was tried.
pub(crate) fn resolve_mesh(
    filename: &str,
    urdf_path: &Path,
    package_paths: &[PathBuf],
    referenced_by: &str,
) -> Result<PathBuf> {
    let urdf_dir = urdf_path.parent().unwrap_or(Path::new(""));
    let candidates = candidates(filename, urdf_dir, package_paths);
    if let Some(found) = candidates.iter().find(|c| c.is_file()) {
        return Ok(found.clone());
    }
    let tried: Vec<String> = candidates.iter().map(|c| c.display().to_string()).collect();
    let hint = if filename.starts_with("package://") {
        format!(
            " (mesh \"{filename}\"; tried: {}; add the folder that holds the package to \
             HandOptions::package_paths)",
            if tried.is_empty() {
                "nothing".to_owned()
            } else {
                tried.join(", ")
            }
        )
    } else {
        format!(" (mesh \"{filename}\", resolved relative to the URDF's folder)")
    };
    Err(Error::MissingFile {
        path: candidates
            .into_iter()
            .next()
            .unwrap_or_else(|| PathBuf::from(filename)),
        referenced_by: referenced_by.to_owned(),
        hint,
    })
}

/// Every path `filename` may name, in the order tried.
fn candidates(filename: &str, urdf_dir: &Path, package_paths: &[PathBuf]) -> Vec<PathBuf> {
    if let Some(rest) = filename.strip_prefix("package://") {
        let (package, inner) = rest.split_once('/').unwrap_or((rest, ""));
        let mut out = Vec::new();
        for p in package_paths {
            out.push(p.join(package).join(inner));
            out.push(p.join(inner));
        }
        // Ancestors of the URDF folder named like the package (a URDF inside its own ROS
        // package, e.g. NAME/urdf/hand.urdf). Canonicalise so "../x/hand.urdf" has names.
        let dir = urdf_dir
            .canonicalize()
            .unwrap_or_else(|_| urdf_dir.to_path_buf());
        for ancestor in dir.ancestors() {
            if ancestor.file_name().is_some_and(|n| n == package) {
                out.push(ancestor.join(inner));
            }
        }
        return out;
    }
    let plain = filename.strip_prefix("file://").unwrap_or(filename);
    let path = Path::new(plain);
    if path.is_absolute() {
        vec![path.to_path_buf()]
    } else {
        vec![urdf_dir.join(path)]
    }
}
