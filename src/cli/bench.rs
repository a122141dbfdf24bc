//! `inhand bench`.

use std::process::ExitCode;

/// Arguments of `inhand bench`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> inhand::Result<ExitCode> {
    Err(inhand::Error::invalid("bench", "not built yet"))
}
