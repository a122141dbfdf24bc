//! The particle filter (paper II, III): initial cloud, prediction, weighing, estimate,
//! resampling, behind [`Tracker::new`] and [`Tracker::step`].
//!
//! - [`config`]: [`TrackerConfig`] with documented defaults and validation;
//! - [`particles`]: the initial cloud (several weighted hypotheses) and pose perturbations;
//! - [`predict`]: the [`Predictor`] trait and the grasp-matrix, static and given-motion models,
//!   with [`groups`] (particles with equal contact lists, which share one grasp solve);
//! - [`grasp`]: the grasp matrix and its SVD pseudo-inverse;
//! - [`resample`]: systematic SIR;
//! - [`fact`]: the [`Fact`] trait (per-particle terms users add) and camera frames
//!   ([`PoseObservation`]), applied at their stamp (issue 27);
//! - [`estimate`]: the reported [`Estimate`], hysteresis, mean, covariance, ESS;
//! - [`measurement`]: the input [`Measurement`];
//! - [`joints`]: the joint readings' noise model and their Kalman filter (beyond the paper);
//! - [`memory`]: the memory a tracker needs, checked before it is allocated;
//! - [`offsets`]: joint-offset self-calibration (beyond the paper);
//! - [`uncertainty`]: each sample set's position σ from the joints' σ (beyond the paper);
//! - [`backend`]: the weighing backend choice;
//! - [`timing`]: where the time of a step goes, per phase;
//! - [`tracker`]: the loop, a flat list of phase calls;
//! - `step`: the phases of a step, one file each, and the state they work on (private).
//!
//! Tests: `tests/cpu/filter.rs` (CPU backends) and `tests/gpu/tracking.rs` (GPU backend).

pub mod backend;
pub mod config;
pub mod estimate;
pub mod fact;
pub mod grasp;
pub mod joints;
pub mod measurement;
pub mod memory;
pub mod offsets;
pub mod particles;
pub mod predict;
pub mod resample;
mod step;
pub mod timing;
pub mod tracker;
pub mod uncertainty;

pub use backend::BackendChoice;
pub use config::{EstimateMode, NoiseScaling, ProcessNoise, TrackerConfig};
pub use estimate::Estimate;
pub use fact::{Fact, FactContext, FrameVerdict, PoseObservation, Rejection};
pub use grasp::{CentredTwist, ContactMotion, GraspSolver};
pub use joints::{JointFilter, JointNoiseConfig};
pub use measurement::{JointReading, Measurement};
pub use memory::MemoryEstimate;
pub use offsets::{JointOffsetConfig, JointOffsetEstimator};
pub use particles::{InitialGuess, ParticleCloud, Spread};
pub use predict::groups;
pub use predict::{
    GivenMotionPredictor, GraspMatrixPredictor, PredictContext, Predictor, StaticPredictor,
};
pub use resample::{resample_systematic, ResamplePolicy, Resampled};
pub use timing::{Phase, StepTimes};
pub use tracker::Tracker;
