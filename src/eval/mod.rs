//! `inhand evaluate`: the tracker judged over a matrix of hands x objects x conditions x runs
//! against doing nothing (the initial guess held) and against the palm-attached guess.
//!
//! - [`conditions`]: the named conditions, each a preset of `inhand simulate`'s flags;
//! - [`spec`]: what a matrix covers (hands, objects, conditions, the base configuration);
//! - [`matrix`]: runs the matrix in parallel, one truth per distinct trajectory;
//! - [`physics`]: a physics cell's ratio window, a drop's judgement, the truth's fidelity;
//! - [`table`]: per-cell figures, the summary, the table and CSV forms;
//! - [`shard`]: `--shard K/N`, a deterministic share of the matrix split by truth;
//! - [`read_back`]: a report's JSON read back (a shard's cells);
//! - [`mod@merge`]: `inhand evaluate merge`, the shards put back together.
//!
//! The heat map of the ratios is [`crate::plot::plot_heatmap`].

pub mod conditions;
pub mod matrix;
pub mod merge;
pub mod physics;
pub mod read_back;
pub mod shard;
pub mod spec;
pub mod table;

pub use conditions::{parse_conditions, Condition, DEFAULT_CONDITIONS, PRESETS};
pub use matrix::{run_matrix, run_shard, ShardPlan};
pub use merge::{merge, read_shard, ShardFile};
pub use shard::{MatrixRecord, Shard, ShardInfo};
pub use spec::MatrixSpec;
pub use table::{CellResult, MatrixHeader, MatrixReport, CELL_TARGET_RATIO, MEDIAN_TARGET_RATIO};
