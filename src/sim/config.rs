//! The configuration of one simulation: a [`SimConfig`] is everything `inhand simulate`
//! accepts; [`SimConfig::validate`] refuses out-of-range values with an error naming the
//! flag, so a bad command line never reaches the simulation.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::Serialize;

use super::physics::plan::Timeline;
use super::physics::PhysicsConfig;
use super::scenario::{MeasurementFaults, MotionSpec, PlacementOverride, Scenario, TactileMode};
use super::vision::VisionConfig;
use crate::filter::TrackerConfig;
use crate::{Error, Result};

/// Everything one simulation needs besides the hand and object files.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimConfig {
    /// The experiment.
    pub scenario: Scenario,
    /// Particles of the tracker.
    pub particles: usize,
    /// Simulated duration, seconds.
    pub seconds: f32,
    /// Measurement rate, Hz (the tracker steps once per measurement).
    pub rate_hz: f32,
    /// σ of the constant per-joint bias, drawn once per run from N(0, b), degrees.
    pub joint_bias_deg: f32,
    /// σ of the white joint noise, degrees.
    pub joint_noise_deg: f32,
    /// Initial guess position error (a random direction of this length), millimetres.
    pub init_error_mm: f32,
    /// Initial guess rotation error (about a random axis), degrees.
    pub init_error_deg: f32,
    /// Number of runs; each draws its own bias, noise and tracker seed from `seed` and its index.
    pub runs: usize,
    /// Master seed.
    pub seed: u64,
    /// A tactile sensor reports contact when its true pair distance is below this, metres.
    pub tactile_threshold_m: f32,
    /// Within-grasp motion.
    pub motion: MotionSpec,
    /// Placement overrides.
    pub placement: PlacementOverride,
    /// Which tactile sensors the simulated hand has.
    pub tactile: TactileMode,
    /// For grasp-failure: the time the object is taken out of the hand, as a fraction of the run.
    pub removal_fraction: f32,
    /// ADD-S below this (metres) counts as converged.
    pub convergence_threshold_m: f32,
    /// The tracker's parameters; every run takes them with its own particles, seed and
    /// initial cloud (see [`crate::sim::track::tracker_config`]).
    pub tracker: TrackerConfig,
    /// Whether runs with a joint bias tell the tracker to estimate the joint offsets
    /// (σ_b = `joint_bias_deg`, unless `tracker.joint_offsets` is set). Default true.
    pub self_calibrate: bool,
    /// Faults of the measurement stream (tactile flips, dropouts, timing jitter).
    pub faults: MeasurementFaults,
    /// The physics truth's settings (physics scenarios only).
    pub physics: PhysicsConfig,
    /// The simulated camera (`--vision-rate-hz`; [`super::vision`]), `None`: no camera
    /// after the initial guess.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vision: Option<VisionConfig>,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            scenario: Scenario::PowerGrasp,
            // The tracker's default: one count for every command.
            particles: TrackerConfig::default().particles,
            seconds: 30.0,
            rate_hz: 20.0,
            joint_bias_deg: 0.0,
            joint_noise_deg: 0.0,
            init_error_mm: 0.0,
            init_error_deg: 0.0,
            runs: 1,
            seed: 1,
            tactile_threshold_m: 0.001,
            motion: MotionSpec::default(),
            placement: PlacementOverride::default(),
            tactile: TactileMode::Skin,
            removal_fraction: 0.5,
            convergence_threshold_m: 0.003,
            tracker: TrackerConfig::default(),
            self_calibrate: true,
            faults: MeasurementFaults::default(),
            physics: PhysicsConfig::default(),
            vision: None,
        }
    }
}

fn finite_non_negative(flag: &str, value: f32) -> Result<()> {
    if !value.is_finite() || value < 0.0 {
        return Err(Error::invalid(
            flag,
            format!("must be a finite number >= 0, got {value}"),
        ));
    }
    Ok(())
}

/// Refuses `|value| > max` (and non-finite values), naming the flag and the range.
fn at_most(flag: &str, value: f32, max: f32, unit: &str) -> Result<()> {
    if value.is_finite() && value.abs() <= max {
        return Ok(());
    }
    Err(Error::invalid(
        flag,
        format!("must be within ±{max} {unit}, got {value}"),
    ))
}

/// The ranges [`SimConfig::validate`] accepts: what a simulated in-hand grasp can mean.
/// Beyond them the motion leaves the hand (or f32) and the figures would be `inf`.
pub mod ranges {
    /// Largest `--init-error-mm`, `--slide-mm`, `--lift-mm` and placement offset, mm (1 m).
    pub const MAX_DISTANCE_MM: f32 = 1000.0;
    /// Largest `--tilt-deg` and `--yaw-deg`, degrees.
    pub const MAX_ANGLE_DEG: f32 = 360.0;
    /// Largest `--joint-bias-deg` and `--joint-noise-deg`, degrees.
    pub const MAX_JOINT_DEG: f32 = 90.0;
    /// Largest `--tactile-threshold-mm`, mm.
    pub const MAX_TACTILE_MM: f32 = 100.0;
    /// Largest `--rate`, Hz.
    pub const MAX_RATE_HZ: f32 = 10_000.0;
    /// Most `--runs`.
    pub const MAX_RUNS: usize = 100_000;
}

impl SimConfig {
    /// Number of measurements (tracker steps) in one run: one at t = 0 and one every 1/rate.
    pub fn steps(&self) -> usize {
        // Saturating: `validate` refuses what this cannot count.
        ((self.seconds * self.rate_hz).floor() as usize).saturating_add(1)
    }

    /// Seconds between two measurements.
    pub fn dt(&self) -> f32 {
        1.0 / self.rate_hz
    }

    /// The error of the tracker's initial guess, (millimetres, degrees): the vision error in
    /// the physics scenarios, `--init-error-*` in the scripted ones. The tracker's initial
    /// cloud is spread by it ([`crate::sim::track::tracker_config`]).
    pub fn guess_error(&self) -> (f32, f32) {
        if self.scenario.is_physics() {
            (self.physics.vision_error_mm, self.physics.vision_error_deg)
        } else {
            (self.init_error_mm, self.init_error_deg)
        }
    }

    /// The times (seconds) at which measurements arrive: `k / rate` for the [`Self::steps`]
    /// nominal steps, less the dropped ones and moved by the timing jitter
    /// ([`MeasurementFaults`]); deterministic from `seed`. Without faults exactly
    /// `k as f32 * dt()`.
    pub fn measurement_times(&self) -> Vec<f32> {
        let faults = &self.faults;
        let mut rng = StdRng::seed_from_u64(self.seed ^ 0x7469_6d69_6e67_0001);
        let mut times = Vec::with_capacity(self.steps());
        for k in 0..self.steps() {
            let mut t = k as f32 * self.dt();
            if k == 0 {
                times.push(t);
                continue;
            }
            if faults.timing_jitter > 0.0 {
                let u: f32 = rng.random_range(-1.0..=1.0);
                t += u * faults.timing_jitter * self.dt();
            }
            if faults.dropout_fraction > 0.0 && rng.random::<f32>() < faults.dropout_fraction {
                continue;
            }
            times.push(t.min(self.seconds));
        }
        times
    }

    /// A key that equals for two configurations exactly when their true trajectories are
    /// the same (scenario, motion, placement, timing, tactile mode and threshold): runs that
    /// differ only in measurement noise, initial error, faults of the readings or the
    /// tracker share one truth (see `inhand evaluate`).
    pub fn truth_key(&self) -> String {
        #[derive(Serialize)]
        struct TruthKey<'a> {
            scenario: Scenario,
            seconds: f32,
            rate_hz: f32,
            motion: &'a MotionSpec,
            placement: &'a PlacementOverride,
            tactile: TactileMode,
            tactile_threshold_m: f32,
            removal_fraction: f32,
            times: Vec<f32>,
            model: &'a crate::model::ModelParams,
            /// Physics: the settings and the seed (each run's truth from the run seed).
            physics: Option<(&'a PhysicsConfig, u64)>,
        }
        let key = TruthKey {
            scenario: self.scenario,
            seconds: self.seconds,
            rate_hz: self.rate_hz,
            motion: &self.motion,
            placement: &self.placement,
            tactile: self.tactile,
            tactile_threshold_m: self.tactile_threshold_m,
            removal_fraction: self.removal_fraction,
            times: self.measurement_times(),
            model: &self.tracker.model,
            physics: self
                .scenario
                .is_physics()
                .then_some((&self.physics, self.seed)),
        };
        serde_json::to_string(&key).unwrap_or_default()
    }

    /// Refuses values out of range ([`ranges`]), naming the command-line flag. The checks
    /// run in this order (the first that fails names its flag): counts and timing, noise and
    /// initial error, motion and placement, fractions and faults, the tracker, the physics.
    pub fn validate(&self) -> Result<()> {
        self.validate_timing()?;
        self.validate_noise()?;
        self.validate_motion()?;
        self.validate_fractions()?;
        self.tracker.validate()?;
        if let Some(vision) = &self.vision {
            vision.validate()?;
        }
        if self.scenario.is_physics() {
            self.validate_physics()?;
        }
        Ok(())
    }

    /// Particles, duration, rate, steps and runs.
    fn validate_timing(&self) -> Result<()> {
        if self.particles == 0 {
            return Err(Error::invalid("--particles", "must be at least 1, got 0"));
        }
        if !self.seconds.is_finite() || self.seconds <= 0.0 {
            return Err(Error::invalid(
                "--seconds",
                format!("must be a finite duration > 0 s, got {}", self.seconds),
            ));
        }
        if !self.rate_hz.is_finite() || self.rate_hz <= 0.0 {
            return Err(Error::invalid(
                "--rate",
                format!("must be a finite rate > 0 Hz, got {}", self.rate_hz),
            ));
        }
        at_most("--rate", self.rate_hz, ranges::MAX_RATE_HZ, "Hz")?;
        if self.steps() < 2 {
            return Err(Error::invalid(
                "--seconds",
                format!(
                    "{} s at {} Hz gives fewer than 2 measurements: make the run longer or the rate higher",
                    self.seconds, self.rate_hz
                ),
            ));
        }
        if self.steps() > 10_000_000 {
            return Err(Error::invalid(
                "--seconds",
                format!("{} steps is too many", self.steps()),
            ));
        }
        if self.runs == 0 {
            return Err(Error::invalid("--runs", "must be at least 1, got 0"));
        }
        Ok(())
    }

    /// Joint bias and noise, initial error, tactile threshold (and the most runs).
    fn validate_noise(&self) -> Result<()> {
        finite_non_negative("--joint-bias-deg", self.joint_bias_deg)?;
        finite_non_negative("--joint-noise-deg", self.joint_noise_deg)?;
        finite_non_negative("--init-error-mm", self.init_error_mm)?;
        finite_non_negative("--init-error-deg", self.init_error_deg)?;
        finite_non_negative("--tactile-threshold-mm", self.tactile_threshold_m)?;
        use ranges::*;
        if self.runs > MAX_RUNS {
            return Err(Error::invalid(
                "--runs",
                format!("must be at most {MAX_RUNS}, got {}", self.runs),
            ));
        }
        at_most("--joint-bias-deg", self.joint_bias_deg, MAX_JOINT_DEG, "°")?;
        at_most(
            "--joint-noise-deg",
            self.joint_noise_deg,
            MAX_JOINT_DEG,
            "°",
        )?;
        at_most("--init-error-mm", self.init_error_mm, MAX_DISTANCE_MM, "mm")?;
        at_most(
            "--tactile-threshold-mm",
            self.tactile_threshold_m * 1e3,
            MAX_TACTILE_MM,
            "mm",
        )?;
        Ok(())
    }

    /// The motion and the placement overrides (and the initial rotation error's 180°).
    fn validate_motion(&self) -> Result<()> {
        use ranges::*;
        for (flag, v, max, unit) in [
            ("--tilt-deg", self.motion.tilt_deg, MAX_ANGLE_DEG, "°"),
            ("--slide-mm", self.motion.slide_mm, MAX_DISTANCE_MM, "mm"),
            ("--lift-mm", self.motion.lift_mm, MAX_DISTANCE_MM, "mm"),
            (
                "--normal-offset-mm",
                self.placement.normal_offset_m * 1e3,
                MAX_DISTANCE_MM,
                "mm",
            ),
            (
                "--finger-offset-mm",
                self.placement.finger_offset_m * 1e3,
                MAX_DISTANCE_MM,
                "mm",
            ),
            (
                "--width-offset-mm",
                self.placement.width_offset_m * 1e3,
                MAX_DISTANCE_MM,
                "mm",
            ),
            ("--yaw-deg", self.placement.yaw_deg, MAX_ANGLE_DEG, "°"),
        ] {
            at_most(flag, v, max, unit)?;
        }
        if self.init_error_deg > 180.0 {
            return Err(Error::invalid(
                "--init-error-deg",
                format!("must be <= 180, got {}", self.init_error_deg),
            ));
        }
        for (flag, v) in [
            ("--tilt-deg", self.motion.tilt_deg),
            ("--slide-mm", self.motion.slide_mm),
            ("--lift-mm", self.motion.lift_mm),
            ("--normal-offset-mm", self.placement.normal_offset_m),
            ("--finger-offset-mm", self.placement.finger_offset_m),
            ("--width-offset-mm", self.placement.width_offset_m),
            ("--yaw-deg", self.placement.yaw_deg),
            ("--motion-period", self.motion.period_s),
        ] {
            if !v.is_finite() {
                return Err(Error::invalid(flag, format!("must be finite, got {v}")));
            }
        }
        if self.motion.period_s <= 0.0 {
            return Err(Error::invalid(
                "--motion-period",
                format!("must be a period > 0 s, got {}", self.motion.period_s),
            ));
        }
        Ok(())
    }

    /// The removal time, the convergence threshold and the faults' fractions.
    fn validate_fractions(&self) -> Result<()> {
        if !(self.removal_fraction > 0.0 && self.removal_fraction < 1.0) {
            return Err(Error::invalid(
                "--removal-at",
                format!(
                    "must be a fraction of the run strictly between 0 and 1, got {}",
                    self.removal_fraction
                ),
            ));
        }
        if !(self.convergence_threshold_m.is_finite() && self.convergence_threshold_m > 0.0) {
            return Err(Error::invalid(
                "convergence_threshold_m",
                format!("must be > 0, got {}", self.convergence_threshold_m),
            ));
        }
        for (flag, value, max) in [
            ("--tactile-flip", self.faults.tactile_flip_probability, 1.0),
            ("--dropouts", self.faults.dropout_fraction, 0.9),
            ("--timing-jitter", self.faults.timing_jitter, 0.45),
        ] {
            if !(value.is_finite() && (0.0..=max).contains(&value)) {
                return Err(Error::invalid(
                    flag,
                    format!("must be a fraction in [0, {max}], got {value}"),
                ));
            }
        }
        Ok(())
    }

    /// The least run length that holds every phase of a physics scenario, seconds (0 for a
    /// scripted one).
    pub fn physics_seconds(&self) -> f32 {
        if self.scenario.is_physics() {
            Timeline::new(self.scenario, &self.physics.phases).end
        } else {
            0.0
        }
    }

    fn validate_physics(&self) -> Result<()> {
        self.physics.validate()?;
        for (flag, v) in [
            ("--init-error-mm", self.init_error_mm),
            ("--init-error-deg", self.init_error_deg),
        ] {
            if v != 0.0 {
                return Err(Error::invalid(
                    flag,
                    format!(
                        "{v}: scenario {} starts the tracker from vision's guess of the object on the table; set its error with --vision-error-mm / --vision-error-deg",
                        self.scenario.name()
                    ),
                ));
            }
        }
        // The physics record is taken at the nominal instants and its events are step
        // indices: dropped or moved measurements are not simulated for it (tactile flips are).
        for (flag, v) in [
            ("--dropouts", self.faults.dropout_fraction),
            ("--timing-jitter", self.faults.timing_jitter),
        ] {
            if v != 0.0 {
                return Err(Error::invalid(
                    flag,
                    format!(
                        "{v}: not simulated with the physics truth of scenario {}",
                        self.scenario.name()
                    ),
                ));
            }
        }
        let needed = self.physics_seconds();
        if self.seconds < needed {
            return Err(Error::invalid(
                "--seconds",
                format!(
                    "scenario {} needs at least {needed:.1} s for its phases, got {} s",
                    self.scenario.name(),
                    self.seconds
                ),
            ));
        }
        Ok(())
    }
}
