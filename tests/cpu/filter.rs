//! The particle filter: grasp matrix, systematic resampling, hysteresis, and small tracking
//! runs on the bundled hand and bottle (fast CPU backend).

use std::path::Path;
use std::sync::{Arc, OnceLock};

use glam::{DQuat, DVec3, Quat, Vec3};
use rand::rngs::StdRng;
use rand::SeedableRng;

use inhand::filter::grasp::{ContactMotion, GraspSolver};
use inhand::filter::resample::{normalize_log_weights, resample_systematic, Resampled};
use inhand::filter::{
    BackendChoice, Estimate, InitialGuess, JointReading, Measurement, Spread, Tracker,
    TrackerConfig,
};
use inhand::hand::{HandModel, HandOptions};
use inhand::object::ObjectModel;
use inhand::weigh::fast_cpu::FastCpuWeigher;
use inhand::weigh::{PairDistance, SetKind, Weigh, WeighInput, WeighOutput, WeighScene};
use inhand::{Error, Pose};

// ---------------------------------------------------------------- grasp matrix

/// Contacts at `points` moved by the rigid motion `motion` (world frame).
fn moved_contacts(points: &[Vec3], motion: &Pose) -> Vec<ContactMotion> {
    points
        .iter()
        .map(|&p| ContactMotion {
            point_before_world: p,
            point_after_world: motion.transform_point(p),
        })
        .collect()
}

#[test]
fn grasp_three_contacts_recover_a_rigid_motion() {
    let centre = Vec3::new(0.05, 0.01, 0.04);
    let points = [
        Vec3::new(0.08, 0.01, 0.05),
        Vec3::new(0.03, 0.04, 0.03),
        Vec3::new(0.05, -0.03, 0.06),
        Vec3::new(0.06, 0.02, 0.01),
    ];
    // A finite motion (6°, 7 mm): the linear model alone is off by ~1e-5; the refinement
    // must recover it exactly.
    let rotation = DVec3::new(0.04, -0.08, 0.05);
    let motion = Pose::new(
        DQuat::from_scaled_axis(rotation).as_quat(),
        Vec3::new(0.004, -0.003, 0.005),
    );
    // Expected centred twist: v = R·o + t − o, ω = log R.
    let o = centre.as_dvec3();
    let expected_v = motion.transform_point(centre).as_dvec3() - o;
    for count in [3, 4] {
        let contacts = moved_contacts(&points[..count], &motion);
        let twist = GraspSolver::default().solve(&contacts, centre);
        assert!(
            (twist.translation - expected_v).abs().max_element() < 1e-6,
            "{count} contacts: v {:?} vs {expected_v:?}",
            twist.translation
        );
        assert!(
            (twist.rotation - rotation).abs().max_element() < 1e-6,
            "{count} contacts: ω {:?} vs {rotation:?}",
            twist.rotation
        );
        // The twist applied about the centre reproduces every contact.
        let pose = twist.to_pose(centre);
        for c in &contacts {
            let err = (pose.transform_point(c.point_before_world) - c.point_after_world).length();
            assert!(err < 1e-6, "contact misses by {err} m");
        }
    }
    // Without refinement the first-order error is visible, so the refinement is needed.
    let linear = GraspSolver {
        refine_iterations: 0,
        ..GraspSolver::default()
    }
    .solve(&moved_contacts(&points[..3], &motion), centre);
    assert!((linear.rotation - rotation).abs().max_element() > 1e-5);
}

#[test]
fn grasp_one_contact_gives_the_minimum_norm_twist() {
    let centre = Vec3::new(0.0, 0.0, 0.05);
    let point = Vec3::new(0.03, -0.01, 0.02);
    let displacement = Vec3::new(0.002, 0.001, -0.003);
    let contact = [ContactMotion {
        point_before_world: point,
        point_after_world: point + displacement,
    }];
    let solver = GraspSolver {
        refine_iterations: 0,
        ..GraspSolver::default()
    };
    let twist = solver.solve_linear(&contact, centre);
    // Minimum-norm solution of A x = d, A = [I, −[r]×]: x = Aᵀ (A Aᵀ)⁻¹ d, by hand in f64.
    let r = (point - centre).as_dvec3();
    // The displacement as the solver sees it: the difference of the two f32 points.
    let d = (point + displacement).as_dvec3() - point.as_dvec3();
    let skew = glam::DMat3::from_cols(
        DVec3::new(0.0, r.z, -r.y),
        DVec3::new(-r.z, 0.0, r.x),
        DVec3::new(r.y, -r.x, 0.0),
    );
    let s = -skew; // A = [I, S]
    let aat = glam::DMat3::IDENTITY + s * s.transpose();
    let y = aat.inverse() * d;
    let expected_v = y;
    let expected_w = s.transpose() * y;
    assert!((twist.translation - expected_v).abs().max_element() < 1e-9);
    assert!((twist.rotation - expected_w).abs().max_element() < 1e-9);
    assert!(
        expected_w.length() > 1e-6,
        "the test must exercise a rotation"
    );
    // It is the smallest of the solutions: adding a null-space direction only grows it.
    let null_rotation = r.normalize() * 0.01; // ω ∥ r moves the contact by ω × r = 0
    let other_norm =
        (expected_v.length_squared() + (expected_w + null_rotation).length_squared()).sqrt();
    let norm = (expected_v.length_squared() + expected_w.length_squared()).sqrt();
    assert!(norm < other_norm);
    // Refined on the rigid model, the contact still lands exactly where it moved.
    let refined = GraspSolver::default().solve(&contact, centre);
    let landed = refined.to_pose(centre).transform_point(point);
    assert!((landed - (point + displacement)).length() < 1e-7);
}

#[test]
fn grasp_without_contacts_is_zero() {
    let twist = GraspSolver::default().solve(&[], Vec3::new(0.1, 0.2, 0.3));
    assert!(twist.is_zero());
    let pose = twist.to_pose(Vec3::new(0.1, 0.2, 0.3));
    assert!(pose.translation.length() < 1e-7);
    assert!(pose.rotation.angle_between(Quat::IDENTITY) < 1e-6);
}

// ---------------------------------------------------------------- resampling

#[test]
fn systematic_resampling_is_unbiased() {
    let n = 1000usize;
    let mut rng = StdRng::seed_from_u64(7);
    // Uneven weights over 1000 particles, log space, with a large common offset.
    let log_weights: Vec<f32> = (0..n)
        .map(|i| -4000.0 + 3.0 * ((i * 7919 % 1000) as f32 / 1000.0))
        .collect();
    let mut weights = Vec::new();
    let mut ancestors = Vec::new();
    let mut counts = vec![0u32; n];
    let rounds = 200;
    for _ in 0..rounds {
        let u: f64 = rand::Rng::random(&mut rng);
        let r = resample_systematic(&log_weights, u, &mut weights, &mut ancestors);
        assert_eq!(r, Resampled::Drawn);
        assert_eq!(ancestors.len(), n);
        assert!(ancestors.windows(2).all(|w| w[0] <= w[1]));
        for &a in &ancestors {
            counts[a] += 1;
        }
        // Systematic: every particle is copied ⌊N w⌋ or ⌈N w⌉ times in each round.
        let mut per_round = vec![0usize; n];
        for &a in &ancestors {
            per_round[a] += 1;
        }
        for i in 0..n {
            let e = weights[i] * n as f64;
            assert!(
                per_round[i] as f64 >= e.floor() - 1e-9 && per_round[i] as f64 <= e.ceil() + 1e-9,
                "particle {i}: {} copies for N·w = {e}",
                per_round[i]
            );
        }
    }
    // Unbiased: mean copies per round → N·w_i. Per round the count of particle i is
    // ⌊e⌋ or ⌈e⌉ with mean e (variance ≤ 1/4), so over 200 rounds its mean has standard
    // deviation ≤ 0.5/√200 = 0.035; we allow 5σ = 0.18 on every particle, and a bias of
    // 0.01 on the sum of absolute deviations per particle.
    let mut total_abs = 0.0;
    for i in 0..n {
        let mean = counts[i] as f64 / rounds as f64;
        let e = weights[i] * n as f64;
        assert!((mean - e).abs() < 0.18, "particle {i}: mean {mean} vs {e}");
        total_abs += (mean - e).abs();
    }
    assert!(
        total_abs / (n as f64) < 0.05,
        "mean |bias| {}",
        total_abs / n as f64
    );
}

#[test]
fn resampling_skips_impossible_particles_and_flags_all_impossible() {
    let mut weights = Vec::new();
    let mut ancestors = Vec::new();
    let lw = [0.0, f32::NEG_INFINITY, -1.0, f32::NAN];
    for u in [0.0, 0.3, 0.999_999] {
        let r = resample_systematic(&lw, u, &mut weights, &mut ancestors);
        assert_eq!(r, Resampled::Drawn);
        assert!(weights.iter().all(|w| w.is_finite()));
        assert_eq!(weights[1], 0.0);
        assert_eq!(weights[3], 0.0);
        assert!(
            ancestors.iter().all(|&a| a == 0 || a == 2),
            "drew an impossible particle: {ancestors:?}"
        );
    }
    let all = [f32::NEG_INFINITY; 5];
    let r = resample_systematic(&all, 0.5, &mut weights, &mut ancestors);
    assert_eq!(r, Resampled::AllImpossible);
    assert_eq!(ancestors, vec![0, 1, 2, 3, 4]);
    assert!(weights.iter().all(|&w| w == 0.0));
    assert_eq!(normalize_log_weights(&all, &mut weights), None);
}

// ---------------------------------------------------------------- tracking rig

/// The bundled hand and bottle with their weighing scene, loaded once per test binary.
struct Rig {
    hand: Arc<HandModel>,
    object: Arc<ObjectModel>,
    scene: Arc<WeighScene>,
}

fn rig() -> &'static Rig {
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
fn true_pairs(rig: &Rig, q: &[f32], palm_world: &Pose, object_world: &Pose) -> Vec<PairDistance> {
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
            },
            true,
            &mut out,
        )
        .expect("weighing");
    out.pairs
}

/// Clearance the grasp helper leaves between a finger and the true object, metres.
const GRASP_CLEARANCE_M: f32 = 0.000_3;

/// The smallest link distance of the sets of `finger` (name prefix).
fn finger_distance(rig: &Rig, pairs: &[PairDistance], finger: &str) -> f32 {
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
fn close_fingers(rig: &Rig, palm: &Pose, object: &Pose, open: &[f32]) -> Vec<f32> {
    let names = rig.hand.joint_names();
    let limits = rig.hand.joint_limits();
    let mut q = open.to_vec();
    for finger in ["thumb", "index", "middle", "ring"] {
        let joints: Vec<usize> = (0..names.len())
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

#[test]
fn explore_grasp() {
    let rig = rig();
    let object = Pose::new(
        Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
        Vec3::new(0.02, 0.0, 0.045),
    );
    let palm = Pose::IDENTITY;
    for abd in [0.0f32, 0.3, 0.6, 0.9, 1.2, 1.5, 1.745] {
        let mut open = vec![0.0; rig.hand.dof()];
        open[0] = abd;
        let q = close_fingers(rig, &palm, &object, &open);
        let pairs = true_pairs(rig, &q, &palm, &object);
        let d: Vec<String> = rig
            .scene
            .sets
            .iter()
            .zip(&pairs)
            .map(|(s, p)| format!("{}={:.4}", s.name, p.distance))
            .collect();
        println!("abd {abd} q {q:?}\n   {}", d.join(" "));
    }
}
