//! MCAP input: the bag written by an independent writer (`tests/fixtures/io/`), joints by
//! name in any order, extra and mimic joints ignored, the TF chain, every tactile type, the
//! tracker rate, and every error naming what is wrong.

use inhand::io::bag::step_indices;
use inhand::io::ros::{self, Header, JointState, RosType, TfMessage, TransformStamped};
use inhand::io::{read_bag, BagOptions};
use serde_json::Value;

use super::{bundled_hand, fixture, scratch, write_test_bag, TestMessage};

fn fixture_options() -> BagOptions {
    BagOptions {
        tactile: [
            ("thumb_distal", "/tactile/bool"),
            ("index_distal", "/tactile/f32"),
            ("middle_distal", "/tactile/f64"),
            ("ring_distal", "/tactile/wrench"),
        ]
        .iter()
        .map(|(s, t)| (s.to_string(), t.to_string()))
        .collect(),
        rate_hz: 0.0,
        ..BagOptions::default()
    }
}

#[test]
fn the_independent_bag_reads_as_its_writer_computed() {
    let hand = bundled_hand();
    let expected: Value = serde_json::from_str(
        &std::fs::read_to_string(fixture("independent_expected.json")).unwrap(),
    )
    .unwrap();
    let (readings, report) =
        read_bag(&fixture("independent.mcap"), &hand, &fixture_options()).unwrap();
    let steps = expected["steps"].as_array().unwrap();
    assert_eq!(readings.len(), steps.len());
    assert_eq!(report.chain, "world -> base -> arm -> palm");
    let ignored: Vec<&str> = report.ignored_joints.iter().map(String::as_str).collect();
    assert_eq!(ignored, ["index_dip", "wrist_extra"]);
    assert!(report.has_truth);
    let origin = expected["origin_ns"].as_i64().unwrap();
    let names = [
        "thumb_distal",
        "index_distal",
        "middle_distal",
        "ring_distal",
    ];
    let keys = ["bool", "f32", "f64", "wrench"];
    for (r, e) in readings.iter().zip(steps) {
        let stamp = e["stamp_ns"].as_i64().unwrap();
        assert_eq!(r.stamp_ns, stamp);
        assert_eq!(r.t, (stamp - origin) as f64 / 1e9);
        // Joints in URDF order although the bag lists them reversed, mimic value 9.0 ignored.
        let joints: Vec<f32> = e["joints_urdf_order"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap() as f32)
            .collect();
        assert_eq!(r.joints, joints);
        let p = &e["palm"]["p"];
        let q = &e["palm"]["q"];
        for i in 0..3 {
            let d = f64::from(r.palm_world.translation[i]) - p[i].as_f64().unwrap();
            assert!(d.abs() < 1e-6, "palm p[{i}] off by {d} at {stamp}");
        }
        let qe = glam::Quat::from_xyzw(
            q[0].as_f64().unwrap() as f32,
            q[1].as_f64().unwrap() as f32,
            q[2].as_f64().unwrap() as f32,
            q[3].as_f64().unwrap() as f32,
        );
        assert!(
            r.palm_world.rotation.dot(qe).abs() > 1.0 - 1e-6,
            "palm q at {stamp}"
        );
        for (name, key) in names.iter().zip(keys) {
            assert_eq!(
                r.tactile[*name],
                e["tactile"][key].as_bool().unwrap(),
                "{name} ({key}) at {stamp}"
            );
        }
        let truth = r.truth.unwrap();
        assert!((f64::from(truth.translation.x) - e["truth_p"][0].as_f64().unwrap()).abs() < 1e-7);
    }
    // At 5 Hz the ticks 0, 0.2, 0.4 s pick the messages at 0, 0.2 and 0.4 s.
    let options = BagOptions {
        rate_hz: 5.0,
        ..fixture_options()
    };
    let (at5, _) = read_bag(&fixture("independent.mcap"), &hand, &options).unwrap();
    let stamps: Vec<i64> = at5
        .iter()
        .map(|r| r.stamp_ns - readings[0].stamp_ns)
        .collect();
    assert_eq!(stamps, [0, 200_000_000, 400_000_000]);
}

#[test]
fn the_rate_picks_the_message_nearest_each_tick() {
    // 1 kHz with ±0.2 ms jitter, 20 Hz: 21 steps on the messages nearest 0, 50, ... 1000 ms.
    let jitter = |k: i64| [0, 200_000, -150_000, 90_000][(k % 4) as usize];
    let stamps: Vec<i64> = (0..=1000).map(|k| k * 1_000_000 + jitter(k)).collect();
    let steps = step_indices(&stamps, 20.0);
    assert_eq!(steps.len(), 21);
    for (k, &i) in steps.iter().enumerate() {
        let tick = stamps[0] + k as i64 * 50_000_000;
        let best = (0..stamps.len())
            .min_by_key(|&j| (stamps[j] - tick).abs())
            .unwrap();
        assert_eq!(i, best, "tick {k}");
    }
    // 20 Hz recorded, 20 Hz tracked, stamps a few ns off the grid: every message once.
    let grid: Vec<i64> = (0..100).map(|k| k * 50_000_000 + (k % 3) * 7).collect();
    assert_eq!(step_indices(&grid, 20.0), (0..100).collect::<Vec<_>>());
    // A gap: no message twice, none invented.
    let gap = [0, 50_000_000, 9_000_000_000, 9_050_000_000];
    assert_eq!(step_indices(&gap, 20.0), [0, 1, 2, 3]);
    assert_eq!(step_indices(&gap, 0.0), [0, 1, 2, 3]);
    // Faster than the data: each message once.
    assert_eq!(step_indices(&grid[..5], 1000.0), [0, 1, 2, 3, 4]);
}

fn header(ns: i64, frame: &str) -> Header {
    Header {
        sec: (ns / 1_000_000_000) as i32,
        nanosec: (ns % 1_000_000_000) as u32,
        frame_id: frame.into(),
    }
}

fn joints(ns: i64, names: &[&str], values: &[f64]) -> TestMessage {
    let m = JointState {
        header: header(ns, ""),
        name: names.iter().map(|s| s.to_string()).collect(),
        position: values.to_vec(),
        ..JointState::default()
    };
    TestMessage::new("/joint_states", RosType::JointState, ns as u64, m.encode())
}

fn palm_tf(ns: i64) -> TestMessage {
    let m = TfMessage {
        transforms: vec![TransformStamped {
            header: header(ns, "world"),
            child_frame_id: "palm".into(),
            translation: [0.1, 0.0, 0.0],
            rotation: [0.0, 0.0, 0.0, 1.0],
        }],
    };
    TestMessage::new("/tf", RosType::TfMessage, ns as u64, m.encode())
}

/// Every actuated joint of the bundled hand at 0.1 rad.
fn all_joints(ns: i64) -> TestMessage {
    let hand = bundled_hand();
    let names = hand.joint_names();
    joints(ns, &names, &vec![0.1; names.len()])
}

fn read_err(messages: Vec<TestMessage>, options: &BagOptions) -> String {
    let dir = scratch("bag_errors");
    let path = dir.join("bag.mcap");
    write_test_bag(&path, &messages);
    read_bag(&path, &bundled_hand(), options)
        .unwrap_err()
        .to_string()
}

#[test]
fn missing_and_mistyped_topics_are_named() {
    let o = BagOptions::default();
    let e = read_err(vec![palm_tf(0)], &o);
    assert!(
        e.contains("'/joint_states'") && e.contains("/tf (tf2_msgs/msg/TFMessage)"),
        "{e}"
    );
    let wrong = TestMessage::new("/joint_states", RosType::Bool, 0, ros::encode_bool(true));
    let e = read_err(vec![wrong], &o);
    assert!(
        e.contains("has type 'std_msgs/msg/Bool', expected sensor_msgs/msg/JointState"),
        "{e}"
    );
    let tactile = BagOptions {
        tactile: vec![("thumb_distal".into(), "/touch".into())],
        ..BagOptions::default()
    };
    let e = read_err(vec![all_joints(0), palm_tf(0)], &tactile);
    assert!(
        e.contains("--tactile thumb_distal=/touch") && e.contains("no topic '/touch'"),
        "{e}"
    );
    let unknown = BagOptions {
        tactile: vec![("thumb".into(), "/touch".into())],
        ..BagOptions::default()
    };
    let e = read_err(vec![all_joints(0), palm_tf(0)], &unknown);
    assert!(
        e.contains("--tactile thumb") && e.contains("thumb_distal"),
        "{e}"
    );
}

#[test]
fn joint_errors_name_the_joint_and_hold_missing_holds() {
    let hand = bundled_hand();
    let names = hand.joint_names();
    let o = BagOptions::default();
    // Without thumb_abd.
    let partial = joints(50_000_000, &names[1..], &vec![0.2; names.len() - 1]);
    let e = read_err(
        vec![all_joints(0), partial, palm_tf(0), palm_tf(50_000_000)],
        &o,
    );
    assert!(
        e.contains("missing actuated joints: thumb_abd") && e.contains("--hold-missing"),
        "{e}"
    );
    // Held: thumb_abd keeps 0.1, the others move to 0.2.
    let dir = scratch("bag_hold");
    let path = dir.join("bag.mcap");
    let partial = joints(50_000_000, &names[1..], &vec![0.2; names.len() - 1]);
    write_test_bag(
        &path,
        &[all_joints(0), partial, palm_tf(0), palm_tf(50_000_000)],
    );
    let hold = BagOptions {
        hold_missing: true,
        ..BagOptions::default()
    };
    let (readings, _) = read_bag(&path, &hand, &hold).unwrap();
    assert_eq!(readings[1].joints[0], 0.1);
    assert_eq!(readings[1].joints[1], 0.2);

    let mut values = vec![0.1; names.len()];
    values[3] = f64::NAN;
    let e = read_err(vec![joints(0, &names, &values), palm_tf(0)], &o);
    assert!(e.contains("joint 'thumb_dip'") && e.contains("NaN"), "{e}");
    let e = read_err(vec![joints(0, &names, &[0.1]), palm_tf(0)], &o);
    assert!(e.contains("13 names but 1 positions"), "{e}");
}

#[test]
fn tf_gaps_skip_steps_and_a_missing_chain_is_an_error() {
    let o = BagOptions::default();
    let e = read_err(vec![all_joints(0)], &o);
    assert!(
        e.contains("TF chain 'world' -> 'palm'") && e.contains("frames there: none"),
        "{e}"
    );
    let elsewhere = BagOptions {
        world_frame: "map".into(),
        ..BagOptions::default()
    };
    let e = read_err(vec![all_joints(0), palm_tf(0)], &elsewhere);
    assert!(e.contains("frame 'map' is not on /tf"), "{e}");
    // Joints at 0, 50, 100 ms; TF only at 50 and 100 ms: the first step is skipped.
    let dir = scratch("bag_gap");
    let path = dir.join("bag.mcap");
    write_test_bag(
        &path,
        &[
            all_joints(0),
            all_joints(50_000_000),
            all_joints(100_000_000),
            palm_tf(50_000_000),
            palm_tf(100_000_000),
        ],
    );
    let (readings, report) = read_bag(&path, &bundled_hand(), &o).unwrap();
    assert_eq!((readings.len(), report.skipped_before_tf), (2, 1));
    assert_eq!(readings[0].palm_world.translation.x, 0.1);
    // A fixed hand: the palm is the world frame, no TF needed.
    let fixed = BagOptions {
        world_frame: "palm".into(),
        ..BagOptions::default()
    };
    let (readings, _) = read_bag(&path, &bundled_hand(), &fixed).unwrap();
    assert_eq!(readings.len(), 3);
    assert_eq!(readings[0].palm_world, inhand::Pose::IDENTITY);
}

#[test]
fn broken_files_and_payloads_are_named() {
    let dir = scratch("bag_broken");
    let path = dir.join("not.mcap");
    std::fs::write(&path, b"this is not an mcap file").unwrap();
    let e = read_bag(&path, &bundled_hand(), &BagOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("not.mcap") && e.contains("not a rosbag2 bag"),
        "{e}"
    );
    let mut cut = all_joints(0);
    cut.data.truncate(30);
    let e = read_err(vec![cut], &BagOptions::default());
    assert!(
        e.contains("topic '/joint_states' message 0") && e.contains("field 'name"),
        "{e}"
    );
}
