//! Wavefront OBJ, with our own parser of the two statements geometry needs: `v x y z` and
//! `f i j k ...` (each reference `v`, `v/vt`, `v//vn` or `v/vt/vn`, 1-based, negative ones
//! counting back from the last vertex). Every other statement (`vt`, `vn`, `o`, `g`, `s`,
//! `usemtl`, `mtllib`, `l`, `p`, ...) is ignored, so a missing `.mtl` is fine, and every error
//! names its line.
//!
//! Faces of more than three vertices are triangulated by ear clipping in their plane
//! ([`super::polygon`]); a face that is not planar, not simple, or has more than
//! [`MAX_FACE_VERTICES`] vertices is refused. The vertices are kept in order of their first
//! use by a face (unused ones are dropped), all objects and groups merged.

use std::path::Path;

use glam::Vec3;

use super::load::format_error;
use super::{polygon, TriMesh};
use crate::limits::MAX_FACE_VERTICES;
use crate::Result;

/// Parses OBJ bytes into a raw mesh (not welded, not scaled).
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
    let mut positions: Vec<Vec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut face: Vec<u32> = Vec::new();
    for (index, raw_line) in text.lines().enumerate() {
        let line_number = index + 1;
        let err = |reason: String| format_error(path, Some(line_number), reason);
        let mut tokens = raw_line.split_whitespace();
        match tokens.next() {
            Some("v") => {
                let mut xyz = [0.0f32; 3];
                for (k, slot) in xyz.iter_mut().enumerate() {
                    let c = tokens
                        .next()
                        .ok_or_else(|| err(format!("truncated vertex: {k} of 3 coordinates")))?;
                    let value: f32 = c
                        .parse()
                        .map_err(|_| err(format!("vertex coordinate '{c}' is not a number")))?;
                    if !value.is_finite() {
                        return Err(err(format!("vertex coordinate '{c}' is not finite")));
                    }
                    *slot = value;
                }
                if positions.len() >= u32::MAX as usize {
                    return Err(err("more vertices than u32 indices address".into()));
                }
                positions.push(Vec3::from_array(xyz));
            }
            Some("f") => {
                face.clear();
                for r in tokens {
                    if face.len() == MAX_FACE_VERTICES {
                        return Err(err(format!(
                            "face with more than {MAX_FACE_VERTICES} vertices \
                             (inhand::limits::MAX_FACE_VERTICES)"
                        )));
                    }
                    face.push(resolve_reference(r, positions.len()).map_err(&err)?);
                }
                if face.len() < 3 {
                    return Err(err(format!(
                        "truncated face: {} vertex references, a face needs at least 3",
                        face.len()
                    )));
                }
                if face.len() == 3 {
                    triangles.push([face[0], face[1], face[2]]);
                    continue;
                }
                // A vertex repeated next to itself adds no edge.
                face.dedup();
                if face.len() > 1 && face.first() == face.last() {
                    face.pop();
                }
                if face.len() < 3 {
                    // No area at all: a zero-area triangle, which the checks tolerate.
                    let (a, b) = (face[0], *face.last().unwrap_or(&face[0]));
                    triangles.push([a, b, b]);
                    continue;
                }
                polygon::triangulate(&positions, &face, &mut triangles).map_err(err)?;
            }
            _ => {}
        }
    }
    if triangles.is_empty() {
        return Err(format_error(
            path,
            None,
            format!("no triangles ({} vertices, no faces)", positions.len()),
        ));
    }
    Ok(compact(path, positions, triangles))
}

/// The 0-based vertex index of one face reference, `vertices` being defined so far. The
/// texture and normal parts (`v/vt/vn`, `v//vn`) are not used, but must be indices too.
fn resolve_reference(reference: &str, vertices: usize) -> std::result::Result<u32, String> {
    let mut parts = reference.split('/');
    let first = parts.next().unwrap_or("");
    let others: Vec<&str> = parts.collect();
    if others.len() > 2
        || others
            .iter()
            .any(|p| !p.is_empty() && p.parse::<i64>().is_err())
    {
        return Err(format!(
            "face vertex reference '{reference}' is not of the form v, v/vt, v//vn or v/vt/vn"
        ));
    }
    let value: i64 = first
        .parse()
        .map_err(|_| format!("face vertex reference '{reference}' is not an index"))?;
    let defined = vertices as i64;
    // OBJ indices are 1-based; negative ones count back from the last vertex.
    let resolved = if value < 0 {
        defined + value + 1
    } else {
        value
    };
    if value == 0 || resolved < 1 || resolved > defined {
        return Err(format!(
            "face index {value} out of range: {vertices} vertices are defined above this line"
        ));
    }
    Ok((resolved - 1) as u32)
}

/// The mesh with only the vertices its triangles use, in order of first use.
fn compact(path: &Path, positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> TriMesh {
    let mut new_index = vec![u32::MAX; positions.len()];
    let mut kept = Vec::new();
    let triangles = triangles
        .into_iter()
        .map(|t| {
            t.map(|old| {
                let slot = &mut new_index[old as usize];
                if *slot == u32::MAX {
                    *slot = kept.len() as u32;
                    kept.push(positions[old as usize]);
                }
                *slot
            })
        })
        .collect();
    TriMesh {
        name: path.display().to_string(),
        positions: kept,
        triangles,
    }
}
