//! The step-level benchmark: the whole [`Tracker::step`] on the simulated power grasp, per
//! phase ([`crate::filter::timing`]), on a converged cloud and on a wide initial one. Used by
//! `inhand bench --step` and `benches/step.rs`.
//!
//! - [`StepCase::Converged`]: a perfect initial guess (the tracker's smallest cloud, 1 mm /
//!   1° per axis), and `warmup` steps before the timed ones, so the timed steps see what a
//!   tracker sees while it holds the object: a resampled cloud with contacts.
//! - [`StepCase::Wide`]: a guess 20 mm / 20° off (a cloud of 12 mm / 12° per axis, most of
//!   it implausible): the search before the cloud converges, recoveries included. Its timed
//!   steps start after the first (which has nothing to predict from).
//!
//! The measurements are the truth's (no joint bias, no noise), so every backend and every
//! particle count sees the same input.

use std::path::Path;
use std::time::Duration;

use serde::Serialize;

use super::config::SimConfig;
use super::measure::{JointSensor, SimMeasurement};
use super::run::{SimBackend, SimSetup};
use super::track::{initial_guess, to_measurement, tracker_config};
use crate::filter::{BackendChoice, Measurement, Phase, StepTimes, Tracker};
use crate::object::MeshOptions;
use crate::{Error, Result};

/// The cloud a benchmark steps (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StepCase {
    /// A converged grasp: perfect guess, after warm-up steps.
    Converged,
    /// A wide initial cloud: a guess 20 mm / 20° off.
    Wide,
}

impl StepCase {
    /// The name on the command line and in reports.
    pub fn name(&self) -> &'static str {
        match self {
            StepCase::Converged => "converged",
            StepCase::Wide => "wide",
        }
    }

    /// Parses "converged" or "wide".
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "converged" => Ok(StepCase::Converged),
            "wide" => Ok(StepCase::Wide),
            other => Err(Error::invalid(
                "--cases",
                format!("unknown case '{other}' (converged, wide)"),
            )),
        }
    }

    /// Initial guess error: millimetres and degrees.
    fn init_error(&self) -> (f32, f32) {
        match self {
            StepCase::Converged => (0.0, 0.0),
            StepCase::Wide => (20.0, 20.0),
        }
    }

    /// Untimed steps before the timed ones (at least 1: the first step predicts nothing).
    pub fn warmup(&self, converged_warmup: usize) -> usize {
        match self {
            StepCase::Converged => converged_warmup.max(1),
            StepCase::Wide => 1,
        }
    }
}

/// Loads the hand and object and simulates a power grasp long enough for `steps`
/// measurements (at the default 20 Hz).
pub fn bench_setup(hand: &Path, object: &Path, steps: usize) -> Result<SimSetup> {
    bench_setup_with(hand, object, steps, &MeshOptions::default())
}

/// [`bench_setup`], the object checked as `mesh` says.
pub fn bench_setup_with(
    hand: &Path,
    object: &Path,
    steps: usize,
    mesh: &MeshOptions,
) -> Result<SimSetup> {
    let mut config = SimConfig::default();
    config.seconds = steps.max(2) as f32 / config.rate_hz;
    SimSetup::load_with(hand, object, config, mesh)
}

/// The truth's measurements of `setup` (exact joints, palm and tactile readings).
pub fn measurements(setup: &SimSetup) -> Result<Vec<Measurement>> {
    let mut sensor = JointSensor::new(&setup.hand, 0.0, 0.0, 1)?;
    setup
        .truth
        .steps()
        .map(|s| {
            s.map(|s| {
                to_measurement(&SimMeasurement {
                    t: s.t,
                    joints: sensor.read(&s.q),
                    palm_world: s.palm_world,
                    tactile: s.tactile.clone(),
                })
            })
        })
        .collect()
}

/// A tracker of `particles` for `case` on `setup`'s first measurement.
pub fn bench_tracker(
    setup: &SimSetup,
    case: StepCase,
    particles: usize,
    backend: &SimBackend,
) -> Result<Tracker> {
    bench_tracker_with(setup, case, particles, backend.choice())
}

/// [`bench_tracker`] on any backend (a test's own weigher among them).
pub fn bench_tracker_with(
    setup: &SimSetup,
    case: StepCase,
    particles: usize,
    backend: BackendChoice,
) -> Result<Tracker> {
    let mut config = setup.config.clone();
    (config.init_error_mm, config.init_error_deg) = case.init_error();
    config.particles = particles;
    config.validate()?;
    let seed = config.seed;
    let first = setup.truth.steps().next().transpose()?;
    let first = first.ok_or_else(|| crate::Error::invalid("seconds", "no true step"))?;
    let guess = initial_guess(&first.object_world, setup.object.centroid, &config, seed);
    Tracker::with_scene(
        setup.hand.clone(),
        setup.object.clone(),
        setup.scene.clone(),
        tracker_config(&config, guess, seed),
        backend,
    )
}

/// CPU time this process has used so far, all threads, user and system, seconds (Linux's
/// `/proc/self/stat`, in ticks of 1/100 s); `None` where it cannot be read. On a shared
/// machine a step's CPU time varies far less than its wall time, which waits while other
/// processes run.
pub fn process_cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the command name (which may hold spaces) start at field 3, state.
    let fields: Vec<&str> = text.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks = |field: usize| fields.get(field - 3)?.parse::<u64>().ok();
    Some((ticks(14)? + ticks(15)?) as f64 / 100.0)
}

/// The timed steps of one case: their times, and the process's CPU seconds per timed step
/// (all threads; `None` without `/proc`).
#[derive(Clone, Debug)]
pub struct CaseRun {
    /// Each timed step's phases.
    pub times: Vec<StepTimes>,
    /// Process CPU seconds over the timed steps, per step.
    pub cpu_seconds_per_step: Option<f64>,
}

/// Steps a fresh tracker through `warmup` untimed and then `timed` timed measurements of
/// `case`; returns the timed steps' times.
pub fn run_case(
    setup: &SimSetup,
    measurements: &[Measurement],
    case: StepCase,
    particles: usize,
    backend: &SimBackend,
    warmup: usize,
    timed: usize,
) -> Result<Vec<StepTimes>> {
    run_case_measured(setup, measurements, case, particles, backend, warmup, timed)
        .map(|run| run.times)
}

/// [`run_case`] that also measures the process's CPU time over the timed steps.
pub fn run_case_measured(
    setup: &SimSetup,
    measurements: &[Measurement],
    case: StepCase,
    particles: usize,
    backend: &SimBackend,
    warmup: usize,
    timed: usize,
) -> Result<CaseRun> {
    let warmup = case.warmup(warmup);
    if warmup + timed > measurements.len() {
        return Err(Error::invalid(
            "--steps",
            format!(
                "{warmup} warm-up + {timed} timed steps need more than the {} measurements",
                measurements.len()
            ),
        ));
    }
    let mut tracker = bench_tracker(setup, case, particles, backend)?;
    let mut times = Vec::with_capacity(timed);
    let mut cpu = Some(0.0);
    for (k, m) in measurements[..warmup + timed].iter().enumerate() {
        let before = process_cpu_seconds();
        tracker.step(m)?;
        if k >= warmup {
            times.push(tracker.last_step_times());
            cpu = cpu
                .zip(before.zip(process_cpu_seconds()))
                .map(|(sum, (a, b))| sum + (b - a));
        }
    }
    Ok(CaseRun {
        cpu_seconds_per_step: cpu.map(|c| c / times.len().max(1) as f64),
        times,
    })
}

/// Medians over the timed steps of one (case, backend, N), and the whole step's 95th
/// percentile.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StepSummary {
    /// Timed steps.
    pub steps: usize,
    /// Median whole step, seconds.
    pub step_seconds: f64,
    /// 95th percentile of the whole step (nearest rank: the slowest of up to 20 steps),
    /// seconds: what a real-time loop must budget for, not only the typical step.
    pub p95_step_seconds: f64,
    /// Median step without the device wait, seconds.
    pub host_seconds: f64,
    /// Median device wait, seconds (0 on the CPU).
    pub device_wait_seconds: f64,
    /// Median of each phase, seconds, in step order.
    pub phases: Vec<(Phase, f64)>,
}

fn median(mut values: Vec<Duration>) -> f64 {
    values.sort();
    values
        .get(values.len() / 2)
        .map_or(0.0, Duration::as_secs_f64)
}

/// The nearest-rank 95th percentile: the smallest value with at least 95% of the values at
/// or below it (0 for no values).
fn p95(mut values: Vec<Duration>) -> f64 {
    values.sort();
    let rank = (values.len() * 95).div_ceil(100);
    values
        .get(rank.saturating_sub(1))
        .map_or(0.0, Duration::as_secs_f64)
}

impl StepSummary {
    /// The medians of `times` (each phase on its own).
    pub fn of(times: &[StepTimes]) -> Self {
        let of = |f: &dyn Fn(&StepTimes) -> Duration| median(times.iter().map(f).collect());
        StepSummary {
            steps: times.len(),
            step_seconds: of(&|t| t.total()),
            p95_step_seconds: p95(times.iter().map(|t| t.total()).collect()),
            host_seconds: of(&|t| t.host()),
            device_wait_seconds: of(&|t| t.device_wait),
            phases: Phase::ALL
                .iter()
                .map(|&p| (p, of(&|t| t.phase(p))))
                .collect(),
        }
    }

    /// Each phase's share of the sum of the phase medians (so the shares add up to 1).
    pub fn shares(&self) -> Vec<(Phase, f64)> {
        let sum: f64 = self.phases.iter().map(|p| p.1).sum();
        self.phases
            .iter()
            .map(|&(p, s)| (p, if sum > 0.0 { s / sum } else { 0.0 }))
            .collect()
    }
}
