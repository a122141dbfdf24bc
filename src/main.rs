//! `inhand`: the command-line front end (inspect, crosscheck, bench, simulate, evaluate,
//! track, figures, generate-assets).

use inhand::cli;

use clap::{Parser, Subcommand};

/// Online in-hand object localization.
#[derive(Parser)]
#[command(name = "inhand", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the GPU adapter the library would use (backend from WGPU_BACKEND).
    Adapter(cli::adapter::Args),
    /// Load a URDF hand (and optionally an object) and report links, joints and meshes.
    Inspect(cli::inspect::Args),
    /// Weigh random particles on the GPU and the parry reference and compare.
    Crosscheck(cli::crosscheck::Args),
    /// Time one weighing per backend and particle count (--step: the whole filter step).
    Bench(cli::bench::Args),
    /// Simulate a grasp and track it end to end (the main job).
    Simulate(cli::simulate::Args),
    /// Track a recording (ROS 2 bag in MCAP) or a JSON-lines stream; estimates as JSON lines
    /// and/or MCAP with a Foxglove 3-D scene.
    Track(cli::track::Args),
    /// Judge the tracker over hands x objects x conditions against doing nothing.
    Evaluate(cli::evaluate::Args),
    /// Measured figures: step time vs particles (Fig. 15), the particle cloud (Fig. 14-like).
    Figures(cli::figures::Args),
    /// Regenerate the bundled hand and objects in assets/.
    GenerateAssets(cli::generate_assets::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Adapter(args) => cli::adapter::run(args),
        Command::Inspect(args) => cli::inspect::run(args),
        Command::Crosscheck(args) => cli::crosscheck::run(args),
        Command::Bench(args) => cli::bench::run(args),
        Command::Simulate(args) => cli::simulate::run(args),
        Command::Track(args) => cli::track::run(args),
        Command::Evaluate(args) => cli::evaluate::run(args),
        Command::Figures(args) => cli::figures::run(args),
        Command::GenerateAssets(args) => cli::generate_assets::run(args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err}");
            std::process::ExitCode::from(2)
        }
    }
}
