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
//!
//! [`ContactSlipMeter`] measures a truth against the tracker's premise that contacts move with
//! the object: how far each contact's point slips over the object while the contact lasts.

use std::sync::Arc;

use glam::Vec3;
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

use super::truth::TruthProbe;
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

/// A contact in progress: the link point that touched and where it touched the object.
#[derive(Clone, Copy, Debug, PartialEq)]
struct OpenContact {
    /// The touching sample in its link's frame (a material point of the link), metres.
    point_link: Vec3,
    /// Where that point was in the object frame when the contact began, metres.
    point_object: Vec3,
}

/// The contact slip of a trajectory, step by step: a link set whose true pair distance is
/// below the touch distance is in contact; when its contact begins, the meter notes the
/// touching sample (the link's nearest, a material point of the link) and where it is in the
/// OBJECT frame; while the contact lasts, the contact's slip is how far that same link point
/// has moved in the object frame since (a contact that sticks: 0; one that slides 3 mm over
/// the surface: 3 mm; one that rolls: the distance its first touching point left). The
/// contact ends when the set's distance reaches the touch distance; touching again later
/// starts a new contact. Every link set counts, the palm's too (an object sliding on the palm
/// breaks the premise as much as on a finger).
///
/// It reads only the steps' geometry (palm, joints, object), so it checks any truth, scripted
/// or simulated, independently of how it was made.
pub struct ContactSlipMeter {
    hand: Arc<HandModel>,
    probe: TruthProbe,
    touch_distance: f32,
    /// Per scene set (link sets only), the contact in progress.
    open: Vec<Option<OpenContact>>,
}

impl ContactSlipMeter {
    /// A meter of `hand` against the object of `scene`; a link set whose pair distance is
    /// below `touch_distance` (metres) is in contact.
    pub fn new(hand: Arc<HandModel>, scene: Arc<WeighScene>, touch_distance: f32) -> Self {
        Self {
            open: vec![None; scene.sets.len()],
            probe: TruthProbe::new(scene),
            hand,
            touch_distance,
        }
    }

    /// The step with the palm at `palm_world`, the joints at `q` and the object at
    /// `object_world`: the largest slip of a contact in progress (metres, 0 if none).
    pub fn observe(&mut self, palm_world: &Pose, q: &[f32], object_world: &Pose) -> Result<f32> {
        let poses = self.hand.link_poses_world(palm_world, q)?;
        let scene = self.probe.scene_arc();
        let pairs = self.probe.link_pairs(object_world, &poses)?;
        Ok(observe_pairs(
            &mut self.open,
            &scene,
            pairs,
            &poses,
            object_world,
            self.touch_distance,
        ))
    }
}

/// [`ContactSlipMeter::observe`] on pair distances already computed.
fn observe_pairs(
    open: &mut [Option<OpenContact>],
    scene: &WeighScene,
    pairs: &[PairDistance],
    link_poses_world: &[Pose],
    object_world: &Pose,
    touch_distance: f32,
) -> f32 {
    let to_object = object_world.inverse();
    let mut worst = 0.0f32;
    for ((set, pair), contact) in scene.sets.iter().zip(pairs).zip(open.iter_mut()) {
        let touching = set.kind == SetKind::Link
            && pair.distance < touch_distance
            && pair.sample_index != PairDistance::NO_SAMPLE;
        if !touching {
            *contact = None;
            continue;
        }
        let pose = link_poses_world[set.link];
        let started = contact.get_or_insert_with(|| {
            let point_link = set.points[pair.sample_index as usize];
            OpenContact {
                point_link,
                point_object: to_object.transform_point(pose.transform_point(point_link)),
            }
        });
        let now = to_object.transform_point(pose.transform_point(started.point_link));
        worst = worst.max((now - started.point_object).length());
    }
    worst
}
