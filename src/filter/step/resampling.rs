//! Phase 10 of a step (when it does not recover), the resampling: systematic SIR by the
//! configured [`ResamplePolicy`], each copy keeping its ancestor's row of pairs. Without a
//! resampling ([`ResamplePolicy::BelowEss`] above its fraction) the step's accumulated
//! log-weights are carried to the next, as importance sampling requires.

use rand::rngs::StdRng;
use rand::Rng;

use super::cloud_state::CloudState;
use super::scratch::Scratch;
use super::setup::Setup;
use super::statistics::CloudStatistics;
use crate::filter::resample::{resample_systematic, ResamplePolicy};

/// Resamples the committed cloud from `scratch.total_log_weights` (one uniform draw from
/// `rng`), or
/// carries the weights when the policy says it is not due.
pub(crate) fn resample(
    setup: &Setup,
    rng: &mut StdRng,
    state: &mut CloudState,
    scratch: &mut Scratch,
    stats: &CloudStatistics,
) {
    let n = setup.particles();
    let due = match setup.config.resample {
        ResamplePolicy::Always => true,
        ResamplePolicy::BelowEss(f) => stats.ess < f64::from(f) * n as f64,
    };
    if !due {
        state.carried_log_weights.clear();
        state
            .carried_log_weights
            .extend_from_slice(&scratch.total_log_weights);
        return;
    }
    let u: f64 = rng.random();
    // All-impossible clouds keep their particles (identity ancestors); the estimate
    // already says so through `plausible_now`.
    resample_systematic(
        &scratch.total_log_weights,
        u,
        &mut scratch.weights,
        &mut scratch.ancestors,
    );
    state
        .cloud
        .resample_from(&scratch.ancestors, &mut scratch.spare);
    state.carried_log_weights.clear();
}
