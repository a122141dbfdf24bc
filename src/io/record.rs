//! A simulated run written in the form `inhand track` reads: a ROS 2 bag (MCAP, CDR) or JSON
//! lines, so that tracking the recording can be compared with the in-process run.
//!
//! The bag: `sensor_msgs/msg/JointState` on `/joint_states` (the actuated joints, URDF
//! order, as measured: biased and noisy), `tf2_msgs/msg/TFMessage` on `/tf` (world -> the
//! URDF's root link), one `std_msgs/msg/Bool` topic per tactile sensor ([`tactile_topic`]),
//! and the truth as `geometry_msgs/msg/PoseStamped` on `/inhand/truth`. Every message of a
//! step has the step's stamp, `seconds_to_nanos(t)` ([`super::time`]), which reads back as
//! exactly the time the in-process run gives its tracker ([`crate::sim::track::to_measurement`]).
//! The `f32` values are written as `f64` (exact) and read back as `f32` (exact).
//!
//! The bag written by `inhand simulate --record` also carries a [`RecordingMeta`] in an MCAP
//! `Metadata` record named [`METADATA_NAME`], before the first message: the hand and object
//! paths, the sensors, the topics, the rate and the tracker configuration, so that `inhand
//! track --input run.mcap` alone replays it ([`read_recording_meta`]).
//!
//! The JSON lines carry the same values in the schema of [`super::jsonl`], every number the
//! shortest decimal of its `f64` (serde_json's `float_roundtrip` parses it back exactly).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use serde_json::{json, Map, Value};

use super::ros::{self, Header, JointState, PoseStamped, RosType, TfMessage, TransformStamped};
use super::rosbag2_out::Ros2Writer;
use super::time::{nanos_to_stamp, seconds_to_nanos};
use crate::hand::HandModel;
use crate::pose::Pose;
use crate::sim::measure::SimMeasurement;
use crate::{Error, Result};

/// The world frame of a recording.
pub const WORLD_FRAME: &str = "world";
/// The joint topic of a recording.
pub const JOINTS_TOPIC: &str = "/joint_states";
/// The truth topic of a recording.
pub const TRUTH_TOPIC: &str = "/inhand/truth";
/// The prefix of the tactile topics of a recording.
pub const TACTILE_PREFIX: &str = "/tactile";
/// The name of the MCAP `Metadata` record of a recording ([`RecordingMeta`]).
pub const METADATA_NAME: &str = "inhand";
/// The version of the [`RecordingMeta`] keys; a reader refuses another.
pub const METADATA_VERSION: &str = "1";

/// How a recording is to be tracked: what `inhand simulate --record` knew and `inhand track`
/// would otherwise need as flags. Stored as the string map of an MCAP `Metadata` record
/// ([`RecordingMeta::to_map`]).
#[derive(Clone, Debug, PartialEq)]
pub struct RecordingMeta {
    /// The URDF as given to the simulation.
    pub hand: String,
    /// The URDF's absolute path when it was recorded (found from any directory).
    pub hand_absolute: Option<String>,
    /// The object mesh as given.
    pub object: String,
    /// The object mesh's absolute path.
    pub object_absolute: Option<String>,
    /// The tactile sensors: `hand` or `skin` (`inhand track --sensors`).
    pub sensors: String,
    /// The JointState topic.
    pub joints_topic: String,
    /// The world frame of the palm pose.
    pub world_frame: String,
    /// The truth topic.
    pub truth_topic: String,
    /// `(sensor, topic)` of every tactile sensor.
    pub tactile: Vec<(String, String)>,
    /// The tracker rate the replay uses, Hz (0: every joint message).
    pub rate_hz: f64,
    /// The tracker configuration, JSON (exactly the in-process run's).
    pub tracker_config: String,
}

impl RecordingMeta {
    /// The record's string map (`version` included; the tactile pairs as a JSON array of
    /// `[sensor, topic]`, the rate as the shortest decimal that reads back exactly).
    pub fn to_map(&self) -> BTreeMap<String, String> {
        let mut map = BTreeMap::new();
        let mut put = |k: &str, v: &str| {
            map.insert(k.to_owned(), v.to_owned());
        };
        put("version", METADATA_VERSION);
        put("hand", &self.hand);
        put("object", &self.object);
        if let Some(p) = &self.hand_absolute {
            put("hand_absolute", p);
        }
        if let Some(p) = &self.object_absolute {
            put("object_absolute", p);
        }
        put("sensors", &self.sensors);
        put("joints_topic", &self.joints_topic);
        put("world_frame", &self.world_frame);
        put("truth_topic", &self.truth_topic);
        put("tactile", &json!(self.tactile).to_string());
        put("rate_hz", &self.rate_hz.to_string());
        put("tracker_config", &self.tracker_config);
        map
    }

    /// The metadata of a record's map; errors name the key (`source` names the file).
    pub fn from_map(source: &str, map: &BTreeMap<String, String>) -> Result<Self> {
        let field = |k: &str| format!("{source}: metadata '{METADATA_NAME}' key '{k}'");
        let get = |k: &str| {
            map.get(k)
                .cloned()
                .ok_or_else(|| Error::invalid(field(k), "is missing"))
        };
        let version = get("version")?;
        if version != METADATA_VERSION {
            return Err(Error::invalid(
                field("version"),
                format!("is {version}; this inhand reads version {METADATA_VERSION}"),
            ));
        }
        let tactile: Vec<(String, String)> = serde_json::from_str(&get("tactile")?)
            .map_err(|e| Error::invalid(field("tactile"), e.to_string()))?;
        let rate_hz: f64 = get("rate_hz")?
            .parse()
            .map_err(|e| Error::invalid(field("rate_hz"), format!("{e}")))?;
        if !(rate_hz.is_finite() && rate_hz >= 0.0) {
            return Err(Error::invalid(field("rate_hz"), "must be a rate >= 0 Hz"));
        }
        Ok(Self {
            hand: get("hand")?,
            hand_absolute: map.get("hand_absolute").cloned(),
            object: get("object")?,
            object_absolute: map.get("object_absolute").cloned(),
            sensors: get("sensors")?,
            joints_topic: get("joints_topic")?,
            world_frame: get("world_frame")?,
            truth_topic: get("truth_topic")?,
            tactile,
            rate_hz,
            tracker_config: get("tracker_config")?,
        })
    }
}

/// The [`RecordingMeta`] of the MCAP file at `path`, or `None` when it has none: the file
/// is read record by record up to the first message or chunk (the record comes before them
/// where `inhand simulate --record` writes it), so any other bag costs a few records. A file
/// that is not MCAP (another format, a directory) has none; a malformed record is an error.
pub fn read_recording_meta(path: &Path) -> Result<Option<RecordingMeta>> {
    use std::io::Read;
    if !path.is_file() {
        return Ok(None);
    }
    let mut file = File::open(path).map_err(|e| Error::io(path, e))?;
    let mut magic = [0u8; 8];
    let is_mcap = file.read_exact(&mut magic).is_ok() && magic[..] == *mcap::MAGIC;
    if !is_mcap {
        return Ok(None);
    }
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let mut source = std::io::BufReader::new(file);
    let mut reader = mcap::sans_io::LinearReader::new();
    let fail = |e: mcap::McapError| {
        Error::invalid(
            path.display().to_string(),
            format!("not a readable MCAP file: {e}"),
        )
    };
    while let Some(event) = reader.next_event() {
        match event.map_err(fail)? {
            mcap::sans_io::LinearReadEvent::ReadRequest(n) => {
                let buffer = reader.insert(n);
                let read = source.read(buffer).map_err(|e| Error::io(path, e))?;
                reader.notify_read(read);
            }
            mcap::sans_io::LinearReadEvent::Record { data, opcode } => match opcode {
                mcap::records::op::MESSAGE | mcap::records::op::CHUNK => return Ok(None),
                mcap::records::op::METADATA => {
                    if let mcap::records::Record::Metadata(m) =
                        mcap::parse_record(opcode, data).map_err(fail)?
                    {
                        if m.name == METADATA_NAME {
                            let source = path.display().to_string();
                            return RecordingMeta::from_map(&source, &m.metadata).map(Some);
                        }
                    }
                }
                _ => {}
            },
        }
    }
    Ok(None)
}

/// One recorded step: the measurement and the true object pose.
#[derive(Clone, Copy, Debug)]
pub struct RecordedStep<'a> {
    /// What the hand measured.
    pub measurement: &'a SimMeasurement,
    /// Where the object really was.
    pub truth: &'a Pose,
}

/// The topic of tactile sensor `sensor` under `prefix`: `prefix/name`, with every character
/// a ROS topic name cannot hold (other than `A-Z a-z 0-9 _`) replaced by `_`, e.g.
/// `skin:index_distal` -> `/tactile/skin_index_distal`.
pub fn tactile_topic(prefix: &str, sensor: &str) -> String {
    let name: String = sensor
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{}/{name}", prefix.trim_end_matches('/'))
}

/// `(sensor, topic)` for every sensor of `hand` under `prefix`. Errors: two sensors whose
/// names map to one topic.
pub fn tactile_topics(hand: &HandModel, prefix: &str) -> Result<Vec<(String, String)>> {
    let mut seen: BTreeMap<String, String> = BTreeMap::new();
    let mut out = Vec::new();
    for sensor in &hand.sensors {
        let topic = tactile_topic(prefix, &sensor.name);
        if let Some(other) = seen.insert(topic.clone(), sensor.name.clone()) {
            return Err(Error::invalid(
                format!("tactile topic '{topic}'"),
                format!(
                    "sensors '{other}' and '{}' map to the same topic",
                    sensor.name
                ),
            ));
        }
        out.push((sensor.name.clone(), topic));
    }
    Ok(out)
}

fn header(nanos: i64, frame: &str) -> Result<Header> {
    let (sec, nanosec) = nanos_to_stamp(nanos)?;
    Ok(Header {
        sec,
        nanosec,
        frame_id: frame.into(),
    })
}

fn f64s<const N: usize>(v: [f32; N]) -> [f64; N] {
    v.map(f64::from)
}

/// Writes `steps` as a ROS 2 bag at `path` (module docs), without metadata.
pub fn write_bag(path: &Path, hand: &HandModel, steps: &[RecordedStep<'_>]) -> Result<()> {
    write_bag_with_meta(path, hand, steps, None)
}

/// Writes `steps` as a ROS 2 bag at `path` (module docs), with `meta` as its first record.
pub fn write_bag_with_meta(
    path: &Path,
    hand: &HandModel,
    steps: &[RecordedStep<'_>],
    meta: Option<&RecordingMeta>,
) -> Result<()> {
    // A conforming ros2-profile bag: QoS on every channel, the rosbag2 metadata record.
    let mut writer = Ros2Writer::create(path)?;
    if let Some(meta) = meta {
        writer.write_metadata(METADATA_NAME, meta.to_map())?;
    }
    let joints = writer.add_topic(JOINTS_TOPIC, RosType::JointState)?;
    let tf = writer.add_topic("/tf", RosType::TfMessage)?;
    let truth = writer.add_topic(TRUTH_TOPIC, RosType::PoseStamped)?;
    let mut tactile = BTreeMap::new();
    for (sensor, topic) in tactile_topics(hand, TACTILE_PREFIX)? {
        tactile.insert(sensor, writer.add_topic(&topic, RosType::Bool)?);
    }
    let names: Vec<String> = hand.joint_names().iter().map(|s| s.to_string()).collect();
    let palm_frame = hand.links[0].name.clone();
    for step in steps {
        let m = step.measurement;
        let nanos = seconds_to_nanos(f64::from(m.t))?;
        if nanos < 0 {
            return Err(Error::invalid("time", "a recording starts at t >= 0"));
        }
        let tf_message = TfMessage {
            transforms: vec![TransformStamped {
                header: header(nanos, WORLD_FRAME)?,
                child_frame_id: palm_frame.clone(),
                translation: f64s(m.palm_world.translation.to_array()),
                rotation: f64s(m.palm_world.rotation.to_array()),
            }],
        };
        writer.write(tf, nanos, &tf_message.encode())?;
        let joint_state = JointState {
            header: header(nanos, "")?,
            name: names.clone(),
            position: m.joints.iter().map(|&q| f64::from(q)).collect(),
            ..JointState::default()
        };
        writer.write(joints, nanos, &joint_state.encode())?;
        for (sensor, active) in &m.tactile {
            let Some(&id) = tactile.get(sensor) else {
                return Err(Error::invalid(
                    format!("tactile '{sensor}'"),
                    "is not a sensor of the recorded hand",
                ));
            };
            writer.write(id, nanos, &ros::encode_bool(*active))?;
        }
        let truth_message = PoseStamped {
            header: header(nanos, WORLD_FRAME)?,
            position: f64s(step.truth.translation.to_array()),
            orientation: f64s(step.truth.rotation.to_array()),
        };
        writer.write(truth, nanos, &truth_message.encode())?;
    }
    writer.finish()
}

fn pose_value(p: &Pose) -> Value {
    json!({
        "p": f64s(p.translation.to_array()),
        "q": f64s(p.rotation.to_array()),
    })
}

/// Writes `steps` as JSON lines at `path` (module docs).
pub fn write_json_lines(path: &Path, hand: &HandModel, steps: &[RecordedStep<'_>]) -> Result<()> {
    let file = File::create(path).map_err(|e| Error::io(path, e))?;
    let mut out = BufWriter::new(file);
    let names = hand.joint_names();
    for step in steps {
        let m = step.measurement;
        let t = super::time::quantize_seconds(f64::from(m.t))?;
        let joints: Map<String, Value> = names
            .iter()
            .zip(&m.joints)
            .map(|(n, &q)| (n.to_string(), json!(f64::from(q))))
            .collect();
        let tactile: Map<String, Value> = m
            .tactile
            .iter()
            .map(|(s, a)| (s.clone(), Value::Bool(*a)))
            .collect();
        let line = json!({
            "t": t,
            "joints": joints,
            "palm": pose_value(&m.palm_world),
            "tactile": tactile,
            "truth": pose_value(step.truth),
        });
        writeln!(out, "{line}").map_err(|e| Error::io(path, e))?;
    }
    out.flush().map_err(|e| Error::io(path, e))
}
