//! The tracked estimate's update from the cloud (beyond the paper): the kept pose, moved by its
//! own prediction, is corrected towards the cloud's posterior only along the directions that
//! this step's measurement informs.
//!
//! # Why
//! Along the directions no contact constrains (a bottle's axis, a turn about it) every particle
//! is as likely as every other, so the best particle, or the cloud's mean, sits wherever the
//! cloud's spread and its resampling put it: at the first step a random draw from the initial
//! spread (measured: 10.6 mm along the bottle's axis within 0.1 s, from a guess 3 mm off), then
//! a random walk. Holding the initial guess (doing nothing) is better than that; measurements
//! that say nothing about a direction must not move the estimate along it.
//!
//! # How
//! In coordinates about the reference pose `x̂⁻` (the predicted kept estimate: centroid
//! displacement in its frame, and rotation vector), the cloud before weighing (uniform, or the
//! carried weights) has mean `μ⁻` and covariance `Σ⁻`, after weighing `μ⁺` and `Σ⁺`. For a
//! linear-Gaussian measurement this is a Kalman update, `Σ⁺ = (I − KH) Σ⁻` and the estimate's
//! update `x̂⁺ = x̂⁻ + μ⁺ − (I − KH) μ⁻`. The generalised eigenvectors of `Σ⁺ v = λ Σ⁻ v` are the
//! directions the measurement sees, each with the fraction `1 − λ` of its variance that the
//! measurement removed. The correction is applied along the directions whose fraction is at
//! least [`INFORMED_FRACTION`] (`u·μ⁺ − λ u·μ⁻` in the whitened coordinates), and not at all
//! along the others: there the sampled moments differ only by sampling noise
//! (`σ/√ESS` per step), which would otherwise add up to a random walk.

use glam::{DVec3, Quat, Vec3};
use nalgebra::{Matrix6, SymmetricEigen, Vector6};

use crate::pose::Pose;

/// A direction counts as informed when the measurement removed at least this fraction of the
/// cloud's variance along it.
pub const INFORMED_FRACTION: f64 = 0.5;

/// Length that scales rotations (radians) against translations (metres) in the moments, so
/// that the 6x6 matrices are well conditioned (the update itself does not depend on it).
const ROTATION_SCALE_M: f64 = 0.05;

/// The update of `reference` from `poses` with prior weights `prior` (empty: uniform) and
/// posterior weights `posterior` (normalised), about the object centroid `centroid_object`.
/// Returns `reference` unchanged when the moments are degenerate.
pub fn informed_update(
    reference: &Pose,
    centroid_object: Vec3,
    poses: &[Pose],
    prior: &[f64],
    posterior: &[f64],
) -> Pose {
    let n = poses.len();
    if n < 2 || posterior.len() != n {
        return *reference;
    }
    let inv_rotation = reference.rotation.conjugate();
    let centre = reference.transform_point(centroid_object);
    let coordinates: Vec<Vector6<f64>> = poses
        .iter()
        .map(|p| {
            let d = (inv_rotation * (p.transform_point(centroid_object) - centre)).as_dvec3();
            let turn = (inv_rotation * p.rotation).normalize();
            let turn = if turn.w < 0.0 { -turn } else { turn };
            let r = turn.to_scaled_axis().as_dvec3() * ROTATION_SCALE_M;
            Vector6::new(d.x, d.y, d.z, r.x, r.y, r.z)
        })
        .collect();
    let uniform = 1.0 / n as f64;
    let prior_weight = |i: usize| if prior.len() == n { prior[i] } else { uniform };
    let (mu_prior, sigma_prior) = moments(&coordinates, prior_weight);
    let (mu_post, sigma_post) = moments(&coordinates, |i| posterior[i]);
    // Whiten by the prior: Σ⁻ = L Lᵀ, A = L⁻¹ Σ⁺ L⁻ᵀ, eigenvalues λ = remaining variance share.
    let regularised = sigma_prior + Matrix6::identity() * 1e-14;
    let Some(chol) = regularised.cholesky() else {
        return *reference;
    };
    let l = chol.l();
    let Some(l_inv) = l.try_inverse() else {
        return *reference;
    };
    let a = l_inv * sigma_post * l_inv.transpose();
    let a = (a + a.transpose()) * 0.5;
    let eigen = SymmetricEigen::new(a);
    let y_post = l_inv * mu_post;
    let y_prior = l_inv * mu_prior;
    let mut step_white = Vector6::<f64>::zeros();
    for k in 0..6 {
        let lambda = eigen.eigenvalues[k].max(0.0);
        if 1.0 - lambda < INFORMED_FRACTION {
            continue;
        }
        let u = eigen.eigenvectors.column(k);
        let c = u.dot(&y_post) - lambda * u.dot(&y_prior);
        step_white += u * c;
    }
    let step = l * step_white;
    if step.iter().any(|v| !v.is_finite()) {
        return *reference;
    }
    let shift = DVec3::new(step[0], step[1], step[2]);
    let turn = DVec3::new(step[3], step[4], step[5]) / ROTATION_SCALE_M;
    let rotation = (reference.rotation * Quat::from_scaled_axis(turn.as_vec3())).normalize();
    let centre_new = centre + reference.rotation * shift.as_vec3();
    Pose::new(rotation, centre_new - rotation * centroid_object)
}

/// Weighted mean and covariance of `points` (weights from `weight`, summing to 1).
fn moments(
    points: &[Vector6<f64>],
    weight: impl Fn(usize) -> f64,
) -> (Vector6<f64>, Matrix6<f64>) {
    let total: f64 = (0..points.len()).map(&weight).sum();
    let scale = if total > 0.0 { 1.0 / total } else { 0.0 };
    let mut mean = Vector6::zeros();
    for (i, p) in points.iter().enumerate() {
        mean += p * (weight(i) * scale);
    }
    let mut cov = Matrix6::zeros();
    for (i, p) in points.iter().enumerate() {
        let d = p - mean;
        cov += d * d.transpose() * (weight(i) * scale);
    }
    (mean, cov)
}
