//! The MCAP output: a conforming ros2-profile bag (every channel cdr + ros2msg with
//! `offered_qos_profiles`, the `rosbag2` metadata record with the topics and their counts;
//! the pose with its covariance in ROS's convention, the particles, TF) and the Foxglove
//! scene beside it (meshes once, frames and particles every step, every JSON message checked
//! against its Foxglove schema, and the schema check shown to reject a wrong message). The
//! covariance mapping is checked on clouds of known spread.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use inhand::filter::estimate::tangent_covariance;
use inhand::filter::{BackendChoice, Estimate, InitialGuess, Spread, Tracker, TrackerConfig};
use inhand::io::foxglove::{
    check_schema, FRAME_TRANSFORMS_SCHEMA, POINT_CLOUD_SCHEMA, SCENE_UPDATE_SCHEMA,
};
use inhand::io::ros::{PoseArray, PoseStamped, PoseWithCovarianceStamped, TfMessage};
use inhand::io::rosbag2_out::{serialized_metadata, BagSummary, OFFERED_QOS_PROFILES};
use inhand::io::scene::{
    ros_covariance, scene_path, McapSink, CLOUD_TOPIC, ESTIMATE_FRAME, ESTIMATE_TOPIC,
    PARTICLES_TOPIC, POSE_TOPIC, SCENE_TOPIC, TF_TOPIC, TRANSFORMS_TOPIC, TRUTH_FRAME,
};
use inhand::io::sink::{EstimateSink, Step};
use inhand::io::{track_readings, Reading};
use inhand::Pose;
use serde_json::Value;

use super::{bottle, bundled_hand, read_all, scratch};

/// Keeps every step's estimate and particles (what the MCAP sink was given).
#[derive(Default)]
struct Keep {
    steps: Vec<(Estimate, Vec<Pose>)>,
}

impl EstimateSink for Keep {
    fn write(&mut self, step: &Step<'_>) -> inhand::Result<()> {
        self.steps
            .push((step.estimate.clone(), step.particles.to_vec()));
        Ok(())
    }

    fn finish(&mut self) -> inhand::Result<()> {
        Ok(())
    }
}

const PARTICLES: usize = 12;
const STEPS: i64 = 4;

/// Tracks 4 steps (a truth from step 2) into `dir/out.mcap` (+ `out.scene.mcap`).
fn tracked(dir: &Path) -> Keep {
    let hand = Arc::new(bundled_hand());
    let object = Arc::new(bottle());
    let guess = Pose::from_translation(glam::Vec3::new(0.05, 0.0, 0.06));
    let config = TrackerConfig {
        particles: PARTICLES,
        init: InitialGuess::single(guess, Spread::isotropic(0.005, 0.05)),
        ..TrackerConfig::default()
    };
    let mut tracker =
        Tracker::new(hand.clone(), object.clone(), config, BackendChoice::Cpu).unwrap();
    let q = hand.clamp_to_limits(&vec![0.3; hand.dof()]);
    let readings: Vec<Reading> = (0..STEPS)
        .map(|k| Reading {
            t: k as f64 * 0.05,
            stamp_ns: 1_700_000_000_000_000_000 + k * 50_000_000,
            joints: q.clone(),
            palm_world: Pose::from_translation(glam::Vec3::new(0.0, 0.0, 0.01 * k as f32)),
            tactile: Default::default(),
            truth: (k >= 2).then_some(guess),
            line: None,
        })
        .collect();
    let mut sink = McapSink::create(&dir.join("out.mcap"), hand, object, "world").unwrap();
    let mut keep = Keep::default();
    track_readings(&mut tracker, &readings, &mut [&mut sink, &mut keep]).unwrap();
    keep
}

#[test]
fn the_scene_has_meshes_once_and_every_message_fits_its_schema() {
    let dir = scratch("scene");
    tracked(&dir);
    let path = scene_path(&dir.join("out.mcap"));
    assert_eq!(path, dir.join("out.scene.mcap"));
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(profile(&bytes), "", "JSON channels belong to no profile");
    let hand = bundled_hand();
    let schemas = [
        (SCENE_TOPIC, "foxglove.SceneUpdate", SCENE_UPDATE_SCHEMA),
        (
            TRANSFORMS_TOPIC,
            "foxglove.FrameTransforms",
            FRAME_TRANSFORMS_SCHEMA,
        ),
        (PARTICLES_TOPIC, "foxglove.PointCloud", POINT_CLOUD_SCHEMA),
    ];
    let mut counts = BTreeMap::<String, usize>::new();
    let mut scene_entities = Vec::new();
    for (topic, schema_name, data) in read_all(&path) {
        *counts.entry(topic.clone()).or_default() += 1;
        let (_, name, schema) = schemas
            .iter()
            .find(|(t, ..)| *t == topic)
            .unwrap_or_else(|| panic!("{topic} is not a scene topic"));
        assert_eq!(&schema_name, name);
        let value: Value = serde_json::from_slice(&data).unwrap();
        let schema: Value = serde_json::from_str(schema).unwrap();
        check_schema(&value, &schema).unwrap_or_else(|e| panic!("{topic}: {e}"));
        if topic == SCENE_TOPIC {
            for e in value["entities"].as_array().unwrap() {
                scene_entities.push(e["id"].as_str().unwrap().to_owned());
            }
        }
        if topic == PARTICLES_TOPIC {
            let data = value["data"].as_str().unwrap();
            assert_eq!(
                data.len(),
                PARTICLES * 12 / 3 * 4,
                "12 particles x 12 bytes, base64"
            );
        }
        if topic == TRANSFORMS_TOPIC {
            let n = value["transforms"].as_array().unwrap().len();
            // world->palm, palm->16 links, world->estimate (+ world->truth from step 2).
            assert!(
                n == hand.links.len() + 1 || n == hand.links.len() + 2,
                "{n}"
            );
        }
    }
    assert_eq!(counts[TRANSFORMS_TOPIC], STEPS as usize);
    assert_eq!(counts[PARTICLES_TOPIC], STEPS as usize);
    assert_eq!(
        counts[SCENE_TOPIC], 2,
        "the meshes once, the truth's mesh once it is known"
    );
    let links_with_mesh = hand.links.iter().filter(|l| l.geometry.is_some()).count();
    assert_eq!(scene_entities.len(), links_with_mesh + 2);
    assert!(scene_entities.contains(&"object/truth".to_owned()));
}

/// The Header record's profile.
fn profile(bytes: &[u8]) -> String {
    let first = mcap::read::LinearReader::new(bytes)
        .unwrap()
        .next()
        .unwrap();
    match first.unwrap() {
        mcap::records::Record::Header(h) => h.profile,
        other => panic!("the first record is not a header: {other:?}"),
    }
}

/// `key: value` lines of a QoS profile (the YAML rosbag2 writes), by key path.
fn qos_fields(text: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut parent = String::new();
    for line in text.lines() {
        let body = line.trim_start_matches(['-', ' ']);
        let indent = line.len() - line.trim_start().len();
        let (key, value) = body.split_once(':').expect("every line is key: value");
        let value = value.trim();
        if value.is_empty() {
            parent = key.to_owned();
        } else if indent >= 4 {
            out.insert(format!("{parent}.{key}"), value.to_owned());
        } else {
            out.insert(key.to_owned(), value.to_owned());
        }
    }
    out
}

/// Per topic, the `message_count` of the `serialized_metadata` YAML, and its total.
fn metadata_counts(yaml: &str) -> (BTreeMap<String, u64>, u64) {
    let mut counts = BTreeMap::new();
    let mut total = None;
    let mut topic = None;
    let mut file_total = None;
    for line in yaml.lines() {
        if let Some(name) = line.strip_prefix("    name: ") {
            topic = Some(serde_json::from_str::<String>(name).unwrap());
        } else if let Some(n) = line.strip_prefix("  message_count: ") {
            // A topic's count, or (after the topics) the one file's, which is the total.
            let n: u64 = n.parse().unwrap();
            match topic.take() {
                Some(t) => {
                    counts.insert(t, n);
                }
                None => file_total = Some(n),
            }
        } else if let Some(n) = line.strip_prefix("message_count: ") {
            total = Some(n.parse().unwrap());
        }
    }
    assert_eq!(file_total, total, "the file's count is the total: {yaml}");
    (counts, total.expect("a total message_count"))
}

#[test]
fn the_ros_file_is_a_conforming_ros2_bag() {
    let dir = scratch("ros2");
    tracked(&dir);
    let path = dir.join("out.mcap");
    let topics = check_ros2_bag(&path);
    let want: BTreeMap<String, String> = [
        (POSE_TOPIC, "geometry_msgs/msg/PoseWithCovarianceStamped"),
        (ESTIMATE_TOPIC, "geometry_msgs/msg/PoseStamped"),
        (CLOUD_TOPIC, "geometry_msgs/msg/PoseArray"),
        (TF_TOPIC, "tf2_msgs/msg/TFMessage"),
    ]
    .into_iter()
    .map(|(a, b)| (a.to_owned(), b.to_owned()))
    .collect();
    assert_eq!(topics, want);
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let index = &summary.metadata_indexes[0];
    let yaml = &mcap::read::metadata(&bytes, index).unwrap().metadata["serialized_metadata"];
    assert_eq!(metadata_counts(yaml).1, STEPS as u64 * 4);
    assert!(yaml.contains("nanoseconds_since_epoch: 1700000000000000000"));
    assert!(yaml.contains("nanoseconds: 150000000"), "duration: {yaml}");
}

/// Checks a ros2-profile bag (profile, cdr + ros2msg channels with their QoS, the rosbag2
/// record's counts against the messages); returns topic -> type.
fn check_ros2_bag(path: &Path) -> BTreeMap<String, String> {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(profile(&bytes), "ros2");
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let mut topics = BTreeMap::new();
    for channel in summary.channels.values() {
        assert_eq!(channel.message_encoding, "cdr", "{}", channel.topic);
        let schema = channel.schema.as_ref().expect("a schema");
        assert_eq!(schema.encoding, "ros2msg", "{}", channel.topic);
        let qos = channel
            .metadata
            .get("offered_qos_profiles")
            .unwrap_or_else(|| panic!("{}: no offered_qos_profiles", channel.topic));
        let fields = qos_fields(qos);
        assert_eq!(fields["reliability"], "1", "reliable: {qos}");
        assert_eq!(fields["durability"], "2", "volatile: {qos}");
        assert_eq!(fields["deadline.sec"], "9223372036", "{qos}");
        assert_eq!(fields.len(), 12, "{fields:?}");
        topics.insert(channel.topic.clone(), schema.name.clone());
    }
    let index = summary
        .metadata_indexes
        .iter()
        .find(|m| m.name == "rosbag2")
        .expect("a rosbag2 metadata record");
    let record = mcap::read::metadata(&bytes, index).unwrap();
    assert_eq!(record.metadata["ROS_DISTRO"], "humble");
    let yaml = &record.metadata["serialized_metadata"];
    let (counts, total) = metadata_counts(yaml);
    let mut actual = BTreeMap::<String, u64>::new();
    for (topic, ..) in read_all(path) {
        *actual.entry(topic).or_default() += 1;
    }
    assert_eq!(counts, actual, "{yaml}");
    assert_eq!(total, actual.values().sum::<u64>());
    assert!(yaml.contains("storage_identifier: mcap"), "{yaml}");
    let name = path.file_name().unwrap().to_str().unwrap();
    assert!(
        yaml.contains(&format!("- \"{name}\"")),
        "relative_file_paths: {yaml}"
    );
    topics
}

#[test]
fn simulate_records_a_conforming_ros2_bag_too() {
    // The committed recording, which `unchanged_record_and_track` shows `simulate --record`
    // writes byte for byte.
    let path = super::root().join("tests/fixtures/unchanged/run.mcap");
    let topics = check_ros2_bag(&path);
    assert_eq!(topics["/joint_states"], "sensor_msgs/msg/JointState");
    assert_eq!(topics["/tf"], "tf2_msgs/msg/TFMessage");
    assert!(topics.keys().filter(|t| t.starts_with("/tactile/")).count() > 0);
}

#[test]
fn the_ros_messages_hold_the_estimate_its_covariance_and_the_particles() {
    let dir = scratch("ros2-messages");
    let keep = tracked(&dir);
    // The k-th message of each topic belongs to step k.
    let mut seen = BTreeMap::<String, usize>::new();
    let mut step_of = |topic: &str| {
        let n = seen.entry(topic.to_owned()).or_default();
        *n += 1;
        *n - 1
    };
    for (topic, _, data) in read_all(&dir.join("out.mcap")) {
        let k = step_of(&topic);
        let (estimate, particles) = &keep.steps[k];
        let position = estimate.pose.translation.as_dvec3().to_array();
        let orientation = estimate.pose.rotation.to_array().map(f64::from);
        let stamp = (1_700_000_000, k as u32 * 50_000_000);
        if topic == POSE_TOPIC {
            let m = PoseWithCovarianceStamped::decode(&data).unwrap();
            assert_eq!((m.header.sec, m.header.nanosec), stamp);
            assert_eq!(m.header.frame_id, "world");
            assert_eq!((m.position, m.orientation), (position, orientation));
            let want = ros_covariance(&estimate.covariance, &estimate.mean);
            assert_eq!(m.covariance, want);
            assert!(m.covariance[0] > 0.0 && m.covariance[35] > 0.0, "a spread");
        } else if topic == ESTIMATE_TOPIC {
            let m = PoseStamped::decode(&data).unwrap();
            assert_eq!((m.position, m.orientation), (position, orientation));
        } else if topic == CLOUD_TOPIC {
            let m = PoseArray::decode(&data).unwrap();
            assert_eq!(m.header.frame_id, "world");
            assert_eq!(m.poses.len(), PARTICLES);
            for (got, p) in m.poses.iter().zip(particles) {
                let want = (
                    p.translation.as_dvec3().to_array(),
                    p.rotation.to_array().map(f64::from),
                );
                assert_eq!(*got, want);
            }
        } else {
            assert_eq!(topic, TF_TOPIC);
            let m = TfMessage::decode(&data).unwrap();
            let t = &m.transforms[0];
            assert_eq!(
                (t.header.frame_id.as_str(), t.child_frame_id.as_str()),
                ("world", ESTIMATE_FRAME)
            );
            assert_eq!((t.translation, t.rotation), (position, orientation));
            // The truth's frame once the input has one (steps 2 and 3).
            assert_eq!(m.transforms.len(), if k >= 2 { 2 } else { 1 });
            if k >= 2 {
                assert_eq!(m.transforms[1].child_frame_id, TRUTH_FRAME);
            }
        }
    }
    assert_eq!(seen.len(), 4, "{seen:?}");
    assert!(seen.values().all(|&n| n == STEPS as usize), "{seen:?}");
}

/// `T_i = mean · exp(ξ_i)` for every twist, and the tracker's covariance of them.
fn cloud(mean: &Pose, twists: &[[f32; 6]]) -> (Vec<Pose>, [[f32; 6]; 6]) {
    let poses: Vec<Pose> = twists.iter().map(|xi| *mean * Pose::exp(*xi)).collect();
    let weights = vec![1.0 / poses.len() as f64; poses.len()];
    let covariance = tangent_covariance(&poses, &weights, mean);
    (poses, covariance)
}

#[test]
fn the_covariance_maps_to_world_axes_on_clouds_of_known_spread() {
    // The mean turned 90° about z: its x axis is the world's y, its y the world's -x.
    let mean = Pose::new(
        glam::Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
        glam::Vec3::new(0.1, -0.2, 0.3),
    );
    let s = 0.002f32;
    // Positions ± 2 mm along the object's x: ROS variance s² on the world's y only.
    let (_, c) = cloud(
        &mean,
        &[[s, 0.0, 0.0, 0.0, 0.0, 0.0], [-s, 0.0, 0.0, 0.0, 0.0, 0.0]],
    );
    let ros = ros_covariance(&c, &mean);
    for (i, v) in ros.iter().enumerate() {
        let want = if i == 6 + 1 { f64::from(s * s) } else { 0.0 };
        assert!((v - want).abs() < 1e-10, "[{}][{}] = {v:e}", i / 6, i % 6);
    }
    // Rotations ± 0.02 rad about the object's y: about the world's -x, variance on rot X.
    let b = 0.02f32;
    let (_, c) = cloud(
        &mean,
        &[[0.0, 0.0, 0.0, 0.0, b, 0.0], [0.0, 0.0, 0.0, 0.0, -b, 0.0]],
    );
    let ros = ros_covariance(&c, &mean);
    for (i, v) in ros.iter().enumerate() {
        let want = if i == 3 * 6 + 3 {
            f64::from(b * b)
        } else {
            0.0
        };
        assert!((v - want).abs() < 1e-9, "[{}][{}] = {v:e}", i / 6, i % 6);
    }
    // A correlated cloud against the ROS convention computed from the poses themselves:
    // position error in world axes and the world-axis rotation vector `log(R_i R⁻¹)`.
    let twists: Vec<[f32; 6]> = (0..64)
        .map(|i| {
            let a = i as f32 * 0.7;
            let r = ((i % 7) as f32 - 3.0) / 3.0;
            [
                0.001 * a.sin(),
                0.002 * a.cos() + 0.0005 * r,
                0.0015 * r,
                0.01 * a.cos(),
                0.004 * r,
                0.008 * (2.0 * a).sin() + 0.005 * r,
            ]
        })
        .collect();
    // A generic mean rotation: a 90° one would not tell R from Rᵀ (180° apart, which leaves
    // a covariance unchanged).
    let mean = Pose::from_xyz_rpy([0.1, -0.2, 0.3], [0.3, -0.7, 1.1]);
    let (poses, c) = cloud(&mean, &twists);
    let ros = ros_covariance(&c, &mean);
    let errors: Vec<[f64; 6]> = poses
        .iter()
        .map(|p| {
            let dp = (p.translation - mean.translation).as_dvec3();
            let dq = (p.rotation * mean.rotation.conjugate()).normalize();
            let dq = if dq.w < 0.0 { -dq } else { dq };
            let w = dq.to_scaled_axis().as_dvec3();
            [dp.x, dp.y, dp.z, w.x, w.y, w.z]
        })
        .collect();
    let n = errors.len() as f64;
    let scale = |i: usize| if i < 3 { 0.002 } else { 0.01 };
    for a in 0..6 {
        for b in 0..6 {
            let direct: f64 = errors.iter().map(|e| e[a] * e[b]).sum::<f64>() / n;
            let got = ros[6 * a + b];
            // First order: the neglected term is ~|ω| |v| (about 1 % here) of the scale².
            let tolerance = 0.03 * scale(a) * scale(b);
            assert!(
                (got - direct).abs() < tolerance,
                "[{a}][{b}]: mapped {got:e}, from the poses {direct:e}"
            );
        }
    }
    // Without the rotation into world axes the same comparison fails (the test can fail).
    let unrotated = c[1][1] as f64;
    let direct_yy: f64 = errors.iter().map(|e| e[1] * e[1]).sum::<f64>() / n;
    assert!((unrotated - direct_yy).abs() > 0.1 * direct_yy);
}

#[test]
fn the_metadata_yaml_lists_every_topic_with_its_count() {
    use inhand::io::ros::RosType;
    use inhand::io::rosbag2_out::TopicCount;
    let summary = BagSummary {
        file_name: "a \"b\".mcap".into(),
        topics: vec![
            TopicCount {
                topic: "/x".into(),
                kind: RosType::PoseArray,
                count: 3,
            },
            TopicCount {
                topic: "/tf".into(),
                kind: RosType::TfMessage,
                count: 5,
            },
        ],
        span_ns: Some((10, 35)),
        custom_data: BTreeMap::from([("writer".to_owned(), "inhand".to_owned())]),
    };
    let yaml = serialized_metadata(&summary);
    let (counts, total) = metadata_counts(&yaml);
    assert_eq!(
        counts,
        BTreeMap::from([("/x".to_owned(), 3), ("/tf".to_owned(), 5)])
    );
    assert_eq!(total, 8);
    assert!(yaml.contains("nanoseconds: 25\n"), "{yaml}");
    assert!(yaml.contains("- \"a \\\"b\\\".mcap\""), "quoted: {yaml}");
    assert!(yaml.contains("  \"writer\": \"inhand\"\n"), "{yaml}");
    assert_eq!(qos_fields(OFFERED_QOS_PROFILES).len(), 12);
}

#[test]
fn the_schema_check_rejects_wrong_messages() {
    let schema: Value = serde_json::from_str(POINT_CLOUD_SCHEMA).unwrap();
    let cloud = inhand::io::foxglove::PointCloud::from_points(
        inhand::io::foxglove::Time { sec: 1, nsec: 2 },
        "world",
        &[glam::Vec3::ONE],
    );
    let good = serde_json::to_value(&cloud).unwrap();
    check_schema(&good, &schema).unwrap();
    let mut missing = good.clone();
    missing.as_object_mut().unwrap().remove("point_stride");
    assert!(check_schema(&missing, &schema)
        .unwrap_err()
        .contains("point_stride: missing"));
    let mut extra = good.clone();
    extra["points"] = Value::Null;
    assert!(check_schema(&extra, &schema)
        .unwrap_err()
        .contains("not in the schema"));
    let mut kind = good.clone();
    kind["fields"][0]["type"] = 9.into();
    assert!(check_schema(&kind, &schema).unwrap_err().contains("enum"));
    let mut nsec = good.clone();
    nsec["timestamp"]["nsec"] = 1_000_000_000u64.into();
    assert!(check_schema(&nsec, &schema)
        .unwrap_err()
        .contains("out of range"));
    let mut data = good;
    data["data"] = "not base64!".into();
    assert!(check_schema(&data, &schema).unwrap_err().contains("base64"));
}
