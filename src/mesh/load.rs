//! `TriMesh::load`: pick the parser by file extension, then apply the checks every format
//! shares (at least one triangle, finite coordinates) and the explicit unit scale.

use std::path::Path;

use glam::Vec3;

use super::{load_obj, load_stl, TriMesh};
use crate::{Error, Result};

/// Builds the [`Error::MeshFormat`] every parser reports.
pub(super) fn format_error(path: &Path, line: Option<usize>, reason: impl Into<String>) -> Error {
    Error::MeshFormat {
        path: path.to_path_buf(),
        line,
        reason: reason.into(),
    }
}

impl TriMesh {
    /// Loads a mesh file, raw (vertices as stored, not welded), every position multiplied
    /// component-wise by `scale` (the explicit unit scale, e.g. `Vec3::splat(0.001)` for a file
    /// in millimetres).
    ///
    /// The format is chosen by extension, case-insensitively: `.obj` (parsed by tobj, all
    /// models merged, faces triangulated as fans, materials ignored so a missing `.mtl` is
    /// fine) or `.stl` (binary or ASCII). A scale with an odd number of negative components
    /// mirrors the mesh; the winding is then reversed so that outward stays outward.
    ///
    /// # Errors
    /// [`Error::Io`] if the file cannot be read; [`Error::MeshFormat`] naming the file (and
    /// the 1-based line for text formats) for an unknown extension, an empty or truncated
    /// file, a face index out of range, a NaN or infinite coordinate, a binary STL whose
    /// triangle count disagrees with its size, or a file without triangles;
    /// [`Error::InvalidInput`] for a zero or non-finite `scale`.
    pub fn load(path: &Path, scale: Vec3) -> Result<TriMesh> {
        if !scale.is_finite() || scale.x == 0.0 || scale.y == 0.0 || scale.z == 0.0 {
            return Err(Error::invalid(
                format!("scale of mesh {}", path.display()),
                format!("{scale} must be finite and non-zero in every component"),
            ));
        }
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let parse: fn(&Path, &[u8]) -> Result<TriMesh> = match extension.as_deref() {
            Some("obj") => load_obj::parse_obj,
            Some("stl") => load_stl::parse_stl,
            _ => {
                return Err(format_error(
                    path,
                    None,
                    "unknown mesh format: expected a .obj or .stl file",
                ))
            }
        };
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        if bytes.iter().all(|b| b.is_ascii_whitespace()) {
            return Err(format_error(
                path,
                None,
                "empty file: no vertices, no triangles",
            ));
        }
        let mut mesh = parse(path, &bytes)?;
        if mesh.triangles.is_empty() {
            return Err(format_error(
                path,
                None,
                format!("no triangles ({} vertices)", mesh.positions.len()),
            ));
        }
        mesh.name = path.display().to_string();
        let mirrored = scale.x * scale.y * scale.z < 0.0;
        for (index, p) in mesh.positions.iter_mut().enumerate() {
            *p *= scale;
            if !p.is_finite() {
                // The parsers reject non-finite input, so this is an overflow from `scale`.
                return Err(format_error(
                    path,
                    None,
                    format!("vertex {index} is not finite after scaling by {scale}"),
                ));
            }
        }
        if mirrored {
            for t in &mut mesh.triangles {
                t.swap(1, 2);
            }
        }
        Ok(mesh)
    }
}
