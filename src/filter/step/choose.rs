//! Phase 8 of a step, the reported pose with hysteresis: the best particle replaces the kept
//! estimate only if it beats it by `hysteresis_margin`; with [`EstimateMode::ModeMean`] a
//! switch then reports the weighted mean of the chosen particle's mode instead of the
//! particle itself (it is predicted next step with the chosen particle's pairs: it lies within
//! the mode radius of it).

use super::cloud_state::CloudState;
use super::scratch::Scratch;
use super::setup::Setup;
use crate::filter::config::EstimateMode;
use crate::filter::estimate::{best_index, mode_mean, should_switch};

/// The outcome of the choice, for the plausibility and the report.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Choice {
    /// The kept estimate's log-likelihood (the switched-to particle's after a switch).
    pub kept_ll: f32,
    /// The best particle's log-likelihood (−∞: none finite).
    pub best_ll: f32,
    /// Whether the kept estimate moved to the best particle.
    pub switched: bool,
    /// The prediction's contact count of the reported pose.
    pub contacts: usize,
}

/// Chooses the kept estimate from the committed cloud and the weighing's log-weights (slot
/// N: the kept estimate's); needs the cloud's normalised weights in `scratch.weights`
/// ([`super::statistics`]) for the mode mean.
pub(crate) fn choose(setup: &Setup, state: &mut CloudState, scratch: &mut Scratch) -> Choice {
    let (n, s, config) = (setup.particles(), setup.sets(), &setup.config);
    let lw = &scratch.output.log_weights;
    let mut kept_ll = lw[n];
    let best = best_index(&lw[..n]);
    let best_ll = best.map_or(f32::NEG_INFINITY, |b| lw[b]);
    // Both modes switch by the paper's rule; the mode mean then reports the mean of the
    // best particle's mode instead of the particle itself.
    let switched = best.is_some_and(|_| should_switch(kept_ll, best_ll, config.hysteresis_margin));
    if let Some(b) = best.filter(|_| switched) {
        state.kept = state.cloud.poses[b];
        state.kept_pairs.clear();
        state
            .kept_pairs
            .extend_from_slice(&state.cloud.pairs[b * s..(b + 1) * s]);
        kept_ll = best_ll;
    }
    let contacts = match switched {
        true => best.and_then(|b| scratch.contacts.get(b)),
        false => scratch.contacts.get(n),
    };
    if config.estimate == EstimateMode::ModeMean && switched {
        state.kept = mode_mean(
            &state.cloud.poses,
            &scratch.weights,
            &state.kept,
            config.mode_radius_m,
            config.mode_radius_rad,
            &mut scratch.mode_weights,
        );
    }
    Choice {
        kept_ll,
        best_ll,
        switched,
        contacts: contacts.copied().unwrap_or(0) as usize,
    }
}
