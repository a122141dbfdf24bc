//! Reading a bag's topics: joint messages matched by name, the TF buffer, tactile and truth
//! samples, sorted by stamp.

use std::borrow::Cow;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::io::Read;
use std::path::Path;

use glam::{DQuat, DVec3};

use super::message::{Cut, RawMessage, Visit};
use super::sniff::ZSTD_MAGIC;
use super::BagOptions;
use crate::io::cdr::CdrError;
use crate::io::reading::{JointNames, JointRole};
use crate::io::ros::{self, JointState, PoseStamped, RosType, TfMessage, WrenchStamped};
use crate::io::tf::{TfBuffer, Transform64};
use crate::io::time::stamp_to_nanos;
use crate::limits::MAX_COORDINATE_M;
use crate::pose::Pose;
use crate::{Error, Result};

/// One decoded joint message.
pub(super) struct JointSample {
    pub(super) nanos: i64,
    pub(super) values: Vec<Option<f32>>,
}

/// A stamped value of a topic.
#[derive(Clone, Copy)]
pub(super) struct Stamped<T> {
    pub(super) nanos: i64,
    pub(super) value: T,
}

/// The latest value at or before `nanos` (samples sorted by stamp).
pub(super) fn latest<T: Copy>(samples: &[Stamped<T>], nanos: i64) -> Option<T> {
    let after = samples.partition_point(|s| s.nanos <= nanos);
    after.checked_sub(1).map(|i| samples[i].value)
}

fn cdr_error(path: &Path, topic: &str, index: usize, e: CdrError) -> Error {
    Error::invalid(
        format!("{}: topic '{topic}' message {index}", path.display()),
        e.to_string(),
    )
}

fn header_nanos(path: &Path, topic: &str, index: usize, h: &ros::Header) -> Result<i64> {
    stamp_to_nanos(h.sec, h.nanosec).map_err(|e| {
        Error::invalid(
            format!("{}: topic '{topic}' message {index}", path.display()),
            e.to_string(),
        )
    })
}

/// Everything decoded from the file, before the steps are chosen.
pub(super) struct Topics {
    pub(super) joints: Vec<JointSample>,
    pub(super) tf: TfBuffer,
    pub(super) tactile: HashMap<String, Vec<Stamped<bool>>>,
    pub(super) truth: Vec<Stamped<Pose>>,
    pub(super) has_truth: bool,
    pub(super) ignored: BTreeSet<String>,
    /// Tactile sensors whose topic has no header (stamped by log time).
    pub(super) headerless: BTreeSet<String>,
    /// Every topic of the file with its schema name.
    pub(super) seen_topics: BTreeMap<String, String>,
}

/// Reads every message of the bag at `path` (any container: [`super::open`]),
/// decoding the topics `options` names (joints, `/tf`, `/tf_static`, truth, tactile) and
/// skipping the others, then checks that the joint topic and every tactile topic were there
/// and sorts each topic by stamp. A bag cut short gives what precedes the cut, and the cut.
pub(super) fn decode_topics(
    path: &Path,
    names: &JointNames,
    options: &BagOptions,
) -> Result<(Topics, Option<Cut>)> {
    decode_with(path, names, options, |visit| {
        super::open::read_messages(path, visit)
    })
}

/// [`decode_topics`] on the messages `read` delivers (a file, a directory, bytes in memory);
/// `path` names the bag in errors.
pub(super) fn decode_with(
    path: &Path,
    names: &JointNames,
    options: &BagOptions,
    read: impl FnOnce(&mut Visit<'_>) -> Result<Option<Cut>>,
) -> Result<(Topics, Option<Cut>)> {
    let mut decoder = Decoder::new(path, names, options);
    let mut last_log = 0u64;
    let cut = read(&mut |m| {
        last_log = last_log.max(m.log_time);
        decoder.read(m)
    })?;
    let mut topics = decoder.finish(cut.as_ref())?;
    if let Some(cut) = &cut {
        // The recorder writes in receive order: what was received before the last message
        // read is all there, but the other topics of that last instant may lie beyond the
        // cut, so joint messages stamped at or after it are dropped.
        let last = i64::try_from(last_log).unwrap_or(i64::MAX);
        topics.joints.retain(|j| j.nanos < last);
        if topics.joints.is_empty() {
            return Err(Error::invalid(
                format!("{}: topic '{}'", path.display(), options.joints_topic),
                format!(
                    "the file is cut short at byte {} ({}) before a complete step",
                    cut.at_byte, cut.reason
                ),
            ));
        }
    }
    Ok((topics, cut))
}

/// The largest message decompressed (rosbag2's message compression), bytes: the wanted
/// topics' messages are a few hundred bytes; a corrupt frame must not fill the memory.
const MAX_MESSAGE_BYTES: u64 = 64 << 20;

/// A message's data: as it is, or decompressed when it is a zstd frame (rosbag2's message
/// compression; CDR data starts with its encapsulation header, 00 01 00 00 for
/// little-endian, never with zstd's magic).
fn message_data<'d>(
    path: &Path,
    topic: &str,
    index: usize,
    data: &'d [u8],
) -> Result<Cow<'d, [u8]>> {
    if !data.starts_with(ZSTD_MAGIC) {
        return Ok(Cow::Borrowed(data));
    }
    let fail = |e: String| {
        Error::invalid(
            format!("{}: topic '{topic}' message {index}", path.display()),
            format!("zstd-compressed (rosbag2 message compression), but {e}"),
        )
    };
    let decoder = zstd::stream::read::Decoder::new(data).map_err(|e| fail(e.to_string()))?;
    let mut out = Vec::new();
    decoder
        .take(MAX_MESSAGE_BYTES + 1)
        .read_to_end(&mut out)
        .map_err(|e| fail(format!("it does not decompress: {e}")))?;
    if out.len() as u64 > MAX_MESSAGE_BYTES {
        return Err(fail(format!(
            "it decompresses to more than {MAX_MESSAGE_BYTES} bytes"
        )));
    }
    Ok(Cow::Owned(out))
}

/// The topics a bag is read for and what has been decoded from them so far.
struct Decoder<'a> {
    path: &'a Path,
    names: &'a JointNames,
    options: &'a BagOptions,
    /// Tactile topic -> sensor name.
    tactile_topics: HashMap<&'a str, &'a str>,
    /// Every topic of the file with its schema name (listed in errors).
    seen_topics: BTreeMap<String, String>,
    /// Messages read so far per wanted topic (a message's index in errors).
    counts: HashMap<String, usize>,
    topics: Topics,
}

/// One message of a wanted topic, with what its errors name.
struct Message<'m> {
    path: &'m Path,
    topic: &'m str,
    /// Index of the message within its topic.
    index: usize,
    schema_name: &'m str,
    data: &'m [u8],
    /// The log time, nanoseconds (the stamp of a message without a header).
    log_nanos: i64,
}

impl Message<'_> {
    /// The topic, as errors name it.
    fn field(&self) -> String {
        format!("{}: topic '{}'", self.path.display(), self.topic)
    }

    /// The message's type if it is one of `wanted`, else an error naming the topic.
    fn expect(&self, wanted: &[RosType]) -> Result<RosType> {
        match RosType::from_name(self.schema_name) {
            Some(k) if wanted.contains(&k) => Ok(k),
            _ => Err(Error::invalid(
                self.field(),
                format!(
                    "has type '{}', expected {}",
                    self.schema_name,
                    wanted
                        .iter()
                        .map(|k| k.name())
                        .collect::<Vec<_>>()
                        .join(" or ")
                ),
            )),
        }
    }

    /// A CDR decoding error of this message.
    fn cdr_error(&self, e: CdrError) -> Error {
        cdr_error(self.path, self.topic, self.index, e)
    }

    /// The stamp of header `h` of this message, nanoseconds.
    fn header_nanos(&self, h: &ros::Header) -> Result<i64> {
        header_nanos(self.path, self.topic, self.index, h)
    }
}

impl<'a> Decoder<'a> {
    fn new(path: &'a Path, names: &'a JointNames, options: &'a BagOptions) -> Self {
        Decoder {
            path,
            names,
            options,
            tactile_topics: options
                .tactile
                .iter()
                .map(|(s, t)| (t.as_str(), s.as_str()))
                .collect(),
            seen_topics: BTreeMap::new(),
            counts: HashMap::new(),
            topics: Topics {
                joints: Vec::new(),
                tf: TfBuffer::new(),
                tactile: options
                    .tactile
                    .iter()
                    .map(|(s, _)| (s.clone(), Vec::new()))
                    .collect(),
                truth: Vec::new(),
                has_truth: false,
                ignored: BTreeSet::new(),
                headerless: BTreeSet::new(),
                seen_topics: BTreeMap::new(),
            },
        }
    }

    /// Whether `topic` is one the bag is read for.
    fn wanted(&self, topic: &str) -> bool {
        topic == self.options.joints_topic
            || topic == "/tf"
            || topic == "/tf_static"
            || topic == self.options.truth_topic
            || self.tactile_topics.contains_key(topic)
    }

    /// Notes the message's topic, and decodes the message if its topic is wanted.
    fn read(&mut self, message: &RawMessage<'_>) -> Result<()> {
        let topic = message.topic;
        let schema_name = message.type_name;
        if !self.seen_topics.contains_key(topic) {
            self.seen_topics
                .insert(topic.to_owned(), schema_name.to_owned());
        }
        if !self.wanted(topic) {
            return Ok(());
        }
        let index = {
            let c = self.counts.entry(topic.to_owned()).or_default();
            *c += 1;
            *c - 1
        };
        let data = message_data(self.path, topic, index, message.data)?;
        let m = Message {
            path: self.path,
            topic,
            index,
            schema_name,
            data: &data,
            log_nanos: i64::try_from(message.log_time).unwrap_or(i64::MAX),
        };
        if message.encoding != ros::MESSAGE_ENCODING {
            return Err(Error::invalid(
                m.field(),
                format!(
                    "message encoding '{}' is not CDR (a ROS 2 bag writes 'cdr')",
                    message.encoding
                ),
            ));
        }
        if topic == self.options.joints_topic {
            self.joint_message(&m)
        } else if topic == "/tf" || topic == "/tf_static" {
            self.tf_message(&m)
        } else if topic == self.options.truth_topic {
            self.truth_message(&m)
        } else if let Some(&sensor) = self.tactile_topics.get(topic) {
            self.tactile_message(&m, sensor)
        } else {
            Ok(())
        }
    }

    /// A `JointState`: one value per actuated joint.
    fn joint_message(&mut self, m: &Message<'_>) -> Result<()> {
        m.expect(&[RosType::JointState])?;
        let msg = JointState::decode(m.data).map_err(|e| m.cdr_error(e))?;
        let nanos = m.header_nanos(&msg.header)?;
        self.topics.joints.push(decode_joints(
            m.path,
            m.topic,
            m.index,
            nanos,
            &msg,
            self.names,
            &mut self.topics.ignored,
        )?);
        Ok(())
    }

    /// A `TFMessage` on `/tf` or `/tf_static`: every transform into the TF buffer.
    fn tf_message(&mut self, m: &Message<'_>) -> Result<()> {
        m.expect(&[RosType::TfMessage])?;
        let msg = TfMessage::decode(m.data).map_err(|e| m.cdr_error(e))?;
        for t in &msg.transforms {
            let nanos = m.header_nanos(&t.header)?;
            check_coordinates(
                m,
                &format!("transform to '{}'", t.child_frame_id),
                t.translation,
            )?;
            let [x, y, z, w] = t.rotation;
            let transform = Transform64 {
                rotation: DQuat::from_xyzw(x, y, z, w),
                translation: DVec3::from_array(t.translation),
            };
            self.topics.tf.insert(
                &t.header.frame_id,
                &t.child_frame_id,
                nanos,
                transform,
                m.topic == "/tf_static",
                &format!("{} message {}", m.field(), m.index),
            )?;
        }
        Ok(())
    }

    /// A `PoseStamped` of the truth topic: the object's true pose.
    fn truth_message(&mut self, m: &Message<'_>) -> Result<()> {
        m.expect(&[RosType::PoseStamped])?;
        let msg = PoseStamped::decode(m.data).map_err(|e| m.cdr_error(e))?;
        let nanos = m.header_nanos(&msg.header)?;
        check_coordinates(m, "position", msg.position)?;
        let [x, y, z, w] = msg.orientation;
        if !msg.orientation.iter().all(|v| v.is_finite())
            || DQuat::from_array(msg.orientation).length() < 0.5
        {
            return Err(Error::invalid(
                format!("{} message {}", m.field(), m.index),
                format!(
                    "orientation {:?} is not a rotation quaternion",
                    msg.orientation
                ),
            ));
        }
        let pose = Transform64 {
            rotation: DQuat::from_xyzw(x, y, z, w),
            translation: DVec3::from_array(msg.position),
        }
        .to_pose();
        self.topics.has_truth = true;
        self.topics.truth.push(Stamped { nanos, value: pose });
        Ok(())
    }

    /// A message of `sensor`'s tactile topic: contact or not.
    fn tactile_message(&mut self, m: &Message<'_>, sensor: &str) -> Result<()> {
        let (nanos, active) = tactile_contact(m, self.options.tactile_threshold)?;
        if RosType::from_name(m.schema_name) != Some(RosType::WrenchStamped) {
            self.topics.headerless.insert(sensor.to_owned());
        }
        self.topics
            .tactile
            .get_mut(sensor)
            .expect("one list per sensor")
            .push(Stamped {
                nanos,
                value: active,
            });
        Ok(())
    }

    /// Refuses a file without joint messages or without a tactile topic asked for, then
    /// sorts every topic by stamp.
    fn finish(self, cut: Option<&Cut>) -> Result<Topics> {
        let Decoder {
            path,
            options,
            seen_topics,
            mut topics,
            ..
        } = self;
        let listing = || {
            seen_topics
                .iter()
                .map(|(t, s)| format!("{t} ({s})"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        if topics.joints.is_empty() {
            return Err(Error::invalid(
                format!("{}: topic '{}'", path.display(), options.joints_topic),
                format!(
                    "has no JointState messages (topics in the file: {}); {}",
                    listing(),
                    match cut {
                        Some(cut) => format!(
                            "the file is cut short at byte {} ({}) before any",
                            cut.at_byte, cut.reason
                        ),
                        None => "set --joints-topic".to_owned(),
                    }
                ),
            ));
        }
        for (sensor, topic) in &options.tactile {
            if !seen_topics.contains_key(topic) {
                return Err(Error::invalid(
                    format!("--tactile {sensor}={topic}"),
                    format!(
                        "{}: the file has no topic '{topic}' (topics: {})",
                        path.display(),
                        listing()
                    ),
                ));
            }
        }
        topics.tf.finish();
        topics.joints.sort_by_key(|j| j.nanos);
        for samples in topics.tactile.values_mut() {
            samples.sort_by_key(|s| s.nanos);
        }
        topics.truth.sort_by_key(|s| s.nanos);
        topics.seen_topics = seen_topics;
        Ok(topics)
    }
}

/// Refuses a position beyond [`MAX_COORDINATE_M`] of the origin (and a non-finite one):
/// the tracker's poses are f32, and such a palm or truth is no hand in reach.
fn check_coordinates(m: &Message<'_>, what: &str, p: [f64; 3]) -> Result<()> {
    if p.iter().all(|v| v.abs() <= f64::from(MAX_COORDINATE_M)) {
        return Ok(());
    }
    Err(Error::invalid(
        format!("{} message {}", m.field(), m.index),
        format!("{what}: {p:?} lies beyond {MAX_COORDINATE_M} m of the origin"),
    ))
}

/// The stamp and contact of a tactile message: a `Bool` as it is, a `Float32` / `Float64`
/// or a `WrenchStamped`'s force magnitude above `threshold` newtons; stamped by the log time
/// but for the wrench, which has a header.
fn tactile_contact(m: &Message<'_>, threshold: f64) -> Result<(i64, bool)> {
    let kind = m.expect(&[
        RosType::Bool,
        RosType::Float32,
        RosType::Float64,
        RosType::WrenchStamped,
    ])?;
    let data = m.data;
    let cdr = |e| m.cdr_error(e);
    Ok(match kind {
        RosType::Bool => (m.log_nanos, ros::decode_bool(data).map_err(cdr)?),
        RosType::Float32 => (
            m.log_nanos,
            f64::from(ros::decode_f32(data).map_err(cdr)?) > threshold,
        ),
        RosType::Float64 => (m.log_nanos, ros::decode_f64(data).map_err(cdr)? > threshold),
        _ => {
            let msg = WrenchStamped::decode(data).map_err(cdr)?;
            let force = DVec3::from_array(msg.force).length();
            (m.header_nanos(&msg.header)?, force > threshold)
        }
    })
}

fn decode_joints(
    path: &Path,
    topic: &str,
    index: usize,
    nanos: i64,
    msg: &JointState,
    names: &JointNames,
    ignored: &mut BTreeSet<String>,
) -> Result<JointSample> {
    let field = || format!("{}: topic '{topic}' message {index}", path.display());
    if msg.position.len() != msg.name.len() {
        return Err(Error::invalid(
            field(),
            format!(
                "{} names but {} positions (JointState needs one position per name)",
                msg.name.len(),
                msg.position.len()
            ),
        ));
    }
    let mut values = vec![None; names.actuated().len()];
    for (name, &position) in msg.name.iter().zip(&msg.position) {
        match names.role(name) {
            JointRole::Actuated(slot) => {
                // The tracker's joints are f32: 1e300 is finite here but not there.
                if !(position as f32).is_finite() {
                    return Err(Error::invalid(
                        format!("{} joint '{name}'", field()),
                        format!("position {position} is not a finite number (as f32)"),
                    ));
                }
                if values[slot].is_some() {
                    return Err(Error::invalid(
                        format!("{} joint '{name}'", field()),
                        "is named twice",
                    ));
                }
                values[slot] = Some(position as f32);
            }
            JointRole::Mimic | JointRole::Fixed | JointRole::Unknown => {
                if !ignored.contains(name) {
                    ignored.insert(name.clone());
                }
            }
        }
    }
    Ok(JointSample { nanos, values })
}
