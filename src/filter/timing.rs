//! Where the time of one [`super::Tracker::step`] goes: the wall clock of each phase of the
//! step (paper Fig. 6), and of the weighing the part spent waiting for a device.
//!
//! The tracker laps one clock at each phase boundary (`PhaseClock`), so the phases add up
//! to the whole step (a few `Instant::now()` calls per step, ~100 ns). `inhand bench --step`
//! and `benches/step.rs` report them.

use std::time::{Duration, Instant};

use serde::Serialize;

/// A phase of one filter step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Phase {
    /// Input validation, forward kinematics (and the joint-offset update, which re-runs it).
    Kinematics,
    /// The predictor: contacts and the grasp-matrix solve of every particle.
    Prediction,
    /// Process noise on the particles.
    ProcessNoise,
    /// The weighing (and a recovery's re-weighing), the device wait included.
    Weighing,
    /// Commit, best particle with hysteresis, weights, mean, covariance, plausibility.
    Estimate,
    /// Resampling, or the recovery's re-drawn cloud (its weighing counts as weighing).
    Resampling,
}

impl Phase {
    /// Every phase, in step order.
    pub const ALL: [Phase; 6] = [
        Phase::Kinematics,
        Phase::Prediction,
        Phase::ProcessNoise,
        Phase::Weighing,
        Phase::Estimate,
        Phase::Resampling,
    ];

    /// A short name for reports, e.g. "prediction".
    pub fn name(&self) -> &'static str {
        match self {
            Phase::Kinematics => "FK",
            Phase::Prediction => "prediction",
            Phase::ProcessNoise => "noise",
            Phase::Weighing => "weighing",
            Phase::Estimate => "estimate",
            Phase::Resampling => "resampling",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// The wall-clock time of each phase of one step, and the weighing's device wait.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepTimes {
    phases: [Duration; 6],
    /// Of [`Phase::Weighing`], the time spent waiting for the device to finish and the
    /// readback to map ([`crate::weigh::Weigh::last_device_wait`]); zero on CPU backends.
    pub device_wait: Duration,
}

impl StepTimes {
    /// The time of one phase.
    pub fn phase(&self, phase: Phase) -> Duration {
        self.phases[phase.index()]
    }

    /// The whole step: the sum of its phases.
    pub fn total(&self) -> Duration {
        self.phases.iter().sum()
    }

    /// The step without the device wait: what the host's CPU spent on it.
    pub fn host(&self) -> Duration {
        self.total().saturating_sub(self.device_wait)
    }

    /// Adds `time` to `phase`.
    pub fn add(&mut self, phase: Phase, time: Duration) {
        self.phases[phase.index()] += time;
    }
}

/// A clock lapped at phase boundaries: each lap charges the time since the previous lap to
/// one phase of the step's [`StepTimes`], which it holds for the step (so a step that fails
/// keeps the times of its successful part).
#[derive(Debug)]
pub(crate) struct PhaseClock<'a> {
    last: Instant,
    times: &'a mut StepTimes,
}

impl<'a> PhaseClock<'a> {
    /// Starts the clock now, on `times` reset to zero.
    pub(crate) fn start(times: &'a mut StepTimes) -> Self {
        *times = StepTimes::default();
        Self {
            last: Instant::now(),
            times,
        }
    }

    /// Charges the time since the last lap (or the start) to `phase`.
    pub(crate) fn lap(&mut self, phase: Phase) {
        let now = Instant::now();
        self.times.add(phase, now - self.last);
        self.last = now;
    }

    /// Adds a weighing's device wait ([`crate::weigh::Weigh::last_device_wait`]).
    pub(crate) fn add_device_wait(&mut self, wait: Duration) {
        self.times.device_wait += wait;
    }
}
