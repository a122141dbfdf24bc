//! STL, binary and ASCII, with our own parser.
//!
//! Binary: an 80-byte header, a little-endian u32 triangle count, then 50 bytes per triangle
//! (normal, three vertices, a 16-bit attribute). Some binary exporters start the header with
//! `solid`, so a file is taken as binary whenever its size matches its count exactly, and as
//! ASCII only when it starts with `solid` and is plain text.

use std::path::Path;

use glam::Vec3;

use super::format_error::format_error;
use super::TriMesh;
use crate::Result;

/// Bytes before the first triangle of a binary STL.
const BINARY_HEADER_BYTES: usize = 84;
/// Bytes per triangle of a binary STL.
const BINARY_TRIANGLE_BYTES: usize = 50;

/// Parses STL bytes, binary or ASCII. Every triangle gets its own three vertices (raw).
pub(super) fn parse_stl(path: &Path, bytes: &[u8]) -> Result<TriMesh> {
    let declared = binary_count(bytes);
    if let Some(count) = declared {
        if BINARY_HEADER_BYTES + BINARY_TRIANGLE_BYTES * count as usize == bytes.len() {
            return parse_binary(path, bytes, count as usize);
        }
    }
    let starts_solid = bytes.trim_ascii_start().starts_with(b"solid");
    let is_text = !bytes.contains(&0) && std::str::from_utf8(bytes).is_ok();
    if starts_solid && is_text {
        // Checked above: valid UTF-8.
        let text = std::str::from_utf8(bytes).unwrap_or_default();
        return parse_ascii(path, text);
    }
    match declared {
        Some(count) => Err(format_error(
            path,
            None,
            format!(
                "binary STL declares {count} triangles ({} bytes expected) but the file has {} \
                 bytes: truncated or corrupt",
                BINARY_HEADER_BYTES as u64 + BINARY_TRIANGLE_BYTES as u64 * count as u64,
                bytes.len()
            ),
        )),
        None => Err(format_error(
            path,
            None,
            format!(
                "truncated binary STL: {} bytes, a binary STL has at least {BINARY_HEADER_BYTES}",
                bytes.len()
            ),
        )),
    }
}

/// The triangle count of a binary STL header, if the file is long enough to have one.
fn binary_count(bytes: &[u8]) -> Option<u32> {
    let field = bytes.get(80..BINARY_HEADER_BYTES)?;
    Some(u32::from_le_bytes([field[0], field[1], field[2], field[3]]))
}

fn parse_binary(path: &Path, bytes: &[u8], count: usize) -> Result<TriMesh> {
    if count > (u32::MAX / 3) as usize {
        return Err(format_error(
            path,
            None,
            format!("binary STL with {count} triangles: more vertices than u32 indices address"),
        ));
    }
    // The count comes from the file (checked against its size): reserve fallibly.
    let mut mesh = TriMesh::default();
    let reserved = mesh
        .positions
        .try_reserve_exact(3 * count)
        .and_then(|()| mesh.triangles.try_reserve_exact(count));
    if reserved.is_err() {
        return Err(format_error(
            path,
            None,
            format!("cannot allocate memory for {count} triangles"),
        ));
    }
    let read_f32 =
        |at: usize| f32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    for triangle in 0..count {
        // Skip the stored normal (12 bytes): we derive normals from the winding.
        let start = BINARY_HEADER_BYTES + triangle * BINARY_TRIANGLE_BYTES + 12;
        for corner in 0..3 {
            let at = start + corner * 12;
            let p = Vec3::new(read_f32(at), read_f32(at + 4), read_f32(at + 8));
            if !p.is_finite() {
                return Err(format_error(
                    path,
                    None,
                    format!("triangle {triangle} vertex {corner} is not finite: {p}"),
                ));
            }
            mesh.positions.push(p);
        }
        let base = 3 * triangle as u32;
        mesh.triangles.push([base, base + 1, base + 2]);
    }
    Ok(mesh)
}

/// Where the ASCII parser is inside the `solid` / `facet` / `outer loop` nesting.
#[derive(PartialEq)]
enum AsciiState {
    /// Between solids (before the first `solid` or after an `endsolid`).
    Outside,
    /// Inside `solid`, between facets.
    InSolid,
    /// After `facet normal ...`, before `outer loop`.
    InFacet,
    /// Inside `outer loop`, collecting vertices.
    InLoop,
    /// After `endloop`, before `endfacet`.
    AfterLoop,
}

fn parse_ascii(path: &Path, text: &str) -> Result<TriMesh> {
    let mut mesh = TriMesh::default();
    let mut state = AsciiState::Outside;
    let mut facet_line = 0;
    let mut corners: Vec<Vec3> = Vec::with_capacity(3);
    for (index, line) in text.lines().enumerate() {
        let line_number = index + 1;
        let err = |reason: String| format_error(path, Some(line_number), reason);
        let mut tokens = line.split_whitespace();
        let Some(keyword) = tokens.next() else {
            continue;
        };
        let unexpected = || err(format!("unexpected '{keyword}' in ASCII STL"));
        match (keyword, &state) {
            ("solid", AsciiState::Outside) => state = AsciiState::InSolid,
            ("endsolid", AsciiState::InSolid) => state = AsciiState::Outside,
            ("facet", AsciiState::InSolid) => {
                state = AsciiState::InFacet;
                facet_line = line_number;
            }
            ("outer", AsciiState::InFacet) => {
                state = AsciiState::InLoop;
                corners.clear();
            }
            ("vertex", AsciiState::InLoop) => {
                let mut xyz = [0.0f32; 3];
                for value in &mut xyz {
                    let token = tokens
                        .next()
                        .ok_or_else(|| err("truncated vertex: fewer than 3 coordinates".into()))?;
                    *value = token
                        .parse()
                        .map_err(|_| err(format!("vertex coordinate '{token}' is not a number")))?;
                    if !value.is_finite() {
                        return Err(err(format!("vertex coordinate '{token}' is not finite")));
                    }
                }
                if corners.len() == 3 {
                    return Err(err("facet has more than 3 vertices".into()));
                }
                corners.push(Vec3::from_array(xyz));
            }
            ("endloop", AsciiState::InLoop) => {
                if corners.len() != 3 {
                    return Err(err(format!(
                        "facet has {} vertices, expected 3",
                        corners.len()
                    )));
                }
                let base = mesh.positions.len() as u32;
                mesh.positions.extend_from_slice(&corners);
                mesh.triangles.push([base, base + 1, base + 2]);
                state = AsciiState::AfterLoop;
            }
            ("endfacet", AsciiState::AfterLoop) => state = AsciiState::InSolid,
            _ => return Err(unexpected()),
        }
    }
    match state {
        AsciiState::Outside => Ok(mesh),
        AsciiState::InSolid => Err(format_error(
            path,
            Some(text.lines().count()),
            "truncated ASCII STL: the file ends without 'endsolid'",
        )),
        _ => Err(format_error(
            path,
            Some(text.lines().count()),
            format!("truncated ASCII STL: the file ends inside the facet of line {facet_line}"),
        )),
    }
}
