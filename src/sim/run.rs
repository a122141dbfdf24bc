//! Runs a simulation: the true trajectory once, then R tracked runs (each with its own joint
//! bias, noise, initial-guess direction and tracker seed, all derived from the master seed
//! and the run index), their metrics, the two baselines and the aggregate.
//!
//! Baselines on the same run: "no filter" holds the initial guess in the world; "attached to
//! the palm" moves the initial guess rigidly with the palm (`T_WP(t)·T_WP(0)⁻¹·guess`).

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;

use super::digits::HandLayout;
use super::measure::{JointSensor, SimMeasurement};
use super::metrics::{anomalies, summarize, AnomalySummary, ErrorModel, ErrorSummary, StepError};
use super::scenario::{SimConfig, TactileMode};
use super::track::{initial_guess, to_measurement, tracker_config};
use super::truth_run::{true_trajectory, TrueStep, TrueTrajectory};
use crate::filter::{BackendChoice, Tracker, TrackerConfig};
use crate::hand::{HandModel, HandOptions, TactileSensor};
use crate::object::ObjectModel;
use crate::pose::Pose;
use crate::weigh::WeighScene;
use crate::Result;

/// Hand, object, scene and truth shared by every run of a simulation.
pub struct SimSetup {
    /// The hand.
    pub hand: Arc<HandModel>,
    /// The object.
    pub object: Arc<ObjectModel>,
    /// The weighing scene (built once, shared by the truth probe and every tracker).
    pub scene: Arc<WeighScene>,
    /// The true trajectory.
    pub truth: TrueTrajectory,
    /// Metrics model of the object.
    pub error_model: ErrorModel,
    /// The configuration.
    pub config: SimConfig,
}

impl SimSetup {
    /// Loads the hand and object files and computes the truth.
    pub fn load(hand_path: &Path, object_path: &Path, config: SimConfig) -> Result<SimSetup> {
        config.validate()?;
        let hand = HandModel::load_urdf(hand_path, &HandOptions::default())?;
        let object = ObjectModel::load(object_path, glam::Vec3::ONE)?;
        Self::new(Arc::new(hand), Arc::new(object), config)
    }

    /// `hand` with the sensors `mode` asks for (see [`TactileMode`]).
    pub fn with_tactile(hand: HandModel, mode: TactileMode) -> Result<HandModel> {
        match mode {
            TactileMode::Hand => Ok(hand),
            TactileMode::Skin => {
                let layout = HandLayout::infer(&hand)?;
                let mut sensors = Vec::new();
                for digit in &layout.digits {
                    for &link in &digit.links {
                        if let Some(geometry) = &hand.links[link].geometry {
                            sensors.push(TactileSensor::from_points(
                                format!("skin:{}", hand.links[link].name),
                                link,
                                geometry.samples.clone(),
                            )?);
                        }
                    }
                }
                hand.with_sensors(sensors)
            }
        }
    }

    /// Computes the truth for a loaded hand and object; the hand's sensors are replaced as
    /// `config.tactile` says.
    pub fn new(hand: Arc<HandModel>, object: Arc<ObjectModel>, config: SimConfig) -> Result<Self> {
        config.validate()?;
        let hand = Arc::new(Self::with_tactile((*hand).clone(), config.tactile)?);
        let model = config.tracker.model;
        let scene = Arc::new(WeighScene::new(&hand, &object, model)?);
        let truth = true_trajectory(&hand, &object, &scene, &config)?;
        Ok(SimSetup {
            error_model: ErrorModel::new(&object),
            hand,
            object,
            scene,
            truth,
            config,
        })
    }
}

/// How each run's tracker weighs.
#[derive(Clone)]
pub enum SimBackend {
    /// The fast CPU backend.
    Cpu,
    /// The GPU backend on a device shared by every run.
    Gpu {
        /// The device.
        device: wgpu::Device,
        /// Its queue.
        queue: wgpu::Queue,
    },
}

impl SimBackend {
    fn choice(&self) -> BackendChoice {
        match self {
            SimBackend::Cpu => BackendChoice::Cpu,
            SimBackend::Gpu { device, queue } => BackendChoice::Gpu {
                device: device.clone(),
                queue: queue.clone(),
            },
        }
    }
}

/// One step of a tracked run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TrackedStep {
    /// Time, seconds.
    pub t: f32,
    /// The tracker's estimate (object pose in the world).
    pub estimate: Pose,
    /// The tracker's plausibility flag.
    pub plausible: bool,
    /// Whether the tracker had found the object by then ([`crate::filter::Estimate::acquired`]).
    pub acquired: bool,
    /// Errors of the estimate.
    pub error: StepError,
}

/// Results of one run.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    /// Run index.
    pub run: usize,
    /// Seed of this run (bias, noise, guess direction, tracker).
    pub seed: u64,
    /// Tracker errors over the evaluated steps.
    pub tracker: ErrorSummary,
    /// "No filter" baseline.
    pub baseline_static: ErrorSummary,
    /// "Attached to the palm" baseline.
    pub baseline_palm: ErrorSummary,
    /// Anomaly flags.
    pub anomalies: AnomalySummary,
    /// Tracker steps per second (wall clock of `Tracker::step` only).
    pub steps_per_second: f32,
    /// Joint bias drawn for this run, degrees.
    pub joint_bias_deg: Vec<f32>,
    /// Every step.
    #[serde(skip)]
    pub steps: Vec<TrackedStep>,
}

/// The seed of run `index` from the master seed (SplitMix64 of both).
pub fn run_seed(master: u64, index: usize) -> u64 {
    let mut z = master.wrapping_add((index as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The tracker configuration of run `index` and its initial guess.
pub fn run_tracker_config(setup: &SimSetup, index: usize) -> (TrackerConfig, Pose) {
    let config = &setup.config;
    let seed = run_seed(config.seed, index);
    let first = &setup.truth.steps[0];
    let guess = initial_guess(&first.object_world, setup.object.centroid, config, seed);
    (tracker_config(config, guess, seed), guess)
}

/// The joint sensor (bias and noise) of run `index`.
pub fn run_joint_sensor(setup: &SimSetup, index: usize) -> Result<JointSensor> {
    let config = &setup.config;
    JointSensor::new(
        &setup.hand,
        config.joint_bias_deg.to_radians(),
        config.joint_noise_deg.to_radians(),
        run_seed(config.seed, index).wrapping_add(1),
    )
}

/// The measurement of one true step (the sensor draws its noise in step order).
pub fn measure(sensor: &mut JointSensor, true_step: &TrueStep) -> SimMeasurement {
    SimMeasurement {
        t: true_step.t,
        joints: sensor.read(&true_step.q),
        palm_world: true_step.palm_world,
        tactile: true_step.tactile.clone(),
    }
}

/// Every measurement of run `index`, as [`run_once`] feeds them to its tracker (for
/// recording a run: `crate::io::record`).
pub fn run_measurements(setup: &SimSetup, index: usize) -> Result<Vec<SimMeasurement>> {
    let mut sensor = run_joint_sensor(setup, index)?;
    Ok(setup
        .truth
        .steps
        .iter()
        .map(|s| measure(&mut sensor, s))
        .collect())
}

/// Runs run `index` of a simulation; `on_step` is called after every tracker step.
pub fn run_once(
    setup: &SimSetup,
    index: usize,
    backend: &SimBackend,
    on_step: &mut dyn FnMut(),
) -> Result<RunResult> {
    let config = &setup.config;
    let seed = run_seed(config.seed, index);
    let truth = &setup.truth.steps;
    let first = &truth[0];
    let (tracker_config, guess) = run_tracker_config(setup, index);
    let mut tracker = Tracker::with_scene(
        setup.hand.clone(),
        setup.object.clone(),
        setup.scene.clone(),
        tracker_config,
        backend.choice(),
    )?;
    let mut sensor = run_joint_sensor(setup, index)?;
    let palm_at_start = first.palm_world;
    let mut steps = Vec::with_capacity(truth.len());
    let (mut times, mut tracked, mut static_errors, mut palm_errors) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut step_seconds = 0.0f64;
    for true_step in truth {
        let measurement = measure(&mut sensor, true_step);
        let start = Instant::now();
        let estimate = tracker.step(&to_measurement(&measurement))?;
        step_seconds += start.elapsed().as_secs_f64();
        on_step();
        let error = setup
            .error_model
            .error(&true_step.object_world, &estimate.pose);
        steps.push(TrackedStep {
            t: true_step.t,
            estimate: estimate.pose,
            plausible: estimate.plausible,
            acquired: estimate.acquired,
            error,
        });
        if true_step.evaluate {
            times.push(true_step.t);
            tracked.push(error);
            static_errors.push(setup.error_model.error(&true_step.object_world, &guess));
            let attached = true_step.palm_world * palm_at_start.inverse() * guess;
            palm_errors.push(setup.error_model.error(&true_step.object_world, &attached));
        }
    }
    let threshold_mm = config.convergence_threshold_m * 1e3;
    let all_times: Vec<f32> = steps.iter().map(|s| s.t).collect();
    let plausible: Vec<bool> = steps.iter().map(|s| s.plausible).collect();
    let acquired: Vec<bool> = steps.iter().map(|s| s.acquired).collect();
    let held: Vec<bool> = truth.iter().map(|s| s.held).collect();
    Ok(RunResult {
        run: index,
        seed,
        tracker: summarize(&times, &tracked, threshold_mm),
        baseline_static: summarize(&times, &static_errors, threshold_mm),
        baseline_palm: summarize(&times, &palm_errors, threshold_mm),
        anomalies: anomalies(
            &all_times,
            &plausible,
            &acquired,
            &held,
            setup.truth.removal_step,
        ),
        steps_per_second: (truth.len() as f64 / step_seconds.max(1e-9)) as f32,
        joint_bias_deg: sensor.bias().iter().map(|b| b.to_degrees()).collect(),
        steps,
    })
}

/// Runs every run of the configuration; `progress(done_steps, total_steps)` is called after
/// each tracker step (all runs together) and may print a progress bar.
pub fn run_all(
    setup: &SimSetup,
    backend: &SimBackend,
    mut progress: impl FnMut(usize, usize),
) -> Result<Vec<RunResult>> {
    let runs = setup.config.runs;
    let total = runs * setup.truth.steps.len();
    let mut done = 0;
    let mut results = Vec::with_capacity(runs);
    for index in 0..runs {
        let mut on_step = || {
            done += 1;
            progress(done, total);
        };
        results.push(run_once(setup, index, backend, &mut on_step)?);
    }
    Ok(results)
}
