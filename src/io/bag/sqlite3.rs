//! rosbag2's `sqlite3` storage (`.db3`, Humble's default): the `topics` table (id, name,
//! type, serialization format) and the `messages` table (topic id, receive time, CDR data),
//! read with the SQLite bundled in `rusqlite`. Humble's db3 carries no message definitions:
//! the types are decoded by name ([`crate::io::ros::RosType::from_name`]), as from an MCAP,
//! whose schema text the reader does not use either.
//!
//! Messages are read in insertion (row id) order, which SQLite streams without sorting, so
//! a file cut short gives every message up to the first page it lacks; the decoder sorts
//! each topic by stamp afterwards.

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use rusqlite::{Connection, OpenFlags};

use super::message::{Cut, RawMessage, Visit};
use crate::{Error, Result};

/// A topic of the `topics` table.
struct Topic {
    name: String,
    type_name: String,
    encoding: String,
}

fn sql_error(path: &Path, what: &str, e: &rusqlite::Error) -> Error {
    Error::invalid(
        path.display().to_string(),
        format!("not a readable rosbag2 sqlite3 bag ({what}: {e})"),
    )
}

/// The page size and page count the database header gives, when its page count is valid
/// (its "version valid for" equals the change counter, as SQLite requires).
pub fn header_pages(header: &[u8]) -> Option<(u64, u64)> {
    let be32 = |at: usize| {
        header
            .get(at..at + 4)
            .map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]))
    };
    let page_size = header
        .get(16..18)
        .map(|b| u16::from_be_bytes([b[0], b[1]]))?;
    // 1 stands for 65536; anything but a power of two from 512 is no valid header.
    let page_size = if page_size == 1 {
        65536
    } else {
        u64::from(page_size)
    };
    if !(page_size.is_power_of_two() && page_size >= 512) {
        return None;
    }
    let (changes, valid_for, pages) = (be32(24)?, be32(92)?, be32(28)?);
    (changes == valid_for && pages > 0).then_some((page_size, u64::from(pages)))
}

/// Reads the db3 file at `path` (`len` bytes); one shorter than its header says is read from
/// memory ([`read_db3_bytes`]).
pub fn read_db3_file(path: &Path, len: u64, visit: &mut Visit<'_>) -> Result<Option<Cut>> {
    let mut header = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(100).read_to_end(&mut header))
        .map_err(|e| Error::io(path, e))?;
    if header_pages(&header).is_some_and(|(size, pages)| len < size * pages) {
        let data = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        return read_db3_bytes(path, &data, visit);
    }
    let conn = Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(|e| sql_error(path, "opening it", &e))?;
    read_db3(path, &conn, None, visit)
}

/// Reads a db3 held in memory; `path` names it in errors. One shorter than its header says
/// (cut short) loses its last partial page, and its header is made to count the whole pages
/// there are: SQLite then reads every row on them and reports the first page it lacks as
/// corrupt, where the rows of a partial page would be zeros read as data.
pub fn read_db3_bytes(path: &Path, data: &[u8], visit: &mut Visit<'_>) -> Result<Option<Cut>> {
    let len = data.len() as u64;
    let mut owned;
    let mut bytes = data;
    let mut cut = None;
    if let Some((size, pages)) = header_pages(data).filter(|&(size, pages)| len < size * pages) {
        let whole = len / size;
        if whole == 0 {
            return Err(Error::invalid(
                path.display().to_string(),
                format!("an SQLite file cut short at byte {len}, before its first page ends"),
            ));
        }
        owned = data[..(whole * size) as usize].to_vec();
        owned[28..32].copy_from_slice(&(whole as u32).to_be_bytes());
        bytes = &owned;
        cut = Some(Cut {
            file: path.to_owned(),
            at_byte: len,
            reason: format!(
                "the SQLite header counts {pages} pages of {size} bytes, the file holds {len} bytes"
            ),
        });
    }
    let mut conn = Connection::open_in_memory().map_err(|e| sql_error(path, "opening it", &e))?;
    conn.deserialize_read_exact(rusqlite::MAIN_DB, bytes, bytes.len(), true)
        .map_err(|e| sql_error(path, "loading it", &e))?;
    read_db3(path, &conn, cut, visit)
}

/// Reads the topics, then every message in row order. `cut`: the file was cut short, and a
/// row that cannot be read ends the reading there instead of failing it.
fn read_db3(
    path: &Path,
    conn: &Connection,
    cut: Option<Cut>,
    visit: &mut Visit<'_>,
) -> Result<Option<Cut>> {
    let topics = read_topics(path, conn)?;
    let mut statement = conn
        .prepare("SELECT topic_id, timestamp, data FROM messages ORDER BY id")
        .map_err(|e| sql_error(path, "its messages table", &e))?;
    let mut rows = statement
        .query([])
        .map_err(|e| sql_error(path, "its messages table", &e))?;
    let mut index = 0usize;
    loop {
        let row = match rows.next() {
            Ok(Some(row)) => row,
            Ok(None) => return Ok(cut),
            Err(e) => match cut {
                Some(cut) => {
                    return Ok(Some(Cut {
                        reason: format!("{}; SQLite: {e}", cut.reason),
                        ..cut
                    }))
                }
                None => return Err(sql_error(path, &format!("message row {index}"), &e)),
            },
        };
        let field = |e: rusqlite::Error| sql_error(path, &format!("message row {index}"), &e);
        let topic_id: i64 = row.get(0).map_err(field)?;
        let stamp: i64 = row.get(1).map_err(field)?;
        let data = row.get_ref(2).map_err(field)?;
        let data = data.as_blob().map_err(|e| field(e.into()))?;
        let Some(topic) = topics.get(&topic_id) else {
            return Err(Error::invalid(
                format!("{}: message row {index}", path.display()),
                format!("names topic id {topic_id}, which the topics table lacks"),
            ));
        };
        let log_time = u64::try_from(stamp).map_err(|_| {
            Error::invalid(
                format!("{}: message row {index}", path.display()),
                format!("timestamp {stamp} ns is before 1970"),
            )
        })?;
        visit(&RawMessage {
            topic: &topic.name,
            type_name: &topic.type_name,
            encoding: &topic.encoding,
            data,
            log_time,
        })?;
        index += 1;
    }
}

/// The `topics` table by id.
fn read_topics(path: &Path, conn: &Connection) -> Result<HashMap<i64, Topic>> {
    let fail = |e: rusqlite::Error| sql_error(path, "its topics table", &e);
    let mut statement = conn
        .prepare("SELECT id, name, type, serialization_format FROM topics")
        .map_err(fail)?;
    let rows = statement
        .query_map([], |row| {
            Ok((
                row.get::<_, i64>(0)?,
                Topic {
                    name: row.get(1)?,
                    type_name: row.get(2)?,
                    encoding: row.get(3)?,
                },
            ))
        })
        .map_err(fail)?;
    rows.collect::<rusqlite::Result<HashMap<_, _>>>()
        .map_err(fail)
}
