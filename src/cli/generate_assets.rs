//! `inhand generate-assets`: writes the bundled hand and objects (see `inhand::assets_gen`).

use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `inhand generate-assets`.
#[derive(clap::Args)]
pub struct Args {
    /// Folder to write into (the repository's `assets/` by default); other files there are kept.
    #[arg(long, default_value = "assets")]
    pub out: PathBuf,
}

/// Runs the subcommand: writes every bundled file and lists them on stdout.
pub fn run(args: Args) -> inhand::Result<ExitCode> {
    let written = inhand::assets_gen::generate(&args.out)?;
    for path in &written {
        println!("{}", path.display());
    }
    eprintln!("wrote {} files under {}", written.len(), args.out.display());
    Ok(ExitCode::SUCCESS)
}
