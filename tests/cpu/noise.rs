//! Tests: the tracker's model of measurement uncertainty (issue 12) — the joint Kalman filter,
//! the sets' position σ from the joints' σ, the robust sensor term, the mode-mean estimate and
//! the mean-reverting process noise.

use std::path::Path;

use glam::{Quat, Vec3};
use inhand::filter::estimate::{mode_mean, weighted_mean};
use inhand::filter::particles::{pull_towards, SpreadSampler};
use inhand::filter::uncertainty::set_position_sigmas;
use inhand::filter::{JointFilter, JointNoiseConfig, Spread, TrackerConfig};
use inhand::hand::{HandModel, HandOptions};
use inhand::model::{sensor_term, sensor_term_sigma, widened_sigma, ModelParams, SensorMixture};
use inhand::object::ObjectModel;
use inhand::weigh::WeighScene;
use inhand::Pose;
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

fn bundled_hand() -> HandModel {
    HandModel::load_urdf(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/hands/inhand_hand/inhand_hand.urdf"),
        &HandOptions::default(),
    )
    .unwrap()
}

fn noisy(sigma: f32) -> JointNoiseConfig {
    JointNoiseConfig {
        sigma,
        ..JointNoiseConfig::default()
    }
}

/// Runs one joint through the filter: `truth(t)` read with white noise σ at 20 Hz for
/// `steps` steps; returns (true, filtered) pairs.
fn filter_one_joint(
    config: JointNoiseConfig,
    truth: impl Fn(f64) -> f64,
    steps: usize,
    seed: u64,
) -> Vec<(f64, f64)> {
    let mut rng = StdRng::seed_from_u64(seed);
    let noise = Normal::new(0.0, f64::from(config.sigma.max(1e-12))).unwrap();
    let sigma_zero = config.sigma == 0.0;
    let mut filter = JointFilter::new(config, 1);
    let mut sigmas = Vec::new();
    (0..steps)
        .map(|k| {
            let t = k as f64 * 0.05;
            let q = truth(t);
            let z = if sigma_zero {
                q
            } else {
                q + noise.sample(&mut rng)
            };
            let out = filter.filter(t, &[z as f32], &mut sigmas);
            (q, f64::from(out[0]))
        })
        .collect()
}

fn rms(errors: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = errors.collect();
    (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn joint_filter_without_noise_passes_readings_through_bit_for_bit() {
    let mut filter = JointFilter::new(JointNoiseConfig::default(), 3);
    let mut sigmas = Vec::new();
    for k in 0..20 {
        let z = [0.1 * k as f32, -0.3 + 0.01 * k as f32, 1.234_567];
        let out = filter.filter(k as f64 * 0.05, &z, &mut sigmas);
        assert_eq!(out, z.to_vec());
        assert_eq!(sigmas, vec![0.0; 3]);
    }
}

#[test]
fn joint_filter_averages_a_still_joint_and_follows_a_moving_one() {
    let sigma = 1f32.to_radians();
    // Still: after a second the filtered error is well below the reading's σ.
    let still = filter_one_joint(noisy(sigma), |_| 0.4, 200, 1);
    let still_rms = rms(still[20..].iter().map(|(q, f)| f - q));
    assert!(
        still_rms < 0.5 * f64::from(sigma),
        "still joint: filtered RMS {still_rms} vs σ {sigma}"
    );
    // A steady motion (0.2 rad/s) is followed without lag: the error stays within the same
    // bound, and its mean (the lag) is a small fraction of σ.
    let ramp = filter_one_joint(noisy(sigma), |t| 0.2 * t, 200, 2);
    let ramp_rms = rms(ramp[40..].iter().map(|(q, f)| f - q));
    let lag = ramp[40..].iter().map(|(q, f)| q - f).sum::<f64>() / 160.0;
    assert!(ramp_rms < 0.6 * f64::from(sigma), "ramp RMS {ramp_rms}");
    assert!(lag.abs() < 0.2 * f64::from(sigma), "ramp lag {lag}");
}

#[test]
fn joint_filter_opens_on_a_sudden_motion() {
    // The fingers start closing at 1.5 rad/s after 2 s (a grasp on nothing). With the
    // maneuver factor the filter is back within 3 σ of the truth 5 steps later; with the
    // factor disabled (an unreachable gate) it lags far behind.
    let sigma = 0.5f32.to_radians();
    let truth = |t: f64| if t < 2.0 { 0.2 } else { 0.2 + 1.5 * (t - 2.0) };
    let adaptive = filter_one_joint(noisy(sigma), truth, 60, 3);
    let rigid = filter_one_joint(
        JointNoiseConfig {
            maneuver_gate: 1e6,
            ..noisy(sigma)
        },
        truth,
        60,
        3,
    );
    let error_after = |run: &[(f64, f64)]| (run[45].0 - run[45].1).abs();
    assert!(
        error_after(&adaptive) < 3.0 * f64::from(sigma),
        "adaptive filter {} rad behind 5 steps after the start",
        error_after(&adaptive)
    );
    assert!(
        error_after(&rigid) > 3.0 * error_after(&adaptive),
        "without the maneuver factor: {} vs {}",
        error_after(&rigid),
        error_after(&adaptive)
    );
}

#[test]
fn joint_noise_config_is_validated_by_field() {
    for (config, field) in [
        (noisy(-0.1), "joint_noise.sigma"),
        (noisy(f32::NAN), "joint_noise.sigma"),
        (
            JointNoiseConfig {
                per_joint: vec![0.01, f32::INFINITY],
                ..noisy(0.01)
            },
            "joint_noise.per_joint[1]",
        ),
        (
            JointNoiseConfig {
                acceleration_density: 0.0,
                ..noisy(0.01)
            },
            "joint_noise.acceleration_density",
        ),
        (
            JointNoiseConfig {
                maneuver_decay: 1.0,
                ..noisy(0.01)
            },
            "joint_noise.maneuver_decay",
        ),
    ] {
        let tracker = TrackerConfig {
            joint_noise: config,
            ..TrackerConfig::default()
        };
        let err = tracker.validate().unwrap_err().to_string();
        assert!(err.contains(field), "{err} should name {field}");
    }
}

#[test]
fn set_sigmas_bound_every_sample_motion_of_a_joint() {
    let hand = bundled_hand();
    let object = ObjectModel::from_mesh(inhand::mesh::TriMesh::cylinder(0.03, 0.19, 32)).unwrap();
    let scene = WeighScene::new(&hand, &object, ModelParams::default()).unwrap();
    let q = hand.clamp_to_limits(&vec![0.3; hand.dof()]);
    let mut none = Vec::new();
    set_position_sigmas(&hand, &scene.sets, &q, &vec![0.0; hand.dof()], &mut none).unwrap();
    assert!(none.iter().all(|&s| s == 0.0));
    // One joint uncertain: only the sets it moves get a σ, and σ / σ_q bounds how far any of
    // their samples moves per radian of that joint (and is not far above the largest).
    let k = hand
        .joint_names()
        .iter()
        .position(|n| *n == "index_mcp")
        .unwrap();
    let sigma_q = 0.01f32;
    let mut sigmas_q = vec![0.0; hand.dof()];
    sigmas_q[k] = sigma_q;
    let mut sigmas = Vec::new();
    set_position_sigmas(&hand, &scene.sets, &q, &sigmas_q, &mut sigmas).unwrap();
    let before = hand.forward_kinematics(&q).unwrap();
    let mut moved_q = q.clone();
    moved_q[k] += 1e-3;
    let after = hand.forward_kinematics(&moved_q).unwrap();
    let mut moved_sets = 0;
    for (set, &sigma) in scene.sets.iter().zip(&sigmas) {
        let largest = set
            .points
            .iter()
            .map(|p| {
                (after[set.link].transform_point(*p) - before[set.link].transform_point(*p))
                    .length()
                    / 1e-3
            })
            .fold(0.0f32, f32::max);
        let lever = sigma / sigma_q;
        assert!(
            lever >= largest * 0.999,
            "set {}: lever {lever} below the largest sample motion {largest}",
            set.name
        );
        if largest > 0.0 {
            moved_sets += 1;
            assert!(
                lever < largest * 2.0 + 0.01,
                "set {}: {lever} vs {largest}",
                set.name
            );
        } else {
            assert_eq!(sigma, 0.0, "set {} does not move with index_mcp", set.name);
        }
    }
    assert!(
        moved_sets >= 3,
        "index_mcp moves the index's three phalanges"
    );
}

#[test]
fn sensor_term_without_outliers_is_the_papers_and_with_them_is_bounded() {
    let plain = ModelParams::default();
    let robust = ModelParams {
        sensor_outlier: 0.05,
        ..plain
    };
    let mixture = SensorMixture::new(&robust);
    let floor = 0.05f32.ln();
    for k in -400..=400 {
        let d = k as f32 * 5e-5;
        let x = d / plain.sigma_sensor;
        assert_eq!(sensor_term(d, &plain), -0.5 * x * x, "ε = 0 at d = {d}");
        let got = sensor_term_sigma(d, plain.sigma_sensor, &mixture);
        let exact = ((0.95f64) * (-0.5 * f64::from(x) * f64::from(x)).exp() + 0.05).ln();
        assert!(
            (f64::from(got) - exact).abs() < 1e-5,
            "d = {d}: {got} vs exact {exact}"
        );
        assert!(got >= floor - 1e-6, "d = {d}: {got} below ln ε {floor}");
    }
    // The GPU's ε = 0 constant is finite and gives the same value.
    let gpu_plain = SensorMixture {
        log_inlier: 0.0,
        log_outlier: f32::MIN,
    };
    for d in [0.0f32, 0.0003, -0.002, 0.012] {
        assert_eq!(
            sensor_term_sigma(d, 0.001, &gpu_plain),
            sensor_term(d, &plain)
        );
    }
    assert_eq!(widened_sigma(0.001, 0.0), 0.001);
    assert!((widened_sigma(0.003, 0.004) - 0.005).abs() < 1e-9);
}

fn pose_at(x_mm: f32, turn_deg: f32) -> Pose {
    Pose::new(
        Quat::from_rotation_z(turn_deg.to_radians()),
        Vec3::new(x_mm * 1e-3, 0.0, 0.0),
    )
}

#[test]
fn mode_mean_is_the_mean_of_the_best_particles_mode_only() {
    // Two hypotheses 30 mm apart with equal total weight; the best particle is in the first.
    let mut poses = Vec::new();
    let mut weights = Vec::new();
    for k in 0..10 {
        poses.push(pose_at(k as f32 * 0.2, 0.0));
        weights.push(if k == 3 { 0.2 } else { 0.3 / 9.0 });
    }
    for k in 0..10 {
        poses.push(pose_at(30.0 + k as f32 * 0.2, 0.0));
        weights.push(0.05);
    }
    let mut scratch = Vec::new();
    let mode = mode_mean(&poses, &weights, &poses[3], 0.005, 0.1, &mut scratch);
    let plain = weighted_mean(&poses, &weights);
    assert!(
        mode.translation.x < 0.002,
        "mode mean {} must stay in the first mode",
        mode.translation.x
    );
    assert!(
        plain.translation.x > 0.010,
        "the plain mean lies between: {plain:?}"
    );
    // Inside the mode it is the weighted mean: ≈ 0.2·0.6 + (0.3/9)·Σ others.
    let expected: f32 = (0..10)
        .map(|k| k as f32 * 0.2e-3 * if k == 3 { 0.2 } else { 0.3 / 9.0 })
        .sum::<f32>()
        / 0.5;
    assert!(
        (mode.translation.x - expected).abs() < 1e-6,
        "{} vs {expected}",
        mode.translation.x
    );
}

#[test]
fn mean_reversion_pulls_a_particle_by_its_fraction_about_the_centroid() {
    let centroid = Vec3::new(0.0, 0.0, 0.05);
    let reference = Pose::new(Quat::from_rotation_x(0.3), Vec3::new(0.1, 0.0, 0.0));
    let offset = Pose::new(Quat::from_rotation_y(0.2), Vec3::new(0.004, -0.002, 0.001));
    let particle = reference * offset;
    let pulled = pull_towards(&particle, &reference, centroid, 0.25);
    let c = |p: &Pose| p.transform_point(centroid);
    let shift_before = (c(&particle) - c(&reference)).length();
    let shift_after = (c(&pulled) - c(&reference)).length();
    assert!((shift_after - 0.75 * shift_before).abs() < 1e-6);
    let angle_before = particle.rotation.angle_between(reference.rotation);
    let angle_after = pulled.rotation.angle_between(reference.rotation);
    assert!((angle_after - 0.75 * angle_before).abs() < 1e-4);
    // Fraction 0 keeps the particle (up to rounding).
    let kept = pull_towards(&particle, &reference, centroid, 0.0);
    assert!((kept.translation - particle.translation).length() < 1e-6);
    assert!(kept.rotation.angle_between(particle.rotation) < 1e-4);
}

#[test]
fn centred_process_noise_keeps_the_cloud_mean_and_its_spread() {
    let sampler = SpreadSampler::new(&Spread::isotropic(0.002, 0.02), "process_noise").unwrap();
    let mut rng = StdRng::seed_from_u64(7);
    let mut deltas = Vec::new();
    sampler.draw_centred(4000, &mut rng, &mut deltas);
    assert_eq!(deltas.len(), 4000);
    for axis in 0..6 {
        let mean: f64 = deltas.iter().map(|d| d[axis]).sum::<f64>() / 4000.0;
        assert!(mean.abs() < 1e-15, "axis {axis}: mean {mean}");
        let sd = (deltas.iter().map(|d| d[axis] * d[axis]).sum::<f64>() / 4000.0).sqrt();
        let expected = if axis < 3 { 0.002 } else { 0.02 };
        assert!((sd / expected - 1.0).abs() < 0.05, "axis {axis}: σ {sd}");
    }
    // Plain draws of the same generator do not have a zero mean.
    let mut rng = StdRng::seed_from_u64(7);
    let plain: f64 = (0..4000).map(|_| sampler.draw(&mut rng)[0]).sum::<f64>() / 4000.0;
    assert!(plain.abs() > 1e-7, "{plain}");
    let zero = SpreadSampler::new(&Spread::isotropic(0.0, 0.0), "process_noise").unwrap();
    zero.draw_centred(3, &mut rng, &mut deltas);
    assert_eq!(deltas, vec![[0.0; 6]; 3]);
}
