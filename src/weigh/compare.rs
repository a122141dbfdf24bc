//! Comparing two weighings of the same input (backend against backend): the cross-check that
//! `tests/cpu/distance.rs` (fast CPU vs parry) and `tests/gpu/crosscheck.rs` (GPU vs CPU) share.
//!
//! A comparison fails on any non-finite value, a length mismatch, a pair distance differing by
//! more than `max_abs_distance`, a sign disagreement where either distance is beyond
//! `sign_band` from the surface, or a log-weight differing by more than `log_weight_rel`
//! relative to `max(|a|, |b|, 1)`; the floor of 1 keeps log-weights near 0 (every link
//! clear of the object) from turning rounding noise into a relative failure.

use super::WeighOutput;

/// Tolerances of a comparison; the default is the contract of the pair algorithm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Largest accepted |Δd| of a pair, metres (default 1e-5).
    pub max_abs_distance: f32,
    /// Signs must agree where |d| exceeds this, metres (default 1e-4).
    pub sign_band: f32,
    /// Largest accepted |Δ log w| / max(|log w|, 1) (default 1e-4).
    pub log_weight_rel: f32,
}

impl Default for Tolerance {
    fn default() -> Self {
        Self {
            max_abs_distance: 1e-5,
            sign_band: 1e-4,
            log_weight_rel: 1e-4,
        }
    }
}

/// The outcome of [`compare_pairs`]; [`Comparison::passed`] applies the tolerance.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Comparison {
    /// The tolerances applied.
    pub tolerance: Tolerance,
    /// Pairs compared.
    pub pairs: usize,
    /// Particles compared.
    pub particles: usize,
    /// True when the two outputs have different pair or particle counts.
    pub length_mismatch: bool,
    /// Non-finite pair distances or log-weights, in either output.
    pub non_finite: usize,
    /// Largest |Δd| over the pairs, metres.
    pub max_abs_diff: f32,
    /// Index of the pair with the largest |Δd|.
    pub worst_pair: Option<usize>,
    /// Pairs with |Δd| above the tolerance.
    pub distance_mismatches: usize,
    /// Pairs whose signs differ while either |d| exceeds the sign band.
    pub sign_mismatches: usize,
    /// Index of the first sign mismatch.
    pub first_sign_mismatch: Option<usize>,
    /// Largest |Δ log w| / max(|log w|, 1).
    pub max_log_weight_rel_diff: f32,
    /// Index of the particle with the largest log-weight difference.
    pub worst_particle: Option<usize>,
    /// Particles whose log-weights differ beyond the tolerance.
    pub log_weight_mismatches: usize,
}

impl Comparison {
    /// True when nothing exceeded the tolerance.
    pub fn passed(&self) -> bool {
        !self.length_mismatch
            && self.non_finite == 0
            && self.distance_mismatches == 0
            && self.sign_mismatches == 0
            && self.log_weight_mismatches == 0
    }

    /// A one-line account, for test messages and the CLI.
    pub fn summary(&self) -> String {
        format!(
            "{} pairs / {} particles: max |Δd| {:.3e} m (pair {:?}, {} over {:.0e}), {} sign \
             mismatches (first {:?}), max log-weight rel diff {:.3e} (particle {:?}, {} over \
             {:.0e}), {} non-finite{}",
            self.pairs,
            self.particles,
            self.max_abs_diff,
            self.worst_pair,
            self.distance_mismatches,
            self.tolerance.max_abs_distance,
            self.sign_mismatches,
            self.first_sign_mismatch,
            self.max_log_weight_rel_diff,
            self.worst_particle,
            self.log_weight_mismatches,
            self.tolerance.log_weight_rel,
            self.non_finite,
            if self.length_mismatch {
                ", LENGTH MISMATCH"
            } else {
                ""
            }
        )
    }
}

/// Compares two weighings of the same input pair by pair and particle by particle.
pub fn compare_pairs(a: &WeighOutput, b: &WeighOutput, tolerance: &Tolerance) -> Comparison {
    let mut c = Comparison {
        tolerance: *tolerance,
        length_mismatch: a.pairs.len() != b.pairs.len()
            || a.log_weights.len() != b.log_weights.len(),
        ..Comparison::default()
    };
    for (i, (pa, pb)) in a.pairs.iter().zip(&b.pairs).enumerate() {
        c.pairs += 1;
        let (da, db) = (pa.distance, pb.distance);
        if !(da.is_finite() && db.is_finite()) {
            c.non_finite += 1;
            continue;
        }
        let diff = (da - db).abs();
        if diff > c.max_abs_diff || c.worst_pair.is_none() {
            c.max_abs_diff = c.max_abs_diff.max(diff);
            c.worst_pair = Some(i);
        }
        if diff > tolerance.max_abs_distance {
            c.distance_mismatches += 1;
        }
        let beyond_band = da.abs() > tolerance.sign_band || db.abs() > tolerance.sign_band;
        if beyond_band && (da < 0.0) != (db < 0.0) {
            c.sign_mismatches += 1;
            c.first_sign_mismatch.get_or_insert(i);
        }
    }
    for (i, (&wa, &wb)) in a.log_weights.iter().zip(&b.log_weights).enumerate() {
        c.particles += 1;
        if !(wa.is_finite() && wb.is_finite()) {
            c.non_finite += 1;
            continue;
        }
        let rel = (wa - wb).abs() / wa.abs().max(wb.abs()).max(1.0);
        if rel > c.max_log_weight_rel_diff || c.worst_particle.is_none() {
            c.max_log_weight_rel_diff = c.max_log_weight_rel_diff.max(rel);
            c.worst_particle = Some(i);
        }
        if rel > tolerance.log_weight_rel {
            c.log_weight_mismatches += 1;
        }
    }
    c
}
