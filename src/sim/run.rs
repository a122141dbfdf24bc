//! Runs a simulation: the true trajectory once, then R tracked runs (each with its own joint
//! bias, noise, initial-guess direction and tracker seed, all derived from the master seed
//! and the run index), their metrics, the two baselines and the aggregate.
//!
//! Baselines on the same run: "no filter" holds the initial guess in the world; "attached to
//! the palm" moves the initial guess rigidly with the palm (`T_WP(t)·T_WP(t_a)⁻¹·guess` from
//! the attach step `t_a` on: 0 in the scripted scenarios, the closure of the grasp in the
//! physics ones, before which it holds the guess).
//!
//! Memory: the truth is computed one step at a time and every run of a group takes that step
//! before the next is computed (the runs of a group step in lockstep; each run's results are
//! those it would have alone); the metrics accumulate per step. So a run of any length holds
//! one true step, the trackers and, only when asked ([`RunOptions::keep_steps`], for plots),
//! each run's steps. Groups hold as many runs as half the memory budget allows (all of them,
//! usually); each further group computes the truth again.
//!
//! The physics scenarios simulate one truth per run (each run's vision error points its own
//! way; in parallel, whole, cached per configuration: [`super::physics::cache`]); each run is
//! then a group of its own, its truth streamed from memory.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::Serialize;

use super::config::SimConfig;
use super::digits::HandLayout;
use super::figures::RunFigures;
use super::grasp::TOUCH_DISTANCE;
use super::measure::{ContactSlipMeter, JointSensor, SimMeasurement};
use super::metrics::{AnomalyAccumulator, ErrorAccumulator, ErrorModel};
use super::phases::phase_figures;
use super::physics::{physics_trajectory, PhysicsScene, TruthCache};
use super::scenario::TactileMode;
pub use super::step::TrackedStep;
use super::track::{initial_guess, to_measurement, tracker_config};
use super::truth_run::{TrueStep, TruthPlan};
use super::vision::{add_phase_figures, Camera, VisionFigures};
use crate::filter::memory::{available_memory, MemoryEstimate};
use crate::filter::{BackendChoice, InitialGuess, Spread, Tracker, TrackerConfig};
use crate::hand::{HandModel, HandOptions, TactileSensor};
use crate::object::{MeshOptions, ObjectModel};
use crate::pose::Pose;
use crate::weigh::WeighScene;
use crate::Result;
use rayon::prelude::*;

/// Hand, object, scene and truth shared by every run of a simulation.
pub struct SimSetup {
    /// The hand.
    pub hand: Arc<HandModel>,
    /// The object.
    pub object: Arc<ObjectModel>,
    /// The weighing scene (built once, shared by the truth probe and every tracker).
    pub scene: Arc<WeighScene>,
    /// The truth: grasp, contact points, and its steps one at a time; in the physics
    /// scenarios, run 0's.
    pub truth: TruthPlan,
    /// The physics scenarios: the truth of every run (recorded plans; run 0's is also
    /// `truth`). Empty for the scripted scenarios.
    pub run_truths: Vec<TruthPlan>,
    /// Metrics model of the object.
    pub error_model: ErrorModel,
    /// The configuration.
    pub config: SimConfig,
}

impl SimSetup {
    /// Loads the hand and object files and computes the truth.
    pub fn load(hand_path: &Path, object_path: &Path, config: SimConfig) -> Result<SimSetup> {
        Self::load_with(hand_path, object_path, config, &MeshOptions::default())
    }

    /// [`SimSetup::load`], the object checked as `mesh` says.
    pub fn load_with(
        hand_path: &Path,
        object_path: &Path,
        config: SimConfig,
        mesh: &MeshOptions,
    ) -> Result<SimSetup> {
        config.validate()?;
        let hand = HandModel::load_urdf(hand_path, &HandOptions::default())?;
        let object = ObjectModel::load_with(object_path, glam::Vec3::ONE, mesh)?;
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

    /// Plans the truth for a loaded hand and object (grasp, contact points; the steps are
    /// computed as the runs take them); the hand's sensors are replaced as `config.tactile`
    /// says.
    pub fn new(hand: Arc<HandModel>, object: Arc<ObjectModel>, config: SimConfig) -> Result<Self> {
        config.validate()?;
        let hand = Arc::new(Self::with_tactile((*hand).clone(), config.tactile)?);
        let model = config.tracker.model;
        let scene = Arc::new(WeighScene::new(&hand, &object, model)?);
        let (truth, run_truths) = if config.scenario.is_physics() {
            let truths = physics_truths(&hand, &object, &scene, &config)?;
            (truths[0].clone(), truths)
        } else {
            (TruthPlan::new(&hand, &object, &scene, &config)?, Vec::new())
        };
        Ok(SimSetup {
            error_model: ErrorModel::new(&object, Arc::new(scene.field.clone())),
            hand,
            object,
            scene,
            truth,
            run_truths,
            config,
        })
    }

    /// The truth of run `index`.
    pub fn truth_of(&self, index: usize) -> &TruthPlan {
        self.run_truths.get(index).unwrap_or(&self.truth)
    }

    /// Every distinct truth (one per run in the physics scenarios, else one).
    pub fn truths(&self) -> Vec<&TruthPlan> {
        if self.run_truths.is_empty() {
            vec![&self.truth]
        } else {
            self.run_truths.iter().collect()
        }
    }
}

/// The physics truth of every run of `config`, simulated in parallel (or read from the
/// process's cache), each as a recorded plan.
fn physics_truths(
    hand: &Arc<HandModel>,
    object: &ObjectModel,
    scene: &Arc<WeighScene>,
    config: &SimConfig,
) -> Result<Vec<TruthPlan>> {
    let shared = PhysicsScene::new(hand, object, scene, config)?;
    (0..config.runs.max(1))
        .into_par_iter()
        .map(|index| {
            let seed = run_seed(config.seed, index);
            physics_trajectory(
                hand,
                object,
                scene,
                &shared,
                config,
                seed,
                TruthCache::global(),
            )
            .map(|t| TruthPlan::recorded(t, hand, scene))
        })
        .collect()
}

impl SimSetup {
    /// The object's file name without its folders (the object's name is the path it was
    /// loaded from): how figure titles name it.
    pub fn object_label(&self) -> &str {
        let name = &self.object.name;
        name.rsplit('/').next().unwrap_or(name)
    }

    /// This setup's hand, object, scene and truth with another configuration, which must
    /// have the same true trajectory ([`SimConfig::truth_key`]): runs that differ in noise,
    /// initial error or tracker parameters share one simulated truth.
    pub fn sharing_truth(&self, config: SimConfig) -> Result<SimSetup> {
        config.validate()?;
        if config.truth_key() != self.config.truth_key() {
            return Err(crate::Error::invalid(
                "config",
                "the configuration has another true trajectory than the shared one",
            ));
        }
        if !self.run_truths.is_empty() && config.runs > self.run_truths.len() {
            return Err(crate::Error::invalid(
                "--runs",
                format!(
                    "{} runs, but the shared physics truth has {}",
                    config.runs,
                    self.run_truths.len()
                ),
            ));
        }
        Ok(SimSetup {
            hand: self.hand.clone(),
            object: self.object.clone(),
            scene: self.scene.clone(),
            truth: self.truth.clone(),
            run_truths: self.run_truths.clone(),
            error_model: self.error_model.clone(),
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
    /// The tracker's backend for this choice.
    pub fn choice(&self) -> BackendChoice {
        match self {
            SimBackend::Cpu => BackendChoice::Cpu,
            SimBackend::Gpu { device, queue } => BackendChoice::Gpu {
                device: device.clone(),
                queue: queue.clone(),
            },
        }
    }
}

/// Facts about the truth of a run, gathered as its steps pass.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct TruthSummary {
    /// Largest slip of a contact over the object while it lasted, metres
    /// ([`super::measure::ContactSlipMeter`], from the steps' geometry).
    pub max_contact_slip: f32,
    /// Largest IK residual (a contact point's distance from where the IK keeps it), metres.
    pub max_ik_residual: f32,
    /// Largest touch error of a wrapped phalanx, metres.
    pub max_touch_error: f32,
    /// Deepest true link penetration over the held steps, metres (0 if none).
    pub max_true_penetration: f32,
}

impl TruthSummary {
    fn push(&mut self, step: &TrueStep) {
        self.max_ik_residual = self.max_ik_residual.max(step.ik_residual);
        self.max_touch_error = self.max_touch_error.max(step.touch_error);
        if step.held {
            self.max_true_penetration = self.max_true_penetration.max(-step.min_link_distance);
        }
    }
}

/// Results of one run.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    /// Run index.
    pub run: usize,
    /// Seed of this run (bias, noise, guess direction, tracker).
    pub seed: u64,
    /// What the run measured: tracker and baselines, flags, speed, physics phases.
    #[serde(flatten)]
    pub figures: RunFigures,
    /// Joint bias drawn for this run, degrees.
    pub joint_bias_deg: Vec<f32>,
    /// Facts about the truth (the same for every run of a simulation).
    #[serde(skip)]
    pub truth: TruthSummary,
    /// Every step, when [`RunOptions::keep_steps`] asked for them (else empty).
    #[serde(skip)]
    pub steps: Vec<TrackedStep>,
    /// The camera's figures (`--vision-rate-hz`; [`super::vision`]).
    #[serde(skip)]
    pub vision: Option<VisionFigures>,
}

/// What [`run_with`] keeps besides each run's figures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// Keep every step of every run in [`RunResult::steps`] (plots need them; memory grows
    /// with the run's length).
    pub keep_steps: bool,
}

/// The seed of run `index` from the master seed (SplitMix64 of both).
pub fn run_seed(master: u64, index: usize) -> u64 {
    let mut z = master.wrapping_add((index as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The tracker configuration of run `index` and its initial guess (vision's guess in the
/// physics scenarios, else drawn around the first true step).
pub fn run_tracker_config(setup: &SimSetup, index: usize) -> Result<(TrackerConfig, Pose)> {
    let first = setup.truth_of(index).steps().next().transpose()?;
    let first = first.ok_or_else(|| crate::Error::invalid("--seconds", "no true step"))?;
    Ok(run_tracker_config_at(setup, index, &first))
}

/// [`run_tracker_config`] from the first true step at hand.
fn run_tracker_config_at(
    setup: &SimSetup,
    index: usize,
    first: &TrueStep,
) -> (TrackerConfig, Pose) {
    let config = &setup.config;
    let seed = run_seed(config.seed, index);
    let guess = setup
        .truth_of(index)
        .vision_guess
        .unwrap_or_else(|| initial_guess(&first.object_world, setup.object.centroid, config, seed));
    (tracker_config(config, guess, seed), guess)
}

/// Misfiring tactile sensors: each reading flipped with a probability, per sensor and step
/// ([`super::scenario::MeasurementFaults::tactile_flip_probability`]).
struct TactileFaults {
    probability: f32,
    rng: StdRng,
}

impl TactileFaults {
    fn new(probability: f32, run_seed: u64) -> Self {
        Self {
            probability,
            rng: StdRng::seed_from_u64(run_seed.wrapping_add(2)),
        }
    }

    /// The readings as the faulty sensors report them.
    fn read(&mut self, truth: &[(String, bool)]) -> Vec<(String, bool)> {
        truth
            .iter()
            .map(|(name, touching)| {
                let flipped = self.probability > 0.0 && self.rng.random::<f32>() < self.probability;
                (name.clone(), *touching != flipped)
            })
            .collect()
    }
}

/// The sensors of one run: joint encoders (bias and noise) and tactile sensors (misfires).
pub struct RunSensors {
    joints: JointSensor,
    tactile: TactileFaults,
}

impl RunSensors {
    /// The sensors of run `index`.
    pub fn new(setup: &SimSetup, index: usize) -> Result<RunSensors> {
        let config = &setup.config;
        let seed = run_seed(config.seed, index);
        Ok(RunSensors {
            joints: JointSensor::new(
                &setup.hand,
                config.joint_bias_deg.to_radians(),
                config.joint_noise_deg.to_radians(),
                seed.wrapping_add(1),
            )?,
            tactile: TactileFaults::new(config.faults.tactile_flip_probability, seed),
        })
    }

    /// The measurement of one true step (the sensors draw their noise in step order).
    pub fn measure(&mut self, true_step: &TrueStep) -> SimMeasurement {
        SimMeasurement {
            t: true_step.t,
            joints: self.joints.read(&true_step.q),
            palm_world: true_step.palm_world,
            tactile: self.tactile.read(&true_step.tactile),
        }
    }

    /// The per-joint bias of this run (radians or metres).
    pub fn joint_bias(&self) -> &[f32] {
        self.joints.bias()
    }
}

/// Every measurement of run `index`, as [`run_once`] feeds them to its tracker (for
/// recording a run: `crate::io::record`; in memory, like the recording).
pub fn run_measurements(setup: &SimSetup, index: usize) -> Result<Vec<SimMeasurement>> {
    let mut sensors = RunSensors::new(setup, index)?;
    setup
        .truth_of(index)
        .steps()
        .map(|s| s.map(|s| sensors.measure(&s)))
        .collect()
}

/// Runs run `index` of a simulation, keeping its steps; `on_step` is called after every
/// tracker step.
pub fn run_once(
    setup: &SimSetup,
    index: usize,
    backend: &SimBackend,
    on_step: &mut dyn FnMut(),
) -> Result<RunResult> {
    run_observed(setup, index, backend, &mut |_| {
        on_step();
        Ok(())
    })
}

/// What the run loop shows an observer after each step of a run: the true step, the tracked
/// step and the tracker itself (its particles, for the cloud figure:
/// [`super::cloud::record_cloud`]).
pub struct StepView<'a> {
    /// Run index.
    pub run: usize,
    /// The true step.
    pub truth: &'a TrueStep,
    /// The tracked step (estimate, errors, baselines).
    pub step: &'a TrackedStep,
    /// The run's tracker after the step.
    pub tracker: &'a Tracker,
}

/// [`run_once`] with an observer: `observe` is called after every tracker step, in step
/// order, and an error it returns stops the run.
pub fn run_observed(
    setup: &SimSetup,
    index: usize,
    backend: &SimBackend,
    observe: &mut dyn FnMut(&StepView) -> Result<()>,
) -> Result<RunResult> {
    let options = RunOptions { keep_steps: true };
    let results = run_group(setup, &[index], backend, &options, observe)?;
    results
        .into_iter()
        .next()
        .ok_or_else(|| crate::Error::invalid("--seconds", "no true step"))
}

/// Runs every run of the configuration, keeping their steps; `progress(done_steps,
/// total_steps)` is called after each tracker step (all runs together) and may print a
/// progress bar.
pub fn run_all(
    setup: &SimSetup,
    backend: &SimBackend,
    progress: impl FnMut(usize, usize),
) -> Result<Vec<RunResult>> {
    let options = RunOptions { keep_steps: true };
    run_with(setup, backend, &options, progress, |_, _, _| Ok(()))
}

/// Runs every run of the configuration in lockstep groups (module docs).
/// `progress(done_steps, total_steps)` is called after each tracker step; `observe(run,
/// true step, tracked step)` after each step of each run, in step order within a run (a
/// trajectory writer), and an error it returns stops the simulation.
pub fn run_with(
    setup: &SimSetup,
    backend: &SimBackend,
    options: &RunOptions,
    mut progress: impl FnMut(usize, usize),
    mut observe: impl FnMut(usize, &TrueStep, &TrackedStep) -> Result<()>,
) -> Result<Vec<RunResult>> {
    let runs = setup.config.runs;
    let total = (0..runs).map(|r| setup.truth_of(r).len).sum();
    // Runs with truths of their own (physics) cannot share a pass of the truth.
    let group = if setup.run_truths.is_empty() {
        group_size(setup, backend)
    } else {
        1
    };
    let mut done = 0;
    let mut results = Vec::with_capacity(runs);
    let indices: Vec<usize> = (0..runs).collect();
    for chunk in indices.chunks(group) {
        let mut on_step = |view: &StepView| {
            done += 1;
            progress(done, total);
            observe(view.run, view.truth, view.step)
        };
        results.extend(run_group(setup, chunk, backend, options, &mut on_step)?);
    }
    Ok(results)
}

/// How many runs step together: as many trackers as half the memory budget holds.
fn group_size(setup: &SimSetup, backend: &SimBackend) -> usize {
    let config = &setup.config;
    let gpu = matches!(backend, SimBackend::Gpu { .. });
    let per_run = MemoryEstimate::tracker(config.particles, setup.scene.sets.len(), gpu)
        .host_bytes
        .max(1);
    let budget = config.tracker.memory_budget_bytes.or_else(available_memory);
    let fit = budget.map_or(usize::MAX, |b| (b / 2 / per_run) as usize);
    fit.clamp(1, config.runs.max(1))
}

/// One run's tracker, sensor and accumulators while its group steps.
struct RunState {
    index: usize,
    seed: u64,
    guess: Pose,
    tracker: Tracker,
    sensors: RunSensors,
    tracker_errors: ErrorAccumulator,
    static_errors: ErrorAccumulator,
    palm_errors: ErrorAccumulator,
    anomalies: AnomalyAccumulator,
    step_seconds: f64,
    steps: Vec<TrackedStep>,
    /// The camera (`--vision-rate-hz`), the camera alone's errors and its ADD-S per step.
    vision: Option<(Camera, ErrorAccumulator, Vec<f32>)>,
}

/// Runs the runs `indices` in lockstep over one pass of their truth (which they share: the
/// truth of `indices[0]`).
fn run_group(
    setup: &SimSetup,
    indices: &[usize],
    backend: &SimBackend,
    options: &RunOptions,
    on_step: &mut dyn FnMut(&StepView) -> Result<()>,
) -> Result<Vec<RunResult>> {
    let Some(&lead) = indices.first() else {
        return Ok(Vec::new());
    };
    let plan = setup.truth_of(lead);
    let mut truth_steps = plan.steps();
    let Some(first) = truth_steps.next().transpose()? else {
        return Ok(Vec::new());
    };
    // The phase figures of a physics run need its steps (its truth is in memory anyway).
    let keep_steps = options.keep_steps || plan.physics.is_some();
    let mut states = indices
        .iter()
        .map(|&index| RunState::new(setup, index, &first, backend, plan.removal_step))
        .collect::<Result<Vec<_>>>()?;
    let mut truth_summary = TruthSummary::default();
    let mut slip_meter =
        ContactSlipMeter::new(setup.hand.clone(), setup.scene.clone(), TOUCH_DISTANCE);
    let mut palm_at_attach = None;
    let mut true_step = Some(first);
    let mut k = 0;
    while let Some(truth) = true_step.take() {
        truth_summary.push(&truth);
        let slip = slip_meter.observe(&truth.palm_world, &truth.q, &truth.object_world)?;
        truth_summary.max_contact_slip = truth_summary.max_contact_slip.max(slip);
        if k == plan.attach_step {
            palm_at_attach = Some(truth.palm_world);
        }
        for state in &mut states {
            let step = track_step(setup, state, &truth, palm_at_attach)?;
            if keep_steps {
                state.steps.push(step);
            }
            on_step(&StepView {
                run: state.index,
                truth: &truth,
                step: &step,
                tracker: &state.tracker,
            })?;
        }
        true_step = truth_steps.next().transpose()?;
        k += 1;
    }
    Ok(states
        .into_iter()
        .map(|s| s.finish(plan, options, truth_summary))
        .collect())
}

impl RunState {
    /// The state of run `index` before its first step (`first`: the first true step).
    fn new(
        setup: &SimSetup,
        index: usize,
        first: &TrueStep,
        backend: &SimBackend,
        removal_step: Option<usize>,
    ) -> Result<RunState> {
        let config = &setup.config;
        let threshold_mm = config.convergence_threshold_m * 1e3;
        let (mut tracker_config, mut guess) = run_tracker_config_at(setup, index, first);
        let seed = run_seed(config.seed, index);
        let vision = config.vision.as_ref().map(|v| {
            let axis = setup.error_model.symmetry_axis;
            let mut camera = Camera::new(v, seed, setup.object.centroid, axis);
            // The initial guess is the first frame, its cloud the camera's declared σ.
            guess = camera.first(step_time(first.t), &first.object_world);
            let (sp, sr) = v.declared_sigmas();
            tracker_config.init = InitialGuess::single(guess, Spread::isotropic(sp, sr));
            (camera, ErrorAccumulator::new(threshold_mm), Vec::new())
        });
        let mut tracker = Tracker::with_scene(
            setup.hand.clone(),
            setup.object.clone(),
            setup.scene.clone(),
            tracker_config,
            backend.choice(),
        )?;
        if let Some(v) = &config.vision {
            // Late frames are applied at their stamp: a history longer than the latency.
            tracker.set_fact_history((f64::from(v.latency_ms) * 1e-3 + 0.2).max(0.5))?;
        }
        Ok(RunState {
            index,
            seed,
            guess,
            tracker,
            sensors: RunSensors::new(setup, index)?,
            tracker_errors: ErrorAccumulator::new(threshold_mm),
            static_errors: ErrorAccumulator::new(threshold_mm),
            palm_errors: ErrorAccumulator::new(threshold_mm),
            anomalies: AnomalyAccumulator::new(removal_step),
            step_seconds: 0.0,
            steps: Vec::new(),
            vision,
        })
    }

    /// The run's result once every step of `plan` has passed.
    fn finish(mut self, plan: &TruthPlan, options: &RunOptions, truth: TruthSummary) -> RunResult {
        let mut phases = plan
            .physics
            .as_ref()
            .map(|facts| phase_figures(plan.removal_step, facts, &self.steps));
        if let (Some(p), Some(facts), Some((_, _, add_s))) =
            (phases.as_mut(), plan.physics.as_ref(), self.vision.as_ref())
        {
            add_phase_figures(p, facts, add_s);
        }
        let vision = self
            .vision
            .as_ref()
            .map(|(camera, errors, _)| VisionFigures {
                baseline: errors.summary(),
                counts: camera.counts,
            });
        if !options.keep_steps {
            self.steps = Vec::new();
        }
        RunResult {
            run: self.index,
            seed: self.seed,
            figures: RunFigures {
                tracker: self.tracker_errors.summary(),
                baseline_static: self.static_errors.summary(),
                baseline_palm: self.palm_errors.summary(),
                flags: self.anomalies.summary(),
                steps_per_second: (plan.len as f64 / self.step_seconds.max(1e-9)) as f32,
                phases,
            },
            joint_bias_deg: self
                .sensors
                .joint_bias()
                .iter()
                .map(|b| b.to_degrees())
                .collect(),
            truth,
            steps: self.steps,
            vision,
        }
    }
}

/// One tracker step of one run: measurement, estimate, errors and baselines
/// (`palm_at_attach`: the palm at the attach step, once it has passed).
fn track_step(
    setup: &SimSetup,
    state: &mut RunState,
    truth: &TrueStep,
    palm_at_attach: Option<Pose>,
) -> Result<TrackedStep> {
    let measurement = to_measurement(&state.sensors.measure(truth));
    let frames = match &mut state.vision {
        Some((camera, _, _)) => {
            camera.arrivals(measurement.t, &truth.object_world, truth.min_link_distance)
        }
        None => Vec::new(),
    };
    for frame in &frames {
        state.tracker.observe_pose(frame.observation.clone())?;
    }
    let start = Instant::now();
    let estimate = state.tracker.step(&measurement)?;
    state.step_seconds += start.elapsed().as_secs_f64();
    let model = &setup.error_model;
    if let Some((camera, errors, add_s)) = &mut state.vision {
        // The tracker's verdicts come in stamp order, the order the frames arrived in.
        for (frame, verdict) in frames.iter().zip(state.tracker.last_frames()) {
            camera.count(frame, verdict.rejection.is_some());
        }
        let alone = model.error(&truth.object_world, &camera.held.unwrap_or(state.guess));
        if truth.evaluate {
            errors.push(truth.t, &alone);
        }
        add_s.push(alone.add_s_mm);
    }
    let error = model.error(&truth.object_world, &estimate.pose);
    let guess = state.guess;
    let attached = match palm_at_attach {
        Some(palm) => truth.palm_world * palm.inverse() * guess,
        None => guess,
    };
    let baseline_static = model.error(&truth.object_world, &guess);
    let baseline_palm = model.error(&truth.object_world, &attached);
    if truth.evaluate {
        state.tracker_errors.push(truth.t, &error);
        state.static_errors.push(truth.t, &baseline_static);
        state.palm_errors.push(truth.t, &baseline_palm);
    }
    state
        .anomalies
        .push(truth.t, estimate.plausible, estimate.acquired, truth.held);
    Ok(TrackedStep {
        t: truth.t,
        estimate: estimate.pose,
        plausible: estimate.plausible,
        acquired: estimate.acquired,
        error,
        baseline_static,
        baseline_palm,
        truth: truth.object_world,
        palm: truth.palm_world,
    })
}

/// A truth step's time as the tracker sees it ([`to_measurement`]'s clock).
fn step_time(t: f32) -> f64 {
    let t = f64::from(t);
    crate::time::quantize_seconds(t).unwrap_or(t)
}
