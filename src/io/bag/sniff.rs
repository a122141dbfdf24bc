//! Telling an input's format by its content, not its name: a renamed bag is still a bag, and
//! a file that is neither a bag nor JSON lines gets an error saying what it looks like
//! instead of a UTF-8 error from the JSON-lines reader.

use std::io::Read;
use std::path::Path;

use crate::{Error, Result};

/// MCAP's magic, the first 8 bytes of an MCAP file.
pub const MCAP_MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// The first 16 bytes of an SQLite 3 database (rosbag2's `.db3`).
pub const SQLITE_MAGIC: &[u8; 16] = b"SQLite format 3\0";
/// A zstd frame's magic number (little-endian 0xFD2FB528): rosbag2's file and message
/// compression.
pub const ZSTD_MAGIC: &[u8; 4] = b"\x28\xb5\x2f\xfd";
/// The key that opens a rosbag2 `metadata.yaml`.
pub const METADATA_KEY: &str = "rosbag2_bagfile_information";

/// A bag file's storage, told by its first bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Storage {
    /// MCAP (rosbag2's default since Iron).
    Mcap,
    /// SQLite 3 (rosbag2's `sqlite3` storage, Humble's default).
    Sqlite3,
}

impl Storage {
    /// The storage in words.
    pub fn name(self) -> &'static str {
        match self {
            Storage::Mcap => "MCAP",
            Storage::Sqlite3 => "SQLite 3 (rosbag2 sqlite3)",
        }
    }
}

/// What an input is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputFormat {
    /// One bag file: its storage, and whether the whole file is zstd-compressed (rosbag2's
    /// file compression, `.mcap.zstd` / `.db3.zstd`).
    BagFile {
        /// The storage inside.
        storage: Storage,
        /// Whole-file zstd compression.
        zstd: bool,
    },
    /// A rosbag2 directory (or its `metadata.yaml`).
    Rosbag2Dir,
    /// JSON lines (`-`, stdin, or a text file whose first non-blank character is `{`; an
    /// empty file too, which the JSON-lines reader reports).
    JsonLines,
}

impl InputFormat {
    /// Whether the input is a ROS 2 bag (any layout).
    pub fn is_bag(self) -> bool {
        !matches!(self, InputFormat::JsonLines)
    }
}

/// The storage whose magic `head` starts with.
pub fn storage_of(head: &[u8]) -> Option<Storage> {
    if head.starts_with(MCAP_MAGIC) {
        Some(Storage::Mcap)
    } else if head.starts_with(SQLITE_MAGIC) {
        Some(Storage::Sqlite3)
    } else {
        None
    }
}

/// Up to `n` first bytes of `reader` (fewer at its end).
fn head_of(reader: impl Read, n: usize) -> std::io::Result<Vec<u8>> {
    let mut head = Vec::with_capacity(n);
    reader.take(n as u64).read_to_end(&mut head)?;
    Ok(head)
}

/// The format of the input `path` names (`-`: stdin, JSON lines), by its content: a
/// directory is a rosbag2 directory, a file's first bytes tell MCAP, SQLite, zstd (and then
/// the decompressed first bytes tell what it holds), a rosbag2 `metadata.yaml` or JSON
/// lines. Anything else is an error naming what the file looks like.
pub fn input_format(path: &Path) -> Result<InputFormat> {
    if path.as_os_str() == "-" {
        return Ok(InputFormat::JsonLines);
    }
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Ok(InputFormat::Rosbag2Dir);
    }
    let open = || std::fs::File::open(path).map_err(|e| Error::io(path, e));
    let head = head_of(open()?, 512).map_err(|e| Error::io(path, e))?;
    classify(path, &head, || Ok(zstd_head(open()?)))
}

/// The format of a file held whole in `data`; `path` names it in errors.
pub fn format_of_bytes(path: &Path, data: &[u8]) -> Result<InputFormat> {
    classify(path, &data[..data.len().min(512)], || Ok(zstd_head(data)))
}

/// The first 16 decompressed bytes of a zstd stream (fewer, or none, where the frame is
/// corrupt or cut before them): enough to tell what it holds.
fn zstd_head(source: impl Read) -> std::result::Result<Vec<u8>, String> {
    let decoder = zstd::stream::read::Decoder::new(source).map_err(|e| e.to_string())?;
    head_of(decoder, 16).map_err(|e| e.to_string())
}

/// The format of a file whose first bytes are `head`; `inner` gives the decompressed first
/// bytes of a zstd file.
fn classify(
    path: &Path,
    head: &[u8],
    inner: impl FnOnce() -> Result<std::result::Result<Vec<u8>, String>>,
) -> Result<InputFormat> {
    if let Some(storage) = storage_of(head) {
        return Ok(InputFormat::BagFile {
            storage,
            zstd: false,
        });
    }
    if head.starts_with(ZSTD_MAGIC) {
        let inner = match inner()? {
            Ok(inner) => inner,
            Err(e) => {
                return Err(not_a_bag(
                    path,
                    &format!(
                        "zstd-compressed, but nothing of it decompresses (a file cut short \
                         before its first block ends, or a corrupt one: {e})"
                    ),
                ))
            }
        };
        return match storage_of(&inner) {
            Some(storage) => Ok(InputFormat::BagFile {
                storage,
                zstd: true,
            }),
            None => Err(not_a_bag(
                path,
                &format!(
                    "zstd-compressed, but what it holds starts with {} (neither MCAP nor SQLite)",
                    describe(&inner)
                ),
            )),
        };
    }
    let text = String::from_utf8_lossy(head);
    let trimmed = text.trim_start_matches('\u{feff}').trim_start();
    if trimmed.starts_with(METADATA_KEY) {
        return Ok(InputFormat::Rosbag2Dir);
    }
    if trimmed.is_empty() || trimmed.starts_with('{') {
        return Ok(InputFormat::JsonLines);
    }
    Err(not_a_bag(
        path,
        &format!("it starts with {}", describe(head)),
    ))
}

/// The error for a file that is no input `inhand track` reads.
fn not_a_bag(path: &Path, what: &str) -> Error {
    Error::invalid(
        path.display().to_string(),
        format!(
            "not a rosbag2 bag nor JSON lines: neither MCAP (magic 89 4D 43 41 50 30 0D 0A), \
             SQLite ('SQLite format 3'), zstd (28 B5 2F FD), a rosbag2 directory or \
             metadata.yaml, nor JSON lines (first character '{{'); {what}"
        ),
    )
}

/// The first bytes of a file in hex, and what they are when a common magic tells.
pub fn describe(head: &[u8]) -> String {
    let hex: Vec<String> = head.iter().take(8).map(|b| format!("{b:02X}")).collect();
    let hex = if hex.is_empty() {
        "nothing (empty)".to_owned()
    } else {
        hex.join(" ")
    };
    let known: &[(&[u8], &str)] = &[
        (
            b"#ROSBAG V2.0",
            "a ROS 1 bag: convert it to ROS 2 first (e.g. rosbags-convert)",
        ),
        (b"\x1f\x8b", "gzip: decompress it first"),
        (b"PK\x03\x04", "a zip archive: unpack it first"),
        (b"\xfd7zXZ\0", "xz: decompress it first"),
        (b"BZh", "bzip2: decompress it first"),
        (b"\x04\x22\x4d\x18", "an lz4 frame: decompress it first"),
        (b"\x89PNG", "a PNG image"),
        (b"ply", "a PLY mesh"),
        (b"solid", "an ASCII STL mesh"),
        (b"<?xml", "XML (a URDF?)"),
        (b"<robot", "a URDF"),
    ];
    match known.iter().find(|(magic, _)| head.starts_with(magic)) {
        Some((_, what)) => format!("{hex}: {what}"),
        None => hex,
    }
}
