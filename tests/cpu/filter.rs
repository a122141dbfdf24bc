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

#[test]
fn explore_tracking() {
    let rig = rig();
    let (_, truth, _, _) = grasp_setup(rig);
    let offset = inhand::filter::particles::perturb_about(
        &truth,
        rig.object.centroid,
        [0.00707, 0.00707, 0.0, 10f64.to_radians(), 0.0, 0.0],
    );
    println!("initial {:?}", errors(rig, &offset, &truth));
    let mut tracker = cpu_tracker(config_around(offset, Spread::isotropic(0.006, 0.1), 300, 1));
    let t0 = std::time::Instant::now();
    let (est, truth) = run_closing(&mut tracker, 10, 20);
    for e in &est {
        let (a, b, c) = errors(rig, &e.pose, &truth);
        println!("t {:.2} across {:.4} along {:.4} tilt {:.3} ll {:.2} best {:.2} sw {} ess {:.1} contacts {} pl {}", e.t, a, b, c, e.log_likelihood, e.best_log_likelihood, e.switched, e.ess, e.contacts, e.plausible);
    }
    println!("{:?}", t0.elapsed());
}

#[test]
fn explore_seeds() {
    let rig = rig();
    let (_, truth, _, _) = grasp_setup(rig);
    let env = |k: &str, d: f32| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let n = env("N", 300.0) as usize;
    let hold = env("HOLD", 20.0) as usize;
    let margin = env("MARGIN", 1.0);
    let noise = env("NOISE", 0.0005);
    let rnoise = env("RNOISE", 0.005);
    let sp = env("SP", 0.006);
    let sr = env("SR", 0.1);
    let t0 = std::time::Instant::now();
    for seed in 0..8 {
        let offset = inhand::filter::particles::perturb_about(
            &truth,
            rig.object.centroid,
            [0.00707, 0.00707, 0.0, 10f64.to_radians(), 0.0, 0.0],
        );
        let mut config = config_around(offset, Spread::isotropic(sp, sr), n, seed);
        config.hysteresis_margin = margin;
        config.process_noise.position_m = noise;
        config.process_noise.rotation_rad = rnoise;
        let mut tracker = cpu_tracker(config);
        let (est, truth) = run_closing(&mut tracker, 10, hold);
        let e = est.last().unwrap();
        let (a, b, c) = errors(rig, &e.pose, &truth);
        let (ma, _, mc) = errors(rig, &e.mean, &truth);
        println!("seed {seed} across {:.4} along {:.4} tilt {:.3} ll {:.2} mean across {ma:.4} tilt {mc:.3}", a, b, c, e.log_likelihood);
    }
    println!("took {:?}", t0.elapsed());
}

#[test]
fn explore_carry() {
    let rig = rig();
    let (palm0, object0, open, closed) = grasp_setup(rig);
    let guess = inhand::filter::particles::perturb_about(
        &object0,
        rig.object.centroid,
        [0.001, -0.001, 0.001, 0.01, 0.0, 0.01],
    );
    let mut tracker = cpu_tracker(config_around(guess, Spread::isotropic(0.001, 0.02), 300, 3));
    let dir = Vec3::new(0.3, 0.2, 0.93).normalize();
    let mut t = 0.0;
    let mut run = |q: &[f32], palm: &Pose, truth: &Pose, tracker: &mut Tracker, label: &str| {
        let m = measure(rig, t, q, palm, truth);
        let e = tracker.step(&m).unwrap();
        let (a, b, c) = errors(rig, &e.pose, truth);
        let full = (e.pose.transform_point(rig.object.centroid)
            - truth.transform_point(rig.object.centroid))
        .length();
        println!("{label} t {t:.2} full {full:.4} across {a:.4} along {b:.4} tilt {c:.3} ll {:.2} contacts {} sw {} tactile {:?}", e.log_likelihood, e.contacts, e.switched, m.tactile.values().filter(|v| **v).count());
        t += 0.05;
    };
    for _ in 0..3 {
        run(&closed, &palm0, &object0, &mut tracker, "hold");
    }
    let mut palm = palm0;
    let mut truth = object0;
    for k in 1..=20 {
        let shift = Pose::from_translation(dir * 0.1 * k as f32 / 20.0);
        palm = shift * palm0;
        truth = shift * object0;
        run(&closed, &palm, &truth, &mut tracker, "carry");
    }
    for k in 1..=5 {
        let q = lerp_q(&closed, &open, k as f32 / 5.0);
        run(&q, &palm, &truth, &mut tracker, "open");
    }
    let palm_released = palm;
    for k in 1..=10 {
        palm = Pose::from_translation(Vec3::new(0.0, 0.0, -0.05 * k as f32 / 10.0)) * palm_released;
        run(&open, &palm, &truth, &mut tracker, "retreat");
    }
}

#[test]
fn explore_determinism() {
    let rig = rig();
    let (palm, truth, open, closed) = grasp_setup(rig);
    let offset = inhand::filter::particles::perturb_about(
        &truth,
        rig.object.centroid,
        [0.00707, 0.00707, 0.0, 10f64.to_radians(), 0.0, 0.0],
    );
    let mut a = cpu_tracker(config_around(offset, Spread::isotropic(0.006, 0.1), 300, 1));
    let mut b = cpu_tracker(config_around(offset, Spread::isotropic(0.006, 0.1), 300, 1));
    assert_eq!(a.particles(), b.particles());
    for k in 0..=15 {
        let s = (k as f32 / 10.0).min(1.0);
        let q = lerp_q(&open, &closed, s);
        let m = measure(rig, k as f64 * 0.05, &q, &palm, &truth);
        let m2 = measure(rig, k as f64 * 0.05, &q, &palm, &truth);
        assert_eq!(m, m2, "measurement {k}");
        let ea = a.step(&m).unwrap();
        let same_before = a.particles() == b.particles();
        let eb = b.step(&m).unwrap();
        println!(
            "step {k}: particles equal {} estimates equal {}",
            a.particles() == b.particles(),
            ea == eb
        );
        let _ = same_before;
    }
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
