//! `inhand crosscheck`.

use std::process::ExitCode;

/// Arguments of `inhand crosscheck`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> inhand::Result<ExitCode> {
    Err(inhand::Error::invalid("crosscheck", "not built yet"))
}
