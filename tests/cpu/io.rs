//! Tests: recorded data in and out (`src/io`) and `inhand track`.
//!
//! - `time`: the nanosecond <-> seconds round trip;
//! - `ros`: CDR of the ROS 2 messages against an independent encoder, malformed payloads;
//! - `tf`: TF chains of several frames, static and dynamic, slerp, errors;
//! - `bag`: MCAP input: the independent fixture, name order, extras, mimics, every error;
//! - `bag_formats`: rosbag2 as recorded (directories, splits, sqlite3, zstd, renamed files,
//!   a bag cut short), written by `rosbags`, against the plain MCAP's estimates;
//! - `jsonl`: JSON-lines input: every error with its line and field, holding, streaming;
//! - `replay`: a recorded simulation replays bit for bit (bag, JSON lines, the CLI);
//! - `scene`: the MCAP output: topics, schemas, meshes once, every message against its schema.

mod bag;
mod bag_formats;
mod jsonl;
mod replay;
mod ros;
mod scene;
mod tf;
mod time;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::Vec3;
use inhand::hand::{HandModel, HandOptions};
use inhand::io::ros::RosType;
use inhand::object::ObjectModel;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn fixture(name: &str) -> PathBuf {
    root().join("tests/fixtures/io").join(name)
}

fn bundled_hand() -> HandModel {
    HandModel::load_urdf(
        &root().join("assets/hands/inhand_hand/inhand_hand.urdf"),
        &HandOptions::default(),
    )
    .expect("bundled hand loads")
}

fn bottle() -> ObjectModel {
    ObjectModel::load(&root().join("assets/objects/bottle.obj"), Vec3::ONE).expect("bottle loads")
}

/// A fresh scratch directory under the target dir, one per call (tests run in parallel).
fn scratch(name: &str) -> PathBuf {
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("io")
        .join(format!("{name}-{n}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A message of a test bag: topic, type, stamp (log time), CDR payload.
struct TestMessage {
    topic: String,
    kind: RosType,
    log_ns: u64,
    data: Vec<u8>,
}

impl TestMessage {
    fn new(topic: &str, kind: RosType, log_ns: u64, data: Vec<u8>) -> Self {
        Self {
            topic: topic.into(),
            kind,
            log_ns,
            data,
        }
    }
}

/// Writes `messages` as an MCAP with ros2msg schemas (one channel per topic).
fn write_test_bag(path: &Path, messages: &[TestMessage]) {
    let file = std::fs::File::create(path).unwrap();
    let mut writer = mcap::Writer::new(std::io::BufWriter::new(file)).unwrap();
    let mut channels: BTreeMap<String, u16> = BTreeMap::new();
    for m in messages {
        let id = match channels.get(&m.topic) {
            Some(&id) => id,
            None => {
                let schema = writer
                    .add_schema(m.kind.name(), "ros2msg", m.kind.definition().as_bytes())
                    .unwrap();
                let id = writer
                    .add_channel(schema, &m.topic, "cdr", &BTreeMap::new())
                    .unwrap();
                channels.insert(m.topic.clone(), id);
                id
            }
        };
        writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: id,
                    sequence: 0,
                    log_time: m.log_ns,
                    publish_time: m.log_ns,
                },
                &m.data,
            )
            .unwrap();
    }
    writer.finish().unwrap();
}

/// Every message of an MCAP: (topic, schema name, payload).
fn read_all(path: &Path) -> Vec<(String, String, Vec<u8>)> {
    let file = std::fs::File::open(path).unwrap();
    mcap::io::MessageReader::new(std::io::BufReader::new(file))
        .map(|m| {
            let m = m.unwrap();
            let schema = m
                .channel
                .schema
                .as_ref()
                .map_or(String::new(), |s| s.name.clone());
            (m.channel.topic.clone(), schema, m.data.into_owned())
        })
        .collect()
}
