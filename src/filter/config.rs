//! The tracker's parameters, with documented defaults and [`TrackerConfig::validate`].

use serde::{Deserialize, Serialize};

use super::grasp::GraspSolver;
use super::joints::JointNoiseConfig;
use super::offsets::JointOffsetConfig;
use super::particles::{
    InitialGuess, Spread, SpreadSampler, MAX_SPREAD_POSITION_M, MAX_SPREAD_ROTATION_RAD,
};
use super::resample::ResamplePolicy;
use crate::model::ModelParams;
use crate::pose::Pose;
use crate::{Error, Result};

/// The largest particle count accepted: pair indices (`(N + 1) × sets`) must fit the GPU's
/// 32-bit indices with room for 200 sample sets.
pub const MAX_PARTICLES: usize = (u32::MAX as usize) / 256;

/// How the process noise scales with the time step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum NoiseScaling {
    /// The σ are per filter step, whatever its duration.
    PerStep,
    /// The σ are per √second (a random walk): each step uses `σ · √dt`.
    PerSqrtSecond,
}

/// Gaussian noise added to every particle after its prediction (object frame, about the
/// centroid, as in [`super::particles`]); it keeps the cloud exploring the directions the
/// prediction cannot see (paper III.E: the prediction "reduces" the needed spread, it does
/// not remove it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProcessNoise {
    /// Position σ, metres (per step or per √s).
    pub position_m: f32,
    /// Rotation σ, radians (per step or per √s).
    pub rotation_rad: f32,
    /// Per step or per √second.
    pub scaling: NoiseScaling,
    /// Fraction of its offset from the tracked estimate that every particle loses per step
    /// before its noise (beyond the paper: 0 is its random walk). A random walk lets the
    /// cloud spread without bound along the directions no contact constrains, and where one
    /// side is blocked (a finger on one end) it drifts away from the block; pulled back by
    /// this fraction the cloud's spread there settles at `σ / √(2·reversion)`.
    pub reversion: f32,
}

impl Default for ProcessNoise {
    /// 0.5 mm and 0.005 rad per step, reversion 0.05.
    fn default() -> Self {
        Self {
            position_m: 0.0005,
            rotation_rad: 0.005,
            scaling: NoiseScaling::PerStep,
            reversion: 0.05,
        }
    }
}

impl ProcessNoise {
    /// The spread for a step of `dt` seconds. Per √second, a long gap between two
    /// measurements saturates at [`MAX_SPREAD_POSITION_M`] and [`MAX_SPREAD_ROTATION_RAD`]
    /// (the widest spreads accepted), so no gap can make the noise infinite.
    pub fn spread(&self, dt: f64) -> Spread {
        let f = match self.scaling {
            NoiseScaling::PerStep => 1.0,
            NoiseScaling::PerSqrtSecond => dt.max(0.0).sqrt(),
        };
        let scaled = |sigma: f32, max: f32| (f64::from(sigma) * f).min(f64::from(max)) as f32;
        Spread::isotropic(
            scaled(self.position_m, MAX_SPREAD_POSITION_M),
            scaled(self.rotation_rad, MAX_SPREAD_ROTATION_RAD),
        )
    }
}

/// How the reported pose is inferred from the cloud (paper III.C).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EstimateMode {
    /// The paper's: the particle of highest log-likelihood, kept (and moved by its own
    /// prediction) unless a new best beats it by [`TrackerConfig::hysteresis_margin`].
    Best,
    /// The paper's rule decides when the estimate moves (the kept pose unless the best
    /// particle beats it by [`TrackerConfig::hysteresis_margin`]); when it does, it moves to
    /// the weighted mean of the particles within [`TrackerConfig::mode_radius_m`] /
    /// [`TrackerConfig::mode_radius_rad`] of the best one (beyond the paper), the mean of
    /// that particle's mode: with noisy joints the best particle is the one that fits this
    /// step's noise best, and a second hypothesis farther away does not pull the mode's mean
    /// (which the plain mean would). Measured (bundled hand and bottle, 10 s, 1 run; ADD-S
    /// best / this / the mode mean reported at every step): perfect joints 0.51 / 0.61 /
    /// 0.39 mm, 1° joint noise 0.94 / 1.07 / 0.76 mm; but the mean at every step follows a
    /// posterior that the model's errors bias where nothing beats the kept pose (Allegro
    /// pinching the cracker box, ±1° tilt: 0.04 / 0.04 / 1.02 mm, the guess held 0.29 mm),
    /// and on 30 cells of `inhand evaluate` this mode had the lower median ratio (0.60 vs
    /// 0.67) and fewer false alarms (7 vs 10 steps). A tracked estimate corrected only along
    /// the directions each measurement informs (a Kalman-style update from the cloud's
    /// moments) was worse than both (0.71 / 1.54 / 0.64 mm) and was removed.
    ModeMean,
}

/// Everything the tracker needs besides the hand, the object and the backend. Fields missing
/// from a serialised config take their defaults; a field it does not know is an error
/// ([`TrackerConfig::from_json`]), so a misspelt one is never silently ignored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerConfig {
    /// Number of particles N, constant over the run. Default 1000, the one default of
    /// `simulate`, `evaluate`, `track`, `bench --step` and the Python binding: acquisition
    /// (vision's guess 15 mm / 10° off) is a search that 200 particles lose and that a
    /// count near real time on two CPU cores finds (docs/evaluate.md, "The particle count").
    pub particles: usize,
    /// Seed of every random draw (initial cloud, process noise, resampling, recovery).
    /// Same seed + CPU backend ⇒ bit-identical estimates. Default 0.
    pub seed: u64,
    /// The initial guess (paper III.A). Default: the world origin with σ 5 mm / 0.1 rad;
    /// set it from your vision system.
    pub init: InitialGuess,
    /// The measurement model (σ_l, σ_s, d_max). Default [`ModelParams::default`].
    pub model: ModelParams,
    /// δ_contact: a link pair closer than this (metres; penetrations included) is a sticking
    /// contact for the grasp-matrix prediction. Default 2 mm.
    pub contact_distance: f32,
    /// Drop link contacts that move away from the object (see [`super::predict`]): without
    /// it a palm backing off after a release drags the object along. Default true.
    pub unilateral_contacts: bool,
    /// Process noise. Default 0.5 mm and 0.005 rad per step.
    pub process_noise: ProcessNoise,
    /// How the reported pose is inferred. Default [`EstimateMode::ModeMean`].
    pub estimate: EstimateMode,
    /// With [`EstimateMode::Best`], the "update" fact: the reported pose moves to a new best
    /// particle only when its log-likelihood exceeds the kept estimate's by more than this
    /// (natural log). Default 1.0 (the new pose explains the measurement e ≈ 2.7 times
    /// better).
    pub hysteresis_margin: f32,
    /// With [`EstimateMode::ModeMean`], the mode's radius in position, metres. Default 0.005.
    pub mode_radius_m: f32,
    /// ... and in rotation angle, radians. Default 0.1 (5.7°).
    pub mode_radius_rad: f32,
    /// When to resample. Default [`ResamplePolicy::Always`] (paper III.D).
    pub resample: ResamplePolicy,
    /// A step is plausible when its best log-likelihood is at least this. Default −20: e.g.
    /// one link about 6 σ_l inside the object, or an active sensor 6 σ_s from the surface.
    pub implausible_threshold: f32,
    /// k: the estimate is flagged implausible (and the cloud recovers) after k consecutive
    /// implausible steps. Default 4: 0.2 s at 20 Hz. In the simulated grasp failure the best
    /// log-likelihood falls below the threshold one step after the removal (the fingers must
    /// first close into the estimated object), so k = 4 flags it 5 steps after the removal.
    pub implausible_steps: u32,
    /// Recovery: after k implausible steps the particles are re-drawn around the estimate with
    /// the initial spread times this factor (>= 1). Default 3.
    pub recovery_inflation: f32,
    /// The grasp-matrix solver (rank tolerance, refinement, sliding contacts). Default
    /// [`GraspSolver::default`].
    pub grasp: GraspSolver,
    /// How many penetrating links an [`super::Estimate`] lists at most. Default 5.
    pub reported_links: usize,
    /// Joint-offset self-calibration ([`super::offsets`]): `Some` estimates a constant
    /// offset per actuated joint and weighs the corrected joints. Default `None` (the joints
    /// are taken as measured, as in the paper).
    pub joint_offsets: Option<JointOffsetConfig>,
    /// The most memory the tracker may take, bytes: [`super::memory::MemoryEstimate`] of N
    /// and the scene is checked against it before anything large is allocated. Default `None`:
    /// the memory the operating system reports available (Linux: `MemAvailable`, the
    /// process's address-space limit and its cgroup's limit, whichever is least).
    pub memory_budget_bytes: Option<u64>,
    /// The joint readings' white noise and the filter that takes it out
    /// ([`super::joints`]). Default: σ = 0 (readings taken as exact, as in the paper).
    pub joint_noise: JointNoiseConfig,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        Self {
            particles: 1000,
            seed: 0,
            init: InitialGuess::single(Pose::IDENTITY, Spread::isotropic(0.005, 0.1)),
            model: ModelParams::default(),
            contact_distance: 0.002,
            unilateral_contacts: true,
            process_noise: ProcessNoise::default(),
            estimate: EstimateMode::ModeMean,
            hysteresis_margin: 1.0,
            mode_radius_m: 0.005,
            mode_radius_rad: 0.1,
            resample: ResamplePolicy::Always,
            implausible_threshold: -20.0,
            implausible_steps: 4,
            recovery_inflation: 3.0,
            grasp: GraspSolver::default(),
            reported_links: 5,
            joint_offsets: None,
            memory_budget_bytes: None,
            joint_noise: JointNoiseConfig::default(),
        }
    }
}

fn finite_nonneg(field: &str, value: f32, unit: &str) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            format!("{value} must be a finite value >= 0 ({unit})"),
        ))
    }
}

/// Most Gauss-Newton refinements per prediction ([`GraspSolver::refine_iterations`]).
pub const MAX_REFINE_ITERATIONS: u32 = 100;

impl TrackerConfig {
    /// A configuration from JSON: any subset of the fields, the rest at their defaults.
    /// `source` names the text in errors (a file name).
    ///
    /// # Errors
    /// [`Error::InvalidInput`] naming `source`, the line and the column: malformed JSON, a
    /// value of the wrong type, or a field that does not exist (at any depth; the message
    /// names it and lists the fields that do). The values are not checked here: see
    /// [`TrackerConfig::validate`].
    pub fn from_json(source: &str, text: &str) -> Result<TrackerConfig> {
        serde_json::from_str(text).map_err(|e| {
            Error::invalid(
                format!("{source}:{}:{}", e.line(), e.column()),
                e.to_string(),
            )
        })
    }

    /// [`TrackerConfig::from_json`] of a file (a regular file of at most
    /// [`crate::limits::MAX_CONFIG_FILE_BYTES`]), then [`TrackerConfig::validate`].
    ///
    /// # Errors
    /// Those of reading the file, of [`TrackerConfig::from_json`] and of
    /// [`TrackerConfig::validate`] (the field prefixed with the file name).
    pub fn from_json_file(path: &std::path::Path) -> Result<TrackerConfig> {
        let text = crate::limits::read_text(
            path,
            crate::limits::MAX_CONFIG_FILE_BYTES,
            "tracker configuration",
        )?;
        let source = path.display().to_string();
        let config = Self::from_json(&source, &text)?;
        config.validate().map_err(|e| match e {
            Error::InvalidInput { field, reason } => {
                Error::invalid(format!("{source}: {field}"), reason)
            }
            other => other,
        })?;
        Ok(config)
    }

    /// Checks every field; the error names the first offending one. Beyond each field's own
    /// range, values that would break later steps are refused here: spreads wider than
    /// [`MAX_SPREAD_POSITION_M`] / [`MAX_SPREAD_ROTATION_RAD`] (the initial one, its
    /// recovery inflation and the process noise), a contact distance beyond `model.d_max`,
    /// more than [`MAX_REFINE_ITERATIONS`] refinements.
    pub fn validate(&self) -> Result<()> {
        self.validate_particles()?;
        self.init.validate()?;
        self.validate_model()?;
        self.validate_process_noise()?;
        self.validate_estimate()?;
        self.validate_recovery()?;
        self.validate_grasp()?;
        // The process noise's sampler for a step of one second.
        SpreadSampler::new(&self.process_noise.spread(1.0), "process_noise")?;
        if let Some(offsets) = &self.joint_offsets {
            offsets.validate()?;
        }
        self.validate_memory_budget()?;
        self.joint_noise.validate()?;
        Ok(())
    }

    /// `particles`: at least 1, at most [`MAX_PARTICLES`].
    fn validate_particles(&self) -> Result<()> {
        if self.particles == 0 {
            return Err(Error::invalid(
                "particles",
                "0 particles cannot track anything: use at least 1 (default 500)",
            ));
        }
        if self.particles > MAX_PARTICLES {
            return Err(Error::invalid(
                "particles",
                format!(
                    "{} exceeds the maximum of {MAX_PARTICLES} (32-bit pair indices)",
                    self.particles
                ),
            ));
        }
        Ok(())
    }

    /// `model` (its fields prefixed with `model.`) and `contact_distance` within its `d_max`.
    fn validate_model(&self) -> Result<()> {
        self.model.validate().map_err(|e| match e {
            Error::InvalidInput { field, reason } => {
                Error::invalid(format!("model.{field}"), reason)
            }
            other => other,
        })?;
        finite_nonneg("contact_distance", self.contact_distance, "metres")?;
        if self.contact_distance > self.model.d_max {
            return Err(Error::invalid(
                "contact_distance",
                format!(
                    "{} m is beyond model.d_max = {} m: pair distances stop there",
                    self.contact_distance, self.model.d_max
                ),
            ));
        }
        Ok(())
    }

    /// `process_noise`: σ no wider than the widest spread, a reversion fraction in [0, 1).
    fn validate_process_noise(&self) -> Result<()> {
        for (field, value, max, unit) in [
            (
                "process_noise.position_m",
                self.process_noise.position_m,
                MAX_SPREAD_POSITION_M,
                "metres",
            ),
            (
                "process_noise.rotation_rad",
                self.process_noise.rotation_rad,
                MAX_SPREAD_ROTATION_RAD,
                "radians",
            ),
        ] {
            finite_nonneg(field, value, unit)?;
            if value > max {
                return Err(Error::invalid(
                    field,
                    format!("{value} {unit} is wider than the widest spread accepted, {max}"),
                ));
            }
        }
        if !(self.process_noise.reversion.is_finite()
            && (0.0..1.0).contains(&self.process_noise.reversion))
        {
            return Err(Error::invalid(
                "process_noise.reversion",
                format!(
                    "{} must be a fraction in [0, 1)",
                    self.process_noise.reversion
                ),
            ));
        }
        Ok(())
    }

    /// The estimate's and the plausibility's fields: `hysteresis_margin`, the mode radii,
    /// `resample`, `implausible_threshold`, `implausible_steps`.
    fn validate_estimate(&self) -> Result<()> {
        finite_nonneg(
            "hysteresis_margin",
            self.hysteresis_margin,
            "log-likelihood",
        )?;
        for (field, value) in [
            ("mode_radius_m", self.mode_radius_m),
            ("mode_radius_rad", self.mode_radius_rad),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::invalid(
                    field,
                    format!("{value} must be a positive finite radius"),
                ));
            }
        }
        if let ResamplePolicy::BelowEss(f) = self.resample {
            if !(f > 0.0 && f <= 1.0) {
                return Err(Error::invalid(
                    "resample",
                    format!("BelowEss({f}): the fraction of N must be in (0, 1]"),
                ));
            }
        }
        if !self.implausible_threshold.is_finite() {
            return Err(Error::invalid(
                "implausible_threshold",
                format!(
                    "{} must be a finite log-likelihood",
                    self.implausible_threshold
                ),
            ));
        }
        if self.implausible_steps == 0 {
            return Err(Error::invalid("implausible_steps", "must be at least 1"));
        }
        Ok(())
    }

    /// `recovery_inflation`, and the spread the recovery re-draws with.
    fn validate_recovery(&self) -> Result<()> {
        if !(self.recovery_inflation.is_finite() && self.recovery_inflation >= 1.0) {
            return Err(Error::invalid(
                "recovery_inflation",
                format!("{} must be finite and >= 1", self.recovery_inflation),
            ));
        }
        // The recovery re-draws with the initial spread times the inflation.
        SpreadSampler::new(
            &self.init.spread.scaled(self.recovery_inflation),
            "recovery_inflation (times init.spread)",
        )?;
        Ok(())
    }

    /// `grasp`: the solver's iterations, tolerance, tangential weight and slip speed.
    fn validate_grasp(&self) -> Result<()> {
        let g = &self.grasp;
        if g.refine_iterations > MAX_REFINE_ITERATIONS {
            return Err(Error::invalid(
                "grasp.refine_iterations",
                format!(
                    "{} exceeds the maximum of {MAX_REFINE_ITERATIONS}",
                    g.refine_iterations
                ),
            ));
        }
        if !(g.rank_tolerance.is_finite() && g.rank_tolerance >= 0.0 && g.rank_tolerance < 1.0) {
            return Err(Error::invalid(
                "grasp.rank_tolerance",
                format!("{} must be in [0, 1)", g.rank_tolerance),
            ));
        }
        if !(g.tangential_weight.is_finite() && (0.0..=1.0).contains(&g.tangential_weight)) {
            return Err(Error::invalid(
                "grasp.tangential_weight",
                format!("{} must be in [0, 1]", g.tangential_weight),
            ));
        }
        if !g.slip_speed_m_per_s.is_finite() || g.slip_speed_m_per_s < 0.0 {
            return Err(Error::invalid(
                "grasp.slip_speed_m_per_s",
                format!("{} must be >= 0 (m/s)", g.slip_speed_m_per_s),
            ));
        }
        Ok(())
    }

    /// `memory_budget_bytes`: not zero (`None`: the memory available).
    fn validate_memory_budget(&self) -> Result<()> {
        if self.memory_budget_bytes == Some(0) {
            return Err(Error::invalid(
                "memory_budget_bytes",
                "0 bytes hold no tracker: give a budget in bytes, or null for the memory available",
            ));
        }
        Ok(())
    }
}
