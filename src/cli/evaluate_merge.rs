//! `inhand evaluate merge a.json b.json ...`: the `--shard K/N --json` files of one matrix
//! joined into the whole matrix's table, JSON, CSV and heat map (see `inhand::eval::merge`).

use std::path::PathBuf;
use std::process::ExitCode;

use inhand::eval::{merge, read_shard, ShardFile};

use super::evaluate::Outputs;

/// Arguments of `inhand evaluate merge`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The shards' JSON files (`inhand evaluate --shard K/N --json`), all N of them, in any
    /// order.
    #[arg(required = true, value_name = "SHARD.json")]
    files: Vec<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Also write the cells as CSV to this file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Also draw the heat map of the ratio filter / no-filter ADD-S (PNG).
    #[arg(long)]
    plot: Option<PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: Args) -> inhand::Result<ExitCode> {
    let outputs = Outputs {
        json: args.json,
        csv: args.csv,
        plot: args.plot,
    };
    let shards: Vec<ShardFile> = args
        .files
        .iter()
        .map(|path| read_shard(path))
        .collect::<inhand::Result<_>>()?;
    let report = merge(&shards)?;
    outputs.refuse_unwritable()?;
    outputs.write(&report)?;
    Ok(ExitCode::SUCCESS)
}
