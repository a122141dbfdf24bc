//! Wavefront OBJ through tobj, after a pass of our own over the lines: tobj reports no line
//! numbers, so that pass checks the two statements geometry needs, `v x y z` and
//! `f i j k ...` (each reference `v`, `v/vt`, `v//vn` or `v/vt/vn`, 1-based, negative ones
//! counting back from the last vertex), and names the line of a truncated vertex or face, a
//! coordinate that is not a finite number, a face index out of range or a face of more than
//! [`MAX_FACE_VERTICES`] vertices. tobj then reads the geometry, all objects and groups
//! merged; every other statement (`vt`, `vn`, `o`, `g`, `s`, `usemtl`, `mtllib`, ...) is
//! ignored and the `.mtl` is never opened (it is often missing).
//!
//! tobj is asked for the faces as they are (`triangulate: false`): its triangulation is a fan,
//! right only for convex faces. Faces of more than three vertices are triangulated here by ear
//! clipping in their plane ([`super::polygon`]); a face that is not planar or not simple is
//! refused, naming its line (the scan keeps the line of every face, in file order, which is
//! tobj's order too). The vertices are kept in order of their first use by a face (unused
//! ones are dropped).

use std::path::Path;

use glam::Vec3;

use super::format_error::format_error;
use super::{polygon, TriMesh};
use crate::limits::MAX_FACE_VERTICES;
use crate::Result;

/// Parses OBJ bytes into a raw mesh (not welded, not scaled): the line check, then tobj.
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
    let (vertices, face_lines) = check_lines(path, text)?;
    let options = tobj::LoadOptions {
        triangulate: false,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    // Materials are irrelevant to geometry: never open the `.mtl`.
    let (models, _materials) =
        tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &options, |_| {
            Err(tobj::LoadError::OpenFileFailed)
        })
        .map_err(|e| format_error(path, None, format!("OBJ parse error (tobj): {e}")))?;
    let mut positions: Vec<Vec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut corners: Vec<u32> = Vec::new();
    let mut faces = 0usize;
    for model in &models {
        let mesh = &model.mesh;
        let offset = positions.len() as u32;
        positions.extend(
            mesh.positions
                .chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2])),
        );
        // An empty arity list means every face is a triangle.
        let triangle_count = mesh.indices.len() / 3;
        let arities: Box<dyn Iterator<Item = usize>> = if mesh.face_arities.is_empty() {
            Box::new(std::iter::repeat_n(3, triangle_count))
        } else {
            Box::new(mesh.face_arities.iter().map(|&a| a as usize))
        };
        let mut next = 0usize;
        for arity in arities {
            let line = face_lines.get(faces).copied();
            faces += 1;
            let Some(indices) = mesh.indices.get(next..next + arity) else {
                return Err(format_error(path, line, "tobj returned a truncated face"));
            };
            next += arity;
            corners.clear();
            for &i in indices {
                if i as usize >= mesh.positions.len() / 3 {
                    return Err(format_error(
                        path,
                        line,
                        "tobj returned an index out of range",
                    ));
                }
                corners.push(i + offset);
            }
            add_face(&positions, &mut corners, &mut triangles)
                .map_err(|reason| format_error(path, line, reason))?;
        }
    }
    if faces != face_lines.len() {
        // Both read the same `f` lines; a difference means one of them misread the file.
        return Err(format_error(
            path,
            None,
            format!(
                "tobj read {faces} faces where the file has {} `f` lines",
                face_lines.len()
            ),
        ));
    }
    if triangles.is_empty() {
        return Err(format_error(
            path,
            None,
            format!("no triangles ({vertices} vertices, no faces)"),
        ));
    }
    Ok(compact(path, positions, triangles))
}

/// The line check: every `v` and `f` statement well formed, every face reference defined
/// above its line. Returns the number of vertices and the line number of every face, in file
/// order.
fn check_lines(path: &Path, text: &str) -> Result<(usize, Vec<usize>)> {
    let mut vertices = 0usize;
    let mut face_lines = Vec::new();
    for (index, raw_line) in text.lines().enumerate() {
        let line_number = index + 1;
        let err = |reason: String| format_error(path, Some(line_number), reason);
        let mut tokens = raw_line.split_whitespace();
        match tokens.next() {
            Some("v") => {
                for k in 0..3 {
                    let c = tokens
                        .next()
                        .ok_or_else(|| err(format!("truncated vertex: {k} of 3 coordinates")))?;
                    let value: f32 = c
                        .parse()
                        .map_err(|_| err(format!("vertex coordinate '{c}' is not a number")))?;
                    if !value.is_finite() {
                        return Err(err(format!("vertex coordinate '{c}' is not finite")));
                    }
                }
                if vertices >= u32::MAX as usize {
                    return Err(err("more vertices than u32 indices address".into()));
                }
                vertices += 1;
            }
            Some("f") => {
                let mut count = 0usize;
                for r in tokens {
                    if count == MAX_FACE_VERTICES {
                        return Err(err(format!(
                            "face with more than {MAX_FACE_VERTICES} vertices \
                             (inhand::limits::MAX_FACE_VERTICES)"
                        )));
                    }
                    resolve_reference(r, vertices).map_err(&err)?;
                    count += 1;
                }
                if count < 3 {
                    return Err(err(format!(
                        "truncated face: {count} vertex references, a face needs at least 3"
                    )));
                }
                face_lines.push(line_number);
            }
            _ => {}
        }
    }
    Ok((vertices, face_lines))
}

/// Appends the triangles of one face (`corners`, indices into `positions`): a triangle as it
/// is, a larger face by ear clipping.
fn add_face(
    positions: &[Vec3],
    corners: &mut Vec<u32>,
    triangles: &mut Vec<[u32; 3]>,
) -> std::result::Result<(), String> {
    if corners.len() == 3 {
        triangles.push([corners[0], corners[1], corners[2]]);
        return Ok(());
    }
    // A vertex repeated next to itself adds no edge.
    corners.dedup();
    if corners.len() > 1 && corners.first() == corners.last() {
        corners.pop();
    }
    if corners.len() < 3 {
        // No area at all: a zero-area triangle, which the checks tolerate.
        let (a, b) = (corners[0], *corners.last().unwrap_or(&corners[0]));
        triangles.push([a, b, b]);
        return Ok(());
    }
    polygon::triangulate(positions, corners, triangles)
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
