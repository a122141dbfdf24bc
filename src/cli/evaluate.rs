//! `inhand evaluate`: the tracker over a matrix of hands x objects x conditions x runs,
//! against the no-filter and palm-attached baselines (see `inhand::eval`); `--shard K/N` runs
//! one share of it, `inhand evaluate merge` ([`MergeArgs`]) joins the shares.

use std::path::PathBuf;
use std::process::ExitCode;

use inhand::eval::{
    merge, parse_conditions, read_shard, run_matrix, run_shard, Condition, MatrixReport,
    MatrixSpec, Shard, ShardFile, DEFAULT_CONDITIONS,
};
use inhand::filter::TrackerConfig;
use inhand::sim::SimConfig;
use inhand::Error;

use super::common::{advance, bundled, progress_bar, read_tracker_config};

/// The default hands: the bundled hand and the Allegro.
const DEFAULT_HANDS: &[&str] = &[
    "assets/hands/inhand_hand/inhand_hand.urdf",
    "assets/third_party/allegro_hand/allegro_hand_right.urdf",
];

/// The default objects: the bundled bottle, box and cup, the YCB mustard bottle and cracker box.
const DEFAULT_OBJECTS: &[&str] = &[
    "assets/objects/bottle.obj",
    "assets/objects/box.obj",
    "assets/objects/cup.obj",
    "assets/third_party/ycb/mustard_bottle.obj",
    "assets/third_party/ycb/cracker_box.obj",
];

/// Arguments of `inhand evaluate`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    #[command(subcommand)]
    command: Option<EvaluateCommand>,
    /// URDF hands, comma separated (default: the bundled hand and the Allegro).
    #[arg(long, value_delimiter = ',')]
    hands: Vec<PathBuf>,
    /// Object meshes, comma separated (default: bottle, box, cup, YCB mustard bottle, YCB
    /// cracker box).
    #[arg(long, value_delimiter = ',')]
    objects: Vec<PathBuf>,
    /// Conditions, comma separated; `a+b` combines two (default: every scripted condition,
    /// and the physics scenarios acquire, pick-place-physics, slip and drop alone, with
    /// joint-noise and with joint-bias: `--list-conditions` prints them).
    #[arg(long)]
    conditions: Option<String>,
    /// Print the default matrix's conditions, one a line, and exit.
    #[arg(long)]
    list_conditions: bool,
    /// For tuning: 1 run per cell, 5 s scripted runs, the physics runs at their phases'
    /// length (`--runs 1 --seconds 5`).
    #[arg(long, conflicts_with_all = ["runs", "seconds"])]
    quick: bool,
    /// Runs per cell (each with its own noise, bias, guess direction and tracker seed).
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// Simulated seconds per run (a physics run lasts at least its phases).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    seconds: f32,
    /// Particles of the tracker.
    #[arg(long, default_value_t = SimConfig::default().particles)]
    particles: usize,
    /// Master seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Tracker parameters as JSON (as `inhand simulate --tracker-config`).
    #[arg(long)]
    tracker_config: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Also write the cells as CSV to this file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Also draw the heat map of the ratio filter / no-filter ADD-S (PNG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Run only shard K of N (K from 0 to N-1: Slurm's $SLURM_ARRAY_TASK_ID with
    /// --array=0-(N-1), Kubernetes' JOB_COMPLETION_INDEX): a deterministic share of the
    /// truths and their cells; write it with --json and join the N files with
    /// `inhand evaluate merge`.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
}

/// The subcommands of `inhand evaluate`.
#[derive(clap::Subcommand, Debug)]
enum EvaluateCommand {
    /// Join the shards of one matrix (`inhand evaluate --shard K/N --json` files) into the
    /// whole matrix's table, JSON, CSV and heat map; refuses missing, overlapping and
    /// mismatched shards.
    Merge(MergeArgs),
}

fn paths(given: &[PathBuf], defaults: &[&str]) -> Vec<PathBuf> {
    if given.is_empty() {
        defaults.iter().map(|p| bundled(p)).collect()
    } else {
        given.to_vec()
    }
}

/// `--quick`'s runs per cell and seconds per scripted run.
const QUICK: (usize, f32) = (1, 5.0);

/// Runs the subcommand.
pub fn run(args: Args) -> inhand::Result<ExitCode> {
    if let Some(EvaluateCommand::Merge(merge)) = args.command {
        return run_merge(merge);
    }
    if args.list_conditions {
        for name in DEFAULT_CONDITIONS {
            println!("{name}");
        }
        return Ok(ExitCode::SUCCESS);
    }
    let shard = args.shard.as_deref().map(str::parse::<Shard>).transpose()?;
    if shard.is_some() && (args.plot.is_some() || args.csv.is_some()) {
        return Err(Error::invalid(
            "--shard",
            "--plot and --csv show the whole matrix: give them to `inhand evaluate merge` with the shards' --json files",
        ));
    }
    let spec = matrix_spec(&args)?;
    let outputs = Outputs {
        json: args.json,
        csv: args.csv,
        plot: args.plot,
    };
    outputs.refuse_unwritable()?;
    // A bar on stderr, drawn only for a person watching (not in pipes or tests).
    let bar = progress_bar(0, "runs");
    let progress = |done, total| advance(&bar, done, total);
    let report = match shard {
        Some(shard) => run_shard(&spec, shard, &progress)?,
        None => run_matrix(&spec, &progress)?,
    };
    outputs.write(&report)?;
    Ok(ExitCode::SUCCESS)
}

/// The matrix the flags describe.
fn matrix_spec(args: &Args) -> inhand::Result<MatrixSpec> {
    let (runs, seconds) = if args.quick {
        QUICK
    } else {
        (args.runs, args.seconds)
    };
    let tracker = match &args.tracker_config {
        Some(path) => read_tracker_config(path)?,
        None => TrackerConfig::default(),
    };
    let conditions = match &args.conditions {
        Some(list) => parse_conditions(list)?,
        None => Condition::all(),
    };
    Ok(MatrixSpec {
        hands: paths(&args.hands, DEFAULT_HANDS),
        objects: paths(&args.objects, DEFAULT_OBJECTS),
        conditions,
        base: SimConfig {
            runs,
            seconds,
            particles: args.particles,
            seed: args.seed,
            tracker,
            ..SimConfig::default()
        },
    })
}

/// Where a report goes: stdout as JSON or as the table, and the CSV and heat map files
/// (`inhand evaluate` and `inhand evaluate merge` alike).
pub struct Outputs {
    /// One JSON object on stdout instead of the table.
    pub json: bool,
    /// The cells as CSV to this file.
    pub csv: Option<PathBuf>,
    /// The heat map to this file (PNG).
    pub plot: Option<PathBuf>,
}

impl Outputs {
    /// Refuses unwritable output files before the work, not after.
    pub fn refuse_unwritable(&self) -> inhand::Result<()> {
        for path in [&self.csv, &self.plot].into_iter().flatten() {
            std::fs::File::create(path).map_err(|source| Error::Io {
                path: path.clone(),
                source,
            })?;
        }
        Ok(())
    }

    /// Writes `report`: the CSV and the heat map if asked, then the JSON or the table (a
    /// shard's table says which share it is).
    pub fn write(&self, report: &MatrixReport) -> inhand::Result<()> {
        if let Some(path) = &self.csv {
            std::fs::write(path, report.csv()).map_err(|source| Error::Io {
                path: path.clone(),
                source,
            })?;
        }
        if let Some(path) = &self.plot {
            inhand::plot::plot_heatmap(path, report)?;
        }
        if self.json {
            let text = serde_json::to_string_pretty(report)
                .map_err(|e| Error::invalid("--json", e.to_string()))?;
            super::common::print_json(&text);
        } else {
            print!("{}", report.table());
            if let Some(shard) = &report.shard {
                println!(
                    "shard {}/{}: {} of {} truths, {} of {} cells (--json writes it for `inhand evaluate merge`)",
                    shard.index,
                    shard.count,
                    shard.truths.len(),
                    shard.total_truths,
                    shard.cells.len(),
                    shard.total_cells
                );
            }
        }
        Ok(())
    }
}

/// Arguments of `inhand evaluate merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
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

/// Runs `inhand evaluate merge`: the `--shard K/N --json` files of one matrix joined into
/// the whole matrix's table, JSON, CSV and heat map (see `inhand::eval::merge`).
fn run_merge(args: MergeArgs) -> inhand::Result<ExitCode> {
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
