//! The MCAP output: PoseStamped estimates for ROS tools and the Foxglove scene (meshes once,
//! frames and particles every step), every JSON message checked against its Foxglove schema,
//! and the schema check shown to reject a wrong message.

use std::sync::Arc;

use inhand::filter::{BackendChoice, InitialGuess, Spread, Tracker, TrackerConfig};
use inhand::io::foxglove::{
    check_schema, FRAME_TRANSFORMS_SCHEMA, POINT_CLOUD_SCHEMA, SCENE_UPDATE_SCHEMA,
};
use inhand::io::ros::PoseStamped;
use inhand::io::scene::{McapSink, ESTIMATE_TOPIC, PARTICLES_TOPIC, SCENE_TOPIC, TRANSFORMS_TOPIC};
use inhand::io::{track_readings, Reading};
use inhand::Pose;
use serde_json::Value;

use super::{bottle, bundled_hand, read_all, scratch};

#[test]
fn the_scene_has_meshes_once_and_every_message_fits_its_schema() {
    let hand = Arc::new(bundled_hand());
    let object = Arc::new(bottle());
    let guess = Pose::from_translation(glam::Vec3::new(0.05, 0.0, 0.06));
    let config = TrackerConfig {
        particles: 12,
        init: InitialGuess::single(guess, Spread::isotropic(0.005, 0.05)),
        ..TrackerConfig::default()
    };
    let mut tracker =
        Tracker::new(hand.clone(), object.clone(), config, BackendChoice::Cpu).unwrap();
    let q = hand.clamp_to_limits(&vec![0.3; hand.dof()]);
    let readings: Vec<Reading> = (0..4)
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
    let path = scratch("scene").join("scene.mcap");
    let mut sink = McapSink::create(&path, hand.clone(), object.clone(), "world").unwrap();
    track_readings(&mut tracker, &readings, &mut [&mut sink]).unwrap();

    let schemas = [
        (SCENE_TOPIC, "foxglove.SceneUpdate", SCENE_UPDATE_SCHEMA),
        (
            TRANSFORMS_TOPIC,
            "foxglove.FrameTransforms",
            FRAME_TRANSFORMS_SCHEMA,
        ),
        (PARTICLES_TOPIC, "foxglove.PointCloud", POINT_CLOUD_SCHEMA),
    ];
    let mut counts = std::collections::BTreeMap::<String, usize>::new();
    let mut scene_entities = Vec::new();
    for (topic, schema_name, data) in read_all(&path) {
        *counts.entry(topic.clone()).or_default() += 1;
        if topic == ESTIMATE_TOPIC {
            assert_eq!(schema_name, "geometry_msgs/msg/PoseStamped");
            let m = PoseStamped::decode(&data).unwrap();
            assert_eq!(m.header.frame_id, "world");
            assert_eq!(m.header.sec, 1_700_000_000);
            continue;
        }
        let (_, name, schema) = schemas.iter().find(|(t, ..)| *t == topic).unwrap();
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
                12 * 12 / 3 * 4,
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
    assert_eq!(counts[ESTIMATE_TOPIC], 4);
    assert_eq!(counts[TRANSFORMS_TOPIC], 4);
    assert_eq!(counts[PARTICLES_TOPIC], 4);
    assert_eq!(
        counts[SCENE_TOPIC], 2,
        "the meshes once, the truth's mesh once it is known"
    );
    let links_with_mesh = hand.links.iter().filter(|l| l.geometry.is_some()).count();
    assert_eq!(scene_entities.len(), links_with_mesh + 2);
    assert!(scene_entities.contains(&"object/truth".to_owned()));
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
