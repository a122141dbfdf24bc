//! Facts: what is known of the object's pose besides the hand's links and tactile sensors,
//! each a per-particle log-likelihood term added to the weighed log-weights before the
//! estimate and the resampling (issue 27).
//!
//! A [`Fact`] is evaluated on the CPU over every particle and the kept estimate (slot N) right
//! after the weighing, so it enters the reported `log_likelihood`, the best particle's, the
//! plausibility threshold, the ESS and the resampling exactly as the link and sensor terms do.
//! On the GPU backend this costs no transfer of its own: the log-weights and pairs are read
//! back every step anyway (the resampling and the estimate run on the host); a fact costs its
//! own evaluation, `(N + 1)` calls per step.
//!
//! Two kinds are added to a [`Tracker`](super::Tracker):
//!
//! - standing facts ([`Tracker::add_fact`](super::Tracker::add_fact)), evaluated every step
//!   at the step's time: a table plane, a workspace box, a known orientation;
//! - camera frames ([`Tracker::observe_pose`](super::Tracker::observe_pose)): a measured pose
//!   with its covariance, frame and stamp, applied once, at the next step, to the particles'
//!   poses *at its stamp* (a late frame is applied where the cloud was when the picture was
//!   taken: the tracker keeps a history of the cloud, at least [`DEFAULT_HISTORY_S`], carried
//!   through every resampling by ancestor index). A frame is rejected when it falls outside
//!   the cloud's χ²(6) 99.9 % gate ([`VISION_GATE_CHI2_6`]) or when it puts the object inside
//!   a link (deeper than [`LINK_GATE_SIGMAS`] of its own position σ): the links contradict it.
//!
//! The pose error of a frame is `[c − c_z, log(R_z⁻¹ R)]`: the object centroid's offset in
//! the world (metres) and the rotation vector in the measured frame (radians); a covariance is
//! given in that order.
//!
//! A user fact, "the object rests on a known table plane" (its base point, in the object
//! frame, lies on the plane z = 0.75 m within 2 mm):
//!
//! ```
//! use inhand::filter::fact::{Fact, FactContext};
//! use inhand::pose::Pose;
//! use glam::Vec3;
//!
//! struct RestsOnTable {
//!     base_in_object: Vec3,
//!     table_z: f32,
//!     sigma_m: f32,
//! }
//!
//! impl Fact for RestsOnTable {
//!     fn name(&self) -> &str {
//!         "rests-on-table"
//!     }
//!     fn log_likelihood(&self, object_world: &Pose, _context: &FactContext<'_>) -> f32 {
//!         let height = object_world.transform_point(self.base_in_object).z - self.table_z;
//!         -0.5 * (height / self.sigma_m).powi(2)
//!     }
//! }
//!
//! let fact = RestsOnTable { base_in_object: Vec3::ZERO, table_z: 0.75, sigma_m: 0.002 };
//! let context = FactContext { t: 0.0, link_poses_world: &[], centroid: Vec3::ZERO };
//! let on = Pose::from_translation(Vec3::new(0.4, 0.0, 0.75));
//! let above = Pose::from_translation(Vec3::new(0.4, 0.0, 0.76));
//! assert_eq!(fact.log_likelihood(&on, &context), 0.0);
//! assert!(fact.log_likelihood(&above, &context) < -10.0);
//! // With a tracker: `tracker.add_fact(Box::new(fact))`; every later step weighs it.
//! ```

use glam::Vec3;
use nalgebra::{Matrix6, Vector6};
use serde::{Deserialize, Serialize};

use crate::pose::Pose;
use crate::{Error, Result};

/// The 99.9 % quantile of χ²(6): a frame whose Mahalanobis distance² to the cloud (its
/// covariance plus the frame's) exceeds it is rejected.
pub const VISION_GATE_CHI2_6: f64 = 22.4577;

/// A frame that puts a link deeper into the object than this many of its own largest
/// position σ is contradicted by the links and rejected.
pub const LINK_GATE_SIGMAS: f32 = 2.0;

/// The cloud history kept once a camera frame has been given, seconds (a frame later than
/// this is rejected as too late; [`crate::filter::Tracker::set_fact_history`] changes it).
pub const DEFAULT_HISTORY_S: f64 = 0.5;

/// What a fact sees besides the pose it weighs.
#[derive(Clone, Copy, Debug)]
pub struct FactContext<'a> {
    /// The time the fact is evaluated at, seconds (a frame's stamp; a standing fact's step).
    pub t: f64,
    /// The hand's link poses in the world at that time (`HandModel::links` order).
    pub link_poses_world: &'a [Pose],
    /// The object's volume centroid in its own frame.
    pub centroid: Vec3,
}

/// A per-particle log-likelihood term (natural log, 0 for a perfect fit, never +∞); module
/// docs have an example.
pub trait Fact: Send {
    /// A short name, for reports and errors.
    fn name(&self) -> &str;

    /// The term of the object pose `object_world` (`T_WO`).
    fn log_likelihood(&self, object_world: &Pose, context: &FactContext<'_>) -> f32;
}

/// A camera frame: the object pose a pose estimator measured, with its covariance, the frame
/// it is expressed in and the time the picture was taken.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseObservation {
    /// When the picture was taken, seconds on the measurements' clock (before the step it is
    /// given to: a late frame).
    pub stamp: f64,
    /// The measured object pose `T_WO` in the tracker's world.
    pub pose: Pose,
    /// Covariance of the error `[c − c_z (m), log(R_z⁻¹ R) (rad)]` (module docs), row-major.
    pub covariance: [[f32; 6]; 6],
    /// The frame the pose was given in before it was brought into the world (for reports).
    pub frame: String,
}

impl PoseObservation {
    /// A frame with independent per-axis σ: `sigma_m` on each position axis, `sigma_rad` on
    /// each rotation axis.
    pub fn isotropic(stamp: f64, pose: Pose, sigma_m: f32, sigma_rad: f32, frame: &str) -> Self {
        let mut covariance = [[0.0f32; 6]; 6];
        for (k, row) in covariance.iter_mut().enumerate() {
            row[k] = if k < 3 { sigma_m } else { sigma_rad }.powi(2);
        }
        PoseObservation {
            stamp,
            pose,
            covariance,
            frame: frame.to_string(),
        }
    }

    /// The inverse of the covariance; errors: a non-finite stamp or pose, a covariance that
    /// is not symmetric positive definite.
    pub fn information(&self) -> Result<Matrix6<f64>> {
        let p = &self.pose;
        if !self.stamp.is_finite() || !p.translation.is_finite() || !p.rotation.is_finite() {
            return Err(Error::invalid(
                "vision frame",
                format!("stamp {} or pose not finite", self.stamp),
            ));
        }
        let c = to_matrix(&self.covariance);
        let symmetric = (c - c.transpose()).abs().max() <= 1e-9 * c.abs().max().max(1e-30);
        match c.cholesky().filter(|_| symmetric) {
            Some(ch) => Ok(ch.inverse()),
            None => Err(Error::invalid(
                "vision frame",
                "covariance is not symmetric positive definite",
            )),
        }
    }

    /// The largest position σ of the covariance, metres.
    pub fn max_position_sigma(&self) -> f32 {
        (0..3)
            .map(|k| self.covariance[k][k].max(0.0).sqrt())
            .fold(0.0, f32::max)
    }
}

/// Why a frame was not applied.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rejection {
    /// Outside the cloud's χ²(6) 99.9 % gate (its Mahalanobis distance²).
    Gate(f64),
    /// It puts the object inside this link, this deep (metres, negative).
    Link(String, f32),
    /// Older than the cloud history (seconds before the step).
    TooLate(f64),
}

/// What became of one camera frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameVerdict {
    /// The frame's stamp.
    pub stamp: f64,
    /// Its Mahalanobis distance² to the cloud at the stamp (its covariance plus the frame's).
    pub mahalanobis2: f64,
    /// `None`: applied.
    pub rejection: Option<Rejection>,
}

/// The error of `pose` against the `reference` pose: `[c − c_ref (m), log(R_ref⁻¹ R) (rad)]`
/// with `c` the world position of the object's `centroid`.
pub fn pose_error(pose: &Pose, reference: &Pose, centroid: Vec3) -> Vector6<f64> {
    let dc = pose.transform_point(centroid) - reference.transform_point(centroid);
    let mut dq = reference.rotation.inverse() * pose.rotation;
    if dq.w < 0.0 {
        dq = -dq;
    }
    let w = dq.to_scaled_axis();
    Vector6::new(
        f64::from(dc.x),
        f64::from(dc.y),
        f64::from(dc.z),
        f64::from(w.x),
        f64::from(w.y),
        f64::from(w.z),
    )
}

/// A row-major 6 × 6 as an nalgebra matrix.
pub fn to_matrix(m: &[[f32; 6]; 6]) -> Matrix6<f64> {
    Matrix6::from_fn(|r, c| f64::from(m[r][c]))
}
