//! The particle filter: grasp matrix, systematic resampling, hysteresis, and small tracking
//! runs on the bundled hand and bottle (fast CPU backend).

use std::path::Path;
use std::sync::{Arc, Mutex, OnceLock};

use glam::{DQuat, DVec3, Quat, Vec3};
use rand::rngs::StdRng;
use rand::SeedableRng;

use inhand::filter::grasp::{ContactMotion, GraspSolver};
use inhand::filter::particles::perturb_about;
use inhand::filter::resample::{normalize_log_weights, resample_systematic, Resampled};
use inhand::filter::{
    BackendChoice, Estimate, InitialGuess, JointReading, Measurement, Spread, Tracker,
    TrackerConfig,
};
use inhand::filter::{ResamplePolicy, StaticPredictor};
use inhand::hand::{HandModel, HandOptions};
use inhand::model::ModelParams;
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
const TOUCH_M: f32 = 0.001;

/// The test grasp: palm at the world origin, the bottle lying across the palm (its axis,
/// object z, along world y) with 1.5 mm clearance, its shoulder under the ring finger.
fn grasp_setup(rig: &Rig) -> (Pose, Pose, Vec<f32>, Vec<f32>) {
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
fn measure(rig: &Rig, t: f64, q: &[f32], palm: &Pose, object: &Pose) -> Measurement {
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
fn errors(rig: &Rig, estimate: &Pose, truth: &Pose) -> (f32, f32, f32) {
    let c = rig.object.centroid;
    let delta = estimate.transform_point(c) - truth.transform_point(c);
    let axis = truth.transform_vector(Vec3::Z);
    let along = delta.dot(axis);
    let across = (delta - along * axis).length();
    let tilt = estimate.transform_vector(Vec3::Z).angle_between(axis);
    (across, along.abs(), tilt)
}

/// Linear interpolation of joint vectors.
fn lerp_q(a: &[f32], b: &[f32], s: f32) -> Vec<f32> {
    a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect()
}

fn config_around(guess: Pose, spread: Spread, particles: usize, seed: u64) -> TrackerConfig {
    TrackerConfig {
        particles,
        seed,
        init: InitialGuess::single(guess, spread),
        ..TrackerConfig::default()
    }
}

fn cpu_tracker(config: TrackerConfig) -> Tracker {
    let rig = rig();
    Tracker::with_scene(
        rig.hand.clone(),
        rig.object.clone(),
        rig.scene.clone(),
        config,
        BackendChoice::Cpu,
    )
    .expect("tracker")
}

/// The held-still run: fingers close from open onto the still bottle over `close_steps`,
/// then hold for `hold_steps`; returns every estimate and the truth.
fn run_closing(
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
fn tight_model() -> ModelParams {
    ModelParams {
        sigma_link: 0.001,
        sigma_sensor: 0.001,
        d_max: 0.006,
    }
}

/// The guess 10 mm (across the bottle axis) and 10° (tilting the axis) from the truth.
fn offset_guess(truth: &Pose) -> Pose {
    let s = 0.01 / 2f64.sqrt();
    perturb_about(
        truth,
        rig().object.centroid,
        [s, s, 0.0, 10f64.to_radians(), 0.0, 0.0],
    )
}

/// Held still while the fingers close: from 10 mm / 10° the estimate converges to within
/// 3 mm across the bottle axis. (Along the axis and about it a body of revolution is
/// unobservable, paper IV.A: those are bounded, not asserted to converge.) Seeds 0-7 all
/// end within 2.5 mm; this runs seed 0.
#[test]
fn tracking_converges_while_fingers_close() {
    let rig = rig();
    let (_, truth, _, _) = grasp_setup(rig);
    let guess = offset_guess(&truth);
    let (across0, _, tilt0) = errors(rig, &guess, &truth);
    assert!((across0 - 0.01).abs() < 1e-4 && (tilt0 - 10f32.to_radians()).abs() < 1e-3);
    let n: usize = std::env::var("N").ok().and_then(|v| v.parse().ok()).unwrap_or(300);
    let seed: u64 = std::env::var("SEED").ok().and_then(|v| v.parse().ok()).unwrap_or(0);
    let mut config = config_around(guess, Spread::isotropic(0.006, 0.1), n, seed);
    config.model = tight_model();
    let mut tracker = Tracker::new(
        rig.hand.clone(),
        rig.object.clone(),
        config,
        BackendChoice::Cpu,
    )
    .expect("tracker");
    let (estimates, truth) = run_closing(&mut tracker, 10, 20);
    let last = estimates.last().unwrap();
    let (across, along, tilt) = errors(rig, &last.pose, &truth);
    println!(
        "final: across {across:.4} m, along {along:.4} m, tilt {tilt:.3} rad, ll {}",
        last.log_likelihood
    );
    assert!(
        across <= 0.003,
        "across-axis error {across} m after convergence"
    );
    assert!(along <= 0.01, "along-axis drift {along} m");
    assert!(tilt < tilt0, "tilt {tilt} rad did not improve on {tilt0}");
    assert!(last.plausible && last.contacts >= 3, "{last:?}");
    // Before any finger touched, the guess was not corrected: the fingers did it.
    let (early, _, _) = errors(rig, &estimates[3].pose, &truth);
    assert!(early > 0.005, "converged before contact ({early} m)");
}

/// Pick and carry: with the bottle grasped the palm moves 10 cm; the estimate follows the
/// object within 2 mm. After the fingers open and the palm backs away, it stays put.
#[test]
fn pick_carry_and_release() {
    let rig = rig();
    let (palm0, object0, open, closed) = grasp_setup(rig);
    let guess = perturb_about(
        &object0,
        rig.object.centroid,
        [0.0005, -0.0005, 0.0005, 0.005, 0.0, 0.005],
    );
    let mut tracker = cpu_tracker(config_around(guess, Spread::isotropic(0.001, 0.02), 300, 3));
    let centre = |p: &Pose| p.transform_point(rig.object.centroid);
    let mut t = 0.0;
    let mut step = |q: &[f32], palm: &Pose, truth: &Pose, tracker: &mut Tracker| {
        let e = tracker
            .step(&measure(rig, t, q, palm, truth))
            .expect("step");
        t += 0.05;
        e
    };
    for _ in 0..3 {
        step(&closed, &palm0, &object0, &mut tracker);
    }
    let direction = Vec3::new(0.3, 0.2, 0.93).normalize();
    let (mut palm, mut truth) = (palm0, object0);
    let mut worst = 0.0f32;
    let start_error = centre(&tracker.estimate_pose()) - centre(&object0);
    for k in 1..=20 {
        let shift = Pose::from_translation(direction * (0.1 * k as f32 / 20.0));
        palm = shift * palm0;
        truth = shift * object0;
        let e = step(&closed, &palm, &truth, &mut tracker);
        // Following: the estimate moves as the object does (its initial error aside).
        let error = centre(&e.pose) - centre(&truth);
        worst = worst.max((error - start_error).length());
        assert!(e.contacts > 0, "carried without contacts at step {k}");
    }
    println!(
        "carry: start error {:.4} m, worst change {worst:.4} m",
        start_error.length()
    );
    assert!(start_error.length() < 0.004);
    assert!(
        worst <= 0.002,
        "estimate lagged the carried object by {worst} m"
    );
    assert!((centre(&truth) - centre(&object0)).length() > 0.099);
    for k in 1..=5 {
        step(
            &lerp_q(&closed, &open, k as f32 / 5.0),
            &palm,
            &truth,
            &mut tracker,
        );
    }
    let released = tracker.estimate_pose();
    let error = centre(&released) - centre(&truth);
    assert!(
        (error - start_error).length() <= 0.002,
        "after opening: {error}"
    );
    let palm_released = palm;
    for k in 1..=10 {
        palm = Pose::from_translation(Vec3::new(0.0, 0.0, -0.005 * k as f32)) * palm_released;
        let e = step(&open, &palm, &truth, &mut tracker);
        assert_eq!(e.contacts, 0, "the retreating hand still moves the object");
    }
    let moved = (centre(&tracker.estimate_pose()) - centre(&released)).length();
    println!("release: estimate moved {moved:.5} m while the palm backed off 5 cm");
    assert!(
        moved <= 0.0005,
        "estimate followed the retreating hand by {moved} m"
    );
}

/// Same seed and CPU backend: bit-identical estimates; another seed differs.
#[test]
fn same_seed_gives_identical_estimates() {
    let rig = rig();
    let (_, truth, _, _) = grasp_setup(rig);
    let run = |seed| {
        let mut tracker = cpu_tracker(config_around(
            offset_guess(&truth),
            Spread::isotropic(0.006, 0.1),
            100,
            seed,
        ));
        run_closing(&mut tracker, 6, 2).0
    };
    let a = run(11);
    let b = run(11);
    assert_eq!(a, b);
    let c = run(12);
    assert_ne!(a, c);
}

// ---------------------------------------------------------------- synthetic weighings

/// What the synthetic backend scores: `−slope · |x − target_x|` for a particle at x.
#[derive(Clone, Copy, Debug)]
struct Line {
    target_x: f32,
    slope: f32,
}

/// A backend with a log-weight set by the test through a shared [`Line`]; every particle's
/// pairs are `distances` (no samples).
struct LineWeigher {
    line: Arc<Mutex<Line>>,
    distances: Vec<f32>,
}

impl Weigh for LineWeigher {
    fn name(&self) -> String {
        "test-line".into()
    }
    fn weigh(
        &mut self,
        input: &WeighInput<'_>,
        _pairs: bool,
        out: &mut WeighOutput,
    ) -> inhand::Result<()> {
        let line = *self.line.lock().unwrap();
        out.log_weights = input
            .particles
            .iter()
            .map(|p| -line.slope * (p.translation.x - line.target_x).abs())
            .collect();
        out.pairs.clear();
        for _ in input.particles {
            out.pairs
                .extend(self.distances.iter().map(|&d| PairDistance {
                    distance: d,
                    sample_index: PairDistance::NO_SAMPLE,
                }));
        }
        Ok(())
    }
}

fn still_measurement(t: f64) -> Measurement {
    Measurement {
        t,
        joints: JointReading::Ordered(vec![0.0; rig().hand.dof()]),
        palm_world: Pose::IDENTITY,
        tactile: Default::default(),
    }
}

/// A tracker of 200 particles on the synthetic backend: no motion, no noise, margin 1.
fn line_tracker(
    init: InitialGuess,
    line: Arc<Mutex<Line>>,
    distances: Vec<f32>,
    resample: ResamplePolicy,
) -> Tracker {
    let rig = rig();
    let mut config = TrackerConfig {
        particles: 200,
        init,
        resample,
        hysteresis_margin: 1.0,
        implausible_steps: 3,
        ..TrackerConfig::default()
    };
    config.process_noise.position_m = 0.0;
    config.process_noise.rotation_rad = 0.0;
    Tracker::with_scene(
        rig.hand.clone(),
        rig.object.clone(),
        rig.scene.clone(),
        config,
        BackendChoice::Custom(Box::new(LineWeigher { line, distances })),
    )
    .expect("tracker")
    .with_predictor(Box::new(StaticPredictor))
}

fn line(target_x: f32, slope: f32) -> Arc<Mutex<Line>> {
    Arc::new(Mutex::new(Line { target_x, slope }))
}

#[test]
fn hysteresis_keeps_the_estimate_unless_clearly_beaten() {
    let shared = line(0.0, 1250.0);
    let sets = rig().scene.sets.len();
    let guess = Pose::IDENTITY;
    let init = InitialGuess::single(guess, Spread::isotropic(0.005, 0.0));
    // Never resampling keeps the cloud spread, so particles near every target exist.
    let never = ResamplePolicy::BelowEss(1e-6);
    let mut tracker = line_tracker(init, shared.clone(), vec![0.01; sets], never);
    let e0 = tracker.step(&still_measurement(0.0)).unwrap();
    assert_eq!(e0.pose, guess, "the guess is the best pose at step 0");
    assert!(!e0.switched);
    // Marginally better: the target moves 0.4 mm, the kept estimate scores −0.5 and the
    // best particle better, but by less than the margin.
    shared.lock().unwrap().target_x = 0.0004;
    let e1 = tracker.step(&still_measurement(0.05)).unwrap();
    assert!(e1.best_log_likelihood > e1.log_likelihood + 0.3, "{e1:?}");
    assert!(e1.best_log_likelihood < e1.log_likelihood + 1.0);
    assert!(!e1.switched);
    assert_eq!(
        e1.pose, guess,
        "a marginally better particle moved the estimate"
    );
    // Clearly better: 4 mm away the kept estimate scores −5; particles near the target win.
    shared.lock().unwrap().target_x = 0.004;
    let e2 = tracker.step(&still_measurement(0.1)).unwrap();
    assert!(e2.switched, "{e2:?}");
    assert!(
        (e2.pose.translation.x - 0.004).abs() < 0.001,
        "{:?}",
        e2.pose
    );
    assert_eq!(e2.log_likelihood, e2.best_log_likelihood);
    assert!(e2.log_likelihood > -4.0);
}

#[test]
fn two_hypotheses_survive_until_one_is_ruled_out() {
    let shared = line(0.0, 0.0);
    let sets = rig().scene.sets.len();
    let flipped = Pose::new(
        Quat::from_rotation_x(std::f32::consts::PI),
        Vec3::new(0.02, 0.0, 0.0),
    );
    let init = InitialGuess {
        hypotheses: vec![(Pose::IDENTITY, 3.0), (flipped, 1.0)],
        spread: Spread::isotropic(0.001, 0.01),
    };
    let mut tracker = line_tracker(
        init,
        shared.clone(),
        vec![0.01; sets],
        ResamplePolicy::Always,
    );
    let near = |t: &Tracker, x: f32| {
        t.particles()
            .iter()
            .filter(|p| (p.translation.x - x).abs() < 0.006)
            .count()
    };
    // Shares follow the weights.
    assert_eq!((near(&tracker, 0.0), near(&tracker, 0.02)), (150, 50));
    // Slope 0: nothing tells them apart; both survive resampling.
    for k in 0..5 {
        tracker.step(&still_measurement(k as f64 * 0.05)).unwrap();
    }
    assert_eq!((near(&tracker, 0.0), near(&tracker, 0.02)), (150, 50));
    // A measurement that rules out the flipped one (−100 at 2 cm).
    shared.lock().unwrap().slope = 5000.0;
    let e = tracker.step(&still_measurement(0.3)).unwrap();
    assert_eq!((near(&tracker, 0.0), near(&tracker, 0.02)), (200, 0));
    assert!(e.pose.translation.x.abs() < 0.006);
}

#[test]
fn implausible_steps_are_flagged_then_recovered() {
    let shared = line(0.0, 0.0);
    let sets = rig().scene.sets.len();
    // Two links penetrate (sets 1 and 3), one sensor set is negative but is not a link.
    let mut distances = vec![0.01; sets];
    distances[1] = -0.002;
    distances[3] = -0.005;
    *distances.last_mut().unwrap() = -0.009;
    let guess = Pose::from_translation(Vec3::new(0.1, 0.0, 0.0));
    let init = InitialGuess::single(guess, Spread::isotropic(0.002, 0.02));
    let mut tracker = line_tracker(init, shared.clone(), distances, ResamplePolicy::Always);
    let e = tracker.step(&still_measurement(0.0)).unwrap();
    assert!(e.plausible && e.plausible_now && !e.recovered);
    let names = &rig().scene.sets;
    assert_eq!(
        e.contradicting_links,
        vec![
            (names[3].name.clone(), -0.005),
            (names[1].name.clone(), -0.002)
        ]
    );
    // Every pose now scores about −1000 (threshold −20): implausible, for k = 3 steps.
    {
        let mut l = shared.lock().unwrap();
        l.slope = 1e4;
        l.target_x = -0.0;
    }
    let mut flags = Vec::new();
    let mut spread_y = 0.0f32;
    for k in 1..=4 {
        let e = tracker.step(&still_measurement(k as f64 * 0.05)).unwrap();
        assert!(!e.plausible_now && e.log_likelihood < -500.0);
        flags.push((e.plausible, e.recovered));
        if e.recovered {
            // Re-spread with the inflated initial spread (3 × 2 mm) around the estimate.
            let y2: f32 = tracker
                .particles()
                .iter()
                .map(|p| p.translation.y.powi(2))
                .sum();
            spread_y = (y2 / 200.0).sqrt();
        }
    }
    assert_eq!(
        flags,
        vec![(true, false), (true, false), (false, true), (true, false)]
    );
    assert!(
        spread_y > 0.0045 && spread_y < 0.0075,
        "σ_y {spread_y} after recovery"
    );
}

#[test]
fn all_impossible_weights_are_implausible_not_nan() {
    struct Impossible(usize);
    impl Weigh for Impossible {
        fn name(&self) -> String {
            "impossible".into()
        }
        fn weigh(
            &mut self,
            input: &WeighInput<'_>,
            _: bool,
            out: &mut WeighOutput,
        ) -> inhand::Result<()> {
            out.log_weights = vec![f32::NEG_INFINITY; input.particles.len()];
            out.pairs = vec![PairDistance::default(); input.particles.len() * self.0];
            Ok(())
        }
    }
    let rig = rig();
    let config = TrackerConfig {
        particles: 50,
        ..TrackerConfig::default()
    };
    let mut tracker = Tracker::with_scene(
        rig.hand.clone(),
        rig.object.clone(),
        rig.scene.clone(),
        config,
        BackendChoice::Custom(Box::new(Impossible(rig.scene.sets.len()))),
    )
    .unwrap();
    let before = tracker.particles().to_vec();
    let e = tracker.step(&still_measurement(0.0)).unwrap();
    assert!(!e.plausible_now);
    assert_eq!(e.ess, 0.0);
    assert_eq!(e.log_likelihood, f32::MIN);
    assert!(e.pose.is_finite() && e.mean.is_finite());
    assert!(e.covariance.iter().flatten().all(|x| x.is_finite()));
    assert_eq!(tracker.particles(), &before[..], "nothing to resample from");
    serde_json::to_string(&e).expect("serialisable");
}

// ---------------------------------------------------------------- bad input

#[test]
fn bad_config_and_measurements_are_errors() {
    let rig = rig();
    let zero = TrackerConfig {
        particles: 0,
        ..TrackerConfig::default()
    };
    match Tracker::with_scene(
        rig.hand.clone(),
        rig.object.clone(),
        rig.scene.clone(),
        zero,
        BackendChoice::Cpu,
    ) {
        Err(Error::InvalidInput { field, .. }) => assert_eq!(field, "particles"),
        other => panic!(
            "expected an error naming particles, got {:?}",
            other.map(|_| ())
        ),
    }
    let mut cov = [[0.0f64; 6]; 6];
    cov[0][0] = -1.0;
    let bad_spread = TrackerConfig {
        init: InitialGuess::single(Pose::IDENTITY, Spread::Covariance(cov)),
        ..TrackerConfig::default()
    };
    assert!(
        matches!(bad_spread.validate(), Err(Error::InvalidInput { field, .. }) if field == "init.spread")
    );

    let mut tracker = cpu_tracker(TrackerConfig {
        particles: 20,
        ..TrackerConfig::default()
    });
    let dof = rig.hand.dof();
    let ok = still_measurement(1.0);
    let field_of = |r: inhand::Result<Estimate>| match r {
        Err(Error::InvalidInput { field, .. }) => field,
        other => panic!("expected InvalidInput, got {:?}", other.map(|_| ())),
    };
    let mut nan = ok.clone();
    nan.joints = JointReading::Ordered(vec![f32::NAN; dof]);
    assert!(field_of(tracker.step(&nan)).contains("joint"));
    let mut short = ok.clone();
    short.joints = JointReading::Ordered(vec![0.0; dof - 1]);
    assert_eq!(field_of(tracker.step(&short)), "joint vector");
    let mut beyond = ok.clone();
    let mut q = vec![0.0; dof];
    q[1] = 10.0;
    beyond.joints = JointReading::Ordered(q);
    assert!(field_of(tracker.step(&beyond)).contains(rig.hand.joint_names()[1]));
    let mut unknown = ok.clone();
    unknown.tactile.insert("no_such_sensor".into(), true);
    assert!(field_of(tracker.step(&unknown)).contains("no_such_sensor"));
    let mut palm = ok.clone();
    palm.palm_world.translation.x = f32::NAN;
    assert_eq!(field_of(tracker.step(&palm)), "palm_world");
    let mut named = ok.clone();
    named.joints = JointReading::Named([("bogus".to_string(), 0.0)].into_iter().collect());
    assert!(field_of(tracker.step(&named)).contains("bogus"));
    // Errors changed nothing: the first good step still works, then time may not go back.
    let particles = tracker.particles().to_vec();
    tracker
        .step(&ok)
        .expect("a good measurement after bad ones");
    assert_ne!(tracker.particles(), &particles[..]);
    assert_eq!(field_of(tracker.step(&still_measurement(0.5))), "t");
    // Measurements round-trip through JSON, joints by order or by name.
    let json = serde_json::to_string(&ok).unwrap();
    assert_eq!(serde_json::from_str::<Measurement>(&json).unwrap(), ok);
    let by_name: Measurement = serde_json::from_str(
        r#"{"t": 0, "joints": {"a": 1.0}, "palm_world": {"rotation": [0,0,0,1], "translation": [0,0,0]}}"#,
    )
    .unwrap();
    assert!(matches!(by_name.joints, JointReading::Named(_)) && by_name.tactile.is_empty());
}
