//! What the tracker reports each step (paper III.C, the "update" fact, problem 1 of I.A): the
//! best estimate with hysteresis, the weighted mean and spread of the cloud, and plausibility.
//!
//! - Best estimate: the particle of highest log-likelihood, but the reported pose is *kept*
//!   (and moved by its own prediction) unless the new best beats the kept one's log-likelihood
//!   by `hysteresis_margin` ([`should_switch`]): "the object is immobile unless a new
//!   hypothesis is significantly improving the results". Without it the estimate would hop
//!   between the many equally good poses of an unobservable direction (a bottle's axis).
//! - Mean: weighted mean position and the weighted quaternion average (the principal
//!   eigenvector of `Σ w q qᵀ`, Markley et al. 2007, indifferent to the sign of each `q`).
//! - Covariance: of `log(T_mean⁻¹ · T_i)` (se(3) twists `[v, ω]`, metres and radians, in
//!   the mean's frame), weighted.

use nalgebra::{Matrix4, SymmetricEigen};
use serde::{Deserialize, Serialize};

use crate::pose::Pose;

/// One step's answer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Measurement time, seconds.
    pub t: f64,
    /// The reported object pose in the world `T_WO`.
    pub pose: Pose,
    /// Log-likelihood of `pose` under this step's measurement (natural log, the weighing's
    /// sum; `f32::MIN` stands for an impossible pose, since JSON has no −∞).
    pub log_likelihood: f32,
    /// Whether `pose` moved to a new best particle this step (false: the kept estimate).
    pub switched: bool,
    /// Log-likelihood of the best particle of the cloud this step (`f32::MIN`: none possible).
    pub best_log_likelihood: f32,
    /// Whether this step's best log-likelihood reached the plausibility threshold.
    pub plausible_now: bool,
    /// Whether the best log-likelihood reached the threshold in at least one of the last k
    /// steps (`TrackerConfig::implausible_steps`; before the k-th step, the steps not yet
    /// taken count as plausible). False means the measurements contradict every hypothesis:
    /// look at `contradicting_links`. It stays false, through the recoveries the tracker
    /// makes every k implausible steps, until a step is plausible again.
    pub plausible: bool,
    /// Whether some step so far had a plausible best estimate (`plausible_now`). While it is
    /// false, `plausible == false` means the cloud has not found the object yet (a guess far
    /// from it: the recovery re-spreads the cloud to search), not that a held object was lost.
    pub acquired: bool,
    /// Links penetrating the object at `pose`, most negative distance first, metres (at most
    /// `TrackerConfig::reported_links` of them).
    pub contradicting_links: Vec<(String, f32)>,
    /// Weighted mean pose of the cloud (before resampling).
    pub mean: Pose,
    /// Weighted covariance of `log(mean⁻¹ · T_i)`, `[v (m), ω (rad)]`.
    pub covariance: [[f32; 6]; 6],
    /// Effective sample size `1 / Σ w²` of the normalised weights (0 when all are zero).
    pub ess: f32,
    /// True on the step where the cloud was re-spread around `pose` after k implausible steps.
    pub recovered: bool,
    /// Contacts that moved `pose` in this step's prediction (pairs within δ_contact plus
    /// active sensors).
    pub contacts: usize,
    /// Whether a camera frame given to this step was rejected ([`crate::filter::fact`]);
    /// `None` (and absent from JSON): no frame this step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vision_rejected: Option<bool>,
}

/// A log-likelihood as reported: finite, `f32::MIN` for −∞ or NaN.
pub fn reportable(log_likelihood: f32) -> f32 {
    if log_likelihood.is_finite() {
        log_likelihood
    } else if log_likelihood == f32::INFINITY {
        f32::MAX
    } else {
        f32::MIN
    }
}

/// Hysteresis: move the estimate to the new best only if it beats the kept estimate by more
/// than `margin` (log-likelihood), or if the kept one has become impossible (−∞ / NaN).
pub fn should_switch(kept_log_likelihood: f32, best_log_likelihood: f32, margin: f32) -> bool {
    if !kept_log_likelihood.is_finite() {
        return best_log_likelihood.is_finite();
    }
    best_log_likelihood > kept_log_likelihood + margin
}

/// Index of the largest finite log-weight (first among equals), or `None` if none is finite.
pub fn best_index(log_weights: &[f32]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, &w) in log_weights.iter().enumerate() {
        if w.is_finite() && best.is_none_or(|b| w > log_weights[b]) {
            best = Some(i);
        }
    }
    best
}

/// Weighted mean of `poses` with normalised `weights` (summing to 1; uniform if they sum to 0).
pub fn weighted_mean(poses: &[Pose], weights: &[f64]) -> Pose {
    let uniform = weights.iter().sum::<f64>() <= 0.0;
    let w = |i: usize| {
        if uniform {
            1.0 / poses.len() as f64
        } else {
            weights[i]
        }
    };
    let mut position = [0.0f64; 3];
    let mut m = Matrix4::<f64>::zeros();
    for (i, p) in poses.iter().enumerate() {
        let wi = w(i);
        position[0] += wi * f64::from(p.translation.x);
        position[1] += wi * f64::from(p.translation.y);
        position[2] += wi * f64::from(p.translation.z);
        let q = p.rotation.to_array().map(f64::from);
        for r in 0..4 {
            for c in 0..4 {
                m[(r, c)] += wi * q[r] * q[c];
            }
        }
    }
    let eig = SymmetricEigen::new(m);
    let k = eig.eigenvalues.imax();
    let v = eig.eigenvectors.column(k);
    // Sign convention w >= 0 so that equal clouds give bit-identical means.
    let sign = if v[3] < 0.0 { -1.0 } else { 1.0 };
    let rotation = glam::Quat::from_xyzw(
        (sign * v[0]) as f32,
        (sign * v[1]) as f32,
        (sign * v[2]) as f32,
        (sign * v[3]) as f32,
    );
    let rotation = if rotation.is_finite() && rotation.length() > 0.5 {
        rotation
    } else {
        poses.first().map(|p| p.rotation).unwrap_or_default()
    };
    Pose::new(
        rotation,
        glam::Vec3::new(position[0] as f32, position[1] as f32, position[2] as f32),
    )
}

/// Weighted covariance of `log(mean⁻¹ · T_i)` (uniform weights if they sum to 0).
pub fn tangent_covariance(poses: &[Pose], weights: &[f64], mean: &Pose) -> [[f32; 6]; 6] {
    let uniform = weights.iter().sum::<f64>() <= 0.0;
    let inv = mean.inverse();
    let mut cov = [[0.0f64; 6]; 6];
    for (i, p) in poses.iter().enumerate() {
        let wi = if uniform {
            1.0 / poses.len() as f64
        } else {
            weights[i]
        };
        if wi == 0.0 {
            continue;
        }
        let xi = (inv * *p).log().map(f64::from);
        for r in 0..6 {
            for c in 0..6 {
                cov[r][c] += wi * xi[r] * xi[c];
            }
        }
    }
    cov.map(|row| row.map(|x| x as f32))
}

/// The weighted mean of the particles within `radius_m` (position) and `radius_rad`
/// (rotation angle) of the pose `centre`: the mean of the mode that holds it, so that a
/// second hypothesis elsewhere does not pull the estimate between the two. Uniform weights
/// within the mode if they sum to 0 there.
pub fn mode_mean(
    poses: &[Pose],
    weights: &[f64],
    centre: &Pose,
    radius_m: f32,
    radius_rad: f32,
    scratch: &mut Vec<f64>,
) -> Pose {
    let c = *centre;
    scratch.clear();
    scratch.extend(poses.iter().zip(weights).map(|(p, &w)| {
        let near = (p.translation - c.translation).length() <= radius_m
            && p.rotation.angle_between(c.rotation) <= radius_rad;
        if near {
            w
        } else {
            0.0
        }
    }));
    let total: f64 = scratch.iter().sum();
    if total <= 0.0 {
        return c;
    }
    scratch.iter_mut().for_each(|w| *w /= total);
    weighted_mean(poses, scratch)
}
