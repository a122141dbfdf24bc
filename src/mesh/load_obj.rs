//! Wavefront OBJ through tobj, after a light pass of our own over the `v` and `f` lines: tobj
//! reports no line numbers, so that pass finds the offending line of a truncated vertex or
//! face, a coordinate that is not a finite number, or a face index out of range.

use std::path::Path;

use glam::Vec3;

use super::load::format_error;
use super::TriMesh;
use crate::Result;

/// Parses OBJ bytes: validation pass, then tobj (triangulated, positions only, every model).
pub(super) fn parse_obj(path: &Path, bytes: &[u8]) -> Result<TriMesh> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1;
        format_error(
            path,
            Some(line),
            "not UTF-8 text: is this really an OBJ file?",
        )
    })?;
    let vertex_count = check_obj_text(path, text)?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    // Materials are irrelevant to geometry: never open the `.mtl` (it is often missing).
    let (models, _materials) =
        tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &options, |_| {
            Err(tobj::LoadError::OpenFileFailed)
        })
        .map_err(|e| format_error(path, None, format!("OBJ parse error (tobj): {e}")))?;
    let mut mesh = TriMesh::default();
    for model in &models {
        let offset = mesh.positions.len() as u32;
        let positions = &model.mesh.positions;
        mesh.positions.extend(
            positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        let count = (positions.len() / 3) as u32;
        for tri in model.mesh.indices.chunks_exact(3) {
            if tri.iter().any(|&i| i >= count) {
                return Err(format_error(
                    path,
                    None,
                    format!("model '{}': face index out of range", model.name),
                ));
            }
            mesh.triangles
                .push([tri[0] + offset, tri[1] + offset, tri[2] + offset]);
        }
    }
    if mesh.triangles.is_empty() {
        // tobj drops the vertices of a file without faces: report what the file holds.
        return Err(format_error(
            path,
            None,
            format!("no triangles ({vertex_count} vertices, no faces)"),
        ));
    }
    Ok(mesh)
}

/// Our own pass over the text: every `v` line has three finite coordinates, every `f` line
/// at least three vertex references, each naming a vertex defined above it. Returns the
/// vertex count.
fn check_obj_text(path: &Path, text: &str) -> Result<i64> {
    let mut vertices_so_far: i64 = 0;
    for (index, raw_line) in text.lines().enumerate() {
        let line_number = index + 1;
        let err = |reason: String| format_error(path, Some(line_number), reason);
        let mut tokens = raw_line.split_whitespace();
        match tokens.next() {
            Some("v") => {
                let coordinates: Vec<&str> = tokens.take(3).collect();
                if coordinates.len() < 3 {
                    return Err(err(format!(
                        "truncated vertex: {} of 3 coordinates",
                        coordinates.len()
                    )));
                }
                for c in coordinates {
                    let value: f32 = c
                        .parse()
                        .map_err(|_| err(format!("vertex coordinate '{c}' is not a number")))?;
                    if !value.is_finite() {
                        return Err(err(format!("vertex coordinate '{c}' is not finite")));
                    }
                }
                vertices_so_far += 1;
            }
            Some("f") => {
                let references: Vec<&str> = tokens.collect();
                if references.len() < 3 {
                    return Err(err(format!(
                        "truncated face: {} vertex references, a face needs at least 3",
                        references.len()
                    )));
                }
                for r in references {
                    let first = r.split('/').next().unwrap_or("");
                    let value: i64 = first
                        .parse()
                        .map_err(|_| err(format!("face vertex reference '{r}' is not an index")))?;
                    // OBJ indices are 1-based; negative ones count back from the last vertex.
                    let resolved = if value < 0 {
                        vertices_so_far + value + 1
                    } else {
                        value
                    };
                    if value == 0 || resolved < 1 || resolved > vertices_so_far {
                        return Err(err(format!(
                            "face index {value} out of range: {vertices_so_far} vertices are \
                             defined above this line"
                        )));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(vertices_so_far)
}
