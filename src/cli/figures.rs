//! `inhand figures`: the measured figures of `docs/RESULTS.md` that need more than one simulation —
//! `step-time` (the paper's Fig. 15: time per step vs particles for E1/E2/E3, per backend),
//! `cloud` (a Fig. 14-like picture of the particle cloud narrowing as the fingers close) and
//! `particles` (acquisition's ADD-S at lift-off against the particle count and the step time).

use std::path::PathBuf;
use std::process::ExitCode;

use inhand::filter::TrackerConfig;
use inhand::plot::{median_seconds, plot_cloud, plot_particles, plot_step_times, ParticlePoint};
use inhand::sim::cloud::record_cloud;
use inhand::sim::run::{run_all, SimBackend, SimSetup};
use inhand::sim::step_times::{measure_step_times, Experiment};
use inhand::sim::{Scenario, SimConfig};
use inhand::{Error, Result};

use super::common::{advance, bundled, progress_bar, BUNDLED_BOTTLE, BUNDLED_HAND};

/// Arguments of `inhand figures`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    figure: Figure,
}

#[derive(clap::Subcommand, Debug)]
enum Figure {
    /// Fig. 15: time per tracker step vs particle count for E1, E2, E3 and each backend.
    StepTime(StepTimeArgs),
    /// Fig. 14-like: the particle cloud at a few instants and its spread over time.
    Cloud(CloudArgs),
    /// Acquisition's accuracy against the particle count: the `acquire` scenario's ADD-S at
    /// lift-off against particles and against the median step time of the same runs, per
    /// hand + object (one tracker at a time, on the fast CPU backend).
    Particles(ParticlesArgs),
}

/// The models and the truth every figure starts from.
#[derive(clap::Args, Debug)]
struct Common {
    /// URDF hand.
    #[arg(long, default_value = BUNDLED_HAND)]
    hand: PathBuf,
    /// Object mesh (OBJ or STL, metres).
    #[arg(long, default_value = BUNDLED_BOTTLE)]
    object: PathBuf,
    #[command(flatten)]
    mesh: super::common::MeshArgs,
    /// Output PNG.
    #[arg(long)]
    out: PathBuf,
    /// Master seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

#[derive(clap::Args, Debug)]
struct StepTimeArgs {
    #[command(flatten)]
    common: Common,
    /// Particle counts of the CPU backend, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "100,300,1000,3000")]
    cpu_particles: Vec<usize>,
    /// Particle counts of the GPU backend (none given: no GPU points), comma separated.
    // No default value: clap parses a default "" as one empty count and refuses it.
    #[arg(long, value_delimiter = ',')]
    gpu_particles: Vec<usize>,
    /// Simulated seconds of each timed run (power grasp, 20 Hz).
    #[arg(long, default_value_t = 3.0)]
    seconds: f32,
    /// Joint bias σ of E2 and E3, degrees.
    #[arg(long, default_value_t = 2.0)]
    joint_bias_deg: f32,
    /// Initial error of E3, millimetres.
    #[arg(long, default_value_t = 10.0)]
    init_error_mm: f32,
    /// Initial error of E3, degrees.
    #[arg(long, default_value_t = 10.0)]
    init_error_deg: f32,
    /// Also print the points as JSON lines.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args, Debug)]
struct CloudArgs {
    #[command(flatten)]
    common: Common,
    /// Scenario: pick-place approaches and closes the fingers during the run.
    #[arg(long, value_enum, default_value = "pick-place")]
    scenario: Scenario,
    /// Particles of the tracker (default: `TrackerConfig::default().particles`).
    #[arg(long, default_value_t = TrackerConfig::default().particles)]
    particles: usize,
    /// Simulated seconds (pick-place: approach 0-15%, closing 15-30% of it).
    #[arg(long, default_value_t = 10.0)]
    seconds: f32,
    /// Initial error, millimetres (scripted scenarios; the physics ones start from vision's
    /// guess, 15 mm / 10° off).
    #[arg(long, default_value_t = 10.0)]
    init_error_mm: f32,
    /// Initial error, degrees (scripted scenarios).
    #[arg(long, default_value_t = 10.0)]
    init_error_deg: f32,
    /// Joint bias σ, degrees.
    #[arg(long, default_value_t = 0.0)]
    joint_bias_deg: f32,
    /// Instants of the scatter panels, seconds, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "0,2,2.5,2.75,3.5,6")]
    at: Vec<f32>,
}

/// The pairs of `inhand figures particles`: the bundled hand + bottle, the Allegro + the YCB
/// mustard bottle (issue 23's two).
const PARTICLE_HANDS: &str =
    "assets/hands/inhand_hand/inhand_hand.urdf,assets/third_party/allegro_hand/allegro_hand_right.urdf";
const PARTICLE_OBJECTS: &str =
    "assets/objects/bottle.obj,assets/third_party/ycb/mustard_bottle.obj";

#[derive(clap::Args, Debug)]
struct ParticlesArgs {
    /// URDF hands, comma separated: the i-th is paired with the i-th object.
    #[arg(long, value_delimiter = ',', default_value = PARTICLE_HANDS)]
    hands: Vec<PathBuf>,
    /// Object meshes, comma separated, one per hand.
    #[arg(long, value_delimiter = ',', default_value = PARTICLE_OBJECTS)]
    objects: Vec<PathBuf>,
    #[command(flatten)]
    mesh: super::common::MeshArgs,
    /// Particle counts, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "200,500,1000,2000,5000")]
    particles: Vec<usize>,
    /// Runs per (pair, count): each its own physics truth, guess direction and seed, the
    /// same at every count.
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// Simulated seconds (acquire lasts at least its phases).
    #[arg(long, default_value_t = 12.0)]
    seconds: f32,
    /// Master seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output PNG.
    #[arg(long)]
    out: PathBuf,
    /// Also print the points as JSON lines.
    #[arg(long)]
    json: bool,
    /// Draw the points of an earlier run's `--json` lines from this file instead of running
    /// (the title takes --runs and --seconds as given).
    #[arg(long, value_name = "POINTS.jsonl")]
    from: Option<PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: Args) -> Result<ExitCode> {
    // The output first: a path that cannot be written fails before minutes of runs.
    let out = match &args.figure {
        Figure::StepTime(a) => &a.common.out,
        Figure::Cloud(a) => &a.common.out,
        Figure::Particles(a) => &a.out,
    };
    let reserved = inhand::output::Reserved::new(out, "--out", &["png"])?;
    let result = match args.figure {
        Figure::StepTime(a) => step_time(a),
        Figure::Cloud(a) => cloud(a),
        Figure::Particles(a) => particles(a),
    };
    if result.is_err() {
        reserved.discard();
    }
    result
}

fn step_time(args: StepTimeArgs) -> Result<ExitCode> {
    let config = SimConfig {
        seconds: args.seconds,
        seed: args.common.seed,
        ..SimConfig::default()
    };
    let mesh = args.common.mesh.options()?;
    let base = SimSetup::load_with(&args.common.hand, &args.common.object, config, &mesh)?;
    let mut backends = Vec::new();
    if !args.cpu_particles.is_empty() {
        backends.push((
            "cpu".to_string(),
            SimBackend::Cpu,
            args.cpu_particles.clone(),
        ));
    }
    let gpu: Vec<usize> = args.gpu_particles.clone();
    if !gpu.is_empty() {
        let context = inhand::weigh::gpu::GpuContext::new_default()?;
        let label = format!("gpu ({})", context.adapter_info.name);
        let backend = SimBackend::Gpu {
            device: context.device.clone(),
            queue: context.queue.clone(),
        };
        backends.push((label, backend, gpu));
    }
    if backends.is_empty() {
        return Err(Error::invalid(
            "--cpu-particles",
            "no particle counts for any backend",
        ));
    }
    let experiments =
        Experiment::paper(args.joint_bias_deg, args.init_error_mm, args.init_error_deg);
    let bar = progress_bar(0, "timed runs");
    let points = measure_step_times(&base, &experiments, &backends, |done, total| {
        advance(&bar, done, total)
    })?;
    for p in &points {
        if args.json {
            let line =
                serde_json::to_string(p).map_err(|e| Error::invalid("--json", e.to_string()))?;
            println!("{line}");
        } else {
            println!(
                "{} {:<40} N = {:>6}  {:9.3} ms/step",
                p.experiment,
                p.backend,
                p.particles,
                p.seconds_per_step * 1e3
            );
        }
    }
    let title = format!(
        "time per step — {} in {}, {} s power grasp at 20 Hz",
        base.object_label(),
        base.hand.name,
        args.seconds
    );
    plot_step_times(&args.common.out, &title, &experiments, &points)?;
    eprintln!("wrote {}", args.common.out.display());
    Ok(ExitCode::SUCCESS)
}

fn cloud(args: CloudArgs) -> Result<ExitCode> {
    // The physics scenarios start the tracker from vision's guess (their default error);
    // the initial-error flags are for the scripted ones.
    let (init_error_mm, init_error_deg) = if args.scenario.is_physics() {
        (0.0, 0.0)
    } else {
        (args.init_error_mm, args.init_error_deg)
    };
    let config = SimConfig {
        scenario: args.scenario,
        particles: args.particles,
        seconds: args.seconds,
        init_error_mm,
        init_error_deg,
        joint_bias_deg: args.joint_bias_deg,
        seed: args.common.seed,
        ..SimConfig::default()
    };
    let mesh = args.common.mesh.options()?;
    let setup = SimSetup::load_with(&args.common.hand, &args.common.object, config, &mesh)?;
    let steps = record_cloud(&setup)?;
    for s in steps.iter().step_by(5) {
        println!(
            "t = {:6.2} s  spread x {:6.2}  y {:6.2}  z {:6.2} mm{}",
            s.t,
            s.spread_mm.x,
            s.spread_mm.y,
            s.spread_mm.z,
            if s.touching { "  contact" } else { "" }
        );
    }
    let (error_mm, error_deg) = setup.config.guess_error();
    let title = format!(
        "particle cloud — {} {} in {}, {} particles, initial error {} mm / {}°",
        args.scenario.name(),
        setup.object_label(),
        setup.hand.name,
        args.particles,
        error_mm,
        error_deg
    );
    plot_cloud(&args.common.out, &title, &steps, &args.at)?;
    eprintln!("wrote {}", args.common.out.display());
    Ok(ExitCode::SUCCESS)
}

/// `inhand figures particles`: every (pair, count) runs `--runs` acquire runs on one shared
/// physics truth per run (the truth does not depend on the count), one tracker at a time so
/// that each step time is one tracker's.
fn particles(args: ParticlesArgs) -> Result<ExitCode> {
    if args.hands.len() != args.objects.len() {
        return Err(Error::invalid(
            "--objects",
            format!(
                "{} hands and {} objects: one object per hand",
                args.hands.len(),
                args.objects.len()
            ),
        ));
    }
    if let Some(&n) = args.particles.iter().find(|&&n| n == 0) {
        return Err(Error::invalid(
            "--particles",
            format!("{n}: counts must be at least 1"),
        ));
    }
    let points = match &args.from {
        Some(path) => read_points(path)?,
        None => measure_points(&args)?,
    };
    let title = format!(
        "acquire: ADD-S at lift-off vs particles and step time ({} runs x {} s each, CPU backend, vision's guess 15 mm / 10° off)",
        args.runs, args.seconds
    );
    plot_particles(&args.out, &title, &points)?;
    eprintln!("wrote {}", args.out.display());
    Ok(ExitCode::SUCCESS)
}

/// The points of `--json` lines in `path`.
fn read_points(path: &std::path::Path) -> Result<Vec<ParticlePoint>> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(k, l)| {
            serde_json::from_str(l)
                .map_err(|e| Error::invalid("--from", format!("{}:{}: {e}", path.display(), k + 1)))
        })
        .collect()
}

/// Runs every (pair, count) and prints each point as it is measured.
fn measure_points(args: &ParticlesArgs) -> Result<Vec<ParticlePoint>> {
    let mesh = args.mesh.options()?;
    let total = args.hands.len() * args.particles.len();
    let bar = progress_bar(total as u64, "counts");
    let mut points = Vec::with_capacity(total);
    for (hand, object) in args.hands.iter().zip(&args.objects) {
        let config = SimConfig {
            scenario: Scenario::Acquire,
            particles: args.particles[0],
            runs: args.runs,
            seconds: args.seconds,
            seed: args.seed,
            ..SimConfig::default()
        };
        let (hand, object) = (resolve(hand), resolve(object));
        let base = SimSetup::load_with(&hand, &object, config, &mesh)?;
        for &n in &args.particles {
            let setup = base.sharing_truth(SimConfig {
                particles: n,
                ..base.config.clone()
            })?;
            let point = particle_point(&setup)?;
            print_point(&point, args.json)?;
            points.push(point);
            advance(&bar, points.len(), total);
        }
    }
    Ok(points)
}

/// A bundled asset's path as given, or against the crate root when it is not here.
fn resolve(path: &std::path::Path) -> PathBuf {
    match path.to_str() {
        Some(text) if !path.exists() => bundled(text),
        _ => path.to_path_buf(),
    }
}

/// The curve's point of `setup`'s runs (its particle count).
fn particle_point(setup: &SimSetup) -> Result<ParticlePoint> {
    let results = run_all(setup, &SimBackend::Cpu, |_, _| {})?;
    let lift_offs: Vec<_> = results
        .iter()
        .filter_map(|r| r.figures.phases.as_ref()?.lift_off)
        .collect();
    Ok(ParticlePoint {
        pair: format!("{} / {}", setup.hand.name, setup.object_label()),
        particles: setup.config.particles,
        lift_off_mm: lift_offs.iter().map(|t| t.tracker).collect(),
        no_filter_lift_off_mm: lift_offs.iter().map(|t| t.baseline_static).collect(),
        runs_without_lift_off: results.len() - lift_offs.len(),
        median_step_seconds: median_seconds(
            results
                .iter()
                .map(|r| 1.0 / f64::from(r.figures.steps_per_second).max(1e-9))
                .collect(),
        ),
    })
}

/// One line per point: as JSON, or as text.
fn print_point(p: &ParticlePoint, json: bool) -> Result<()> {
    if json {
        let line = serde_json::to_string(p).map_err(|e| Error::invalid("--json", e.to_string()))?;
        println!("{line}");
        return Ok(());
    }
    let mm = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.2} mm"));
    println!(
        "{:<40} N = {:>6}  ADD-S at lift-off {} (no filter {}), {} run(s), {} without lift-off, median {:.1} ms/step",
        p.pair,
        p.particles,
        mm(p.mean_lift_off_mm()),
        mm(p.mean_no_filter_mm()),
        p.lift_off_mm.len(),
        p.runs_without_lift_off,
        p.median_step_seconds * 1e3
    );
    Ok(())
}
