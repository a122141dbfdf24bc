//! Tests of the simulation (src/sim): auto-grasp, IK, metrics, end-to-end runs, bad flags.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

use glam::{Quat, Vec3};
use inhand::distance::DistanceField;
use inhand::filter::offsets::OffsetEvidence;
use inhand::filter::{JointOffsetConfig, JointOffsetEstimator, TrackerConfig};
use inhand::hand::{HandModel, HandOptions};
use inhand::mesh::TriMesh;
use inhand::object::ObjectModel;
use inhand::sim::grasp::auto_grasp;
use inhand::sim::ik::{contact_residual, follow_contacts, ContactPoint, IkOptions};
use inhand::sim::measure::JointSensor;
use inhand::sim::metrics::{anomalies, summarize, ErrorModel};
use inhand::sim::report::SimReport;
use inhand::sim::run::{run_all, SimBackend, SimSetup};
use inhand::sim::truth::TruthProbe;
use inhand::sim::{PlacementOverride, Scenario, SimConfig};
use inhand::weigh::WeighScene;
use inhand::{Error, Pose};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn bundled_hand() -> HandModel {
    HandModel::load_urdf(
        &root().join("assets/hands/inhand_hand/inhand_hand.urdf"),
        &HandOptions::default(),
    )
    .expect("bundled hand loads")
}

fn bundled_object(name: &str) -> ObjectModel {
    ObjectModel::load(&root().join("assets/objects").join(name), Vec3::ONE).expect("object loads")
}

/// Every run of `setup` on the CPU backend, summarised.
fn cpu_report(setup: &SimSetup) -> SimReport {
    let results = run_all(setup, &SimBackend::Cpu, |_, _| {}).unwrap();
    SimReport::new(setup, "cpu".into(), &results)
}

fn short_config(seconds: f32) -> SimConfig {
    SimConfig {
        seconds,
        particles: 30,
        ..SimConfig::default()
    }
}

/// The ±1° tilt (one period over the run, no slide) that the default motion was until
/// 2026-12: the tests of mechanisms measured on it (self-calibration, creeping thumbs) keep it.
fn small_tilt(seconds: f32) -> SimConfig {
    SimConfig {
        motion: inhand::sim::MotionSpec {
            tilt_deg: 1.0,
            slide_mm: 0.0,
            lift_mm: 0.0,
            period_s: seconds,
        },
        ..short_config(seconds)
    }
}

#[test]
fn auto_grasp_touches_the_bottle_with_three_digits_without_penetrating() {
    let hand = SimSetup::with_tactile(bundled_hand(), inhand::sim::TactileMode::Skin).unwrap();
    let object = bundled_object("bottle.obj");
    let scene = Arc::new(WeighScene::new(&hand, &object, Default::default()).unwrap());
    let mut probe = TruthProbe::new(scene.clone());
    let grasp = auto_grasp(
        &hand,
        &object,
        &mut probe,
        Scenario::PowerGrasp,
        &PlacementOverride::default(),
    )
    .unwrap();
    assert!(grasp.digits_touching >= 3, "{grasp:?}");
    let poses = hand.link_poses_world(&Pose::IDENTITY, &grasp.q).unwrap();
    for (d, links) in grasp.layout.digits.iter().zip(&grasp.touching_links) {
        if links.is_empty() {
            continue;
        }
        let distance = probe
            .min_link_distance(&grasp.object_in_palm, &poses, &d.links)
            .unwrap();
        // Touching (below 0.5 mm) and never inside the object.
        assert!((-1e-5..5e-4).contains(&distance), "{distance}");
    }
    // The palm normal points to where the object was placed.
    let centre = grasp.object_in_palm.transform_point(object.centroid);
    assert!((centre - grasp.layout.palm_centre).dot(grasp.layout.normal) > 0.01);
}

#[test]
fn auto_grasp_that_reaches_nothing_names_the_placement_flags() {
    let config = SimConfig {
        placement: PlacementOverride {
            normal_offset_m: 0.5,
            ..PlacementOverride::default()
        },
        ..short_config(1.0)
    };
    let err = SimSetup::new(
        Arc::new(bundled_hand()),
        Arc::new(bundled_object("bottle.obj")),
        config,
    )
    .err()
    .expect("a bottle 0.5 m above the palm cannot be grasped");
    let text = err.to_string();
    assert!(text.contains("no digit"), "{text}");
    assert!(text.contains("--normal-offset-mm"), "{text}");
}

#[test]
fn ik_reaches_feasible_contact_targets() {
    // Targets that a known joint vector reaches exactly: the IK must find them from the grasp.
    let hand = bundled_hand();
    let object = bundled_object("bottle.obj");
    let scene = Arc::new(WeighScene::new(&hand, &object, Default::default()).unwrap());
    let mut probe = TruthProbe::new(scene);
    let grasp = auto_grasp(
        &hand,
        &object,
        &mut probe,
        Scenario::PowerGrasp,
        &PlacementOverride::default(),
    )
    .unwrap();
    let digit = &grasp.layout.digits[1];
    let mut q_goal = grasp.q.clone();
    for &j in &digit.joints {
        q_goal[j] += 0.05;
    }
    let q_goal = hand.clamp_to_limits(&q_goal);
    let goal_poses = hand.link_poses_world(&Pose::IDENTITY, &q_goal).unwrap();
    let object_world = grasp.object_in_palm;
    let contacts: Vec<ContactPoint> = digit
        .links
        .iter()
        .map(|&link| {
            let point_link = hand.links[link].geometry.as_ref().unwrap().samples[0];
            let world = goal_poses[link].transform_point(point_link);
            ContactPoint {
                link,
                point_link,
                point_object: object_world.inverse().transform_point(world),
            }
        })
        .collect();
    let mut q = grasp.q.clone();
    let start_poses = hand.link_poses_world(&Pose::IDENTITY, &q).unwrap();
    let before = contact_residual(&contacts, &start_poses, &object_world);
    assert!(before > 1e-3, "the targets must start away: {before}");
    let options = IkOptions {
        iterations: 20,
        ..IkOptions::default()
    };
    let after = follow_contacts(
        &hand,
        &Pose::IDENTITY,
        &object_world,
        &contacts,
        &digit.joints,
        &mut q,
        &options,
    )
    .unwrap();
    assert!(after < 1e-4, "residual {after} m (from {before} m)");
}

/// Worst contact residual over a run with the IK's joints and with the grasp's joints frozen.
fn followed_and_frozen(setup: &SimSetup) -> (f32, f32) {
    let truth = &setup.truth;
    let hand = &setup.hand;
    let mut worst_followed = 0.0f32;
    let mut worst_frozen = 0.0f32;
    for step in truth.steps() {
        let step = step.unwrap();
        let followed = hand.link_poses_world(&step.palm_world, &step.q).unwrap();
        let frozen = hand
            .link_poses_world(&step.palm_world, &truth.grasp.q)
            .unwrap();
        worst_followed = worst_followed.max(contact_residual(
            &truth.contacts,
            &followed,
            &step.object_world,
        ));
        worst_frozen = worst_frozen.max(contact_residual(
            &truth.contacts,
            &frozen,
            &step.object_world,
        ));
    }
    (worst_followed, worst_frozen)
}

#[test]
fn ik_keeps_contacts_fixed_on_the_moving_object() {
    // Precision grasp of the box (one fingertip contact per digit, inside the joint ranges):
    // a 4° tilt and 3 mm slide are followed exactly.
    let setup = SimSetup::new(
        Arc::new(bundled_hand()),
        Arc::new(bundled_object("box.obj")),
        SimConfig {
            scenario: Scenario::PrecisionGrasp,
            motion: inhand::sim::MotionSpec {
                tilt_deg: 4.0,
                slide_mm: 3.0,
                lift_mm: 0.0,
                ..inhand::sim::MotionSpec::default()
            },
            ..short_config(30.0)
        },
    )
    .unwrap();
    assert!(setup.truth.contacts.len() >= 3);
    let (followed, frozen) = followed_and_frozen(&setup);
    let steps = setup.truth.collect().unwrap();
    assert!(
        frozen > 0.002,
        "the motion must move the contacts: {frozen}"
    );
    assert!(followed < 2e-4, "followed {followed} m, frozen {frozen} m");
    let deepest = steps
        .iter()
        .map(|s| s.min_link_distance)
        .fold(0.0, f32::min);
    assert!(deepest > -2e-4, "{deepest}");
}

#[test]
fn ik_power_grasp_keeps_every_wrapped_phalanx_on_the_moving_bottle() {
    // Power grasp of the bottle under a 3° tilt and a 5 mm slide (touch error measured
    // 0.16 mm, penetration 0.13 mm): every phalanx that touched the
    // bottle at the grasp stays on its surface (checked here from the truth's own joints,
    // independently of the IK's bookkeeping), none enters it, and the reported touch error is
    // the one recomputed here. With the joints frozen at the grasp the same motion would
    // leave the wraps millimetres off the surface: the IK is what keeps them there.
    let setup = SimSetup::new(
        Arc::new(bundled_hand()),
        Arc::new(bundled_object("bottle.obj")),
        SimConfig {
            motion: inhand::sim::MotionSpec {
                tilt_deg: 3.0,
                slide_mm: 5.0,
                lift_mm: 0.0,
                ..inhand::sim::MotionSpec::default()
            },
            ..short_config(30.0)
        },
    )
    .unwrap();
    let truth = &setup.truth;
    let steps = truth.collect().unwrap();
    let scene = setup.scene.clone();
    let mut probe = TruthProbe::new(scene.clone());
    let grasp_poses = setup
        .hand
        .link_poses_world(&Pose::IDENTITY, &truth.grasp.q)
        .unwrap();
    let at_grasp = probe
        .pairs(&truth.grasp.object_in_palm, &grasp_poses)
        .unwrap()
        .to_vec();
    let digit_links: Vec<usize> = truth
        .grasp
        .layout
        .digits
        .iter()
        .flat_map(|d| d.links.clone())
        .collect();
    let touching: Vec<(usize, f32)> = scene
        .sets
        .iter()
        .enumerate()
        .filter(|(i, set)| {
            set.kind == inhand::weigh::SetKind::Link
                && digit_links.contains(&set.link)
                && at_grasp[*i].distance < inhand::sim::grasp::TOUCH_DISTANCE
        })
        .map(|(i, _)| (i, at_grasp[i].distance.max(0.0)))
        .collect();
    assert!(touching.len() >= 4, "{touching:?}");
    let worst_touch = |frozen: bool, probe: &mut TruthProbe| -> f32 {
        let mut worst = 0.0f32;
        for step in &steps {
            let q = if frozen { &truth.grasp.q } else { &step.q };
            let poses = setup.hand.link_poses_world(&step.palm_world, q).unwrap();
            let pairs = probe.pairs(&step.object_world, &poses).unwrap();
            for &(set, d0) in &touching {
                worst = worst.max((pairs[set].distance - d0).abs());
            }
        }
        worst
    };
    let followed = worst_touch(false, &mut probe);
    let frozen = worst_touch(true, &mut probe);
    assert!(
        followed < 1.5e-3,
        "a wrapped phalanx left the surface by {followed} m"
    );
    assert!(
        frozen > 3e-3,
        "the motion must move the bottle off frozen fingers: {frozen}"
    );
    let reported = steps.iter().map(|s| s.touch_error).fold(0.0, f32::max);
    assert!(
        (reported - followed).abs() < 1e-5,
        "{reported} vs {followed}"
    );
    let deepest = steps
        .iter()
        .map(|s| s.min_link_distance)
        .fold(0.0, f32::min);
    assert!(
        deepest > -5e-4,
        "a link entered the true bottle by {deepest} m"
    );
}

fn cylinder_object() -> ObjectModel {
    ObjectModel::from_mesh(TriMesh::cylinder(0.03, 0.19, 48)).unwrap()
}

#[test]
fn metrics_on_a_synthetic_trajectory_with_known_errors() {
    let object = cylinder_object();
    let field = DistanceField::build(&object, 0.012).unwrap();
    let model = ErrorModel::new(&object, Arc::new(field));
    let axis = model.symmetry_axis.expect("a cylinder is symmetric");
    assert!(axis.z.abs() > 0.99, "{axis}");

    let truth = Pose::new(Quat::from_rotation_x(0.3), Vec3::new(0.1, 0.2, 0.3));
    // 1 mm along object x, 2 mm along object z (the unobservable axis), 10° about z.
    let shift = truth.rotation * Vec3::new(0.001, 0.0, 0.002);
    let estimate = Pose::new(
        truth.rotation * Quat::from_rotation_z(10f32.to_radians()),
        truth.translation + shift,
    );
    let e = model.error(&truth, &estimate);
    assert!((e.position_mm[0] - 1.0).abs() < 1e-2, "{e:?}");
    assert!((e.position_mm[2] - 2.0).abs() < 1e-2, "{e:?}");
    assert!((e.rotation_deg[2] - 10.0).abs() < 1e-2, "{e:?}");
    // Observable: only the 1 mm across the axis, no rotation.
    assert!((e.observable_position_mm - 1.0).abs() < 1e-2, "{e:?}");
    assert!(e.observable_rotation_deg < 1e-2, "{e:?}");
    // ADD sees the 10° turn (points 30 mm from the axis move ~5 mm); ADD-S barely does.
    assert!(e.add_mm > 3.0, "{e:?}");
    assert!(e.add_s_mm < 2.5, "{e:?}");

    // A series: 10 mm error for 1 s, then 1 mm: RMS and convergence time are known.
    let times: Vec<f32> = (0..40).map(|k| k as f32 * 0.05).collect();
    let errors: Vec<_> = times
        .iter()
        .map(|&t| {
            let d = if t < 1.0 { 0.010 } else { 0.001 };
            let est = Pose::new(
                truth.rotation,
                truth.translation + truth.rotation * Vec3::new(d, 0.0, 0.0),
            );
            model.error(&truth, &est)
        })
        .collect();
    let summary = summarize(&times, &errors, 3.0);
    let expected_rms = ((20.0 * 100.0 + 20.0 * 1.0) / 40.0f32).sqrt();
    assert!(
        (summary.rms_position_mm - expected_rms).abs() < 0.05,
        "{summary:?}"
    );
    assert_eq!(summary.convergence_s, Some(1.0));
    // The final window holds the 1 mm error alone: its ADD-S, which a 1 mm shift bounds
    // (points on the sides it slides along stay on the surface: well below 1 mm).
    let one_mm = errors.last().unwrap().add_s_mm;
    assert!(
        (summary.final_add_s_mm - one_mm).abs() < 1e-4,
        "{summary:?}"
    );
    assert!(one_mm > 0.2 && one_mm <= 1.0 + 1e-3, "{one_mm}");

    // Anomalies: implausible at step 0 (not found yet), found at step 1, flagged from step 7;
    // the object left at step 5; steps 0-4 held.
    let plausible: Vec<bool> = (0..10).map(|k| (1..7).contains(&k)).collect();
    let acquired: Vec<bool> = (0..10).map(|k| k >= 1).collect();
    let held: Vec<bool> = (0..10).map(|k| k < 5).collect();
    let a = anomalies(&times[..10], &plausible, &acquired, &held, Some(5));
    assert_eq!(a.anomaly_steps, 3);
    assert_eq!(a.acquiring_steps, 1);
    assert_eq!(a.detection_latency_steps, Some(2));
    assert_eq!(a.false_alarm_steps, 0);
    assert_eq!(a.first_anomaly_s, Some(times[7]));
    // The same implausible step after the object was found is a false alarm.
    let acquired_from_start = vec![true; 10];
    let b = anomalies(
        &times[..10],
        &plausible,
        &acquired_from_start,
        &held,
        Some(5),
    );
    assert_eq!(
        (b.anomaly_steps, b.acquiring_steps, b.false_alarm_steps),
        (4, 0, 1)
    );
    assert_eq!(b.first_anomaly_s, Some(times[0]));
}

#[test]
fn short_power_grasp_runs_deterministically_and_beats_nothing_by_construction() {
    let run = || {
        let setup = SimSetup::new(
            Arc::new(bundled_hand()),
            Arc::new(bundled_object("bottle.obj")),
            SimConfig {
                runs: 2,
                joint_bias_deg: 1.0,
                ..short_config(2.0)
            },
        )
        .unwrap();
        let results = run_all(&setup, &SimBackend::Cpu, |_, _| {}).unwrap();
        (
            setup.truth.len,
            SimReport::new(&setup, "cpu".into(), &results),
        )
    };
    let (steps, a) = run();
    let (_, b) = run();
    assert_eq!(steps, 41);
    assert_eq!(a.runs, 2);
    assert_eq!(a.per_run.len(), 2);
    // Same seed: identical figures (all but the wall-clock speed); the runs differ.
    let without_timing = |r: &SimReport| {
        let mut v = serde_json::to_value(r).unwrap();
        v.as_object_mut().unwrap().remove("steps_per_second");
        for run in v["per_run"].as_array_mut().unwrap() {
            run.as_object_mut().unwrap().remove("steps_per_second");
        }
        v
    };
    assert_eq!(without_timing(&a), without_timing(&b));
    assert_ne!(a.per_run[0].seed, a.per_run[1].seed);
    for f in [
        a.figures.mean.tracker.rms_position_mm,
        a.figures.mean.tracker.add_s_mm,
        a.figures.mean.tracker.final_add_s_mm,
        a.figures.mean.steps_per_second,
    ] {
        assert!(f.is_finite() && f >= 0.0, "{a:?}");
    }
    // A 2 s run cannot lose the bottle by centimetres.
    assert!(a.figures.mean.tracker.add_s_mm < 10.0, "{a:?}");
}

fn simulate(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_inhand"))
        .arg("simulate")
        .args(args)
        .current_dir(root())
        .output()
        .expect("the binary runs")
}

#[test]
fn bad_flags_are_refused_naming_the_flag() {
    for (args, flag) in [
        (&["--rate", "0"][..], "--rate"),
        (&["--particles", "0"][..], "--particles"),
        (&["--seconds", "-1"][..], "--seconds"),
        (&["--runs", "0"][..], "--runs"),
        (&["--joint-bias-deg", "-2"][..], "--joint-bias-deg"),
    ] {
        let out = simulate(&[&["--backend", "cpu"][..], args].concat());
        assert!(!out.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(flag), "{args:?}: {stderr}");
    }
    let err = SimConfig {
        rate_hz: 0.0,
        ..SimConfig::default()
    }
    .validate()
    .unwrap_err();
    assert!(matches!(err, Error::InvalidInput { ref field, .. } if field == "--rate"));
}

#[test]
fn tracker_config_file_is_read_and_bad_files_are_named() {
    let dir = std::env::temp_dir().join(format!("inhand-tc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A typo'd value: the error names the file, its line and the flag.
    let bad = dir.join("bad.json");
    std::fs::write(&bad, "{\n  \"hysteresis_margin\": \"three\"\n}\n").unwrap();
    let out = simulate(&["--seconds", "1", "--tracker-config", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--tracker-config"), "{stderr}");
    assert!(stderr.contains("bad.json:2:"), "{stderr}");
    // An out-of-range parameter is refused by the tracker's own validation.
    let negative = dir.join("negative.json");
    std::fs::write(&negative, r#"{"hysteresis_margin": -1.0}"#).unwrap();
    let out = simulate(&[
        "--seconds",
        "1",
        "--tracker-config",
        negative.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("hysteresis_margin"));
    // A valid file reaches the tracker: under a plausibility threshold no log-likelihood can
    // reach, the tracker never finds the object (every step counts as still searching, and
    // after every k of them the cloud is re-spread), where the defaults find it at once.
    let strict = dir.join("strict.json");
    std::fs::write(&strict, r#"{"implausible_threshold": 1000.0}"#).unwrap();
    let run = |extra: &[&str]| -> serde_json::Value {
        let out = simulate(
            &[
                &["--seconds", "2", "--particles", "30", "--json"][..],
                extra,
            ]
            .concat(),
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let plain = run(&[]);
    let flagged = run(&["--tracker-config", strict.to_str().unwrap()]);
    assert_eq!(plain["anomaly_steps"], 0, "{plain}");
    assert_eq!(plain["acquiring_steps"], 0, "{plain}");
    // k = 4: from the 4th step on every step is reported implausible (41 steps: 38), the
    // cloud re-spread every 4th (issue 16: the re-spread steps used to be reported plausible).
    assert_eq!(flagged["acquiring_steps"], 38, "{flagged}");
    assert_eq!(flagged["anomaly_steps"], 0, "{flagged}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn cli_json_and_trajectory_file() {
    let dir = std::env::temp_dir().join(format!("inhand-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let trajectory: PathBuf = dir.join("trajectory.jsonl");
    let out = simulate(&[
        "--backend",
        "cpu",
        "--seconds",
        "1",
        "--particles",
        "20",
        "--json",
        "--trajectory",
        trajectory.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "runs",
        "rms_position_mm",
        "rms_rotation_deg",
        "add_s_mm",
        "final_add_s_mm",
        "baseline_static_add_s_mm",
        "baseline_palm_add_s_mm",
        "anomaly_steps",
        "first_anomaly_s",
        "detection_latency_steps",
        "steps_per_second",
        "particles",
        "backend",
    ] {
        assert!(json.get(key).is_some(), "missing {key}: {json}");
    }
    assert_eq!(json["particles"], 20);
    assert_eq!(json["backend"], "cpu");
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&trajectory)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 21);
    let last = &lines[20];
    assert!((last["t"].as_f64().unwrap() - 1.0).abs() < 1e-4);
    assert_eq!(last["truth"]["q"].as_array().unwrap().len(), 4);
    assert_eq!(last["estimate"]["p"].as_array().unwrap().len(), 3);
    // Every line carries the palm pose (the object in the palm is palm⁻¹ · truth).
    assert_eq!(last["palm"]["p"].as_array().unwrap().len(), 3);
    assert_eq!(last["palm"]["q"].as_array().unwrap().len(), 4);
    assert!(last["plausible"].is_boolean());
    std::fs::remove_dir_all(&dir).ok();
}

/// RMS over the active sensors of their pair distance to the object at `object_world` with
/// the joints `q`: 0 when every touching phalanx lies on the surface.
fn active_sensor_residual(
    setup: &SimSetup,
    palm_world: &Pose,
    q: &[f32],
    active: &[bool],
    object_world: &Pose,
) -> f32 {
    let links = setup.hand.link_poses_world(palm_world, q).unwrap();
    let to_object = object_world.inverse();
    let d_max = setup.scene.params.d_max;
    let distances: Vec<f32> = setup
        .scene
        .sensor_sets()
        .iter()
        .zip(active)
        .filter(|(_, &a)| a)
        .map(|(set, _)| {
            inhand::distance::pair_distance(
                &setup.scene.field,
                &(to_object * links[set.link]),
                set,
                d_max,
            )
            .distance
        })
        .collect();
    assert!(!distances.is_empty());
    (distances.iter().map(|d| d * d).sum::<f32>() / distances.len() as f32).sqrt()
}

#[test]
fn joint_offsets_estimated_at_the_true_pose_undo_most_of_a_known_bias() {
    let setup = SimSetup::new(
        Arc::new(bundled_hand()),
        Arc::new(bundled_object("bottle.obj")),
        short_config(0.1),
    )
    .unwrap();
    let step = &setup.truth.collect().unwrap()[0];
    let active: Vec<bool> = setup
        .scene
        .sensor_sets()
        .iter()
        .map(|s| step.tactile.iter().any(|(n, a)| *n == s.name && *a))
        .collect();
    let sigma = 2f32.to_radians();
    let norm = |v: &[f32]| v.iter().map(|x| x * x).sum::<f32>().sqrt();
    for seed in [3u64, 11, 29] {
        let mut sensor = JointSensor::new(&setup.hand, sigma, 0.0, seed).unwrap();
        let measured = sensor.read(&step.q);
        let bias: Vec<f32> = measured.iter().zip(&step.q).map(|(m, t)| m - t).collect();
        let residual = |q: &[f32]| {
            active_sensor_residual(&setup, &step.palm_world, q, &active, &step.object_world)
        };
        let (truth, before) = (residual(&step.q), residual(&measured));
        assert!(
            truth < 1e-3 && before > 3.0 * truth.max(2e-4),
            "{truth} {before}"
        );

        let mut estimator = JointOffsetEstimator::new(
            JointOffsetConfig {
                sigma,
                ..JointOffsetConfig::default()
            },
            setup.hand.dof(),
        );
        let prior_sigmas = estimator.sigmas();
        let evidence = OffsetEvidence {
            hand: &setup.hand,
            scene: &setup.scene,
            palm_world: &step.palm_world,
            joints_measured: &measured,
            active_sensors: &active,
            object_world: &step.object_world,
        };
        let rows = estimator.update(&evidence).unwrap();
        assert!(rows >= 4, "{rows} rows");
        let after = residual(&estimator.corrected(&setup.hand, &measured));
        // The corrected fingers lie on the true surface again (most of the way: the prior
        // keeps part of the bias, and the rows see only its normal components).
        assert!(after < 0.15 * before, "seed {seed}: {before} -> {after}");
        // The offsets point the bias's way: closer to it than no correction is.
        let offsets = estimator.offsets();
        let error: Vec<f32> = offsets.iter().zip(&bias).map(|(o, b)| o - b).collect();
        assert!(
            norm(&error) < 0.8 * norm(&bias),
            "seed {seed}: {offsets:?} vs {bias:?}"
        );
        // Observed joints became more certain, none less.
        let sigmas = estimator.sigmas();
        assert!(sigmas
            .iter()
            .zip(&prior_sigmas)
            .all(|(s, p)| *s <= *p * 1.0001));
        assert!(sigmas.iter().zip(&prior_sigmas).any(|(s, p)| *s < 0.7 * p));
        // A second look at the same contacts moves them further only without `max_updates`.
        let mut capped = JointOffsetEstimator::new(
            JointOffsetConfig {
                sigma,
                max_updates: 1,
                ..JointOffsetConfig::default()
            },
            setup.hand.dof(),
        );
        assert!(capped.update(&evidence).unwrap() > 0);
        let first = capped.offsets();
        assert_eq!(
            first, offsets,
            "the cap changes nothing before it is reached"
        );
        assert_eq!(capped.update(&evidence).unwrap(), 0);
        assert_eq!(capped.offsets(), first);
        assert_eq!(capped.updates(), 1);
        assert!(estimator.update(&evidence).unwrap() > 0);
        assert_ne!(estimator.offsets(), first);
    }
}

#[test]
fn self_calibration_keeps_a_biased_grasp_at_the_pose_vision_gave() {
    let report = |self_calibrate: bool| {
        let setup = SimSetup::new(
            Arc::new(bundled_hand()),
            Arc::new(bundled_object("bottle.obj")),
            SimConfig {
                runs: 4,
                particles: 60,
                joint_bias_deg: 2.0,
                self_calibrate,
                ..small_tilt(3.0)
            },
        )
        .unwrap();
        cpu_report(&setup)
    };
    let (on, off) = (report(true), report(false));
    // Without the offsets the filter settles on the pose that fits the biased fingers
    // (degrees away); with them it stays near the (exact) initial guess.
    assert!(
        on.figures.mean.tracker.rms_rotation_deg < 0.5 * off.figures.mean.tracker.rms_rotation_deg,
        "with {} deg, without {} deg",
        on.figures.mean.tracker.rms_rotation_deg,
        off.figures.mean.tracker.rms_rotation_deg
    );
    assert!(
        on.figures.mean.tracker.rms_rotation_deg < 0.3,
        "{}",
        on.figures.mean.tracker.rms_rotation_deg
    );
    assert_eq!(on.figures.mean.flags.anomaly_steps, 0);
}

#[test]
fn joint_offset_settings_are_validated_by_name() {
    for (config, field) in [
        (
            JointOffsetConfig {
                sigma: -1.0,
                ..JointOffsetConfig::default()
            },
            "joint_offsets.sigma",
        ),
        (
            JointOffsetConfig {
                correlation_steps: 0.5,
                ..JointOffsetConfig::default()
            },
            "joint_offsets.correlation_steps",
        ),
        (
            JointOffsetConfig {
                contact_sigma_m: 0.0,
                ..JointOffsetConfig::default()
            },
            "joint_offsets.contact_sigma_m",
        ),
        (
            JointOffsetConfig {
                converged_rotation_rad: f32::NAN,
                ..JointOffsetConfig::default()
            },
            "joint_offsets.converged_rotation_rad",
        ),
    ] {
        let tracker = TrackerConfig {
            joint_offsets: Some(config),
            ..TrackerConfig::default()
        };
        let err = tracker.validate().unwrap_err();
        assert!(
            matches!(err, Error::InvalidInput { field: ref f, .. } if f == field),
            "{err}"
        );
    }
    // A tracker config file sets them; missing fields keep their defaults.
    let parsed: TrackerConfig =
        serde_json::from_str(r#"{"joint_offsets": {"sigma": 0.01}}"#).unwrap();
    let offsets = parsed.joint_offsets.unwrap();
    assert_eq!(offsets.sigma, 0.01);
    assert_eq!(
        offsets.correlation_steps,
        JointOffsetConfig::default().correlation_steps
    );
}

#[test]
fn sliding_contacts_track_the_allegro_thumb_creeping_along_a_box() {
    // The Allegro's thumb wraps the box with two phalanges that cannot follow the tilt: in
    // the truth they creep up to ~1.9 mm along the box while the three fingertips stick.
    let hand = HandModel::load_urdf(
        &root().join("assets/third_party/allegro_hand/allegro_hand_right.urdf"),
        &HandOptions::default(),
    )
    .expect("the Allegro hand loads");
    let object = ObjectModel::load(
        &root().join("assets/third_party/ycb/cracker_box.obj"),
        Vec3::ONE,
    )
    .expect("the cracker box loads");
    let (hand, object) = (Arc::new(hand), Arc::new(object));
    let report = |tangential_weight: f64| {
        let mut tracker = TrackerConfig::default();
        tracker.grasp.tangential_weight = tangential_weight;
        let setup = SimSetup::new(
            hand.clone(),
            object.clone(),
            SimConfig {
                particles: 60,
                tracker,
                ..small_tilt(8.0)
            },
        )
        .unwrap();
        cpu_report(&setup)
    };
    let (sliding, sticking) = (report(0.2), report(1.0));
    // Sticking contacts drag the estimate with the thumb (measured 0.34 mm ADD-S); sliding,
    // robustly weighted contacts let the fingertips decide (0.06 mm).
    assert!(
        sliding.figures.mean.tracker.add_s_mm < 0.5 * sticking.figures.mean.tracker.add_s_mm,
        "sliding {} mm, sticking {} mm",
        sliding.figures.mean.tracker.add_s_mm,
        sticking.figures.mean.tracker.add_s_mm
    );
    assert!(
        sliding.figures.mean.tracker.add_s_mm < 0.15,
        "{} mm",
        sliding.figures.mean.tracker.add_s_mm
    );
    assert_eq!(sliding.figures.mean.flags.anomaly_steps, 0);
}
