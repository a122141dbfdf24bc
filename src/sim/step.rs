//! One step of a tracked run as the run loop ([`super::run`]) hands it on: the estimate, its
//! errors and those of both baselines, and the true poses. Its own module, below the loop and
//! the phase figures ([`super::phases`]) that read it, so neither depends on the other.

use serde::Serialize;

use super::metrics::StepError;
use crate::pose::Pose;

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
    /// Errors of the "no filter" baseline (the initial guess held in the world).
    pub baseline_static: StepError,
    /// Errors of the "attached to the palm" baseline.
    pub baseline_palm: StepError,
    /// The true object pose in the world.
    pub truth: Pose,
    /// The palm pose in the world.
    pub palm: Pose,
}
