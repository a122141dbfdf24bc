//! What the crate accepts from its input, in one place: file sizes, XML depth, the range of
//! coordinates, scales and angles, and the one way every input file is read.
//!
//! Every limit is far above what a real hand, object or configuration needs and far below
//! what would overflow an `f32`, exhaust memory or the stack. A value outside its range is
//! refused with an error naming the file (and line) or the field, never clamped.
//!
//! Files are read only when they are regular files (after following symbolic links): a
//! directory, a FIFO (which would block), a device such as `/dev/zero` (which never ends) or
//! a socket is refused before it is opened, and a file is read to at most its limit plus one
//! byte, so a file that grows while it is read cannot exhaust memory either.

use std::io::Read;
use std::path::Path;

use crate::{Error, Result};

/// Largest mesh file (OBJ, STL) read, bytes: 256 MiB, about 3 million triangles of OBJ text
/// (the 16,384-triangle YCB scans are 1.4 MB).
pub const MAX_MESH_FILE_BYTES: u64 = 256 << 20;

/// Largest URDF file read, bytes: 16 MiB (real hands: tens of kB).
pub const MAX_URDF_FILE_BYTES: u64 = 16 << 20;

/// Largest JSON file (tracker configuration) or other text setting read, bytes: 16 MiB.
pub const MAX_CONFIG_FILE_BYTES: u64 = 16 << 20;

/// Deepest element nesting of a URDF document accepted (a URDF is about 5 levels deep).
/// Checked before the XML is parsed, so a hostile document cannot exhaust the stack.
pub const MAX_XML_DEPTH: usize = 128;

/// Largest absolute coordinate, metres, of a mesh vertex (after its scale), of a URDF
/// `<origin xyz>` and of a primitive's size: 100 m. Beyond it `f32` resolves less than
/// 8 µm; a mesh in millimetres loaded without its 0.001 scale is caught here.
pub const MAX_COORDINATE_M: f32 = 100.0;

/// Largest absolute coordinate, metres, of a pose in the world (the palm pose of a
/// measurement, an initial guess): 1 km, where `f32` still resolves 61 µm.
pub const MAX_WORLD_COORDINATE_M: f32 = 1000.0;

/// Largest absolute angle, radians, of a URDF `rpy`, a joint limit or a mimic offset (about
/// 16 turns), and largest absolute prismatic limit, metres.
pub const MAX_JOINT_VALUE: f32 = 100.0;

/// Largest absolute mimic multiplier, composed along a chain of mimic joints.
pub const MAX_MIMIC_MULTIPLIER: f32 = 100.0;

/// Smallest and largest absolute component of a mesh scale (URDF `scale`, `TriMesh::load`).
pub const SCALE_RANGE: (f32, f32) = (1e-6, 1e6);

/// Most vertices of one OBJ face (polygon). Ear clipping is quadratic in the vertex count;
/// real exporters write faces of up to a few hundred vertices.
pub const MAX_FACE_VERTICES: usize = 1024;

/// Whether `v` is finite and its magnitude at most `max`.
pub fn within(v: f32, max: f32) -> bool {
    v.is_finite() && v.abs() <= max
}

/// Reads a whole regular file of at most `max_bytes` bytes; `what` names the file's role in
/// the error ("mesh", "URDF", "tracker configuration").
///
/// # Errors
/// [`Error::Io`] when the file does not exist or cannot be read; [`Error::InvalidInput`]
/// naming the file when it is not a regular file (a directory, FIFO, device or socket) or is
/// larger than `max_bytes`.
pub fn read_file(path: &Path, max_bytes: u64, what: &str) -> Result<Vec<u8>> {
    // Follows symbolic links: a link to /dev/zero is a character device here.
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    check_regular(path, &meta, what)?;
    check_size(path, meta.len(), max_bytes, what)?;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    // The file may have been replaced between the two calls: check what was opened.
    let opened = file.metadata().map_err(|e| Error::io(path, e))?;
    check_regular(path, &opened, what)?;
    let mut bytes = Vec::new();
    bytes
        .try_reserve_exact(opened.len().min(max_bytes) as usize)
        .map_err(|_| {
            Error::invalid(
                path.display().to_string(),
                format!("cannot allocate {} bytes to read this {what}", opened.len()),
            )
        })?;
    // One byte more than allowed tells a file that grew past the limit from one that did not.
    file.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    check_size(path, bytes.len() as u64, max_bytes, what)?;
    Ok(bytes)
}

/// [`read_file`] for UTF-8 text.
///
/// # Errors
/// Those of [`read_file`], and [`Error::InvalidInput`] naming the file and the line of the
/// first byte that is not UTF-8.
pub fn read_text(path: &Path, max_bytes: u64, what: &str) -> Result<String> {
    let bytes = read_file(path, max_bytes, what)?;
    String::from_utf8(bytes).map_err(|e| {
        let valid = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = valid.iter().filter(|&&b| b == b'\n').count() + 1;
        Error::invalid(
            format!("{}:{line}", path.display()),
            format!("not UTF-8 text: is this really a {what} file?"),
        )
    })
}

fn check_regular(path: &Path, meta: &std::fs::Metadata, what: &str) -> Result<()> {
    if meta.is_file() {
        return Ok(());
    }
    let kind = if meta.is_dir() {
        "a directory"
    } else if is_fifo(meta) {
        "a FIFO (named pipe)"
    } else {
        "not a regular file (a device or socket)"
    };
    Err(Error::invalid(
        path.display().to_string(),
        format!("is {kind}: expected a {what} file"),
    ))
}

#[cfg(unix)]
fn is_fifo(meta: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::FileTypeExt;
    meta.file_type().is_fifo()
}

#[cfg(not(unix))]
fn is_fifo(_meta: &std::fs::Metadata) -> bool {
    false
}

fn check_size(path: &Path, len: u64, max_bytes: u64, what: &str) -> Result<()> {
    if len <= max_bytes {
        return Ok(());
    }
    Err(Error::invalid(
        path.display().to_string(),
        format!(
            "{what} file of {len} bytes or more exceeds the limit of {max_bytes} bytes \
             (inhand::limits)"
        ),
    ))
}
