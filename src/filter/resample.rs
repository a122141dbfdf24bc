//! Systematic sampling-importance resampling (paper III.D) and weight normalisation.
//!
//! Weights stay in log space until here: they are shifted by their maximum before `exp`, so a
//! cloud whose best particle has log-weight −5000 resamples as well as one at 0. A particle with
//! log-weight −∞ or NaN has zero weight; when every particle does, nothing can be drawn and the
//! caller is told so ([`Resampled::AllImpossible`]) instead of getting NaN.
//!
//! Systematic resampling draws one uniform `u ∈ [0, 1)` and takes the points `(u + k) / N`,
//! k = 0..N, on the cumulative weights: each particle `i` is copied `⌊N w_i⌋` or `⌈N w_i⌉`
//! times (unbiased, with the smallest variance of the usual schemes), in ancestor order.

use serde::{Deserialize, Serialize};

/// When to resample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ResamplePolicy {
    /// Every step (the paper's choice).
    Always,
    /// Only when the effective sample size falls below this fraction of N (0 < f <= 1).
    BelowEss(f32),
}

/// The outcome of [`resample_systematic`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resampled {
    /// `ancestors` holds N indices.
    Drawn,
    /// Every weight was zero (log-weight −∞ or NaN): `ancestors` is the identity, and the cloud
    /// has no plausible particle.
    AllImpossible,
}

/// Normalised weights `w_i = exp(lw_i − max) / Σ`, in f64, into `out` (resized). Returns the
/// maximal log-weight, or `None` when no log-weight is finite (then `out` is all zero).
/// `+∞` cannot be normalised either and is treated like NaN (zero weight).
pub fn normalize_log_weights(log_weights: &[f32], out: &mut Vec<f64>) -> Option<f32> {
    out.clear();
    out.resize(log_weights.len(), 0.0);
    let max = log_weights
        .iter()
        .copied()
        .filter(|w| w.is_finite())
        .fold(f32::NEG_INFINITY, f32::max);
    if !max.is_finite() {
        return None;
    }
    let mut sum = 0.0f64;
    for (o, &lw) in out.iter_mut().zip(log_weights) {
        if lw.is_finite() {
            *o = (f64::from(lw) - f64::from(max)).exp();
            sum += *o;
        }
    }
    // sum >= 1: the maximal particle contributes exp(0).
    for o in out.iter_mut() {
        *o /= sum;
    }
    Some(max)
}

/// Effective sample size `1 / Σ w_i²` of normalised weights; 0 for all-zero weights.
pub fn effective_sample_size(weights: &[f64]) -> f64 {
    let sq: f64 = weights.iter().map(|w| w * w).sum();
    if sq > 0.0 {
        1.0 / sq
    } else {
        0.0
    }
}

/// Systematic resampling of `log_weights` into `ancestors` (N indices, non-decreasing), with
/// the offset `u ∈ [0, 1)` (draw it from the filter's seeded generator). `weights` is scratch
/// space for the normalised weights (left holding them).
pub fn resample_systematic(
    log_weights: &[f32],
    u: f64,
    weights: &mut Vec<f64>,
    ancestors: &mut Vec<usize>,
) -> Resampled {
    let n = log_weights.len();
    ancestors.clear();
    if normalize_log_weights(log_weights, weights).is_none() {
        ancestors.extend(0..n);
        return Resampled::AllImpossible;
    }
    let u = if (0.0..1.0).contains(&u) { u } else { 0.0 };
    let step = 1.0 / n as f64;
    let mut cumulative = 0.0f64;
    let mut i = 0usize;
    // The last particle with non-zero weight: rounding may leave the cumulative sum a few ulps
    // short of 1, and the final pointers must not fall off the end or onto a zero weight.
    let last_positive = weights.iter().rposition(|&w| w > 0.0).unwrap_or(n - 1);
    for k in 0..n {
        let pointer = (u + k as f64) * step;
        // Advancing while `cumulative + w_i <= pointer` also skips every zero-weight particle.
        while i < last_positive && cumulative + weights[i] <= pointer {
            cumulative += weights[i];
            i += 1;
        }
        ancestors.push(i);
    }
    Resampled::Drawn
}
