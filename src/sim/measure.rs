//! Simulated measurements (paper IV.A): joint encoders with a constant per-run bias and white
//! noise, the palm pose from the arm, tactile readings from the true distances.
//!
//! - Joints: `q_measured = clamp(q_true + b + ε)`, `b ~ N(0, bias²)` drawn once per run and
//!   joint, `ε ~ N(0, noise²)` per step and joint. The result is clamped to the joint limits
//!   (a real encoder reports within the hand's range, and the tracker refuses out-of-limit
//!   joints), so a joint resting on its limit loses part of its bias.
//! - Palm pose: exact (the arm's kinematics are not what the paper studies).
//! - Tactile: sensor k reports contact when the true pair distance of its patch is below the
//!   threshold (`--tactile-threshold-mm`, 1 mm by default).

use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

use crate::hand::HandModel;
use crate::pose::Pose;
use crate::weigh::{PairDistance, SetKind, WeighScene};
use crate::Result;

/// One simulated measurement, in the simulator's own terms (converted for the tracker by
/// [`crate::sim::track`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SimMeasurement {
    /// Time, seconds.
    pub t: f32,
    /// Measured actuated joints (hand order), radians or metres.
    pub joints: Vec<f32>,
    /// Palm pose in the world.
    pub palm_world: Pose,
    /// Per sensor (hand order): name and contact flag.
    pub tactile: Vec<(String, bool)>,
}

/// The noise model of one run.
pub struct JointSensor {
    bias: Vec<f32>,
    noise: Option<Normal<f32>>,
    rng: StdRng,
    limits: Vec<(f32, f32)>,
}

impl JointSensor {
    /// Draws the per-joint bias of a run from `seed`; σ in radians.
    pub fn new(hand: &HandModel, bias_sigma: f32, noise_sigma: f32, seed: u64) -> Result<Self> {
        let mut rng = StdRng::seed_from_u64(seed);
        let dof = hand.actuated_joints().len();
        let bias = if bias_sigma > 0.0 {
            let normal = Normal::new(0.0, bias_sigma).map_err(|e| {
                crate::Error::invalid("--joint-bias-deg", format!("invalid σ: {e}"))
            })?;
            (0..dof).map(|_| normal.sample(&mut rng)).collect()
        } else {
            vec![0.0; dof]
        };
        let noise = if noise_sigma > 0.0 {
            Some(Normal::new(0.0, noise_sigma).map_err(|e| {
                crate::Error::invalid("--joint-noise-deg", format!("invalid σ: {e}"))
            })?)
        } else {
            None
        };
        Ok(Self {
            bias,
            noise,
            rng,
            limits: hand.joint_limits(),
        })
    }

    /// The per-joint bias of this run (radians or metres).
    pub fn bias(&self) -> &[f32] {
        &self.bias
    }

    /// A noisy, biased reading of `q_true`, clamped to the limits.
    pub fn read(&mut self, q_true: &[f32]) -> Vec<f32> {
        q_true
            .iter()
            .zip(&self.bias)
            .zip(&self.limits)
            .map(|((q, b), (lo, hi))| {
                let e = self.noise.map_or(0.0, |n| n.sample(&mut self.rng));
                (q + b + e).clamp(*lo, *hi)
            })
            .collect()
    }
}

/// Tactile readings from the true pair distances of the scene's sensor sets.
pub fn tactile_readings(
    scene: &WeighScene,
    pairs: &[PairDistance],
    threshold: f32,
) -> Vec<(String, bool)> {
    scene
        .sets
        .iter()
        .zip(pairs)
        .filter(|(set, _)| set.kind == SetKind::Sensor)
        .map(|(set, pair)| (set.name.clone(), pair.distance < threshold))
        .collect()
}
