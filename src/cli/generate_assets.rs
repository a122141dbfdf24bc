//! `inhand generate-assets`.

use std::process::ExitCode;

/// Arguments of `inhand generate-assets`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> inhand::Result<ExitCode> {
    Err(inhand::Error::invalid("generate-assets", "not built yet"))
}
