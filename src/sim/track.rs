//! The bridge from simulated measurements to the [`crate::filter::Tracker`]: the tracker
//! configuration of a run and the conversion of each measurement.

use std::collections::BTreeMap;

use glam::{Quat, Vec3};
use rand::rngs::StdRng;
use rand::SeedableRng;

use super::config::SimConfig;
use super::measure::SimMeasurement;
use crate::filter::{
    InitialGuess, JointOffsetConfig, JointReading, Measurement, Spread, TrackerConfig,
};
use crate::pose::{random_unit, Pose};

/// Smallest per-axis σ of the initial cloud, metres: even a perfect guess gets a cloud.
pub const MIN_INIT_SIGMA_M: f32 = 0.001;
/// Smallest per-axis σ of the initial cloud, radians (1°).
pub const MIN_INIT_SIGMA_RAD: f32 = 0.017_453_3;

/// The initial guess of a run: the true initial pose moved by exactly `init_error_mm` along a
/// random direction and turned by exactly `init_error_deg` about a random axis through the
/// object centroid (seeded).
pub fn initial_guess(truth: &Pose, centroid: Vec3, config: &SimConfig, seed: u64) -> Pose {
    let mut rng = StdRng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
    let shift = random_unit(&mut rng) * (config.init_error_mm * 1e-3);
    let turn = Quat::from_axis_angle(random_unit(&mut rng), config.init_error_deg.to_radians());
    let c = truth.transform_point(centroid);
    // Turn about the world centroid, then shift.
    let about = Pose::new(turn, c - turn * c);
    Pose::from_translation(shift) * about * *truth
}

/// The tracker configuration of a run: the config's particles, a seed of its own, a cloud
/// around the guess with per-axis σ = 0.6 × the initial error ([`SimConfig::guess_error`];
/// the norm of a 3-D Gaussian with that σ is about the error), at least [`MIN_INIT_SIGMA_M`] / [`MIN_INIT_SIGMA_RAD`];
/// with a joint bias and `config.self_calibrate`, joint-offset estimation with the bias σ as
/// its prior (the hand's known calibration accuracy, as the initial spread is vision's
/// known accuracy) unless `config.tracker` sets its own; the simulated joint noise σ as the
/// tracker's `joint_noise.sigma` unless `config.tracker` names a σ of its own; everything
/// else from `config.tracker`.
pub fn tracker_config(config: &SimConfig, guess: Pose, seed: u64) -> TrackerConfig {
    let (error_mm, error_deg) = config.guess_error();
    let sigma_m = (0.6e-3 * error_mm).max(MIN_INIT_SIGMA_M);
    let sigma_rad = (0.6 * error_deg.to_radians()).max(MIN_INIT_SIGMA_RAD);
    let joint_offsets = match config.tracker.joint_offsets {
        Some(own) => Some(own),
        None if config.self_calibrate && config.joint_bias_deg > 0.0 => Some(JointOffsetConfig {
            sigma: config.joint_bias_deg.to_radians(),
            ..JointOffsetConfig::default()
        }),
        None => None,
    };
    // Told the simulated σ unless the tracker's config names its own.
    let mut joint_noise = config.tracker.joint_noise.clone();
    if joint_noise.sigma == 0.0 && joint_noise.per_joint.is_empty() {
        joint_noise.sigma = config.joint_noise_deg.to_radians();
    }
    TrackerConfig {
        particles: config.particles,
        seed,
        init: InitialGuess::single(guess, Spread::isotropic(sigma_m, sigma_rad)),
        joint_offsets,
        joint_noise,
        ..config.tracker.clone()
    }
}

/// The tracker's form of a simulated measurement. Its time is the simulated `f32` time on a
/// nanosecond clock ([`crate::time::quantize_seconds`]), the time a recording of the run
/// carries, so that replaying the recording gives the tracker the very same `f64`.
pub fn to_measurement(m: &SimMeasurement) -> Measurement {
    let t = f64::from(m.t);
    Measurement {
        // Beyond the clock's 13 days the time stays as it is (and a recording refuses it).
        t: crate::time::quantize_seconds(t).unwrap_or(t),
        joints: JointReading::Ordered(m.joints.clone()),
        palm_world: m.palm_world,
        tactile: m
            .tactile
            .iter()
            .cloned()
            .collect::<BTreeMap<String, bool>>(),
    }
}
