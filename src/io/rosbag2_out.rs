//! A conforming `ros2`-profile MCAP writer ([`Ros2Writer`]), as the MCAP specification's ros2
//! profile and rosbag2's own MCAP storage plugin (`rosbag2_storage_mcap`) have it:
//!
//! - every channel `cdr` with a `ros2msg` schema ([`RosType`]), and nothing else: the ros2
//!   profile allows no other encoding (a JSON channel makes `rosbags` fail with
//!   `KeyError: 'jsonschema'`);
//! - every channel carries the metadata key `offered_qos_profiles` (required by the profile):
//!   [`OFFERED_QOS_PROFILES`], one publisher offering ROS 2's default QoS (reliable, volatile,
//!   every duration infinite) in the YAML text rosbag2 writes for MCAP (numeric policies:
//!   history 3 = unknown, as an offered profile reports it; reliability 1 = reliable;
//!   durability 2 = volatile; liveliness 1 = automatic);
//! - a Metadata record named `rosbag2` at the end of the data section, with `ROS_DISTRO` (what
//!   Humble's plugin writes and reads) and `serialized_metadata` (what Jazzy's plugin and the
//!   Python `rosbags` writer add): the bag's `metadata.yaml` body ([`serialized_metadata`]),
//!   version 8, with the file's topics, types, QoS and message counts, start and duration.
//!
//! Log and publish times are the caller's nanoseconds (negative ones are clamped to 0: MCAP
//! times are unsigned).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use mcap::records::{MessageHeader, Metadata};

use super::ros::{self, RosType};
use crate::{Error, Result};

/// The MCAP profile.
pub const PROFILE: &str = "ros2";
/// The channel metadata key of the QoS profiles.
pub const QOS_KEY: &str = "offered_qos_profiles";
/// The name of the Metadata record rosbag2 reads.
pub const METADATA_NAME: &str = "rosbag2";
/// `ROS_DISTRO` of the metadata record: the message definitions written are Humble's (equal
/// through Jazzy for every type of [`RosType`]), and the QoS text is in the numeric form that
/// every distribution since Humble reads from MCAP.
pub const ROS_DISTRO: &str = "humble";
/// The rosbag2 metadata version of [`serialized_metadata`] (Jazzy's first; `rosbags` 0.11
/// writes it too).
pub const METADATA_VERSION: u32 = 8;

/// One publisher offering ROS 2's default QoS (module docs), as rosbag2 serializes it.
pub const OFFERED_QOS_PROFILES: &str = "- history: 3
  depth: 0
  reliability: 1
  durability: 2
  deadline:
    sec: 9223372036
    nsec: 854775807
  lifespan:
    sec: 9223372036
    nsec: 854775807
  liveliness: 1
  liveliness_lease_duration:
    sec: 9223372036
    nsec: 854775807
  avoid_ros_namespace_conventions: false";

/// A topic of the bag and what was written on it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TopicCount {
    /// Topic name.
    pub topic: String,
    /// Its type.
    pub kind: RosType,
    /// Messages written.
    pub count: u64,
}

/// What [`serialized_metadata`] describes: the file, its topics, its time span.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BagSummary {
    /// The file's name (rosbag2's `relative_file_paths`).
    pub file_name: String,
    /// Topics in channel order.
    pub topics: Vec<TopicCount>,
    /// First and last log time, nanoseconds (`None`: no message).
    pub span_ns: Option<(u64, u64)>,
    /// rosbag2's `custom_data`.
    pub custom_data: BTreeMap<String, String>,
}

/// A YAML double-quoted scalar (a JSON string is one: same escapes).
fn quoted(text: &str) -> String {
    serde_json::Value::String(text.to_owned()).to_string()
}

/// The `serialized_metadata` of the `rosbag2` record: the body of the `metadata.yaml` a
/// rosbag2 directory holding this one file would have (without its top-level
/// `rosbag2_bagfile_information` key, as rosbag2 and `rosbags` write it), version
/// [`METADATA_VERSION`].
pub fn serialized_metadata(summary: &BagSummary) -> String {
    let (start, end) = summary.span_ns.unwrap_or((0, 0));
    let duration = end - start;
    let total: u64 = summary.topics.iter().map(|t| t.count).sum();
    let file = quoted(&summary.file_name);
    let mut y = format!(
        "version: {METADATA_VERSION}\nstorage_identifier: mcap\nduration:\n  nanoseconds: \
         {duration}\nstarting_time:\n  nanoseconds_since_epoch: {start}\nmessage_count: {total}\n\
         topics_with_message_count:\n"
    );
    for t in &summary.topics {
        y.push_str(&format!(
            "- topic_metadata:\n    name: {}\n    type: {}\n    serialization_format: {}\n    \
             offered_qos_profiles: {}\n    type_description_hash: ''\n  message_count: {}\n",
            quoted(&t.topic),
            quoted(t.kind.name()),
            ros::MESSAGE_ENCODING,
            quoted(OFFERED_QOS_PROFILES),
            t.count
        ));
    }
    if summary.topics.is_empty() {
        y.push_str("  []\n");
    }
    y.push_str(&format!(
        "compression_format: ''\ncompression_mode: ''\nrelative_file_paths:\n- {file}\nfiles:\n\
         - path: {file}\n  starting_time:\n    nanoseconds_since_epoch: {start}\n  duration:\n    \
         nanoseconds: {duration}\n  message_count: {total}\n"
    ));
    if summary.custom_data.is_empty() {
        y.push_str("custom_data: {}\n");
    } else {
        y.push_str("custom_data:\n");
        for (k, v) in &summary.custom_data {
            y.push_str(&format!("  {}: {}\n", quoted(k), quoted(v)));
        }
    }
    y.push_str(&format!("ros_distro: {ROS_DISTRO}\n"));
    y
}

/// Writes a conforming ros2-profile MCAP (module docs): add topics, write messages, finish.
pub struct Ros2Writer<W: Write + Seek> {
    writer: mcap::Writer<W>,
    name: String,
    schemas: BTreeMap<&'static str, u16>,
    summary: BagSummary,
    channels: BTreeMap<u16, usize>,
    sequence: u32,
}

impl Ros2Writer<BufWriter<File>> {
    /// Creates the file `path`.
    pub fn create(path: &Path) -> Result<Self> {
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
        let file_name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        Self::new(BufWriter::new(file), path.display().to_string(), file_name)
    }
}

impl<W: Write + Seek> Ros2Writer<W> {
    /// A bag on `out`; `name` names it in errors, `file_name` is the file's name in the
    /// rosbag2 metadata.
    pub fn new(out: W, name: String, file_name: String) -> Result<Self> {
        let writer = mcap::WriteOptions::new()
            .profile(PROFILE)
            .create(out)
            .map_err(|e| Error::invalid(name.clone(), e.to_string()))?;
        Ok(Self {
            writer,
            name,
            schemas: BTreeMap::new(),
            summary: BagSummary {
                file_name,
                topics: Vec::new(),
                span_ns: None,
                custom_data: BTreeMap::new(),
            },
            channels: BTreeMap::new(),
            sequence: 0,
        })
    }

    fn fail(&self, e: mcap::McapError) -> Error {
        Error::invalid(self.name.clone(), e.to_string())
    }

    /// Adds `topic` of type `kind` (its schema once per type); returns its channel id.
    pub fn add_topic(&mut self, topic: &str, kind: RosType) -> Result<u16> {
        let schema = match self.schemas.get(kind.name()) {
            Some(&id) => id,
            None => {
                let id = self
                    .writer
                    .add_schema(
                        kind.name(),
                        ros::SCHEMA_ENCODING,
                        kind.definition().as_bytes(),
                    )
                    .map_err(|e| self.fail(e))?;
                self.schemas.insert(kind.name(), id);
                id
            }
        };
        let metadata = BTreeMap::from([(QOS_KEY.to_owned(), OFFERED_QOS_PROFILES.to_owned())]);
        let channel = self
            .writer
            .add_channel(schema, topic, ros::MESSAGE_ENCODING, &metadata)
            .map_err(|e| self.fail(e))?;
        self.channels.insert(channel, self.summary.topics.len());
        self.summary.topics.push(TopicCount {
            topic: topic.to_owned(),
            kind,
            count: 0,
        });
        Ok(channel)
    }

    /// Sets a `custom_data` entry of the rosbag2 metadata.
    pub fn set_custom_data(&mut self, key: &str, value: &str) {
        self.summary
            .custom_data
            .insert(key.to_owned(), value.to_owned());
    }

    /// Writes a Metadata record of the caller's (`name`, `entries`) where the file stands: before
    /// the first message, a reader that stops at the first message still finds it
    /// (`simulate --record`'s `inhand` record, [`super::record`]).
    pub fn write_metadata(&mut self, name: &str, entries: BTreeMap<String, String>) -> Result<()> {
        let record = Metadata {
            name: name.to_owned(),
            metadata: entries,
        };
        self.writer
            .write_metadata(&record)
            .map_err(|e| self.fail(e))
    }

    /// Writes one CDR payload on `channel` (from [`Ros2Writer::add_topic`]) at `nanos`.
    pub fn write(&mut self, channel: u16, nanos: i64, data: &[u8]) -> Result<()> {
        let Some(&topic) = self.channels.get(&channel) else {
            return Err(Error::invalid(
                self.name.clone(),
                format!("channel {channel} was never added"),
            ));
        };
        let time = nanos.max(0) as u64;
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: time,
            publish_time: time,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(|e| self.fail(e))?;
        self.summary.topics[topic].count += 1;
        self.summary.span_ns = Some(match self.summary.span_ns {
            None => (time, time),
            Some((a, b)) => (a.min(time), b.max(time)),
        });
        Ok(())
    }

    /// What has been written so far.
    pub fn summary(&self) -> &BagSummary {
        &self.summary
    }

    /// Writes the `rosbag2` metadata record and the MCAP summary.
    pub fn finish(mut self) -> Result<()> {
        let metadata = Metadata {
            name: METADATA_NAME.to_owned(),
            metadata: BTreeMap::from([
                ("ROS_DISTRO".to_owned(), ROS_DISTRO.to_owned()),
                (
                    "serialized_metadata".to_owned(),
                    serialized_metadata(&self.summary),
                ),
            ]),
        };
        self.writer
            .write_metadata(&metadata)
            .map_err(|e| self.fail(e))?;
        self.writer.finish().map_err(|e| self.fail(e))?;
        Ok(())
    }
}
