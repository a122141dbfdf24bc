//! `inhand evaluate merge a.json b.json ...`: the shards of one matrix
//! ([`super::shard`]) put back together into the report of the whole, as an unsharded run
//! writes it (but for the timing fields).
//!
//! Each file must be a shard's `--json` ([`read_shard`]: it has the `shard` key, and its
//! fingerprint is its matrix's). Then [`merge`] refuses, naming the files:
//! - shards of another matrix or of another N than the first file's (the keys of the matrix
//!   that differ are listed);
//! - two files with the same K (overlapping shards), or cells held twice;
//! - a missing K, or cells held by no shard.
//!
//! The whole report's cells are the shards' in the matrix's order (each cell was computed
//! whole in one shard: nothing is re-aggregated), and its summary is recomputed over them.
//! Timing: the truths' time is the sum over the shards (the work), the wall time the longest
//! shard's (the shards of an array job run side by side).

use std::path::{Path, PathBuf};

use serde_json::Value;

use super::shard::ShardInfo;
use super::table::{CellResult, MatrixReport};
use crate::{Error, Result};

/// A shard's report read from its file.
#[derive(Clone, Debug)]
pub struct ShardFile {
    /// The file it was read from (how errors name it).
    pub path: PathBuf,
    /// Its report: its cells and their summary.
    pub report: MatrixReport,
    /// Which share of which matrix it is.
    pub shard: ShardInfo,
}

/// An error about `path`.
fn refused(path: &Path, reason: impl Into<String>) -> Error {
    Error::invalid(format!("evaluate merge {}", path.display()), reason)
}

/// Reads a shard's `--json` (`inhand evaluate --shard K/N --json`); refuses a file that is
/// not one, or whose fingerprint, K or cells do not hold together.
pub fn read_shard(path: &Path) -> Result<ShardFile> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let value: Value =
        serde_json::from_str(&text).map_err(|e| refused(path, format!("not JSON: {e}")))?;
    if value.get("shard").is_none() {
        return Err(refused(
            path,
            "not a shard (no \"shard\" key): merge reads what `inhand evaluate --shard K/N --json` writes; an unsharded run's JSON is whole already",
        ));
    }
    let report: MatrixReport = serde_json::from_value(value)
        .map_err(|e| refused(path, format!("not a shard's report: {e}")))?;
    let shard = report.shard.clone().expect("the shard key was there");
    let recorded = shard.matrix.fingerprint();
    if shard.fingerprint != recorded {
        return Err(refused(
            path,
            format!(
                "its fingerprint {} is not its matrix's ({recorded}): the file was edited",
                shard.fingerprint
            ),
        ));
    }
    if shard.index >= shard.count || shard.cells.len() != report.cells.len() {
        return Err(refused(
            path,
            format!(
                "shard {}/{} lists {} cells and holds {}: the file was edited",
                shard.index,
                shard.count,
                shard.cells.len(),
                report.cells.len()
            ),
        ));
    }
    Ok(ShardFile {
        path: path.to_path_buf(),
        report,
        shard,
    })
}

/// Where two JSON values differ: up to `limit` `key: a vs b` lines, keys dotted from `at`.
fn differences(a: &Value, b: &Value, at: &str, limit: usize, out: &mut Vec<String>) {
    if out.len() >= limit || a == b {
        return;
    }
    let key = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let (u, v) = (
                    x.get(k).unwrap_or(&Value::Null),
                    y.get(k).unwrap_or(&Value::Null),
                );
                differences(u, v, &key(k), limit, out);
            }
        }
        _ => out.push(format!("{at}: {a} vs {b}")),
    }
}

/// Refuses a file of another matrix or another N than the first.
fn check_same_matrix(files: &[ShardFile]) -> Result<()> {
    let first = &files[0];
    for file in &files[1..] {
        let (a, b) = (&first.shard, &file.shard);
        if b.count != a.count {
            return Err(refused(
                &file.path,
                format!(
                    "shard {}/{} does not match {} (shard {}/{}): the shards of one matrix have one N",
                    b.index,
                    b.count,
                    first.path.display(),
                    a.index,
                    a.count
                ),
            ));
        }
        if b.matrix != a.matrix {
            let to_value = |m| serde_json::to_value(m).unwrap_or(Value::Null);
            let mut diffs = Vec::new();
            differences(
                &to_value(&a.matrix),
                &to_value(&b.matrix),
                "",
                6,
                &mut diffs,
            );
            return Err(refused(
                &file.path,
                format!(
                    "a shard of another matrix than {first} (fingerprints {} in {first}, {} here); {first} vs this file: {}",
                    a.fingerprint,
                    b.fingerprint,
                    diffs.join("; "),
                    first = first.path.display(),
                ),
            ));
        }
    }
    Ok(())
}

/// Refuses two files of the same K and a K that no file has.
fn check_every_shard_once(files: &[ShardFile]) -> Result<()> {
    let count = files[0].shard.count;
    let mut holder: Vec<Option<&ShardFile>> = vec![None; count];
    for file in files {
        let k = file.shard.index;
        if let Some(other) = holder[k] {
            return Err(refused(
                &file.path,
                format!(
                    "overlapping shards: this file and {} are both shard {k}/{count}",
                    other.path.display()
                ),
            ));
        }
        holder[k] = Some(file);
    }
    let missing: Vec<String> = (0..count)
        .filter(|&k| holder[k].is_none())
        .map(|k| format!("{k}/{count}"))
        .collect();
    if !missing.is_empty() {
        let given: Vec<String> = files
            .iter()
            .map(|f| format!("{} ({}/{count})", f.path.display(), f.shard.index))
            .collect();
        return Err(Error::invalid(
            "evaluate merge",
            format!(
                "missing shard(s) {} of {count}; given: {}",
                missing.join(", "),
                given.join(", ")
            ),
        ));
    }
    Ok(())
}

/// The matrix's cells in its order, each from the one file that holds it; refuses a cell
/// held twice or by none.
fn cells_in_order(files: &[ShardFile]) -> Result<Vec<CellResult>> {
    let total = files[0].shard.total_cells;
    let mut slots: Vec<Option<(&CellResult, &Path)>> = vec![None; total];
    for file in files {
        for (&index, cell) in file.shard.cells.iter().zip(&file.report.cells) {
            let slot = slots.get_mut(index).ok_or_else(|| {
                refused(
                    &file.path,
                    format!("cell {index} is beyond the matrix's {total}: the file was edited"),
                )
            })?;
            if let Some((_, other)) = slot {
                return Err(refused(
                    &file.path,
                    format!(
                        "overlapping shards: this file and {} both hold cell {index} ({} / {} / {})",
                        other.display(),
                        cell.hand,
                        cell.object,
                        cell.condition
                    ),
                ));
            }
            *slot = Some((cell, &file.path));
        }
    }
    let held = slots.iter().filter(|s| s.is_some()).count();
    if held < total {
        return Err(Error::invalid(
            "evaluate merge",
            format!("the shards hold {held} of the matrix's {total} cells"),
        ));
    }
    Ok(slots
        .into_iter()
        .flatten()
        .map(|(cell, _)| cell.clone())
        .collect())
}

/// The whole matrix's report from all of its shards, in any order.
pub fn merge(files: &[ShardFile]) -> Result<MatrixReport> {
    let Some(first) = files.first() else {
        return Err(Error::invalid("evaluate merge", "no shard given"));
    };
    check_same_matrix(files)?;
    check_every_shard_once(files)?;
    let cells = cells_in_order(files)?;
    let truths = files.iter().map(|f| f.report.truths).sum();
    Ok(MatrixReport::assemble(
        first.report.header(),
        cells,
        truths,
        files.iter().map(|f| f.report.truth_seconds).sum(),
        files
            .iter()
            .map(|f| f.report.wall_seconds)
            .fold(0.0, f64::max),
    ))
}
