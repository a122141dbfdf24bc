//! A rosbag2 directory as `ros2 bag record` leaves it: `metadata.yaml` (versions 5, Humble,
//! to 9, Jazzy; the fields read have not changed between them) and the bag files it lists in
//! `relative_file_paths`, split files `<name>_0.mcap`, `<name>_1.mcap`, ... read in that
//! order, each MCAP or db3, plain or zstd-compressed whole (`compression_mode: FILE`, the
//! listed name ending `.zstd`). Messages compressed one by one (`compression_mode:
//! MESSAGE`) are decompressed by the decoder, which tells a zstd frame from CDR by its
//! first bytes.
//!
//! A directory without `metadata.yaml` (a recorder that crashed before writing it) is read
//! from the bag files in it, in split-number order. A listed file that is missing is looked
//! for with and without `.zstd` (rosbag2 compresses each split when the next one starts).

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::container::read_file;
use super::message::{Cut, Visit};
use super::sniff::{input_format, InputFormat};
use crate::{Error, Result};

/// The metadata file's name in a rosbag2 directory.
pub const METADATA_FILE: &str = "metadata.yaml";

/// The part of `metadata.yaml` the reader needs.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(default)]
pub struct Metadata {
    /// Format version (5 Humble, 8 Iron, 9 Jazzy).
    pub version: u32,
    /// `sqlite3` or `mcap`.
    pub storage_identifier: String,
    /// The bag files, relative to the directory, in split order.
    pub relative_file_paths: Vec<String>,
    /// `zstd` or empty.
    pub compression_format: String,
    /// `FILE`, `MESSAGE`, or empty (none).
    pub compression_mode: String,
    /// Messages in the bag.
    pub message_count: u64,
}

#[derive(Deserialize)]
struct MetadataDocument {
    rosbag2_bagfile_information: Metadata,
}

/// Parses `metadata.yaml` text; `path` names it in errors.
pub fn parse_metadata(path: &Path, text: &str) -> Result<Metadata> {
    let fail = |reason: String| Error::invalid(path.display().to_string(), reason);
    let document: MetadataDocument = serde_yaml::from_str(text)
        .map_err(|e| fail(format!("not a rosbag2 metadata.yaml: {e}")))?;
    let metadata = document.rosbag2_bagfile_information;
    if metadata.relative_file_paths.is_empty() {
        return Err(fail(
            "lists no bag files (relative_file_paths is empty)".into(),
        ));
    }
    for file in &metadata.relative_file_paths {
        let p = Path::new(file);
        if p.is_absolute() || p.components().any(|c| c == std::path::Component::ParentDir) {
            return Err(fail(format!(
                "relative_file_paths: '{file}' is not a path inside the bag directory"
            )));
        }
    }
    let compressed = !metadata.compression_mode.is_empty()
        && !metadata.compression_mode.eq_ignore_ascii_case("none");
    if compressed && !metadata.compression_format.eq_ignore_ascii_case("zstd") {
        return Err(fail(format!(
            "compression format '{}' is not one rosbag2 writes (zstd)",
            metadata.compression_format
        )));
    }
    Ok(metadata)
}

/// The split number of a bag file name: `run_12.mcap.zstd` -> 12.
fn split_number(name: &str) -> Option<u64> {
    let stem = name.split('.').next()?;
    stem.rsplit('_').next()?.parse().ok()
}

/// The bag files of `dir`: those `metadata.yaml` lists, or, without it, every bag file in the
/// directory by split number.
pub fn bag_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let metadata_path = dir.join(METADATA_FILE);
    if metadata_path.is_file() {
        let text =
            std::fs::read_to_string(&metadata_path).map_err(|e| Error::io(&metadata_path, e))?;
        let metadata = parse_metadata(&metadata_path, &text)?;
        return metadata
            .relative_file_paths
            .iter()
            .map(|f| locate(dir, f))
            .collect();
    }
    let mut files: Vec<(Option<u64>, String, PathBuf)> = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        let path = entry.map_err(|e| Error::io(dir, e))?.path();
        if path.is_file() && matches!(input_format(&path), Ok(InputFormat::BagFile { .. })) {
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            files.push((split_number(&name), name, path));
        }
    }
    if files.is_empty() {
        return Err(Error::invalid(
            dir.display().to_string(),
            format!("is a directory without {METADATA_FILE} and without bag files (MCAP, db3)"),
        ));
    }
    files.sort();
    Ok(files.into_iter().map(|(_, _, p)| p).collect())
}

/// The file `relative` of `dir`, or its twin with or without `.zstd`.
fn locate(dir: &Path, relative: &str) -> Result<PathBuf> {
    let listed = dir.join(relative);
    let twin = match relative.strip_suffix(".zstd") {
        Some(plain) => dir.join(plain),
        None => dir.join(format!("{relative}.zstd")),
    };
    [listed.clone(), twin]
        .into_iter()
        .find(|p| p.is_file())
        .ok_or_else(|| {
            let present: Vec<String> = std::fs::read_dir(dir)
                .map(|entries| {
                    entries
                        .filter_map(|e| e.ok())
                        .map(|e| e.file_name().to_string_lossy().into_owned())
                        .collect()
                })
                .unwrap_or_default();
            Error::invalid(
                format!("{}", dir.join(METADATA_FILE).display()),
                format!(
                    "lists '{relative}', which is not there (the directory holds: {})",
                    present.join(", ")
                ),
            )
        })
}

/// Reads the rosbag2 directory `path` (or the directory of the `metadata.yaml` it names):
/// every bag file in split order, up to the first that was cut.
pub fn read_dir(path: &Path, visit: &mut Visit<'_>) -> Result<Option<Cut>> {
    let dir = if path.is_dir() {
        path
    } else {
        path.parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."))
    };
    for file in bag_files(dir)? {
        if let Some(cut) = read_file(&file, visit)? {
            return Ok(Some(cut));
        }
    }
    Ok(None)
}
