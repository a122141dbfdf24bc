//! `TriMesh::load`: pick the parser by file extension, then apply the checks every format
//! shares (at least one triangle, coordinates within [`MAX_COORDINATE_M`]) and the explicit
//! unit scale.

use std::path::Path;

use glam::Vec3;

use super::format_error::format_error;
use super::{load_obj, load_stl, TriMesh};
use crate::limits::{read_file, MAX_COORDINATE_M, MAX_MESH_FILE_BYTES, SCALE_RANGE};
use crate::{Error, Result};

impl TriMesh {
    /// Loads a mesh file, raw (vertices as stored, not welded), every position multiplied
    /// component-wise by `scale` (the explicit unit scale, e.g. `Vec3::splat(0.001)` for a file
    /// in millimetres).
    ///
    /// The format is chosen by extension, case-insensitively: `.obj` (read by tobj after our
    /// own check of its `v` and `f` lines, which names the line of an error; all objects
    /// merged, faces of more than three vertices triangulated by ear clipping in their plane,
    /// materials ignored so a missing `.mtl` is fine) or `.stl`
    /// (binary or ASCII). A scale with an odd number of negative components mirrors the mesh;
    /// the winding is then reversed so that outward stays outward. Only a regular file of at
    /// most [`MAX_MESH_FILE_BYTES`] is read ([`crate::limits`]).
    ///
    /// # Errors
    /// [`Error::Io`] if the file cannot be read; [`Error::InvalidInput`] naming the file if it
    /// is not a regular file or is too large; [`Error::MeshFormat`] naming the file (and the
    /// 1-based line for text formats) for an unknown extension, an empty or truncated file, a
    /// face index out of range, a face that is not planar or not simple, a NaN or infinite
    /// coordinate, a coordinate beyond [`MAX_COORDINATE_M`] after scaling, a binary STL whose
    /// triangle count disagrees with its size, or a file without triangles;
    /// [`Error::InvalidInput`] for a `scale` component outside [`SCALE_RANGE`] or non-finite.
    pub fn load(path: &Path, scale: Vec3) -> Result<TriMesh> {
        let parse = parser(path)?;
        check_scale(path, scale)?;
        let bytes = read_file(path, MAX_MESH_FILE_BYTES, "mesh")?;
        finish(path, parse_non_empty(parse, path, &bytes)?, scale)
    }

    /// Parses mesh bytes as [`TriMesh::load`] parses a file: `path` chooses the format by its
    /// extension and names the mesh in errors; nothing is read from disk. What the fuzz
    /// targets run.
    ///
    /// # Errors
    /// Those of [`TriMesh::load`] but the reading.
    pub fn from_bytes(path: &Path, bytes: &[u8], scale: Vec3) -> Result<TriMesh> {
        let parse = parser(path)?;
        check_scale(path, scale)?;
        if bytes.len() as u64 > MAX_MESH_FILE_BYTES {
            return Err(format_error(
                path,
                None,
                format!(
                    "{} bytes exceed the limit of {MAX_MESH_FILE_BYTES}",
                    bytes.len()
                ),
            ));
        }
        finish(path, parse_non_empty(parse, path, bytes)?, scale)
    }
}

/// A parser of the raw bytes of one mesh format.
type Parser = fn(&Path, &[u8]) -> Result<TriMesh>;

/// The parser for `path`'s extension.
fn parser(path: &Path) -> Result<Parser> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("obj") => Ok(load_obj::parse_obj),
        Some("stl") => Ok(load_stl::parse_stl),
        _ => Err(format_error(
            path,
            None,
            "unknown mesh format: expected a .obj or .stl file",
        )),
    }
}

/// `parse(path, bytes)`, after refusing a file of nothing but whitespace.
fn parse_non_empty(parse: Parser, path: &Path, bytes: &[u8]) -> Result<TriMesh> {
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(format_error(
            path,
            None,
            "empty file: no vertices, no triangles",
        ));
    }
    parse(path, bytes)
}

/// Refuses a scale component that is not finite or whose magnitude is outside [`SCALE_RANGE`].
fn check_scale(path: &Path, scale: Vec3) -> Result<()> {
    let (lo, hi) = SCALE_RANGE;
    let ok = scale
        .to_array()
        .iter()
        .all(|s| s.is_finite() && s.abs() >= lo && s.abs() <= hi);
    if ok {
        return Ok(());
    }
    Err(Error::invalid(
        format!("scale of mesh {}", path.display()),
        format!("{scale}: every component must be finite with magnitude in [{lo:e}, {hi:e}]"),
    ))
}

/// The checks every format shares, then the scale.
fn finish(path: &Path, mut mesh: TriMesh, scale: Vec3) -> Result<TriMesh> {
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
        if !p.abs().cmple(Vec3::splat(MAX_COORDINATE_M)).all() {
            // The parsers reject non-finite input: this is a large coordinate or scale.
            return Err(format_error(
                path,
                None,
                format!(
                    "vertex {index} is at {p} m after scaling by {scale}: beyond the \
                     {MAX_COORDINATE_M} m a mesh's own frame may span (inhand::limits; is the \
                     file in millimetres? give it a 0.001 scale)"
                ),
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
