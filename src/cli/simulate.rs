//! `inhand simulate`.

use std::process::ExitCode;

/// Arguments of `inhand simulate`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> inhand::Result<ExitCode> {
    Err(inhand::Error::invalid("simulate", "not built yet"))
}
