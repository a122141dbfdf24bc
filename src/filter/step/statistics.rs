//! Phase 7 of a step, the cloud's statistics on its accumulated log-weights (this step's plus
//! those carried from steps without resampling, as importance sampling requires under
//! [`ResamplePolicy::BelowEss`]): normalised weights, ESS, weighted mean and tangent
//! covariance ([`crate::filter::estimate`]).
//!
//! [`ResamplePolicy::BelowEss`]: crate::filter::ResamplePolicy::BelowEss

use super::cloud_state::CloudState;
use super::scratch::Scratch;
use super::setup::Setup;
use crate::filter::estimate::{tangent_covariance, weighted_mean};
use crate::filter::resample::{effective_sample_size, normalize_log_weights};
use crate::pose::Pose;

/// What the estimate reports of the cloud (the resampling draws from the accumulated
/// log-weights this phase leaves in `Scratch::total_log_weights`).
#[derive(Clone, Debug)]
pub(crate) struct CloudStatistics {
    /// The effective sample size of the normalised weights.
    pub ess: f64,
    /// The weighted mean pose.
    pub mean: Pose,
    /// The weighted covariance in the tangent space at the mean.
    pub covariance: [[f32; 6]; 6],
}

/// The statistics of the committed cloud; leaves its accumulated log-weights in
/// `scratch.total_log_weights` and its normalised weights in `scratch.weights`.
pub(crate) fn cloud_statistics(
    setup: &Setup,
    state: &CloudState,
    scratch: &mut Scratch,
) -> CloudStatistics {
    let n = setup.particles();
    // In a buffer reserved with the others: the step allocates nothing of size N.
    let total = &mut scratch.total_log_weights;
    total.clear();
    total.extend_from_slice(&scratch.output.log_weights[..n]);
    if state.carried_log_weights.len() == n {
        for (t, c) in total.iter_mut().zip(&state.carried_log_weights) {
            *t += c;
        }
    }
    normalize_log_weights(total, &mut scratch.weights);
    let ess = effective_sample_size(&scratch.weights);
    let mean = weighted_mean(&state.cloud.poses, &scratch.weights);
    let covariance = tangent_covariance(&state.cloud.poses, &scratch.weights, &mean);
    CloudStatistics {
        ess,
        mean,
        covariance,
    }
}
