//! The initial particle cloud (paper III.A) and the Gaussian pose perturbations it shares with
//! the process noise and the recovery.
//!
//! A perturbation is a 6-vector `δ = [δp, δθ]` in the object frame: `δp` metres along the
//! object's axes, `δθ` a rotation vector in radians about the object's centroid `c` (not its
//! frame origin, which for scanned objects sits at the bottom: rotating about it would add a
//! lever-arm translation to every rotation error). The perturbed pose is
//! `T_WO · translate(c + δp) · rot(δθ) · translate(−c)`.
//!
//! Several weighted hypotheses (the paper's flipped cup) each get a share of the N particles
//! proportional to their weight (largest remainders, so the counts are deterministic and sum
//! to N), and each share is spread around its own pose.

use glam::{Quat, Vec3};
use nalgebra::{Matrix6, SymmetricEigen, Vector6};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::limits::MAX_WORLD_COORDINATE_M;
use crate::pose::Pose;
use crate::weigh::PairDistance;
use crate::{Error, Result};

/// Largest position σ of a [`Spread`], metres: no in-hand object is a metre off its guess,
/// and a wider cloud only throws particles away.
pub const MAX_SPREAD_POSITION_M: f32 = 1.0;

/// Largest rotation σ of a [`Spread`], radians: beyond π every orientation is equally likely
/// already.
pub const MAX_SPREAD_ROTATION_RAD: f32 = std::f32::consts::PI;

/// A Gaussian spread of poses in the object frame (module docs).
// A configuration value built a handful of times per run, never stored per particle: the
// inline 6x6 covariance keeps it `Copy` and costs nothing that boxing would save.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Spread {
    /// Independent per-axis standard deviations.
    PerAxis {
        /// Position σ along the object's x, y, z, metres.
        position_m: [f32; 3],
        /// Rotation σ about the object's x, y, z (through the centroid), radians.
        rotation_rad: [f32; 3],
    },
    /// A full 6x6 covariance of `[δp (m), δθ (rad)]`, symmetric positive semi-definite.
    Covariance([[f64; 6]; 6]),
}

impl Spread {
    /// The same σ on every position axis and on every rotation axis.
    pub fn isotropic(position_m: f32, rotation_rad: f32) -> Self {
        Spread::PerAxis {
            position_m: [position_m; 3],
            rotation_rad: [rotation_rad; 3],
        }
    }

    /// This spread with its standard deviations multiplied by `factor` (covariance by factor²).
    pub fn scaled(&self, factor: f32) -> Self {
        match *self {
            Spread::PerAxis {
                position_m,
                rotation_rad,
            } => Spread::PerAxis {
                position_m: position_m.map(|s| s * factor),
                rotation_rad: rotation_rad.map(|s| s * factor),
            },
            Spread::Covariance(c) => {
                let f2 = f64::from(factor) * f64::from(factor);
                Spread::Covariance(c.map(|row| row.map(|x| x * f2)))
            }
        }
    }
}

/// Draws perturbations of a [`Spread`]: a square root `L` of the covariance (`L Lᵀ = Σ`).
#[derive(Clone, Debug, PartialEq)]
pub struct SpreadSampler {
    sqrt_covariance: Matrix6<f64>,
    zero: bool,
}

impl SpreadSampler {
    /// Checks the spread (`field` names it in errors) and factors it. A covariance is
    /// factored by a symmetric eigendecomposition, so semi-definite ones (a direction with zero
    /// variance) work too; non-symmetric, negative or non-finite ones are refused, and so is
    /// a position σ above [`MAX_SPREAD_POSITION_M`] or a rotation σ above
    /// [`MAX_SPREAD_ROTATION_RAD`] (for a covariance: a diagonal entry above their squares).
    pub fn new(spread: &Spread, field: &str) -> Result<Self> {
        let mut l = Matrix6::<f64>::zeros();
        match spread {
            Spread::PerAxis {
                position_m,
                rotation_rad,
            } => {
                for (k, s) in position_m.iter().chain(rotation_rad.iter()).enumerate() {
                    if !s.is_finite() || *s < 0.0 {
                        return Err(Error::invalid(
                            field,
                            format!("standard deviation {k} is {s}: must be finite and >= 0"),
                        ));
                    }
                    let (max, unit) = Self::spread_limit(k);
                    if *s > max {
                        return Err(Error::invalid(
                            field,
                            format!("standard deviation {k} is {s} {unit}: at most {max} {unit}"),
                        ));
                    }
                    l[(k, k)] = f64::from(*s);
                }
            }
            Spread::Covariance(c) => {
                let m = Matrix6::from_fn(|r, k| c[r][k]);
                if m.iter().any(|x| !x.is_finite()) {
                    return Err(Error::invalid(field, "covariance has a non-finite entry"));
                }
                for k in 0..6 {
                    let (max, unit) = Self::spread_limit(k);
                    if m[(k, k)] > f64::from(max).powi(2) {
                        return Err(Error::invalid(
                            field,
                            format!(
                                "covariance entry ({k}, {k}) is {:e} {unit}²: at most {max}² \
                                 (σ {max} {unit})",
                                m[(k, k)]
                            ),
                        ));
                    }
                }
                let scale = m.abs().max().max(f64::MIN_POSITIVE);
                if (m - m.transpose()).abs().max() > 1e-9 * scale {
                    return Err(Error::invalid(field, "covariance is not symmetric"));
                }
                let eig = SymmetricEigen::new(m);
                let mut d = Vector6::<f64>::zeros();
                for k in 0..6 {
                    let lambda = eig.eigenvalues[k];
                    if lambda < -1e-9 * scale {
                        return Err(Error::invalid(
                            field,
                            format!(
                                "covariance is not positive semi-definite (eigenvalue {lambda:e})"
                            ),
                        ));
                    }
                    d[k] = lambda.max(0.0).sqrt();
                }
                l = eig.eigenvectors * Matrix6::from_diagonal(&d);
            }
        }
        let zero = l.iter().all(|x| *x == 0.0);
        Ok(Self {
            sqrt_covariance: l,
            zero,
        })
    }

    /// The largest σ of coordinate `k` of `[δp, δθ]` and its unit.
    fn spread_limit(k: usize) -> (f32, &'static str) {
        if k < 3 {
            (MAX_SPREAD_POSITION_M, "m")
        } else {
            (MAX_SPREAD_ROTATION_RAD, "rad")
        }
    }

    /// One perturbation `[δp, δθ]` (metres, radians).
    pub fn draw(&self, rng: &mut impl Rng) -> [f64; 6] {
        let z = Vector6::from_fn(|_, _| rng.sample::<f64, _>(StandardNormal));
        let x = self.sqrt_covariance * z;
        [x[0], x[1], x[2], x[3], x[4], x[5]]
    }

    /// `count` draws with their sample mean subtracted (beyond the paper), into `out`: the
    /// perturbations spread the particles as the covariance says but do not move the
    /// cloud's mean. Plain draws move it by `σ/√N` per step, a random walk that the
    /// weighing only pulls back along the directions a measurement constrains; along the
    /// others (a bottle's axis) the cloud, and any estimate drawn from it, would wander off
    /// the guess (measured: 1 mm in 8 s with 60 particles on a pinched box, where holding
    /// the guess is 0.3 mm off). A zero spread gives zeros and draws nothing.
    pub fn draw_centred(&self, count: usize, rng: &mut impl Rng, out: &mut Vec<[f64; 6]>) {
        out.clear();
        if self.zero {
            out.resize(count, [0.0; 6]);
            return;
        }
        out.extend((0..count).map(|_| self.draw(rng)));
        if count < 2 {
            return;
        }
        let mut mean = [0.0f64; 6];
        for d in out.iter() {
            for (m, x) in mean.iter_mut().zip(d) {
                *m += x / count as f64;
            }
        }
        for d in out.iter_mut() {
            for (x, m) in d.iter_mut().zip(&mean) {
                *x -= m;
            }
        }
    }

    /// `pose` perturbed by one draw about the object centroid (module docs). A zero spread
    /// returns `pose` unchanged and draws nothing.
    pub fn perturb(&self, pose: &Pose, centroid_object: Vec3, rng: &mut impl Rng) -> Pose {
        if self.zero {
            return *pose;
        }
        let d = self.draw(rng);
        perturb_about(pose, centroid_object, d)
    }
}

/// `T · translate(c + δp) · rot(δθ) · translate(−c)` for `delta = [δp, δθ]` (object frame).
pub fn perturb_about(pose: &Pose, centroid_object: Vec3, delta: [f64; 6]) -> Pose {
    let dp = Vec3::new(delta[0] as f32, delta[1] as f32, delta[2] as f32);
    let rot = Quat::from_scaled_axis(Vec3::new(delta[3] as f32, delta[4] as f32, delta[5] as f32));
    let local = Pose::new(rot, centroid_object + dp - rot * centroid_object);
    *pose * local
}

/// The initial guess: weighted hypotheses and the spread around each.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialGuess {
    /// Object poses in the world `T_WO` with relative weights (>= 0, positive sum).
    pub hypotheses: Vec<(Pose, f32)>,
    /// Spread of the particles around each hypothesis (object frame).
    pub spread: Spread,
}

impl InitialGuess {
    /// One hypothesis.
    pub fn single(pose: Pose, spread: Spread) -> Self {
        Self {
            hypotheses: vec![(pose, 1.0)],
            spread,
        }
    }

    /// Checks the hypotheses (non-empty, poses with unit rotations within 1e-3 and
    /// translations within [`MAX_WORLD_COORDINATE_M`], weights >= 0 with a positive sum) and
    /// the spread; errors name `init.hypotheses[k]` or `init.spread`.
    pub fn validate(&self) -> Result<SpreadSampler> {
        if self.hypotheses.is_empty() {
            return Err(Error::invalid(
                "init.hypotheses",
                "no initial guess: give at least one (pose, weight)",
            ));
        }
        let mut sum = 0.0f64;
        for (k, (pose, w)) in self.hypotheses.iter().enumerate() {
            check_world_pose(pose, &format!("init.hypotheses[{k}]"))?;
            if !w.is_finite() || *w < 0.0 {
                return Err(Error::invalid(
                    format!("init.hypotheses[{k}]"),
                    format!("weight {w} must be finite and >= 0"),
                ));
            }
            sum += f64::from(*w);
        }
        if sum <= 0.0 {
            return Err(Error::invalid(
                "init.hypotheses",
                "weights sum to 0: give at least one a positive weight",
            ));
        }
        SpreadSampler::new(&self.spread, "init.spread")
    }

    /// The hypothesis of largest weight (first among equals): the first reported estimate.
    pub fn heaviest(&self) -> Pose {
        let mut best = 0;
        for (k, (_, w)) in self.hypotheses.iter().enumerate() {
            if *w > self.hypotheses[best].1 {
                best = k;
            }
        }
        self.hypotheses.get(best).map(|h| h.0).unwrap_or_default()
    }

    /// How many of `n` particles each hypothesis gets: proportional to weight, largest
    /// remainders first (ties to the earlier hypothesis), summing to `n`.
    pub fn shares(&self, n: usize) -> Vec<usize> {
        let sum: f64 = self.hypotheses.iter().map(|h| f64::from(h.1)).sum();
        if !(sum > 0.0 && sum.is_finite()) {
            // Unvalidated weights: nobody gets a share rather than a division by zero.
            return vec![0; self.hypotheses.len()];
        }
        let exact: Vec<f64> = self
            .hypotheses
            .iter()
            .map(|h| f64::from(h.1) / sum * n as f64)
            .collect();
        let mut counts: Vec<usize> = exact.iter().map(|x| x.floor() as usize).collect();
        let mut left = n.saturating_sub(counts.iter().sum());
        let mut order: Vec<usize> = (0..exact.len()).collect();
        order.sort_by(|&a, &b| {
            let ra = exact[a] - exact[a].floor();
            let rb = exact[b] - exact[b].floor();
            rb.total_cmp(&ra).then(a.cmp(&b))
        });
        for &k in order.iter().cycle() {
            if left == 0 {
                break;
            }
            counts[k] += 1;
            left -= 1;
        }
        counts
    }
}

/// Refuses a world pose that is not finite, whose rotation is not a unit quaternion (within
/// 1e-3) or whose translation lies beyond [`MAX_WORLD_COORDINATE_M`]; `field` names it.
pub fn check_world_pose(pose: &Pose, field: &str) -> Result<()> {
    if !pose.is_finite() {
        return Err(Error::invalid(field, "pose is not finite"));
    }
    let norm = pose.rotation.length();
    if (norm - 1.0).abs() > 1e-3 {
        return Err(Error::invalid(
            field,
            format!("rotation quaternion has norm {norm}, expected 1"),
        ));
    }
    if !pose
        .translation
        .abs()
        .cmple(glam::Vec3::splat(MAX_WORLD_COORDINATE_M))
        .all()
    {
        return Err(Error::invalid(
            field,
            format!(
                "translation {} m is beyond the {MAX_WORLD_COORDINATE_M} m a world pose may \
                 reach (inhand::limits)",
                pose.translation
            ),
        ));
    }
    Ok(())
}

/// Samples `n` particles around the hypotheses of `guess` (hypothesis-major order) into `out`.
pub fn sample_initial(
    guess: &InitialGuess,
    n: usize,
    centroid_object: Vec3,
    rng: &mut impl Rng,
    out: &mut Vec<Pose>,
) -> Result<()> {
    let sampler = guess.validate()?;
    out.clear();
    let mut deltas = Vec::new();
    for ((pose, _), count) in guess.hypotheses.iter().zip(guess.shares(n)) {
        // Centred: each hypothesis's particles have it as their mean.
        sampler.draw_centred(count, rng, &mut deltas);
        out.extend(
            deltas
                .iter()
                .map(|d| perturb_about(pose, centroid_object, *d)),
        );
    }
    Ok(())
}

/// The particles and the contact data each carries from its last weighing.
///
/// The pairs are not copied when the cloud is resampled: `pairs` keeps the weighing's rows
/// (one per weighed pose, `sets` pair distances each) and `rows` says which row each
/// particle carries (paper III.D: the contact data travels with the particle), so a
/// resampling moves one index per particle instead of a row of pairs.
#[derive(Clone, Debug, Default)]
pub struct ParticleCloud {
    /// Object poses in the world `T_WO`.
    pub poses: Vec<Pose>,
    /// Pair distances of the last weighing, row-major (rows of `sets` pairs, at least one
    /// row per particle), or empty when the cloud has not been weighed since it was
    /// (re)sampled.
    pub pairs: Vec<PairDistance>,
    /// The row of `pairs` of each particle; empty: particle `i` carries row `i`.
    pub rows: Vec<u32>,
}

impl ParticleCloud {
    /// The row of `pairs` that particle `i` carries.
    #[inline]
    pub fn row(&self, i: usize) -> usize {
        self.rows.get(i).map_or(i, |&r| r as usize)
    }

    /// The pairs of particle `i` (`sets` of them), or `None` when the cloud carries none.
    pub fn pairs_of(&self, i: usize, sets: usize) -> Option<&[PairDistance]> {
        let start = self.row(i) * sets;
        self.pairs.get(start..start + sets)
    }

    /// Replaces the poses and pairs by those of a new weighing: `pairs` holds at least one
    /// row per pose (row `i` for pose `i`). The old pair buffer is handed back in `pairs`, for
    /// the next weighing to reuse.
    pub fn replace_weighed(&mut self, poses: &[Pose], pairs: &mut Vec<PairDistance>) {
        self.poses.clear();
        self.poses.extend_from_slice(poses);
        std::mem::swap(&mut self.pairs, pairs);
        self.rows.clear();
    }

    /// Replaces the cloud by copies of `ancestors` (indices into it); each copy carries its
    /// ancestor's row of pairs (by index: no pair is copied). `scratch` is reused to avoid
    /// allocating every step.
    pub fn resample_from(&mut self, ancestors: &[usize], scratch: &mut ParticleCloud) {
        scratch.poses.clear();
        scratch
            .poses
            .extend(ancestors.iter().map(|&a| self.poses[a]));
        scratch.rows.clear();
        if !self.pairs.is_empty() {
            scratch
                .rows
                .extend(ancestors.iter().map(|&a| self.row(a) as u32));
        }
        std::mem::swap(&mut self.poses, &mut scratch.poses);
        std::mem::swap(&mut self.rows, &mut scratch.rows);
    }
}

/// `pose` moved towards `reference` by `fraction` of its offset (centroid displacement and
/// rotation about the centroid, `centroid_object` in the object frame): the process noise's
/// reversion ([`super::ProcessNoise::reversion`]).
pub fn pull_towards(pose: &Pose, reference: &Pose, centroid_object: Vec3, fraction: f32) -> Pose {
    let keep = 1.0 - fraction;
    let centre_ref = reference.transform_point(centroid_object);
    let centre = pose.transform_point(centroid_object);
    let turn = (reference.rotation.conjugate() * pose.rotation).normalize();
    let turn = if turn.w < 0.0 { -turn } else { turn };
    let rotation =
        (reference.rotation * Quat::from_scaled_axis(turn.to_scaled_axis() * keep)).normalize();
    let centre_new = centre_ref + (centre - centre_ref) * keep;
    Pose::new(rotation, centre_new - rotation * centroid_object)
}
