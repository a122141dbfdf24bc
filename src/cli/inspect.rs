//! `inhand inspect`.

use std::process::ExitCode;

/// Arguments of `inhand inspect`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> inhand::Result<ExitCode> {
    Err(inhand::Error::invalid("inspect", "not built yet"))
}
