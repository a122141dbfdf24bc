//! Joint-offset self-calibration (beyond the paper; its section V names it as the next step):
//! an estimate of each actuated joint's constant offset ("DC offset", an encoder or
//! calibration bias), so that the tracker weighs the fingers where they are, not where the
//! biased encoders say.
//!
//! # Why
//! A constant joint bias moves every link by the same few millimetres at every step. The
//! filter counts each step's measurement as new evidence, so after a second or two it sits at
//! the pose that best fits the biased fingers (a bottle turned several degrees about the palm
//! normal by a 2° bias), not at the pose vision gave it, although the bias adds no information
//! after the first step. Estimating the bias once and then weighing corrected joints keeps the
//! evidence of the fingers' *motion* (which a constant bias does not distort) and stops the
//! pull of their biased *positions*.
//!
//! # How
//! A Kalman filter over the offset vector `b` (one entry per actuated joint, prior
//! `N(0, σ_b² I)`, constant). The tracker weighs with `q_meas − b̂`. While every cloud so far
//! has converged (position and rotation spread below the gates, the initial spread of a
//! single hypothesis first) on a plausible estimate, each step first takes the predicted kept
//! estimate as the object pose and updates the offsets from every contact of the new
//! measurement, then weighs with the newly corrected joints. A row per contact:
//! - an active sensor: its closest sample should lie on the surface (distance 0);
//! - a penetrating link: its deepest sample should lie on the surface (distance 0);
//!
//! both with σ = `contact_sigma_m`.
//!
//! `∂d/∂b = −∂d/∂q` by finite differences of forward kinematics at the sample (the sample
//! fixed, the distance exact from the object's distance field). The rows' noise is their σ
//! times `√correlation_steps` after the first update: the residual of a constant bias is the
//! same at every step, so a repeated step is worth `1/correlation_steps` of an independent
//! measurement, which keeps the offsets from locking onto whatever the pose was then. Each
//! update is an iterated EKF (the closest samples move with the offsets).
//!
//! # When it cannot help
//! The offsets are only observable against a pose that does not come from the same biased
//! joints: the initial guess (vision) when it is confident. Offsets fitted to a pose the
//! filter found from the biased fingers would be circular (pose and offsets trade off), so
//! once a cloud has not converged (an uncertain guess, a recovery) the offsets stay as they
//! are: from a 10 mm / 10° guess the tracker behaves as without them. Contacts that slip on
//! the object also read as offsets; `max_updates` stops the updates after a count.

use glam::Vec3;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::particles::Spread;
use crate::distance::pair_distance;
use crate::hand::HandModel;
use crate::pose::Pose;
use crate::weigh::{PairDistance, SetKind, WeighScene};
use crate::{Error, Result};

/// Finite-difference step of the joint Jacobian, radians (or metres for a prismatic joint).
const FD_STEP: f32 = 1e-4;

/// Settings of the joint-offset estimate ([`super::TrackerConfig::joint_offsets`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointOffsetConfig {
    /// Prior σ_b of every joint's constant offset, radians (metres for prismatic joints): the
    /// hand's expected calibration accuracy. Default 0.035 (2°).
    pub sigma: f32,
    /// How many steps one step's residuals are worth 1 of: each row's noise is its σ times
    /// the square root of this. Default 20 (1 s at 20 Hz).
    pub correlation_steps: f32,
    /// The offsets update only while the cloud's largest position σ is below this, metres.
    /// Default 0.002.
    pub converged_position_m: f32,
    /// ... and its largest rotation σ below this, radians. Default 0.035 (2°).
    pub converged_rotation_rad: f32,
    /// Updates after which the offsets stay as they are (0: never stop). Default 0.
    pub max_updates: u32,
    /// σ of a contact row, metres: how close to the surface a touching sample lies, on the
    /// scale of the tactile threshold. Default 0.0005 (a sensor that fires within 1 mm of
    /// the surface; a link that must not be inside it at all). Tighter than the measurement
    /// model's σ_s and σ_l on purpose: those are wide so that biased joints still leave
    /// plausible poses, which is what the offsets remove; with them the first update left
    /// 0.3-0.8 mm of a 3σ bias's 1-6 mm at the bundled grasp, and the filter followed the
    /// rest (2° bias, 50 runs: 0.28° RMS with them, 0.08° with 0.5 mm).
    pub contact_sigma_m: f32,
}

impl Default for JointOffsetConfig {
    fn default() -> Self {
        Self {
            sigma: 0.035,
            correlation_steps: 20.0,
            converged_position_m: 0.002,
            converged_rotation_rad: 0.035,
            max_updates: 0,
            contact_sigma_m: 0.0005,
        }
    }
}

impl JointOffsetConfig {
    /// Checks every field; the error names it (prefixed `joint_offsets.`).
    pub fn validate(&self) -> Result<()> {
        for (field, value) in [
            ("joint_offsets.sigma", self.sigma),
            ("joint_offsets.contact_sigma_m", self.contact_sigma_m),
            (
                "joint_offsets.converged_position_m",
                self.converged_position_m,
            ),
            (
                "joint_offsets.converged_rotation_rad",
                self.converged_rotation_rad,
            ),
        ] {
            if !(value.is_finite() && value > 0.0 && value <= 1.0) {
                return Err(Error::invalid(
                    field,
                    format!("must be a positive number of at most 1 (rad or m), got {value}"),
                ));
            }
        }
        if !(self.correlation_steps.is_finite() && (1.0..=1e6).contains(&self.correlation_steps)) {
            return Err(Error::invalid(
                "joint_offsets.correlation_steps",
                format!("must be in [1, 1e6], got {}", self.correlation_steps),
            ));
        }
        Ok(())
    }
}

/// What one update looks at: the step's measurement and a pose of the object taken as known.
pub struct OffsetEvidence<'a> {
    /// The hand.
    pub hand: &'a HandModel,
    /// The weighing scene (sample sets, distance field).
    pub scene: &'a WeighScene,
    /// The palm pose of the step.
    pub palm_world: &'a Pose,
    /// The measured joints (uncorrected).
    pub joints_measured: &'a [f32],
    /// Active flag per sensor set.
    pub active_sensors: &'a [bool],
    /// The object pose taken as known (the tracker's predicted kept estimate).
    pub object_world: &'a Pose,
}

/// One residual row: a set's sample that should lie on the surface.
struct Row {
    link: usize,
    point_link: Vec3,
}

/// The offset estimate: mean `b̂` and covariance.
#[derive(Clone, Debug)]
pub struct JointOffsetEstimator {
    config: JointOffsetConfig,
    mean: DVector<f64>,
    covariance: DMatrix<f64>,
    updates: usize,
}

impl JointOffsetEstimator {
    /// The prior: zero offsets, σ_b on each of the `dof` actuated joints.
    pub fn new(config: JointOffsetConfig, dof: usize) -> Self {
        let var = f64::from(config.sigma).powi(2);
        Self {
            config,
            mean: DVector::zeros(dof),
            covariance: DMatrix::identity(dof, dof) * var,
            updates: 0,
        }
    }

    /// The estimated offsets `b̂` (documented joint order), to subtract from measured joints.
    pub fn offsets(&self) -> Vec<f32> {
        self.mean.iter().map(|&v| v as f32).collect()
    }

    /// The standard deviation of each offset.
    pub fn sigmas(&self) -> Vec<f32> {
        (0..self.mean.len())
            .map(|i| self.covariance[(i, i)].max(0.0).sqrt() as f32)
            .collect()
    }

    /// Number of updates that had at least one row.
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// `q_meas − b̂`, clamped into the joint limits (a corrected joint must stay a valid one).
    pub fn corrected(&self, hand: &HandModel, joints_measured: &[f32]) -> Vec<f32> {
        corrected_by(hand, joints_measured, &self.mean)
    }

    /// Whether a cloud with this covariance (`[v, ω]`, tangent) is converged enough to update.
    pub fn cloud_converged(&self, covariance: &[[f32; 6]; 6]) -> bool {
        let max_var = |range: std::ops::Range<usize>| {
            range
                .map(|i| covariance[i][i])
                .fold(0.0f32, |a, b| a.max(b))
        };
        max_var(0..3).sqrt() <= self.config.converged_position_m
            && max_var(3..6).sqrt() <= self.config.converged_rotation_rad
    }

    /// One iterated Kalman update from the evidence ([`UPDATE_ITERATIONS`] relinearisations:
    /// the closest samples and the normals change with the offsets); returns the number of
    /// rows of the last iteration (0: nothing touched, the offsets are unchanged).
    pub fn update(&mut self, e: &OffsetEvidence<'_>) -> Result<usize> {
        if self.config.max_updates > 0 && self.updates >= self.config.max_updates as usize {
            return Ok(0);
        }
        let dof = self.mean.len();
        // The first update is a measurement of its own; later ones repeat the same bias.
        let inflation = if self.updates == 0 {
            1.0
        } else {
            f64::from(self.config.correlation_steps)
        };
        let variance = f64::from(self.config.contact_sigma_m).powi(2) * inflation;
        let mut iterate = self.mean.clone();
        let mut last = None;
        for _ in 0..UPDATE_ITERATIONS {
            let q = corrected_by(e.hand, e.joints_measured, &iterate);
            let link_poses = e.hand.link_poses_world(e.palm_world, &q)?;
            let rows = contact_rows(e, &link_poses);
            if rows.is_empty() {
                break;
            }
            let (d, h) = linearise(e, &rows, &q)?;
            // Observation of b: its effect on the distances is C = −H, and every row should
            // read 0 (the sample on the surface). Iterated EKF: linearised at the iterate,
            // the update starts from the prior mean.
            let c = -h;
            let innovation = DVector::from_iterator(rows.len(), d.iter().map(|&v| -f64::from(v)))
                - &c * (&self.mean - &iterate);
            let noise = DMatrix::from_diagonal(&DVector::from_iterator(
                rows.len(),
                rows.iter().map(|_| variance),
            ));
            let pc = &self.covariance * c.transpose();
            let Some(s_inv) = (&c * &pc + noise).try_inverse() else {
                break;
            };
            let gain = &pc * s_inv;
            iterate = &self.mean + &gain * innovation;
            last = Some((gain, c, rows.len()));
        }
        let Some((gain, c, rows)) = last else {
            return Ok(0);
        };
        let identity = DMatrix::<f64>::identity(dof, dof);
        let covariance = (&identity - &gain * &c) * &self.covariance;
        // Keep it symmetric against rounding.
        let covariance = (&covariance + covariance.transpose()) * 0.5;
        if iterate
            .iter()
            .chain(covariance.iter())
            .any(|v| !v.is_finite())
        {
            return Ok(0);
        }
        self.mean = iterate;
        self.covariance = covariance;
        self.updates += 1;
        Ok(rows)
    }
}

/// Iterations of the iterated Kalman update.
pub const UPDATE_ITERATIONS: usize = 3;

/// `q − b`, clamped into the joint limits.
fn corrected_by(hand: &HandModel, joints_measured: &[f32], offsets: &DVector<f64>) -> Vec<f32> {
    let q: Vec<f32> = joints_measured
        .iter()
        .enumerate()
        .map(|(i, &v)| v - offsets.get(i).copied().unwrap_or(0.0) as f32)
        .collect();
    hand.clamp_to_limits(&q)
}

/// The rows' distances at the joints `q` and their Jacobian `∂d/∂q` (finite differences of
/// forward kinematics, each row's sample fixed).
fn linearise(e: &OffsetEvidence<'_>, rows: &[Row], q: &[f32]) -> Result<(Vec<f32>, DMatrix<f64>)> {
    let to_object = e.object_world.inverse();
    let distance_at = |poses: &[Pose], row: &Row| -> f32 {
        let world = poses[row.link].transform_point(row.point_link);
        e.scene
            .field
            .signed_distance(to_object.transform_point(world))
    };
    let base = e.hand.link_poses_world(e.palm_world, q)?;
    let d: Vec<f32> = rows.iter().map(|r| distance_at(&base, r)).collect();
    if d.iter().any(|v| !v.is_finite()) {
        return Err(Error::invalid(
            "joint_offsets",
            "a contact sample has no finite distance to the object",
        ));
    }
    let limits = e.hand.joint_limits();
    let mut h = DMatrix::<f64>::zeros(rows.len(), q.len());
    for k in 0..q.len() {
        let mut moved = q.to_vec();
        let step = if moved[k] + FD_STEP <= limits[k].1 {
            FD_STEP
        } else {
            -FD_STEP
        };
        moved[k] += step;
        let poses = e.hand.link_poses_world(e.palm_world, &moved)?;
        for (r, row) in rows.iter().enumerate() {
            h[(r, k)] = f64::from(distance_at(&poses, row) - d[r]) / f64::from(step);
        }
    }
    Ok((d, h))
}

/// The rows of the evidence: active sensors at their closest sample, penetrating links at
/// their deepest sample (from the pair distances at the evidence's object pose).
fn contact_rows(e: &OffsetEvidence<'_>, link_poses_world: &[Pose]) -> Vec<Row> {
    let scene = e.scene;
    let links = scene.sets.len() - e.active_sensors.len();
    let to_object = e.object_world.inverse();
    scene
        .sets
        .iter()
        .enumerate()
        .filter_map(|(j, set)| {
            if set.kind == SetKind::Sensor && !e.active_sensors[j - links] {
                return None;
            }
            let link_to_object = to_object * link_poses_world[set.link];
            let pair = pair_distance(&scene.field, &link_to_object, set, scene.params.d_max);
            let usable = pair.sample_index != PairDistance::NO_SAMPLE
                && (set.kind == SetKind::Sensor || pair.distance < 0.0);
            usable.then(|| Row {
                link: set.link,
                point_link: set.points[pair.sample_index as usize],
            })
        })
        .collect()
}

/// The diagonal covariance (`[v, ω]`) of a spread, for [`JointOffsetEstimator::cloud_converged`].
pub fn spread_covariance(spread: &Spread) -> [[f32; 6]; 6] {
    let mut c = [[0.0f32; 6]; 6];
    match spread {
        Spread::PerAxis {
            position_m,
            rotation_rad,
        } => {
            for i in 0..3 {
                c[i][i] = position_m[i] * position_m[i];
                c[i + 3][i + 3] = rotation_rad[i] * rotation_rad[i];
            }
        }
        Spread::Covariance(full) => {
            for (i, row) in full.iter().enumerate() {
                c[i][i] = row[i] as f32;
            }
        }
    }
    c
}
