//! `inhand simulate`: the paper's section IV on any URDF hand — auto-grasp, object motion,
//! biased measurements, the tracker, metrics and baselines (see `inhand::sim`).

use std::path::PathBuf;
use std::process::ExitCode;

use inhand::filter::TrackerConfig;
use inhand::output::Reserved;
use inhand::sim::physics::PhysicsConfig;
use inhand::sim::report::{SimReport, TrajectoryWriter};
use inhand::sim::run::{run_with, RunOptions, SimBackend, SimSetup};
use inhand::sim::vision::VisionConfig;
use inhand::sim::{
    MeasurementFaults, MotionSpec, PlacementOverride, Scenario, SimConfig, TactileMode,
};
use inhand::Error;

use super::common::{
    advance, bundled, bundled_object, progress_bar, read_json, read_tracker_config, BackendArg,
    BUNDLED_HAND,
};

/// Arguments of `inhand simulate`, grouped by concern (each group under its own heading in
/// `--help`).
#[derive(clap::Args, Debug)]
pub struct Args {
    // The groups' order is the order of the headings in `--help`.
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    faults: FaultArgs,
    #[command(flatten)]
    tactile: TactileArgs,
    #[command(flatten)]
    physics: PhysicsArgs,
    #[command(flatten)]
    vision: VisionArgs,
    #[command(flatten)]
    tracker: TrackerArgs,
    #[command(flatten)]
    output: OutputArgs,
}

/// Scenario and motion: hand, object, scenario, duration, runs, and the object's motion and
/// placement in the grasp.
#[derive(clap::Args, Debug)]
#[command(next_help_heading = "Scenario and motion")]
struct ScenarioArgs {
    /// URDF hand (default: the bundled hand).
    #[arg(long)]
    hand: Option<PathBuf>,
    /// Object mesh, OBJ or STL in metres (default: the bundled bottle; the box for
    /// precision-grasp).
    #[arg(long)]
    object: Option<PathBuf>,
    #[command(flatten)]
    mesh: super::common::MeshArgs,
    /// Experiment.
    #[arg(long, value_enum, default_value = "power-grasp")]
    scenario: Scenario,
    /// Simulated seconds.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    seconds: f32,
    /// Measurement rate, Hz.
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    rate: f32,
    /// Number of runs (each with its own bias, noise and tracker seed).
    #[arg(long, default_value_t = 1)]
    runs: usize,
    /// Master seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Peak tilt of the object in the grasp, degrees.
    #[arg(long, default_value_t = MotionSpec::default().tilt_deg, allow_negative_numbers = true)]
    tilt_deg: f32,
    /// Peak slide of the object along the fingers, millimetres.
    #[arg(long, default_value_t = MotionSpec::default().slide_mm, allow_negative_numbers = true)]
    slide_mm: f32,
    /// Peak lift of the object off the palm, millimetres.
    #[arg(long, default_value_t = MotionSpec::default().lift_mm, allow_negative_numbers = true)]
    lift_mm: f32,
    /// Period of the within-grasp motion, seconds (independent of --seconds).
    #[arg(long, default_value_t = MotionSpec::default().period_s, allow_negative_numbers = true)]
    motion_period: f32,
    /// Placement: extra offset along the palm normal, millimetres.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    normal_offset_mm: f32,
    /// Placement: extra offset along the finger direction, millimetres.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    finger_offset_mm: f32,
    /// Placement: extra offset across the palm, millimetres.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    width_offset_mm: f32,
    /// Placement: extra rotation about the palm normal, degrees.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    yaw_deg: f32,
    /// grasp-failure: when the object is taken out, as a fraction of the run.
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    removal_at: f32,
}

/// Measurement faults: joint bias and noise, misfiring tactile sensors, dropped and late
/// messages.
#[derive(clap::Args, Debug)]
#[command(next_help_heading = "Measurement faults")]
struct FaultArgs {
    /// σ of the constant per-joint bias, degrees (drawn per run).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    joint_bias_deg: f32,
    /// σ of the white joint noise, degrees.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    joint_noise_deg: f32,
    /// Misfiring tactile sensors: each reading is flipped with this probability per sensor
    /// and step.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    tactile_flip: f32,
    /// Dropped messages: this fraction of the measurements never arrives.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    dropouts: f32,
    /// Timing jitter of the measurements, as a fraction of the period (0.2: ±20 %).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    timing_jitter: f32,
}

/// Vision: a camera that sees the object during the run (docs/vision.md), given to the
/// tracker as a fact; without `--vision-rate-hz` only the initial guess comes from vision.
#[derive(clap::Args, Debug)]
#[command(next_help_heading = "Vision")]
struct VisionArgs {
    /// Camera frames per second; turns the camera on (the initial guess is its first frame).
    #[arg(long, allow_negative_numbers = true)]
    vision_rate_hz: Option<f32>,
    /// White noise per position axis, mm.
    #[arg(long, default_value_t = VisionConfig::default().sigma_mm, allow_negative_numbers = true)]
    vision_sigma_mm: f32,
    /// White noise per rotation axis, degrees.
    #[arg(long, default_value_t = VisionConfig::default().sigma_deg, allow_negative_numbers = true)]
    vision_sigma_deg: f32,
    /// Constant hand-eye position bias, mm (a random direction drawn per run).
    #[arg(long, default_value_t = VisionConfig::default().bias_mm, allow_negative_numbers = true)]
    vision_bias_mm: f32,
    /// Constant hand-eye rotation bias, degrees (a random axis drawn per run).
    #[arg(long, default_value_t = VisionConfig::default().bias_deg, allow_negative_numbers = true)]
    vision_bias_deg: f32,
    /// How late each frame reaches the tracker, ms (applied at its stamp).
    #[arg(long, default_value_t = VisionConfig::default().latency_ms, allow_negative_numbers = true)]
    vision_latency_ms: f32,
    /// Fraction of the frames lost once the fingers touch the object.
    #[arg(long, default_value_t = VisionConfig::default().occlusion, allow_negative_numbers = true)]
    vision_occlusion: f32,
    /// Error of an outlier frame, mm (a random direction); 0: no outliers.
    #[arg(long, default_value_t = VisionConfig::default().outlier_mm, allow_negative_numbers = true)]
    vision_outlier_mm: f32,
    /// Fraction of the frames that are outliers (with `--vision-outlier-mm`).
    #[arg(long, default_value_t = VisionConfig::default().outlier_fraction, allow_negative_numbers = true)]
    vision_outlier_fraction: f32,
    /// Fraction of the frames turned 180° about the object's symmetry axis.
    #[arg(long, default_value_t = VisionConfig::default().flip, allow_negative_numbers = true)]
    vision_flip: f32,
}

impl VisionArgs {
    /// The camera, if `--vision-rate-hz` was given.
    fn config(&self) -> Option<VisionConfig> {
        Some(VisionConfig {
            rate_hz: self.vision_rate_hz?,
            sigma_mm: self.vision_sigma_mm,
            sigma_deg: self.vision_sigma_deg,
            bias_mm: self.vision_bias_mm,
            bias_deg: self.vision_bias_deg,
            latency_ms: self.vision_latency_ms,
            occlusion: self.vision_occlusion,
            outlier_mm: self.vision_outlier_mm,
            outlier_fraction: self.vision_outlier_fraction,
            flip: self.vision_flip,
        })
    }
}

/// Tactile: the simulated hand's sensors and their contact threshold.
#[derive(clap::Args, Debug)]
#[command(next_help_heading = "Tactile")]
struct TactileArgs {
    /// Tactile sensors of the simulated hand: a skin on every phalanx, or the hand's own.
    #[arg(long, value_enum, default_value = "skin")]
    tactile: TactileMode,
    /// Tactile contact threshold, millimetres.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    tactile_threshold_mm: f32,
}

/// Physics: the physics scenarios' settings (rapier); each flag overrides `--physics-config`.
#[derive(clap::Args, Debug)]
#[command(next_help_heading = "Physics")]
struct PhysicsArgs {
    /// Physics scenarios: vision's position error of the object on the table, millimetres
    /// (a horizontal shift, its direction drawn per run). Default 15.
    #[arg(long, allow_negative_numbers = true)]
    vision_error_mm: Option<f32>,
    /// Physics scenarios: vision's rotation error about the vertical, degrees. Default 10.
    #[arg(long, allow_negative_numbers = true)]
    vision_error_deg: Option<f32>,
    /// Physics scenarios: object density, kg/m³. Default 700.
    #[arg(long, allow_negative_numbers = true)]
    object_density: Option<f32>,
    /// Physics scenarios: object mass, kg (replaces the density).
    #[arg(long, allow_negative_numbers = true)]
    object_mass_kg: Option<f32>,
    /// Physics scenarios: friction of the finger-object contacts. Default 1.5.
    #[arg(long, allow_negative_numbers = true)]
    friction: Option<f32>,
    /// Physics scenarios: friction of the object-table contact. Default 0.5.
    #[arg(long, allow_negative_numbers = true)]
    table_friction: Option<f32>,
    /// Physics scenarios: restitution of every contact (0 to 1). Default 0.
    #[arg(long, allow_negative_numbers = true)]
    restitution: Option<f32>,
    /// Physics scenarios: physics steps per second. Default 400.
    #[arg(long, allow_negative_numbers = true)]
    physics_rate: Option<f32>,
    /// Physics scenarios: a tactile sensor is active when pressed with at least this force,
    /// N. Default 0.05.
    #[arg(long, allow_negative_numbers = true)]
    tactile_force_n: Option<f32>,
    /// Physics scenarios: the grip's torque per closing joint, N·m. Default 0.5.
    #[arg(long, allow_negative_numbers = true)]
    grip_torque_nm: Option<f32>,
    /// Physics scenarios: physics settings as JSON (any subset of
    /// `inhand::sim::physics::PhysicsConfig`'s fields, its phases included; the rest keep
    /// their defaults); the flags above override it.
    #[arg(long)]
    physics_config: Option<PathBuf>,
}

/// Tracker: particles, initial guess error, weighing backend, configuration file and
/// self-calibration.
#[derive(clap::Args, Debug)]
#[command(next_help_heading = "Tracker")]
struct TrackerArgs {
    /// Particles of the tracker (default: `TrackerConfig::default().particles`).
    #[arg(long, default_value_t = inhand::filter::TrackerConfig::default().particles)]
    particles: usize,
    /// Initial guess position error, millimetres.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    init_error_mm: f32,
    /// Initial guess rotation error, degrees.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    init_error_deg: f32,
    /// Weighing backend. `cpu` by default: a 30 s run is 601 steps, which the fast CPU
    /// backend does in seconds; on a machine whose only Vulkan device is lavapipe the GPU
    /// path runs about 2 steps/s (measured, 100 particles).
    #[arg(long, value_enum, default_value = "cpu")]
    backend: BackendArg,
    /// Tracker parameters as JSON (any subset of `inhand::filter::TrackerConfig`'s fields;
    /// the rest keep their defaults). Particles, seed and initial cloud come from the flags.
    #[arg(long)]
    tracker_config: Option<PathBuf>,
    /// Do not estimate joint offsets in runs with a joint bias (by default the tracker is
    /// told the bias σ as the hand's calibration accuracy and estimates the offsets).
    #[arg(long)]
    no_self_calibration: bool,
}

/// Output: the summary or JSON on stdout, the trajectory, the plot, the recording.
#[derive(clap::Args, Debug)]
#[command(next_help_heading = "Output")]
struct OutputArgs {
    /// Print one JSON object instead of the summary.
    #[arg(long)]
    json: bool,
    /// Write one JSON line per step of the first run to this file.
    #[arg(long)]
    trajectory: Option<PathBuf>,
    /// Plot the estimated vs true trajectory per axis (PNG; shaded: spread over the runs).
    /// Physics scenarios: run 0 in the palm frame with both baselines and the ADD-S (the
    /// paper's Fig. 12 situation).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write the first run's measurements and truth as a ROS 2 bag (F.mcap) or JSON lines
    /// (any other name), with its tracker configuration beside it (F without extension +
    /// .tracker.json), for `inhand track` (see `inhand::io::record`).
    #[arg(long)]
    record: Option<PathBuf>,
}

impl Args {
    fn config(&self) -> inhand::Result<SimConfig> {
        let tracker = match &self.tracker.tracker_config {
            Some(path) => read_tracker_config(path)?,
            None => TrackerConfig::default(),
        };
        let physics = self.physics.apply(match &self.physics.physics_config {
            Some(path) => read_json(path, "--physics-config")?,
            None => PhysicsConfig::default(),
        });
        Ok(SimConfig {
            scenario: self.scenario.scenario,
            particles: self.tracker.particles,
            seconds: self.scenario.seconds,
            rate_hz: self.scenario.rate,
            joint_bias_deg: self.faults.joint_bias_deg,
            joint_noise_deg: self.faults.joint_noise_deg,
            init_error_mm: self.tracker.init_error_mm,
            init_error_deg: self.tracker.init_error_deg,
            runs: self.scenario.runs,
            seed: self.scenario.seed,
            tactile_threshold_m: self.tactile.tactile_threshold_mm * 1e-3,
            motion: MotionSpec {
                tilt_deg: self.scenario.tilt_deg,
                slide_mm: self.scenario.slide_mm,
                lift_mm: self.scenario.lift_mm,
                period_s: self.scenario.motion_period,
            },
            placement: PlacementOverride {
                normal_offset_m: self.scenario.normal_offset_mm * 1e-3,
                finger_offset_m: self.scenario.finger_offset_mm * 1e-3,
                width_offset_m: self.scenario.width_offset_mm * 1e-3,
                yaw_deg: self.scenario.yaw_deg,
                object_in_palm: None,
            },
            tactile: self.tactile.tactile,
            removal_fraction: self.scenario.removal_at,
            tracker,
            self_calibrate: !self.tracker.no_self_calibration,
            faults: MeasurementFaults {
                tactile_flip_probability: self.faults.tactile_flip,
                dropout_fraction: self.faults.dropouts,
                timing_jitter: self.faults.timing_jitter,
            },
            physics,
            vision: self.vision.config(),
            ..SimConfig::default()
        })
    }
}

impl PhysicsArgs {
    /// `base` with the physics flags that were given.
    fn apply(&self, base: PhysicsConfig) -> PhysicsConfig {
        PhysicsConfig {
            vision_error_mm: self.vision_error_mm.unwrap_or(base.vision_error_mm),
            vision_error_deg: self.vision_error_deg.unwrap_or(base.vision_error_deg),
            object_density: self.object_density.unwrap_or(base.object_density),
            object_mass_kg: self.object_mass_kg.or(base.object_mass_kg),
            friction: self.friction.unwrap_or(base.friction),
            table_friction: self.table_friction.unwrap_or(base.table_friction),
            restitution: self.restitution.unwrap_or(base.restitution),
            physics_rate_hz: self.physics_rate.unwrap_or(base.physics_rate_hz),
            tactile_force_n: self.tactile_force_n.unwrap_or(base.tactile_force_n),
            grip_torque_nm: self.grip_torque_nm.unwrap_or(base.grip_torque_nm),
            ..base
        }
    }
}

/// Runs the subcommand.
pub fn run(args: Args) -> inhand::Result<ExitCode> {
    let config = args.config()?;
    config.validate()?;
    // Outputs first: a path that cannot be written fails before the run, not after it.
    let mut trajectory = args
        .output
        .trajectory
        .as_deref()
        .map(TrajectoryWriter::create)
        .transpose()?;
    let plot = args
        .output
        .plot
        .as_deref()
        .map(|p| Reserved::new(p, "--plot", &["png"]))
        .transpose()?;
    let result = simulate(&args, config, trajectory.as_mut(), plot.as_ref());
    if result.is_err() {
        if let Some(plot) = plot {
            plot.discard();
        }
    }
    if let (Ok(_), Some(writer)) = (&result, trajectory) {
        writer.finish()?;
    }
    result
}

/// The run itself, writing to outputs opened by [`run`].
fn simulate(
    args: &Args,
    config: SimConfig,
    trajectory: Option<&mut TrajectoryWriter>,
    plot: Option<&Reserved>,
) -> inhand::Result<ExitCode> {
    let hand = args
        .scenario
        .hand
        .clone()
        .unwrap_or_else(|| bundled(BUNDLED_HAND));
    let object = args
        .scenario
        .object
        .clone()
        .unwrap_or_else(|| bundled(bundled_object(args.scenario.scenario)));
    let setup = SimSetup::load_with(&hand, &object, config, &args.scenario.mesh.options()?)?;
    let (backend, backend_name) = match args.tracker.backend {
        BackendArg::Cpu => (SimBackend::Cpu, "cpu".to_string()),
        BackendArg::Gpu => {
            let context = inhand::weigh::gpu::GpuContext::new_default()?;
            let name = format!("gpu ({})", context.adapter_info.name);
            (
                SimBackend::Gpu {
                    device: context.device.clone(),
                    queue: context.queue.clone(),
                },
                name,
            )
        }
    };
    // A bar on stderr, drawn only for a person watching (not in pipes or tests).
    let bar = progress_bar(0, &format!("{} run(s), step", setup.config.runs));
    // Steps are kept only for the plot; the trajectory is written as the first run goes.
    let options = RunOptions {
        keep_steps: plot.is_some(),
    };
    let mut trajectory = trajectory;
    let results = run_with(
        &setup,
        &backend,
        &options,
        |done, total| advance(&bar, done, total),
        |run, truth, step| match trajectory.as_deref_mut() {
            Some(writer) if run == 0 => writer.write(truth, step),
            _ => Ok(()),
        },
    )?;
    if let Some(path) = &args.output.record {
        super::record::write(path, &setup, args.tactile.tactile, &object)?;
    }
    let report = SimReport::new(&setup, backend_name, &results);
    report.check_finite()?;
    if let Some(plot) = plot {
        if setup.config.scenario.is_physics() {
            inhand::plot::plot_in_palm(plot.path(), &setup, &results[0])?;
        } else {
            inhand::plot::plot_trajectories(plot.path(), &setup, &results)?;
        }
    }
    if args.output.json {
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| Error::invalid("--json", e.to_string()))?;
        super::common::print_json(&text);
    } else {
        print!("{}", report.summary());
    }
    Ok(ExitCode::SUCCESS)
}
