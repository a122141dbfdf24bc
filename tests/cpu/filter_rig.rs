//! The tracking rig shared by `tests/cpu/filter.rs` and `tests/gpu/tracking.rs`: the bundled
//! hand and bottle, a cheap auto-grasp (close each finger until it touches the true object),
//! simulated measurements and error measures.
#![allow(dead_code)]

use std::path::Path;
use std::sync::{Arc, OnceLock};

use glam::{Quat, Vec3};

use inhand::filter::particles::perturb_about;
use inhand::filter::{
    BackendChoice, Estimate, InitialGuess, JointReading, Measurement, Spread, Tracker,
    TrackerConfig,
};
use inhand::hand::{HandModel, HandOptions};
use inhand::model::ModelParams;
use inhand::object::ObjectModel;
use inhand::weigh::fast_cpu::FastCpuWeigher;
use inhand::weigh::{PairDistance, SetKind, Weigh, WeighInput, WeighOutput, WeighScene};
use inhand::Pose;

/// The bundled hand and bottle with their weighing scene, loaded once per test binary.
pub struct Rig {
    pub hand: Arc<HandModel>,
    pub object: Arc<ObjectModel>,
    pub scene: Arc<WeighScene>,
}

pub fn rig() -> &'static Rig {
    static RIG: OnceLock<Rig> = OnceLock::new();
    RIG.get_or_init(|| {
        let hand = HandModel::load_urdf(
            Path::new("assets/hands/inhand_hand/inhand_hand.urdf"),
            &HandOptions::default(),
        )
        .expect("bundled hand loads");
        let object = ObjectModel::load(Path::new("assets/objects/bottle.obj"), Vec3::ONE)
            .expect("bundled bottle loads");
        let scene =
            WeighScene::new(&hand, &object, TrackerConfig::default().model).expect("scene builds");
        Rig {
            hand: Arc::new(hand),
            object: Arc::new(object),
            scene: Arc::new(scene),
        }
    })
}

/// True pair distances (one per sample set) of the object at `object_world`.
pub fn true_pairs(
    rig: &Rig,
    q: &[f32],
    palm_world: &Pose,
    object_world: &Pose,
) -> Vec<PairDistance> {
    let links = rig.hand.link_poses_world(palm_world, q).expect("valid q");
    let active = vec![true; rig.scene.sensor_count()];
    let mut weigher = FastCpuWeigher::new(rig.scene.clone());
    let mut out = WeighOutput::default();
    weigher
        .weigh(
            &WeighInput {
                particles: std::slice::from_ref(object_world),
                link_poses_world: &links,
                active_sensors: &active,
                set_sigmas: &[],
            },
            true,
            &mut out,
        )
        .expect("weighing");
    out.pairs
}

/// Clearance the grasp helper leaves between a finger and the true object, metres.
pub const GRASP_CLEARANCE_M: f32 = 0.000_3;

/// The smallest link distance of the sets of `finger` (name prefix).
pub fn finger_distance(rig: &Rig, pairs: &[PairDistance], finger: &str) -> f32 {
    rig.scene
        .sets
        .iter()
        .zip(pairs)
        .filter(|(s, _)| s.kind == SetKind::Link && s.name.starts_with(finger))
        .map(|(_, p)| p.distance)
        .fold(f32::INFINITY, f32::min)
}

/// Closes each finger's flexion joints together (fraction `s` of their range, from `open`)
/// until the finger comes within [`GRASP_CLEARANCE_M`] of the true object; a finger that
/// would touch nothing stays open. A cheap stand-in for the simulation's auto-grasp.
pub fn close_fingers(rig: &Rig, palm: &Pose, object: &Pose, open: &[f32]) -> Vec<f32> {
    let names = rig.hand.joint_names();
    let limits = rig.hand.joint_limits();
    let mut q = open.to_vec();
    for finger in ["thumb", "index", "middle", "ring"] {
        let joints: Vec<usize> = (0..names.len())
            // The thumb opposes by abduction: it closes with all its joints.
            .filter(|&j| names[j].starts_with(finger) && !names[j].ends_with("_abd"))
            .collect();
        let at = |s: f32, q: &mut Vec<f32>| {
            for &j in &joints {
                q[j] = open[j] + s * (limits[j].1 - open[j]);
            }
        };
        let gap = |s: f32, q: &mut Vec<f32>| {
            at(s, q);
            finger_distance(rig, &true_pairs(rig, q, palm, object), finger) - GRASP_CLEARANCE_M
        };
        if gap(0.0, &mut q) <= 0.0 {
            at(0.0, &mut q);
            continue;
        }
        let steps = 40;
        let mut lo = 0.0f32;
        let mut hi = None;
        for k in 1..=steps {
            let s = k as f32 / steps as f32;
            if gap(s, &mut q) <= 0.0 {
                hi = Some(s);
                break;
            }
            lo = s;
        }
        let Some(mut hi) = hi else {
            at(0.0, &mut q);
            continue;
        };
        for _ in 0..24 {
            let mid = 0.5 * (lo + hi);
            if gap(mid, &mut q) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        at(lo, &mut q);
    }
    q
}

/// Tactile threshold of the simulated sensors: a patch closer than this to the true object
/// reports contact, metres.
pub const TOUCH_M: f32 = 0.001;

/// The test grasp: palm at the world origin, the bottle lying across the palm (its axis,
/// object z, along world y) with 1.5 mm clearance, its shoulder under the ring finger.
pub fn grasp_setup(rig: &Rig) -> (Pose, Pose, Vec<f32>, Vec<f32>) {
    let palm = Pose::IDENTITY;
    let object = Pose::new(
        Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
        Vec3::new(0.02, 0.0, 0.045),
    );
    let open = vec![0.0; rig.hand.dof()];
    let closed = close_fingers(rig, &palm, &object, &open);
    (palm, object, open, closed)
}

/// The measurement of the true scene: joints, palm, and the sensors within [`TOUCH_M`].
pub fn measure(rig: &Rig, t: f64, q: &[f32], palm: &Pose, object: &Pose) -> Measurement {
    let pairs = true_pairs(rig, q, palm, object);
    let links = rig.scene.link_sets().len();
    let tactile = rig
        .scene
        .sensor_sets()
        .iter()
        .zip(&pairs[links..])
        .map(|(s, p)| (s.name.clone(), p.distance < TOUCH_M))
        .collect();
    Measurement {
        t,
        joints: JointReading::Ordered(q.to_vec()),
        palm_world: *palm,
        tactile,
    }
}

/// Errors of an estimate against the truth: the centroid's distance across the bottle axis
/// and along it (metres), and the tilt of the axis (radians). Translation along the axis and
/// rotation about it are unobservable for a body of revolution (paper IV.A).
pub fn errors(rig: &Rig, estimate: &Pose, truth: &Pose) -> (f32, f32, f32) {
    let c = rig.object.centroid;
    let delta = estimate.transform_point(c) - truth.transform_point(c);
    let axis = truth.transform_vector(Vec3::Z);
    let along = delta.dot(axis);
    let across = (delta - along * axis).length();
    let tilt = estimate.transform_vector(Vec3::Z).angle_between(axis);
    (across, along.abs(), tilt)
}

/// Linear interpolation of joint vectors.
pub fn lerp_q(a: &[f32], b: &[f32], s: f32) -> Vec<f32> {
    a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect()
}

pub fn config_around(guess: Pose, spread: Spread, particles: usize, seed: u64) -> TrackerConfig {
    TrackerConfig {
        particles,
        seed,
        init: InitialGuess::single(guess, spread),
        ..TrackerConfig::default()
    }
}

pub fn cpu_tracker(config: TrackerConfig) -> Tracker {
    tracker_on(config, BackendChoice::Cpu)
}

/// A tracker on `backend` (a new scene when `config.model` is not the rig's).
pub fn tracker_on(config: TrackerConfig, backend: BackendChoice) -> Tracker {
    let rig = rig();
    if config.model == rig.scene.params {
        Tracker::with_scene(
            rig.hand.clone(),
            rig.object.clone(),
            rig.scene.clone(),
            config,
            backend,
        )
    } else {
        Tracker::new(rig.hand.clone(), rig.object.clone(), config, backend)
    }
    .expect("tracker")
}

/// The held-still run: fingers close from open onto the still bottle over `close_steps`,
/// then hold for `hold_steps`; returns every estimate and the truth.
pub fn run_closing(
    tracker: &mut Tracker,
    close_steps: usize,
    hold_steps: usize,
) -> (Vec<Estimate>, Pose) {
    let rig = rig();
    let (palm, object, open, closed) = grasp_setup(rig);
    let mut estimates = Vec::new();
    for k in 0..=close_steps + hold_steps {
        let s = (k as f32 / close_steps as f32).min(1.0);
        let q = lerp_q(&open, &closed, s);
        let m = measure(rig, k as f64 * 0.05, &q, &palm, &object);
        estimates.push(tracker.step(&m).expect("step"));
    }
    (estimates, object)
}

/// The test's measurement model: σ_l = σ_s = 1 mm. The σ set the precision the filter can
/// reach: in this grasp a pose 2 mm off costs only ~0.5 nats at the default 2 mm, less than
/// the hysteresis margin, so the default leaves ~5 mm of slack across the bottle axis.
pub fn tight_model() -> ModelParams {
    ModelParams {
        sigma_link: 0.001,
        sigma_sensor: 0.001,
        d_max: 0.006,
        ..ModelParams::default()
    }
}

/// The guess 10 mm (across the bottle axis) and 10° (tilting the axis) from the truth.
pub fn offset_guess(truth: &Pose) -> Pose {
    let s = 0.01 / 2f64.sqrt();
    perturb_about(
        truth,
        rig().object.centroid,
        [s, s, 0.0, 10f64.to_radians(), 0.0, 0.0],
    )
}
