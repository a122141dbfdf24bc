//! The files a ROS 2 bag comes in, read into one stream of messages: an MCAP file, an SQLite
//! 3 `.db3` ([`super::sqlite3`]), either one zstd-compressed whole (rosbag2's file
//! compression, `.mcap.zstd` / `.db3.zstd`). The format is told by content
//! ([`super::sniff`]), not by name; [`super::open`] adds rosbag2 directories.
//!
//! A file that ends early (a recorder that crashed, a copy cut short) is read up to the
//! cut: the messages before it are delivered, and [`Cut`] says where the file ended; any
//! other damage is an error.

use std::io::Read;
use std::path::Path;

pub use super::message::{Cut, RawMessage, Visit};
use super::sniff::{format_of_bytes, InputFormat, Storage};
use crate::{Error, Result};

/// The largest MCAP record (or compressed chunk) read, bytes: a corrupt length field must
/// not make the reader allocate without bound; a bag's chunks are about 1 MB.
pub const MAX_RECORD_BYTES: usize = 256 << 20;

/// Reads one bag file (MCAP or db3, plain or zstd), its format told by content.
pub fn read_file(path: &Path, visit: &mut Visit<'_>) -> Result<Option<Cut>> {
    let len = std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .len();
    match super::sniff::input_format(path)? {
        InputFormat::BagFile {
            storage: Storage::Mcap,
            zstd: false,
        } => {
            let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
            read_mcap(path, std::io::BufReader::new(file), len, visit)
        }
        InputFormat::BagFile {
            storage: Storage::Mcap,
            zstd: true,
        } => {
            let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
            let decoder = zstd::stream::read::Decoder::new(file).map_err(|e| Error::io(path, e))?;
            read_mcap(path, decoder, len, visit)
        }
        InputFormat::BagFile {
            storage: Storage::Sqlite3,
            zstd: false,
        } => super::sqlite3::read_db3_file(path, len, visit),
        InputFormat::BagFile {
            storage: Storage::Sqlite3,
            zstd: true,
        } => {
            let data = std::fs::read(path).map_err(|e| Error::io(path, e))?;
            read_bytes(path, &data, visit)
        }
        InputFormat::Rosbag2Dir | InputFormat::JsonLines => Err(Error::invalid(
            path.display().to_string(),
            "a rosbag2 directory lists it, but it is not a bag file (MCAP or db3)",
        )),
    }
}

/// Reads a bag file held in memory (MCAP or db3, plain or zstd); `path` names it in errors.
/// The fuzz targets' entry, and the way a `.db3.zstd` is opened (SQLite reads it from
/// memory, no temporary file).
pub fn read_bytes(path: &Path, data: &[u8], visit: &mut Visit<'_>) -> Result<Option<Cut>> {
    let len = data.len() as u64;
    match format_of_bytes(path, data)? {
        InputFormat::BagFile {
            storage: Storage::Mcap,
            zstd,
        } => {
            if zstd {
                let decoder =
                    zstd::stream::read::Decoder::new(data).map_err(|e| Error::io(path, e))?;
                read_mcap(path, decoder, len, visit)
            } else {
                read_mcap(path, data, len, visit)
            }
        }
        InputFormat::BagFile {
            storage: Storage::Sqlite3,
            zstd,
        } => {
            if zstd {
                let (db, cut) = decompress_whole(path, data)?;
                let inner = super::sqlite3::read_db3_bytes(path, &db, visit)?;
                Ok(cut.or(inner.map(|c| Cut { at_byte: len, ..c })))
            } else {
                super::sqlite3::read_db3_bytes(path, data, visit)
            }
        }
        InputFormat::Rosbag2Dir | InputFormat::JsonLines => Err(Error::invalid(
            path.display().to_string(),
            format!(
                "is not a bag file (it starts with {})",
                super::sniff::describe(data)
            ),
        )),
    }
}

/// A whole zstd-compressed file, decompressed; a frame that ends early gives what it
/// decompressed up to there, and the cut.
fn decompress_whole(path: &Path, data: &[u8]) -> Result<(Vec<u8>, Option<Cut>)> {
    let mut out = Vec::new();
    let mut decoder = zstd::stream::read::Decoder::new(data).map_err(|e| Error::io(path, e))?;
    match decoder.read_to_end(&mut out) {
        Ok(_) => Ok((out, None)),
        Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => Ok((
            out,
            Some(Cut {
                file: path.to_owned(),
                at_byte: data.len() as u64,
                reason: format!("the zstd frame ends early ({e})"),
            }),
        )),
        Err(e) => Err(Error::invalid(
            path.display().to_string(),
            format!("not a readable zstd file: {e}"),
        )),
    }
}

/// Whether an MCAP reading error means the data ended early (and not that it is corrupt).
fn is_cut(e: &mcap::McapError) -> bool {
    match e {
        mcap::McapError::UnexpectedEof => true,
        mcap::McapError::Io(io) => io.kind() == std::io::ErrorKind::UnexpectedEof,
        _ => false,
    }
}

/// Reads the MCAP from `source` (`len` bytes on disk, compressed or not), calling `visit`
/// on each message.
fn read_mcap(
    path: &Path,
    source: impl Read,
    len: u64,
    visit: &mut Visit<'_>,
) -> Result<Option<Cut>> {
    let options =
        mcap::sans_io::LinearReaderOptions::default().with_record_length_limit(MAX_RECORD_BYTES);
    for message in mcap::io::MessageReader::new_with_options(source, options) {
        let message = match message {
            Ok(m) => m,
            Err(e) if is_cut(&e) => {
                return Ok(Some(Cut {
                    file: path.to_owned(),
                    at_byte: len,
                    reason: e.to_string(),
                }))
            }
            Err(e) => {
                return Err(Error::invalid(
                    path.display().to_string(),
                    format!("not a readable MCAP file: {e}"),
                ))
            }
        };
        let channel = &message.channel;
        let type_name = channel.schema.as_ref().map_or("", |s| s.name.as_str());
        visit(&RawMessage {
            topic: &channel.topic,
            type_name,
            encoding: &channel.message_encoding,
            data: &message.data,
            log_time: message.log_time,
        })?;
    }
    Ok(None)
}
