//! The tracker against hostile configurations and measurements: values that would break later
//! steps, a lost tracker's plausibility, world poses out of range, memory estimates.

use std::collections::BTreeMap;

use glam::{Quat, Vec3};
use inhand::filter::{
    BackendChoice, InitialGuess, JointReading, Measurement, MemoryEstimate, NoiseScaling, Spread,
    Tracker, TrackerConfig,
};
use inhand::{Error, Pose};

use crate::cpu::filter::filter_rig::*;

/// The rig's grasp with every sensor active.
fn grasp_measurement(t: f64) -> Measurement {
    let rig = rig();
    let (palm, _, _, closed) = grasp_setup(rig);
    let tactile: BTreeMap<String, bool> = rig
        .scene
        .sensor_sets()
        .iter()
        .map(|s| (s.name.clone(), true))
        .collect();
    Measurement {
        t,
        joints: JointReading::Ordered(closed),
        palm_world: palm,
        tactile,
    }
}

#[test]
fn plausible_stays_false_while_the_tracker_is_lost_through_its_recoveries() {
    // The object believed 10 m away while every sensor touches it: no pose explains that.
    let rig = rig();
    let (_, truth, _, _) = grasp_setup(rig);
    let far = Pose::new(
        truth.rotation,
        truth.translation + Vec3::new(10.0, 0.0, 0.0),
    );
    let config = config_around(far, Spread::isotropic(0.005, 0.05), 32, 3);
    let k = config.implausible_steps as usize;
    let mut tracker = cpu_tracker(config);
    let estimates: Vec<_> = (0..k + 3)
        .map(|s| tracker.step(&grasp_measurement(s as f64 * 0.05)).unwrap())
        .collect();
    for (s, e) in estimates.iter().enumerate() {
        assert!(!e.plausible_now, "step {s}");
        // Flagged from the k-th implausible step on, and still after the recovery it caused
        // (the old code reported the re-spread cloud as plausible again).
        assert_eq!(e.plausible, s + 1 < k, "step {s}: {e:?}");
        assert_eq!(e.recovered, s + 1 == k, "step {s}");
        assert!(!e.acquired);
    }
}

#[test]
fn configs_that_would_break_later_steps_are_refused_naming_the_field() {
    let base = TrackerConfig::default();
    let cases: Vec<(TrackerConfig, &str)> = vec![
        (
            TrackerConfig {
                process_noise: inhand::filter::ProcessNoise {
                    rotation_rad: 1e30,
                    ..base.process_noise
                },
                ..base.clone()
            },
            "process_noise",
        ),
        (
            TrackerConfig {
                init: InitialGuess::single(Pose::IDENTITY, Spread::isotropic(1e30, 0.1)),
                ..base.clone()
            },
            "init.spread",
        ),
        (
            TrackerConfig {
                recovery_inflation: 1e30,
                ..base.clone()
            },
            "recovery_inflation",
        ),
        (
            TrackerConfig {
                grasp: inhand::filter::GraspSolver {
                    refine_iterations: 4_000_000_000,
                    ..base.grasp
                },
                ..base.clone()
            },
            "grasp.refine_iterations",
        ),
        (
            TrackerConfig {
                model: inhand::model::ModelParams {
                    sigma_sensor: 1e-30,
                    ..base.model
                },
                ..base.clone()
            },
            "model.sigma_sensor",
        ),
        (
            TrackerConfig {
                contact_distance: 1.0,
                ..base.clone()
            },
            "contact_distance",
        ),
        (
            TrackerConfig {
                init: InitialGuess::single(
                    Pose::from_translation(Vec3::new(1e30, 0.0, 0.0)),
                    Spread::isotropic(0.005, 0.1),
                ),
                ..base.clone()
            },
            "init.hypotheses[0]",
        ),
    ];
    for (config, field) in cases {
        match config.validate() {
            Err(Error::InvalidInput { field: named, .. }) => {
                assert!(named.starts_with(field), "{named} for {field}")
            }
            other => panic!("{field}: {other:?}"),
        }
    }
}

/// Runs three steps of the rig's grasp; every estimate finite.
fn steps_finitely(config: TrackerConfig) -> Result<(), String> {
    let mut tracker = Tracker::new(
        rig().hand.clone(),
        rig().object.clone(),
        config,
        BackendChoice::Cpu,
    )
    .map_err(|e| format!("new: {e}"))?;
    for s in 0..3 {
        let e = tracker
            .step(&grasp_measurement(s as f64 * 1e4))
            .map_err(|e| format!("step {s}: {e}"))?;
        let finite = e.pose.is_finite()
            && e.mean.is_finite()
            && e.covariance.iter().flatten().all(|v| v.is_finite())
            && e.ess.is_finite()
            && tracker.particles().iter().all(Pose::is_finite);
        if !finite {
            return Err(format!("step {s}: not finite: {e:?}"));
        }
    }
    Ok(())
}

#[test]
fn every_config_that_validates_steps_finitely_at_its_extremes() {
    let (_, truth, _, _) = grasp_setup(rig());
    let base = TrackerConfig {
        particles: 12,
        init: InitialGuess::single(truth, Spread::isotropic(0.002, 0.02)),
        ..TrackerConfig::default()
    };
    let mut checked = 0;
    for big in [1e30f32, 1e6, 10.0, 3.2, 1.0] {
        let candidates = vec![
            TrackerConfig {
                process_noise: inhand::filter::ProcessNoise {
                    position_m: big.min(1.0),
                    rotation_rad: big,
                    scaling: NoiseScaling::PerSqrtSecond,
                    ..Default::default()
                },
                ..base.clone()
            },
            TrackerConfig {
                recovery_inflation: big,
                ..base.clone()
            },
            TrackerConfig {
                init: InitialGuess::single(truth, Spread::isotropic(big.min(1.0), big)),
                ..base.clone()
            },
            TrackerConfig {
                hysteresis_margin: big,
                implausible_threshold: -big,
                ..base.clone()
            },
        ];
        for config in candidates {
            if config.validate().is_ok() {
                // Time steps 1e4 s apart: per-√second noise must saturate, not overflow.
                steps_finitely(config).unwrap();
                checked += 1;
            }
        }
    }
    assert!(checked >= 8, "{checked} configurations checked");
}

#[test]
fn a_palm_pose_beyond_the_world_range_is_refused_and_the_tracker_goes_on() {
    let (_, truth, _, _) = grasp_setup(rig());
    let mut tracker = cpu_tracker(config_around(truth, Spread::isotropic(0.002, 0.02), 12, 1));
    let mut far = grasp_measurement(0.0);
    far.palm_world = Pose::new(Quat::IDENTITY, Vec3::new(1e30, 0.0, 0.0));
    let msg = tracker.step(&far).unwrap_err().to_string();
    assert!(
        msg.starts_with("palm_world") && msg.contains("beyond"),
        "{msg}"
    );
    assert!(tracker
        .step(&grasp_measurement(0.0))
        .unwrap()
        .pose
        .is_finite());
}

#[test]
fn memory_is_estimated_from_n_and_checked_before_allocating() {
    let rig = rig();
    let sets = rig.scene.sets.len();
    let small = MemoryEstimate::tracker(1000, sets, false);
    let double = MemoryEstimate::tracker(2000, sets, false);
    // Linear in N: at least the four pair copies per particle.
    assert!(double.host_bytes > 2 * small.host_bytes - 4096);
    assert!(small.host_bytes > 4 * 1000 * sets as u64 * 8);
    let gpu = MemoryEstimate::tracker(1000, sets, true);
    assert!(gpu.host_bytes > small.host_bytes && gpu.device_bytes > 0);
    let (_, truth, _, _) = grasp_setup(rig);
    let with_budget = |particles: usize, budget: u64| TrackerConfig {
        memory_budget_bytes: Some(budget),
        ..config_around(truth, Spread::isotropic(0.002, 0.02), particles, 1)
    };
    let build = |config: TrackerConfig| {
        Tracker::with_scene(
            rig.hand.clone(),
            rig.object.clone(),
            rig.scene.clone(),
            config,
            BackendChoice::Cpu,
        )
    };
    // Exactly the estimate passes; a byte less is refused, before any buffer is allocated.
    assert!(build(with_budget(1000, small.host_bytes)).is_ok());
    let msg = build(with_budget(1000, small.host_bytes - 1))
        .unwrap_err()
        .to_string();
    assert!(
        msg.starts_with("particles:") && msg.contains("memory_budget_bytes"),
        "{msg}"
    );
    // Ten million particles under a 1 GiB budget: an error at once, not an abort.
    let msg = build(with_budget(10_000_000, 1 << 30))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("10000000 particles") && msg.contains("GiB"),
        "{msg}"
    );
}
