//! `inhand evaluate --shard K/N`: a deterministic share of a matrix, for array jobs (Slurm's
//! `--array=0-(N-1)` and `$SLURM_ARRAY_TASK_ID`, Kubernetes' indexed Jobs and
//! `JOB_COMPLETION_INDEX`) whose shards `inhand evaluate merge` puts back together
//! ([`mod@super::merge`]).
//!
//! The unit of the split is a truth: the cells that share a simulated trajectory (the same
//! hand, object and [`crate::sim::SimConfig::truth_key`]: a scenario with its timing and
//! tactile mode; in a physics scenario, one simulation per run) go to the same shard with
//! every run of theirs, so no truth is simulated in two shards and every cell is whole in
//! one (its figures are aggregated by the same code as in an unsharded run; a merge only
//! reorders cells). The truths are dealt to the shards largest first, each to the shard
//! with the least work so far ([`assign`], work estimated from the tracker steps), which
//! depends on nothing but the matrix: every shard computes the same plan on its own.
//!
//! A shard's `--json` carries [`ShardInfo`]: its K and N, the matrix it is a share of
//! ([`MatrixRecord`]: the hands, objects, conditions, the base configuration, the backend
//! and the version), a fingerprint of that record, and which truths and cells it holds.

use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::spec::MatrixSpec;
use crate::{Error, Result};

/// One share of a matrix: shard `index` of `count` (`K/N`, `K` from 0 to `N - 1`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// K: which share, from 0.
    pub index: usize,
    /// N: how many shares.
    pub count: usize,
}

/// An unsigned integer written in decimal digits only (no sign, no spaces).
fn digits(text: &str) -> Option<usize> {
    (!text.is_empty() && text.bytes().all(|b| b.is_ascii_digit()))
        .then(|| text.parse().ok())
        .flatten()
}

impl FromStr for Shard {
    type Err = Error;

    /// Parses `K/N`; refuses other text, `N = 0` and `K >= N`, saying what is accepted.
    fn from_str(text: &str) -> Result<Shard> {
        let parsed = text
            .split_once('/')
            .and_then(|(k, n)| Some((digits(k)?, digits(n)?)));
        let Some((index, count)) = parsed else {
            return Err(Error::invalid(
                "--shard",
                format!("'{text}' is not K/N (two whole numbers, e.g. 0/4: the first of 4 shards)"),
            ));
        };
        Shard::new(index, count).map_err(|e| match e {
            Error::InvalidInput { field, reason } => {
                Error::invalid(field, format!("'{text}': {reason}"))
            }
            other => other,
        })
    }
}

impl Shard {
    /// Shard `index` of `count`; refuses `count = 0` and `index >= count`.
    pub fn new(index: usize, count: usize) -> Result<Shard> {
        if count == 0 {
            return Err(Error::invalid(
                "--shard",
                "N is 0; a matrix is split into 1 shard or more",
            ));
        }
        if index >= count {
            return Err(Error::invalid(
                "--shard",
                format!(
                    "K = {index} is not below N = {count}; the shards are 0/{count} to {}/{count} (Slurm: --array=0-{}; Kubernetes: completions {count}, JOB_COMPLETION_INDEX)",
                    count - 1,
                    count - 1
                ),
            ));
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The shard of each of the truths whose estimated work is `costs`, among `count` shards:
/// the largest first (ties in truth order), each to the shard with the least work so far
/// (ties to the lowest shard). Deterministic: it reads nothing but its arguments.
pub fn assign(costs: &[u64], count: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[b].cmp(&costs[a]).then(a.cmp(&b)));
    let mut load = vec![0u64; count.max(1)];
    let mut shard_of = vec![0usize; costs.len()];
    for truth in order {
        let (least, _) = load
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.cmp(b.1).then(a.0.cmp(&b.0)))
            .expect("at least one shard");
        shard_of[truth] = least;
        load[least] += costs[truth];
    }
    shard_of
}

/// What a matrix is, as its shards record it: what must be the same in every shard of one
/// merge (every figure depends on it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MatrixRecord {
    /// The `inhand` version that ran it.
    pub version: String,
    /// How the trackers weigh (the matrix runs on the fast CPU backend).
    pub backend: String,
    /// The hands' URDF paths, as given.
    pub hands: Vec<String>,
    /// The objects' mesh paths, as given.
    pub objects: Vec<String>,
    /// The conditions' names, in column order.
    pub conditions: Vec<String>,
    /// The configuration every condition starts from (runs, seconds, particles, seed, the
    /// tracker's parameters, ...), as `SimConfig` serializes it.
    pub base: serde_json::Value,
}

/// The backend every run of a matrix weighs on ([`crate::sim::run::SimBackend::Cpu`]).
pub const MATRIX_BACKEND: &str = "cpu";

impl MatrixRecord {
    /// The record of `spec`.
    pub fn of(spec: &MatrixSpec) -> Result<MatrixRecord> {
        let paths = |p: &[std::path::PathBuf]| -> Vec<String> {
            p.iter().map(|p| p.display().to_string()).collect()
        };
        Ok(MatrixRecord {
            version: env!("CARGO_PKG_VERSION").to_string(),
            backend: MATRIX_BACKEND.to_string(),
            hands: paths(&spec.hands),
            objects: paths(&spec.objects),
            conditions: spec.conditions.iter().map(|c| c.name.clone()).collect(),
            base: serde_json::to_value(&spec.base)
                .map_err(|e| Error::invalid("--shard", e.to_string()))?,
        })
    }

    /// A digest of the record: 64-bit FNV-1a of its JSON, 16 hex digits (equal records,
    /// equal fingerprints; a short name to compare shards by).
    pub fn fingerprint(&self) -> String {
        let text = serde_json::to_string(self).unwrap_or_default();
        let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            hash ^= u64::from(b);
            hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
        }
        format!("{hash:016x}")
    }
}

/// What a shard's `--json` says about the share it holds (the `shard` key; absent from an
/// unsharded run's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardInfo {
    /// K.
    pub index: usize,
    /// N.
    pub count: usize,
    /// [`MatrixRecord::fingerprint`] of `matrix`.
    pub fingerprint: String,
    /// The whole matrix this is a share of.
    pub matrix: MatrixRecord,
    /// The truths this shard simulated: their indices among the matrix's (numbered in the
    /// order of their first cell).
    pub truths: Vec<usize>,
    /// The matrix's truths.
    pub total_truths: usize,
    /// The cells this shard holds, in the order of its `cells`: their indices in the whole
    /// matrix (hand-major, then object, then condition).
    pub cells: Vec<usize>,
    /// The matrix's cells.
    pub total_cells: usize,
}
