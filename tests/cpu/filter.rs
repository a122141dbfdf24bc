//! The particle filter: grasp matrix, systematic resampling, hysteresis, and small tracking
//! runs on the bundled hand and bottle (fast CPU backend); `filter/prediction.rs`: the
//! shared grasp solves.

use std::sync::{Arc, Mutex};

use glam::{DQuat, DVec3, Quat, Vec3};
use rand::rngs::StdRng;
use rand::SeedableRng;

use inhand::filter::estimate::{tangent_covariance, weighted_mean};
use inhand::filter::grasp::{ContactMotion, GraspSolver};
use inhand::filter::particles::{perturb_about, SpreadSampler};
use inhand::filter::resample::{
    effective_sample_size, normalize_log_weights, resample_systematic, Resampled,
};
use inhand::filter::{
    BackendChoice, Estimate, InitialGuess, JointReading, Measurement, Spread, Tracker,
    TrackerConfig,
};
use inhand::filter::{EstimateMode, GivenMotionPredictor, ResamplePolicy, StaticPredictor};
use inhand::weigh::{PairDistance, Weigh, WeighInput, WeighOutput};
use inhand::{Error, Pose};

// ---------------------------------------------------------------- grasp matrix

/// Contacts at `points` moved by the rigid motion `motion` (world frame).
fn moved_contacts(points: &[Vec3], motion: &Pose) -> Vec<ContactMotion> {
    points
        .iter()
        .map(|&p| ContactMotion::sticking(p, motion.transform_point(p)))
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
    let contact = [ContactMotion::sticking(point, point + displacement)];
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

/// Eight contacts on the faces of a 6 cm cube about `centre`: (point, outward normal). Their
/// normal rows alone fix all six coordinates of a motion.
fn cube_contacts(centre: Vec3) -> Vec<(Vec3, Vec3)> {
    let h = 0.03;
    [
        (Vec3::new(h, 0.01, 0.01), Vec3::X),
        (Vec3::new(h, -0.015, -0.01), Vec3::X),
        (Vec3::new(-h, 0.005, 0.012), Vec3::NEG_X),
        (Vec3::new(0.01, h, -0.012), Vec3::Y),
        (Vec3::new(-0.012, h, 0.01), Vec3::Y),
        (Vec3::new(0.0, -h, 0.004), Vec3::NEG_Y),
        (Vec3::new(0.01, 0.012, h), Vec3::Z),
        (Vec3::new(-0.01, -0.005, -h), Vec3::NEG_Z),
    ]
    .map(|(p, n)| (centre + p, n))
    .to_vec()
}

/// Contacts at `points` (with their surface normals) carried rigidly by `motion`.
fn carried_with_normals(points: &[(Vec3, Vec3)], motion: &Pose) -> Vec<ContactMotion> {
    points
        .iter()
        .map(|&(p, n)| ContactMotion {
            normal_world: n,
            ..ContactMotion::sticking(p, motion.transform_point(p))
        })
        .collect()
}

/// The largest error (metres, radians) of `twist` against the centred twist of `motion`.
fn twist_error(twist: &inhand::filter::CentredTwist, motion: &Pose, centre: Vec3) -> (f64, f64) {
    let expected_v = motion.transform_point(centre).as_dvec3() - centre.as_dvec3();
    let expected_w = motion.rotation.as_dquat().to_scaled_axis();
    (
        (twist.translation - expected_v).length(),
        (twist.rotation - expected_w).length(),
    )
}

fn with_tangential_weight(weight: f64) -> GraspSolver {
    GraspSolver {
        tangential_weight: weight,
        ..GraspSolver::default()
    }
}

#[test]
fn grasp_sliding_contacts_still_recover_a_rigid_motion_exactly() {
    let centre = Vec3::new(0.02, -0.01, 0.05);
    let motion = Pose::new(
        DQuat::from_scaled_axis(DVec3::new(0.03, -0.02, 0.04)).as_quat(),
        Vec3::new(0.002, -0.001, 0.0015),
    );
    let contacts = carried_with_normals(&cube_contacts(centre), &motion);
    // Contacts that agree on one rigid motion give it whatever their weights.
    for weight in [1.0, 0.2, 0.0] {
        let (v, w) = twist_error(
            &with_tangential_weight(weight).solve(&contacts, centre),
            &motion,
            centre,
        );
        assert!(
            v < 1e-6 && w < 1e-5,
            "weight {weight}: errors {v} m, {w} rad"
        );
    }
}

#[test]
fn grasp_a_contact_sliding_along_the_surface_moves_the_object_only_through_its_weight() {
    let centre = Vec3::new(0.02, -0.01, 0.05);
    let motion = Pose::new(
        DQuat::from_scaled_axis(DVec3::new(0.03, -0.02, 0.04)).as_quat(),
        Vec3::new(0.002, -0.001, 0.0015),
    );
    let mut contacts = carried_with_normals(&cube_contacts(centre), &motion);
    // The first finger also slides 1 mm along the (moved) face it presses.
    contacts[0].point_after_world += motion.rotation * Vec3::Y * 0.001;
    let error = |weight: f64| {
        twist_error(
            &with_tangential_weight(weight).solve(&contacts, centre),
            &motion,
            centre,
        )
    };
    let (sticking_v, sticking_w) = error(1.0);
    let (sliding_v, sliding_w) = error(0.2);
    let (free_v, free_w) = error(0.0);
    // A sticking model drags the object along with the slip...
    assert!(sticking_v > 5e-5, "sticking error {sticking_v} m");
    // ...a sliding one follows it by w² of a normal row's weight, and not at all with w = 0.
    assert!(
        sliding_v < 0.25 * sticking_v && sliding_w < 0.25 * sticking_w,
        "w = 0.2: {sliding_v} m, {sliding_w} rad; sticking {sticking_v} m, {sticking_w} rad"
    );
    assert!(
        free_v < 1e-6 && free_w < 1e-5,
        "w = 0: {free_v} m, {free_w} rad"
    );
}

/// A box pinched between two parallel faces (normals ±x), 7 contacts: their normal rows
/// cannot tell the in-plane motion (y, z, rotation about x); only the tangential rows can.
fn pinch_contacts(centre: Vec3) -> Vec<(Vec3, Vec3)> {
    let h = 0.02;
    [
        (Vec3::new(h, 0.01, 0.01), Vec3::X),
        (Vec3::new(h, -0.012, 0.008), Vec3::X),
        (Vec3::new(h, 0.004, -0.015), Vec3::X),
        (Vec3::new(h, -0.006, -0.004), Vec3::X),
        (Vec3::new(-h, 0.008, 0.012), Vec3::NEG_X),
        (Vec3::new(-h, -0.01, -0.006), Vec3::NEG_X),
        (Vec3::new(-h, 0.002, -0.012), Vec3::NEG_X),
    ]
    .map(|(p, n)| (centre + p, n))
    .to_vec()
}

/// The pinch's centre and one step of a slow in-hand motion. The robust scale comes from the
/// linear solution, so a step must be small enough for its second-order error, ~r·θ²/2, to
/// stay below the creep it is to tell apart: 0.03 µm here.
fn slow_step() -> (Vec3, Pose) {
    let motion = Pose::new(
        DQuat::from_scaled_axis(DVec3::new(0.001, 0.0015, -0.001)).as_quat(),
        Vec3::new(0.0001, -0.00005, 0.00008),
    );
    (Vec3::new(0.01, 0.02, 0.05), motion)
}

/// The pinch moved by `motion`, its first contact also sliding by `slide` (world frame).
fn pinch_with_a_slide(centre: Vec3, motion: &Pose, slide: Vec3) -> Vec<ContactMotion> {
    let mut contacts = carried_with_normals(&pinch_contacts(centre), motion);
    contacts[0].point_after_world += slide;
    contacts
}

/// How far (metres) the solved motion carries the contact points from where `motion`
/// carries them, at worst.
fn carried_error(
    twist: &inhand::filter::CentredTwist,
    motion: &Pose,
    centre: Vec3,
    points: &[Vec3],
) -> f32 {
    let solved = twist.to_pose(centre);
    points
        .iter()
        .map(|&p| (solved.transform_point(p) - motion.transform_point(p)).length())
        .fold(0.0, f32::max)
}

#[test]
fn grasp_one_creeping_contact_among_sticking_ones_is_outvoted_where_normals_cannot_decide() {
    let (centre, motion) = slow_step();
    // 20 µm of creep in one step: far inside the tracker's budget (0.25 mm at 20 Hz).
    let slide = 20e-6;
    let contacts = pinch_with_a_slide(centre, &motion, Vec3::new(0.0, slide, 0.0));
    let points: Vec<Vec3> = contacts.iter().map(|c| c.point_before_world).collect();
    let sticking = carried_error(
        &with_tangential_weight(1.0).solve(&contacts, centre),
        &motion,
        centre,
        &points,
    );
    let sliding = carried_error(
        &GraspSolver::default().solve(&contacts, centre),
        &motion,
        centre,
        &points,
    );
    // Least squares with equal tangential weights spreads the slide over the grasp (a
    // seventh of it at the centre, more at the far contacts); the robust weights give the
    // creeping contact almost no say.
    assert!(sticking > 0.1 * slide, "sticking error {sticking} m");
    assert!(
        sliding < 0.25 * sticking,
        "robust sliding error {sliding} m vs sticking {sticking} m"
    );
}

#[test]
fn grasp_a_contact_sliding_faster_than_the_budget_sticks() {
    let (centre, motion) = slow_step();
    // A finger dragging 2 mm in one step (40 mm/s at 20 Hz): beyond a 0.25 mm budget.
    let contacts = pinch_with_a_slide(centre, &motion, Vec3::new(0.0, 0.002, 0.0));
    let points: Vec<Vec3> = contacts.iter().map(|c| c.point_before_world).collect();
    let solver = GraspSolver::default();
    let error = |budget: f64| {
        carried_error(
            &solver.solve_with_slip_budget(&contacts, centre, budget),
            &motion,
            centre,
            &points,
        )
    };
    let sticking = carried_error(
        &with_tangential_weight(1.0).solve(&contacts, centre),
        &motion,
        centre,
        &points,
    );
    let unbudgeted = error(f64::INFINITY);
    let budgeted = error(0.00025);
    // Without a budget the drag is outvoted as creep would be; within one it moves the
    // object as a sticking contact does (the other contacts still slide, so not exactly).
    assert!(unbudgeted < 0.25 * sticking, "{unbudgeted} vs {sticking}");
    assert!(budgeted > 0.5 * sticking, "{budgeted} vs {sticking}");
}

#[test]
fn grasp_contacts_without_a_normal_stick_whatever_the_weight() {
    let centre = Vec3::new(0.0, 0.0, 0.05);
    let contacts: Vec<ContactMotion> = cube_contacts(centre)
        .into_iter()
        .enumerate()
        .map(|(k, (p, _))| ContactMotion::sticking(p, p + Vec3::new(0.001, 0.0, 0.0005 * k as f32)))
        .collect();
    assert_eq!(
        with_tangential_weight(0.2).solve(&contacts, centre),
        with_tangential_weight(1.0).solve(&contacts, centre)
    );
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

// ---------------------------------------------------------------- tracking

#[path = "filter_rig.rs"]
pub mod filter_rig;
use filter_rig::*;

mod cloud;
mod prediction;

/// Held still while the fingers close: from 10 mm / 10° the estimate converges to within
/// 3 mm across the bottle axis. (Along the axis and about it a body of revolution is
/// unobservable, paper IV.A: those are bounded, not asserted to converge.) Measured with 500
/// particles: seeds 0-5 end 0.4-2.1 mm across, 1.4-10.7 mm along; with 300 particles one of
/// six seeds ended at 3.2 mm. This runs seed 0.
#[test]
fn tracking_converges_while_fingers_close() {
    let rig = rig();
    let (_, truth, _, _) = grasp_setup(rig);
    let guess = offset_guess(&truth);
    let (across0, _, tilt0) = errors(rig, &guess, &truth);
    assert!((across0 - 0.01).abs() < 1e-4 && (tilt0 - 10f32.to_radians()).abs() < 1e-3);
    let mut config = config_around(guess, Spread::isotropic(0.006, 0.1), 500, 0);
    config.model = tight_model();
    let mut tracker = cpu_tracker(config);
    let started = std::time::Instant::now();
    let (estimates, truth) = run_closing(&mut tracker, 10, 20);
    println!(
        "{} steps of 500 particles in {:?} (measurement simulation included)",
        estimates.len(),
        started.elapsed()
    );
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
    assert!(along <= 0.015, "along-axis drift {along} m");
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

/// A tracker of 200 particles on the synthetic backend: no motion, no noise, margin 1,
/// reporting the best particle (the paper's rule).
fn line_tracker(
    init: InitialGuess,
    line: Arc<Mutex<Line>>,
    distances: Vec<f32>,
    resample: ResamplePolicy,
) -> Tracker {
    line_tracker_estimating(init, line, distances, resample, EstimateMode::Best)
}

/// [`line_tracker`] with another estimate mode.
fn line_tracker_estimating(
    init: InitialGuess,
    line: Arc<Mutex<Line>>,
    distances: Vec<f32>,
    resample: ResamplePolicy,
    estimate: EstimateMode,
) -> Tracker {
    let rig = rig();
    let mut config = TrackerConfig {
        particles: 200,
        init,
        resample,
        hysteresis_margin: 1.0,
        implausible_steps: 3,
        estimate,
        ..TrackerConfig::default()
    };
    config.process_noise.position_m = 0.0;
    config.process_noise.rotation_rad = 0.0;
    config.process_noise.reversion = 0.0;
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

/// The mode mean switches by the same rule: a marginally better particle leaves the
/// estimate exactly where it was (a plain weighted mean would move it by 0.2 mm); a clearly
/// better mode moves it to that mode's mean.
#[test]
fn mode_mean_holds_the_estimate_unless_the_best_particle_clearly_beats_it() {
    let shared = line(0.0, 1250.0);
    let sets = rig().scene.sets.len();
    let guess = Pose::IDENTITY;
    let init = InitialGuess::single(guess, Spread::isotropic(0.005, 0.0));
    let never = ResamplePolicy::BelowEss(1e-6);
    let mut tracker = line_tracker_estimating(
        init,
        shared.clone(),
        vec![0.01; sets],
        never,
        EstimateMode::ModeMean,
    );
    assert_eq!(tracker.step(&still_measurement(0.0)).unwrap().pose, guess);
    shared.lock().unwrap().target_x = 0.0004;
    let e1 = tracker.step(&still_measurement(0.05)).unwrap();
    assert!(e1.best_log_likelihood > e1.log_likelihood + 0.3, "{e1:?}");
    assert!(!e1.switched);
    assert_eq!(
        e1.pose, guess,
        "a marginally better particle moved the estimate"
    );
    shared.lock().unwrap().target_x = 0.004;
    let e2 = tracker.step(&still_measurement(0.1)).unwrap();
    assert!(e2.switched, "{e2:?}");
    // Never resampled, the weights hold both steps' evidence (targets 0.4 and 4 mm): the
    // mode's mean lies between them.
    let x = e2.pose.translation.x;
    assert!(x > 0.0008 && x < 0.0036, "{:?}", e2.pose);
    // The mean of the mode, not the best particle itself.
    assert!(
        tracker.particles().iter().all(|p| *p != e2.pose),
        "the estimate is one of the particles"
    );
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
    assert!(e.plausible && e.plausible_now && !e.recovered && e.acquired);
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
        // Found at the first step: these are losses, not a search.
        assert!(e.acquired);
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
    // Still implausible after the recovery: the flag stays down until a step is plausible
    // (issue 16: the re-spread cloud used to be reported plausible again).
    assert_eq!(
        flags,
        vec![(true, false), (true, false), (false, true), (false, false)]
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
    // Never plausible: still searching, not lost.
    assert!(!e.acquired);
    assert_eq!(e.ess, 0.0);
    assert_eq!(e.log_likelihood, f32::MIN);
    assert!(e.pose.is_finite() && e.mean.is_finite());
    assert!(e.covariance.iter().flatten().all(|x| x.is_finite()));
    assert_eq!(tracker.particles(), &before[..], "nothing to resample from");
    serde_json::to_string(&e).expect("serialisable");
}

/// A weigher that fails at its `fail_at`-th call and weighs on the fast CPU backend otherwise.
struct FailOnce {
    inner: inhand::weigh::fast_cpu::FastCpuWeigher,
    calls: usize,
    fail_at: usize,
}

impl Weigh for FailOnce {
    fn name(&self) -> String {
        "fail-once".into()
    }
    fn weigh(
        &mut self,
        input: &WeighInput<'_>,
        want_pairs: bool,
        out: &mut WeighOutput,
    ) -> inhand::Result<()> {
        self.calls += 1;
        if self.calls == self.fail_at {
            return Err(Error::invalid("backend", "the device was lost once"));
        }
        self.inner.weigh(input, want_pairs, out)
    }
}

/// A failed weighing changes nothing, the generator included (the process noise draws from
/// a copy that only the commit adopts): stepping again on the same measurement gives what a
/// tracker that never failed gives, bit for bit.
#[test]
fn a_failed_weighing_leaves_the_generator_as_it_was() {
    let rig = rig();
    let tracker_failing_at = |fail_at: usize| {
        let weigher = FailOnce {
            inner: inhand::weigh::fast_cpu::FastCpuWeigher::new(rig.scene.clone()),
            calls: 0,
            fail_at,
        };
        let config = TrackerConfig {
            particles: 50,
            ..TrackerConfig::default()
        };
        Tracker::with_scene(
            rig.hand.clone(),
            rig.object.clone(),
            rig.scene.clone(),
            config,
            BackendChoice::Custom(Box::new(weigher)),
        )
        .unwrap()
    };
    let (mut failing, mut steady) = (tracker_failing_at(2), tracker_failing_at(usize::MAX));
    for t in [0.0, 0.05] {
        steady.step(&still_measurement(t)).unwrap();
    }
    failing.step(&still_measurement(0.0)).unwrap();
    let before = failing.particles().to_vec();
    assert!(failing.step(&still_measurement(0.05)).is_err());
    assert_eq!(failing.particles(), &before[..], "the cloud is as it was");
    failing.step(&still_measurement(0.05)).unwrap();
    assert_eq!(failing.particles(), steady.particles());
    let (a, b) = (
        failing.step(&still_measurement(0.1)).unwrap(),
        steady.step(&still_measurement(0.1)).unwrap(),
    );
    assert_eq!(a.pose, b.pose);
    assert_eq!(a.mean, b.mean);
    assert_eq!(failing.particles(), steady.particles());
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
    for weight in [1.5, -0.1, f64::NAN] {
        let bad_weight = TrackerConfig {
            grasp: with_tangential_weight(weight),
            ..TrackerConfig::default()
        };
        assert!(
            matches!(bad_weight.validate(), Err(Error::InvalidInput { field, .. }) if field == "grasp.tangential_weight"),
            "tangential weight {weight} accepted"
        );
    }
    // A config written before the weight existed still reads, with the default weight.
    let older: TrackerConfig =
        serde_json::from_str(r#"{"grasp": {"rank_tolerance": 0.002, "refine_iterations": 3}}"#)
            .expect("a solver without tangential_weight reads");
    assert_eq!(older.grasp.rank_tolerance, 0.002);
    assert_eq!(
        older.grasp.tangential_weight,
        GraspSolver::default().tangential_weight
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

// ---------------------------------------------------------------- predictors and statistics

/// A planner's expected motion: the estimate and every particle follow the planned object
/// trajectory (interpolated between waypoints), independent of the hand.
#[test]
fn given_motion_predictor_applies_the_planned_motion() {
    let sets = rig().scene.sets.len();
    let plan = GivenMotionPredictor::new(vec![
        (0.0, Pose::IDENTITY),
        (
            1.0,
            Pose::new(Quat::from_rotation_z(0.2), Vec3::new(0.01, 0.0, 0.0)),
        ),
    ])
    .unwrap();
    let halfway = plan.planned_pose(0.5);
    assert!((halfway.translation.x - 0.005).abs() < 1e-6);
    assert!((halfway.rotation.angle_between(Quat::IDENTITY) - 0.1).abs() < 1e-5);
    let init = InitialGuess::single(Pose::IDENTITY, Spread::isotropic(0.001, 0.01));
    let mut tracker = line_tracker(
        init,
        line(0.0, 0.0),
        vec![0.01; sets],
        ResamplePolicy::Always,
    )
    .with_predictor(Box::new(plan));
    tracker.step(&still_measurement(0.0)).unwrap();
    let before = tracker.particles().to_vec();
    let e = tracker.step(&still_measurement(0.5)).unwrap();
    assert!((e.pose.translation - Vec3::new(0.005, 0.0, 0.0)).length() < 1e-6);
    let motion = halfway;
    // Flat weights and systematic resampling keep every particle once: compare one to one.
    for (b, a) in before.iter().zip(tracker.particles()) {
        let expected = motion * *b;
        assert!((expected.translation - a.translation).length() < 1e-6);
        assert!(expected.rotation.dot(a.rotation).abs() > 1.0 - 1e-6);
    }
    assert!(GivenMotionPredictor::new(vec![(1.0, Pose::IDENTITY), (1.0, Pose::IDENTITY)]).is_err());
}

/// The weighted mean and tangent covariance of a cloud drawn with known σ recover them;
/// the quaternion mean ignores each quaternion's sign.
#[test]
fn mean_and_covariance_match_the_drawn_spread() {
    let centre = Pose::new(Quat::from_rotation_y(0.7), Vec3::new(0.1, -0.2, 0.3));
    let sampler = SpreadSampler::new(
        &Spread::PerAxis {
            position_m: [0.002, 0.004, 0.001],
            rotation_rad: [0.05, 0.02, 0.03],
        },
        "test",
    )
    .unwrap();
    let mut rng = StdRng::seed_from_u64(3);
    let mut poses: Vec<Pose> = (0..20_000)
        .map(|_| sampler.perturb(&centre, Vec3::ZERO, &mut rng))
        .collect();
    for p in poses.iter_mut().step_by(2) {
        p.rotation = -p.rotation;
    }
    let weights = vec![1.0 / poses.len() as f64; poses.len()];
    let mean = weighted_mean(&poses, &weights);
    let (dp, angle) = mean.distance_to(&centre);
    assert!(dp < 1e-4 && angle < 2e-3, "mean off by {dp} m, {angle} rad");
    let cov = tangent_covariance(&poses, &weights, &mean);
    let sigma = [0.002f32, 0.004, 0.001, 0.05, 0.02, 0.03];
    for k in 3..6 {
        let s = cov[k][k].sqrt();
        assert!(
            (s - sigma[k]).abs() < 0.05 * sigma[k],
            "σ[{k}] {s} vs {}",
            sigma[k]
        );
    }
    // Translation part of the se(3) log mixes in ω × t terms (t ≈ 0 here about the origin):
    // still within 10 % of the drawn σ.
    for k in 0..3 {
        let s = cov[k][k].sqrt();
        assert!(
            (s - sigma[k]).abs() < 0.1 * sigma[k],
            "σ[{k}] {s} vs {}",
            sigma[k]
        );
    }
    assert!(cov[0][1].abs() < 0.1 * sigma[0] * sigma[1]);
    let ess = effective_sample_size(&weights);
    assert!((ess - poses.len() as f64).abs() < 1e-6);
}
