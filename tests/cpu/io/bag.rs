//! MCAP input: the bag written by an independent writer (`tests/fixtures/io/`), joints by
//! name in any order, extra and mimic joints ignored, the TF chain, every tactile type, the
//! tracker rate, and every error naming what is wrong. Issue 25: re-recordings by `rosbags`
//! (`tests/fixtures/io/steps/`, `make_step_fixtures.py`) of a `simulate --record` bag give
//! its estimates: tactile logged late (defect 1), an arm's JointState between the hand's
//! (defect 2), prefixed joint names (defect 3); unread tactile topics are listed (defect 7).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use inhand::filter::{BackendChoice, Tracker, TrackerConfig};
use inhand::hand::HandModel;
use inhand::io::bag::{step_indices, StepOptions};
use inhand::io::reading::JointRenames;
use inhand::io::record::tactile_topics;
use inhand::io::ros::{self, Header, JointState, RosType, TfMessage, TransformStamped};
use inhand::io::sink::Step;
use inhand::io::{read_bag, track_readings, BagOptions, EstimateSink};
use inhand::sim::run::SimSetup;
use inhand::sim::TactileMode;
use serde_json::Value;

use super::{bottle, bundled_hand, fixture, scratch, write_test_bag, TestMessage};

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

/// The number of readings of `messages`, or the error.
fn read_err_or_len(messages: Vec<TestMessage>, options: &BagOptions) -> Result<usize, String> {
    let dir = scratch("bag_len");
    let path = dir.join("bag.mcap");
    write_test_bag(&path, &messages);
    read_bag(&path, &bundled_hand(), options)
        .map(|(r, _)| r.len())
        .map_err(|e| e.to_string())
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
    // Without thumb_abd 50 ms after it was last given: merged, thumb_abd still fresh.
    let dir = scratch("bag_hold");
    let path = dir.join("bag.mcap");
    let partial = |ns| joints(ns, &names[1..], &vec![0.2; names.len() - 1]);
    write_test_bag(
        &path,
        &[
            all_joints(0),
            partial(50_000_000),
            palm_tf(0),
            palm_tf(200_000_000),
        ],
    );
    let (readings, _) = read_bag(&path, &hand, &o).unwrap();
    assert_eq!((readings[1].joints[0], readings[1].joints[1]), (0.1, 0.2));
    // 200 ms after: stale (older than the 100 ms default), an error naming it and its age.
    let stale = vec![
        all_joints(0),
        partial(200_000_000),
        palm_tf(0),
        palm_tf(200_000_000),
    ];
    let e = read_err(stale, &o);
    assert!(
        e.contains("at 0.200000 s")
            && e.contains("stale actuated joints: thumb_abd (200.0 ms old)")
            && e.contains("--joint-staleness-ms 100")
            && e.contains("--hold-missing"),
        "{e}"
    );
    let patient = BagOptions {
        steps: StepOptions {
            joint_staleness_ns: 250_000_000,
            ..StepOptions::default()
        },
        ..BagOptions::default()
    };
    let stale = vec![
        all_joints(0),
        partial(200_000_000),
        palm_tf(0),
        palm_tf(200_000_000),
    ];
    assert_eq!(read_err_or_len(stale, &patient), Ok(2));
    // Held: thumb_abd keeps 0.1, the others move to 0.2.
    write_test_bag(
        &path,
        &[
            all_joints(0),
            partial(200_000_000),
            palm_tf(0),
            palm_tf(200_000_000),
        ],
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

/// The bundled hand with the skin that `inhand simulate` records by default.
fn skin_hand() -> HandModel {
    SimSetup::with_tactile(bundled_hand(), TactileMode::Skin).unwrap()
}

fn steps_fixture(name: &str) -> PathBuf {
    fixture(&format!("steps/{name}"))
}

/// The options of the replay command `simulate --record` printed for the fixture.
fn replay_options(hand: &HandModel) -> BagOptions {
    BagOptions {
        tactile: tactile_topics(hand, "/tactile").unwrap(),
        rate_hz: 0.0,
        ..BagOptions::default()
    }
}

/// Every estimate's pose, covariance and ESS as bits.
#[derive(Default)]
struct Bits(Vec<Vec<u32>>);

impl EstimateSink for Bits {
    fn write(&mut self, step: &Step<'_>) -> inhand::Result<()> {
        let e = step.estimate;
        let mut bits: Vec<u32> = e.pose.translation.to_array().map(f32::to_bits).to_vec();
        bits.extend(e.pose.rotation.to_array().map(f32::to_bits));
        bits.extend(e.covariance.iter().flatten().map(|x| x.to_bits()));
        bits.push(e.ess.to_bits());
        self.0.push(bits);
        Ok(())
    }
    fn finish(&mut self) -> inhand::Result<()> {
        Ok(())
    }
}

/// The estimates of tracking `path` with `options`, from the fixture's tracker
/// configuration (CPU backend).
fn estimates(path: &Path, options: &BagOptions) -> Vec<Vec<u32>> {
    let hand = Arc::new(skin_hand());
    let (readings, _) = read_bag(path, &hand, options).unwrap_or_else(|e| panic!("{e}"));
    let config = TrackerConfig::from_json_file(&steps_fixture("original.tracker.json")).unwrap();
    let mut tracker = Tracker::new(hand, Arc::new(bottle()), config, BackendChoice::Cpu).unwrap();
    let mut bits = Bits::default();
    track_readings(&mut tracker, &readings, &mut [&mut bits]).unwrap();
    bits.0
}

/// How many of `a`'s estimates equal `b`'s (same length asserted).
fn equal_steps(a: &[Vec<u32>], b: &[Vec<u32>]) -> usize {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).filter(|(x, y)| x == y).count()
}

#[test]
fn headerless_tactile_logged_late_counts_for_its_own_step() {
    // Defect 1: the re-recording logs every Bool 1-3 ms after its step's stamp.
    let hand = skin_hand();
    let original = estimates(&steps_fixture("original.mcap"), &replay_options(&hand));
    assert_eq!(original.len(), 31);
    let late = steps_fixture("latency.mcap");
    let with = |latency_ms: i64, window_ms: Option<i64>, rate_hz: f64| BagOptions {
        rate_hz,
        steps: StepOptions {
            tactile_latency_ns: latency_ms * 1_000_000,
            tactile_window_ns: window_ms.map(|w| w * 1_000_000),
            ..StepOptions::default()
        },
        ..replay_options(&hand)
    };
    // --tactile-latency-ms 2 puts every reading within 1 ms of its step.
    assert_eq!(estimates(&late, &with(2, None, 0.0)), original);
    assert_eq!(estimates(&late, &with(2, Some(1), 0.0)), original);
    // The default window (half the 50 ms period) is enough by itself, at --rate 0 and 20.
    assert_eq!(estimates(&late, &with(0, None, 0.0)), original);
    assert_eq!(estimates(&late, &with(0, None, 20.0)), original);
    // What "the latest at or before the step" did (no window): each reading one step late,
    // another trajectory.
    let before = estimates(&late, &with(0, Some(0), 0.0));
    assert!(equal_steps(&before, &original) < original.len() / 2);
    // The readings themselves: one step late without a window.
    let (on_time, _) = read_bag(&late, &hand, &with(0, None, 0.0)).unwrap();
    let (one_late, _) = read_bag(&late, &hand, &with(0, Some(0), 0.0)).unwrap();
    let changes = (1..on_time.len())
        .filter(|&k| on_time[k].tactile != on_time[k - 1].tactile)
        .count();
    assert!(changes > 0, "the fixture's tactile readings change");
    for k in 1..on_time.len() {
        assert_eq!(one_late[k].tactile, on_time[k - 1].tactile, "step {k}");
    }
}

#[test]
fn an_arms_joint_states_between_the_hands_are_skipped_and_subsets_merged() {
    // Defect 2: an arm's JointState at 100 Hz on /joint_states, the hand's split in two
    // messages of one stamp.
    let hand = skin_hand();
    let original = estimates(&steps_fixture("original.mcap"), &replay_options(&hand));
    let two = steps_fixture("two_publishers.mcap");
    for rate_hz in [0.0, 20.0] {
        let options = BagOptions {
            rate_hz,
            ..replay_options(&hand)
        };
        let (readings, report) = read_bag(&two, &hand, &options).unwrap();
        assert_eq!(readings.len(), 31, "at {rate_hz} Hz");
        assert_eq!(report.steps.foreign_joint_messages, 150);
        assert_eq!(report.joint_messages, 150 + 2 * 31);
        assert!(report.ignored_joints.contains("arm_elbow"));
        assert_eq!(estimates(&two, &options), original, "at {rate_hz} Hz");
    }
}

#[test]
fn a_joint_never_received_is_an_error_naming_the_names_and_their_prefix() {
    // Defect 3: the hand's joints published as rh_<joint>, with the arm's.
    let hand = skin_hand();
    let original = estimates(&steps_fixture("original.mcap"), &replay_options(&hand));
    let prefixed = steps_fixture("prefixed.mcap");
    for hold_missing in [false, true] {
        let options = BagOptions {
            hold_missing,
            ..replay_options(&hand)
        };
        let e = read_bag(&prefixed, &hand, &options)
            .unwrap_err()
            .to_string();
        for words in [
            "topic '/joint_states'",
            "actuated joints never received: thumb_abd, thumb_mcp",
            "the messages carry 19 names: arm_elbow",
            "rh_thumb_abd",
            "prefix 'rh_'",
            "--joint-prefix rh_",
        ] {
            assert!(e.contains(words), "hold {hold_missing}: {words}: {e}");
        }
    }
    let renamed = |renames: JointRenames| BagOptions {
        joint_renames: renames,
        ..replay_options(&hand)
    };
    let strip = JointRenames {
        prefix: Some("rh_".into()),
        ..JointRenames::default()
    };
    assert_eq!(estimates(&prefixed, &renamed(strip)), original);
    // --joint-map: a JSON object; the map wins over a prefix that would strip nothing.
    let map: BTreeMap<String, String> = hand
        .joint_names()
        .iter()
        .map(|n| (format!("rh_{n}"), n.to_string()))
        .collect();
    let text = serde_json::to_string(&map).unwrap();
    let map = JointRenames::parse_map("map.json", &text).unwrap();
    let mapped = JointRenames {
        prefix: Some("lh_".into()),
        map,
    };
    assert_eq!(estimates(&prefixed, &renamed(mapped)), original);
    let e = JointRenames::parse_map("map.json", r#"{"rh_a": 3}"#).unwrap_err();
    assert!(e.to_string().contains("map.json: 'rh_a'"), "{e}");
    // One joint missing from an otherwise complete map: named alone.
    let mut partial: BTreeMap<String, String> = hand
        .joint_names()
        .iter()
        .map(|n| (format!("rh_{n}"), n.to_string()))
        .collect();
    partial.remove("rh_ring_pip");
    let e = read_bag(
        &prefixed,
        &hand,
        &renamed(JointRenames {
            prefix: None,
            map: partial,
        }),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("never received: ring_pip (") && e.contains("--joint-prefix rh_"),
        "{e}"
    );
}

#[test]
fn tactile_like_topics_that_no_sensor_reads_are_listed() {
    // Defect 7, in the reader: the report names them with their types.
    let hand = bundled_hand();
    let names = hand.joint_names();
    let bool_on = |topic: &str| TestMessage::new(topic, RosType::Bool, 0, ros::encode_bool(true));
    let force: Vec<u8> = [0, 1, 0, 0]
        .into_iter()
        .chain(2.0f64.to_le_bytes())
        .collect();
    // A JointState that its name marks as tactile-like.
    let mut contact_states = joints(0, &names, &vec![0.1; names.len()]);
    contact_states.topic = "/contact_states".into();
    let messages = vec![
        all_joints(0),
        palm_tf(0),
        bool_on("/tactile/bool"),
        bool_on("/gripper/closed"),
        TestMessage::new("/fingertip/force", RosType::Float64, 0, force),
        contact_states,
    ];
    let dir = scratch("bag_unread");
    let path = dir.join("bag.mcap");
    write_test_bag(&path, &messages);
    let options = BagOptions {
        tactile: vec![("thumb_distal".into(), "/tactile/bool".into())],
        ..BagOptions::default()
    };
    let (_, report) = read_bag(&path, &hand, &options).unwrap();
    let listed: Vec<(&str, &str)> = report
        .steps
        .unread_tactile
        .iter()
        .map(|(t, k)| (t.as_str(), k.as_str()))
        .collect();
    assert_eq!(
        listed,
        [
            ("/contact_states", "sensor_msgs/msg/JointState"),
            ("/fingertip/force", "std_msgs/msg/Float64"),
            ("/gripper/closed", "std_msgs/msg/Bool"),
        ]
    );
}
