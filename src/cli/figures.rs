//! `inhand figures`: the measured figures of `docs/RESULTS.md` that need more than one simulation —
//! `step-time` (the paper's Fig. 15: time per step vs particles for E1/E2/E3, per backend)
//! and `cloud` (a Fig. 14-like picture of the particle cloud narrowing as the fingers close).

use std::path::PathBuf;
use std::process::ExitCode;

use inhand::plot::{plot_cloud, plot_step_times};
use inhand::sim::cloud::record_cloud;
use inhand::sim::run::{SimBackend, SimSetup};
use inhand::sim::step_times::{measure_step_times, Experiment};
use inhand::sim::{Scenario, SimConfig};
use inhand::{Error, Result};

use super::common::{advance, progress_bar, BUNDLED_BOTTLE, BUNDLED_HAND};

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
    /// Particles of the tracker.
    #[arg(long, default_value_t = 500)]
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

/// Runs the subcommand.
pub fn run(args: Args) -> Result<ExitCode> {
    // The output first: a path that cannot be written fails before minutes of runs.
    let out = match &args.figure {
        Figure::StepTime(a) => &a.common.out,
        Figure::Cloud(a) => &a.common.out,
    };
    let reserved = inhand::output::Reserved::new(out, "--out", &["png"])?;
    let result = match args.figure {
        Figure::StepTime(a) => step_time(a),
        Figure::Cloud(a) => cloud(a),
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
