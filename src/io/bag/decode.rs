//! Reading a bag's topics: joint messages matched by name, the TF buffer, tactile and truth
//! samples, sorted by stamp.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::io::BufReader;
use std::path::Path;

use glam::{DQuat, DVec3};

use super::BagOptions;
use crate::io::cdr::CdrError;
use crate::io::reading::{JointNames, JointRole};
use crate::io::ros::{self, JointState, PoseStamped, RosType, TfMessage, WrenchStamped};
use crate::io::tf::{TfBuffer, Transform64};
use crate::io::time::stamp_to_nanos;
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
}

pub(super) fn decode_topics(
    path: &Path,
    names: &JointNames,
    options: &BagOptions,
) -> Result<Topics> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mcap_error = |e: mcap::McapError| {
        Error::invalid(
            path.display().to_string(),
            format!("not a readable MCAP file: {e}"),
        )
    };
    let tactile_topics: HashMap<&str, &str> = options
        .tactile
        .iter()
        .map(|(s, t)| (t.as_str(), s.as_str()))
        .collect();
    let mut topics = Topics {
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
    };
    let mut seen_topics: BTreeMap<String, String> = BTreeMap::new();
    let mut counts: HashMap<String, usize> = HashMap::new();
    for message in mcap::io::MessageReader::new(BufReader::new(file)) {
        let message = message.map_err(mcap_error)?;
        let channel = &message.channel;
        let topic = channel.topic.as_str();
        let schema_name = channel
            .schema
            .as_ref()
            .map_or(String::new(), |s| s.name.clone());
        seen_topics
            .entry(topic.to_owned())
            .or_insert_with(|| schema_name.clone());
        let wanted = topic == options.joints_topic
            || topic == "/tf"
            || topic == "/tf_static"
            || topic == options.truth_topic
            || tactile_topics.contains_key(topic);
        if !wanted {
            continue;
        }
        let index = {
            let c = counts.entry(topic.to_owned()).or_default();
            *c += 1;
            *c - 1
        };
        let field = || format!("{}: topic '{topic}'", path.display());
        if channel.message_encoding != ros::MESSAGE_ENCODING {
            return Err(Error::invalid(
                field(),
                format!(
                    "message encoding '{}' is not CDR (a ROS 2 bag writes 'cdr')",
                    channel.message_encoding
                ),
            ));
        }
        let kind = RosType::from_name(&schema_name);
        let expect = |wanted: &[RosType]| -> Result<RosType> {
            match kind {
                Some(k) if wanted.contains(&k) => Ok(k),
                _ => Err(Error::invalid(
                    field(),
                    format!(
                        "has type '{schema_name}', expected {}",
                        wanted
                            .iter()
                            .map(|k| k.name())
                            .collect::<Vec<_>>()
                            .join(" or ")
                    ),
                )),
            }
        };
        let data = &message.data;
        let log_nanos = i64::try_from(message.log_time).unwrap_or(i64::MAX);
        if topic == options.joints_topic {
            expect(&[RosType::JointState])?;
            let msg = JointState::decode(data).map_err(|e| cdr_error(path, topic, index, e))?;
            let nanos = header_nanos(path, topic, index, &msg.header)?;
            topics.joints.push(decode_joints(
                path,
                topic,
                index,
                nanos,
                &msg,
                names,
                &mut topics.ignored,
            )?);
        } else if topic == "/tf" || topic == "/tf_static" {
            expect(&[RosType::TfMessage])?;
            let msg = TfMessage::decode(data).map_err(|e| cdr_error(path, topic, index, e))?;
            for t in &msg.transforms {
                let nanos = header_nanos(path, topic, index, &t.header)?;
                let [x, y, z, w] = t.rotation;
                let transform = Transform64 {
                    rotation: DQuat::from_xyzw(x, y, z, w),
                    translation: DVec3::from_array(t.translation),
                };
                topics.tf.insert(
                    &t.header.frame_id,
                    &t.child_frame_id,
                    nanos,
                    transform,
                    topic == "/tf_static",
                    &format!("{} message {index}", field()),
                )?;
            }
        } else if topic == options.truth_topic {
            expect(&[RosType::PoseStamped])?;
            let msg = PoseStamped::decode(data).map_err(|e| cdr_error(path, topic, index, e))?;
            let nanos = header_nanos(path, topic, index, &msg.header)?;
            let [x, y, z, w] = msg.orientation;
            let pose = Transform64 {
                rotation: DQuat::from_xyzw(x, y, z, w),
                translation: DVec3::from_array(msg.position),
            }
            .to_pose();
            topics.has_truth = true;
            topics.truth.push(Stamped { nanos, value: pose });
        } else if let Some(&sensor) = tactile_topics.get(topic) {
            let kind = expect(&[
                RosType::Bool,
                RosType::Float32,
                RosType::Float64,
                RosType::WrenchStamped,
            ])?;
            let threshold = options.tactile_threshold;
            let cdr = |e| cdr_error(path, topic, index, e);
            let (nanos, active) = match kind {
                RosType::Bool => (log_nanos, ros::decode_bool(data).map_err(cdr)?),
                RosType::Float32 => (
                    log_nanos,
                    f64::from(ros::decode_f32(data).map_err(cdr)?) > threshold,
                ),
                RosType::Float64 => (log_nanos, ros::decode_f64(data).map_err(cdr)? > threshold),
                _ => {
                    let msg = WrenchStamped::decode(data).map_err(cdr)?;
                    let force = DVec3::from_array(msg.force).length();
                    (
                        header_nanos(path, topic, index, &msg.header)?,
                        force > threshold,
                    )
                }
            };
            topics
                .tactile
                .get_mut(sensor)
                .expect("one list per sensor")
                .push(Stamped {
                    nanos,
                    value: active,
                });
        }
    }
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
                "has no JointState messages (topics in the file: {}); set --joints-topic",
                listing()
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
    Ok(topics)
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
                if !position.is_finite() {
                    return Err(Error::invalid(
                        format!("{} joint '{name}'", field()),
                        format!("position {position} is not a finite number"),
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
