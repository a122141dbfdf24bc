//! ROS 2 bags in MCAP: the joint, TF, tactile and truth topics of a recording, turned into
//! one [`Reading`] per tracker step.
//!
//! - Joints: `sensor_msgs/msg/JointState` on `joints_topic`, matched by name to the hand's
//!   actuated joints (any order); other names (extra joints, mimic joints, which the hand
//!   model computes) are ignored and listed in [`BagReport::ignored_joints`]. A message
//!   without some actuated joint is an error naming them, unless `hold_missing`.
//! - Palm: the TF chain from `world_frame` to `palm_frame` ([`super::tf`]), looked up at each
//!   joint stamp; steps before or after the chain's stamps are skipped and counted.
//! - Tactile: per sensor a topic of `std_msgs/msg/Bool` (true: contact),
//!   `std_msgs/msg/Float32|Float64` or `geometry_msgs/msg/WrenchStamped` (contact when the
//!   value, or the force's norm, exceeds `tactile_threshold`); the latest reading at or
//!   before the step counts. Messages without a header are stamped with their MCAP log time.
//! - Truth (optional): `geometry_msgs/msg/PoseStamped` on `truth_topic`, the latest at or
//!   before the step.
//! - Rate: the tracker steps once per tick of a `rate_hz` clock started at the first joint
//!   stamp, on the joint message nearest the tick (earlier on a tie; a message is used at
//!   most once); `rate_hz = 0` steps on every joint message. Times are header stamps.
//!
//! The file is read in one pass; the decoded topics are held in memory (about 100 bytes
//! per joint message), then sorted by stamp.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::io::BufReader;
use std::path::Path;

use glam::{DQuat, DVec3};

use super::cdr::CdrError;
use super::reading::{JointHold, JointNames, JointRole, Reading};
use super::ros::{self, JointState, PoseStamped, RosType, TfMessage, WrenchStamped};
use super::tf::{LookupGap, TfBuffer, Transform64};
use super::time::{nanos_to_seconds, origin_of, stamp_to_nanos, MAX_NANOS};
use crate::hand::HandModel;
use crate::pose::Pose;
use crate::{Error, Result};

/// Topics and options of a bag.
#[derive(Clone, Debug, PartialEq)]
pub struct BagOptions {
    /// JointState topic. Default `/joint_states`.
    pub joints_topic: String,
    /// The world frame the palm pose is wanted in. Default `world`.
    pub world_frame: String,
    /// The palm frame (default: the URDF's root link).
    pub palm_frame: Option<String>,
    /// `(sensor, topic)` pairs.
    pub tactile: Vec<(String, String)>,
    /// Contact threshold of Float32/Float64/WrenchStamped tactile topics (newtons).
    pub tactile_threshold: f64,
    /// Truth topic, read when the file has it. Default `/inhand/truth`.
    pub truth_topic: String,
    /// Tracker rate, Hz (0: every joint message). Default 20.
    pub rate_hz: f64,
    /// Hold missing joints at their last values instead of refusing the message.
    pub hold_missing: bool,
}

impl Default for BagOptions {
    fn default() -> Self {
        Self {
            joints_topic: "/joint_states".into(),
            world_frame: "world".into(),
            palm_frame: None,
            tactile: Vec::new(),
            tactile_threshold: 0.5,
            truth_topic: "/inhand/truth".into(),
            rate_hz: 20.0,
            hold_missing: false,
        }
    }
}

/// What reading a bag found besides the readings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BagReport {
    /// Joint messages read.
    pub joint_messages: usize,
    /// Joint names in the messages that are not actuated joints of the hand (ignored).
    pub ignored_joints: BTreeSet<String>,
    /// Actuated joints held at 0 (clamped) before any message gave them (`hold_missing`).
    pub never_received: BTreeSet<String>,
    /// Steps skipped before the TF chain's first stamp.
    pub skipped_before_tf: usize,
    /// Steps skipped after its last stamp.
    pub skipped_after_tf: usize,
    /// The TF chain, in words.
    pub chain: String,
    /// Whether the file had a truth topic.
    pub has_truth: bool,
}

/// One decoded joint message.
struct JointSample {
    nanos: i64,
    values: Vec<Option<f32>>,
}

/// A stamped value of a topic.
#[derive(Clone, Copy)]
struct Stamped<T> {
    nanos: i64,
    value: T,
}

/// The latest value at or before `nanos` (samples sorted by stamp).
fn latest<T: Copy>(samples: &[Stamped<T>], nanos: i64) -> Option<T> {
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
struct Topics {
    joints: Vec<JointSample>,
    tf: TfBuffer,
    tactile: HashMap<String, Vec<Stamped<bool>>>,
    truth: Vec<Stamped<Pose>>,
    has_truth: bool,
    ignored: BTreeSet<String>,
}

/// Reads a bag and returns its steps. Errors name the file, topic, message and field: a
/// missing topic (listing the file's topics), a topic of another type, undecodable CDR, a
/// missing actuated joint, a NaN joint, an unknown tactile sensor, no TF chain.
pub fn read_bag(
    path: &Path,
    hand: &HandModel,
    options: &BagOptions,
) -> Result<(Vec<Reading>, BagReport)> {
    let names = JointNames::new(hand);
    for (sensor, _) in &options.tactile {
        if hand.sensor_index(sensor).is_none() {
            let known: Vec<&str> = hand.sensors.iter().map(|s| s.name.as_str()).collect();
            return Err(Error::invalid(
                format!("--tactile {sensor}"),
                format!(
                    "is not a tactile sensor of this hand (sensors: {})",
                    known.join(", ")
                ),
            ));
        }
    }
    let topics = decode_topics(path, &names, options)?;
    choose_steps(path, hand, &names, options, topics)
}

fn decode_topics(path: &Path, names: &JointNames, options: &BagOptions) -> Result<Topics> {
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

/// The joint messages the tracker steps on (indices into `stamps`, ascending).
pub fn step_indices(stamps: &[i64], rate_hz: f64) -> Vec<usize> {
    if stamps.is_empty() {
        return Vec::new();
    }
    if rate_hz <= 0.0 {
        return (0..stamps.len()).collect();
    }
    let period = ((1e9 / rate_hz).round() as i64).max(1);
    let first = stamps[0];
    let last = *stamps.last().expect("non-empty");
    let mut steps: Vec<usize> = Vec::new();
    let mut i = 0;
    let mut k: i64 = 0;
    loop {
        let tick = first + k * period;
        while i + 1 < stamps.len() && (stamps[i + 1] - tick).abs() < (stamps[i] - tick).abs() {
            i += 1;
        }
        if steps.last() != Some(&i) {
            steps.push(i);
        }
        if tick >= last {
            break;
        }
        // Skip ticks inside a gap: none of them can pick a message after `i`.
        let next = if i + 1 < stamps.len() {
            ((stamps[i] + stamps[i + 1]) / 2 - first) / period
        } else {
            k + 1
        };
        k = (k + 1).max(next);
    }
    steps
}

fn choose_steps(
    path: &Path,
    hand: &HandModel,
    names: &JointNames,
    options: &BagOptions,
    topics: Topics,
) -> Result<(Vec<Reading>, BagReport)> {
    let palm_frame = options
        .palm_frame
        .clone()
        .unwrap_or_else(|| hand.links[0].name.clone());
    let chain = if palm_frame == options.world_frame {
        None
    } else {
        Some(topics.tf.chain(&options.world_frame, &palm_frame)?)
    };
    let stamps: Vec<i64> = topics.joints.iter().map(|j| j.nanos).collect();
    let origin = origin_of(stamps[0]);
    if stamps.last().expect("non-empty") - origin > MAX_NANOS {
        return Err(Error::invalid(
            format!("{}: topic '{}'", path.display(), options.joints_topic),
            "the recording spans more than 2^50 ns (13 days)",
        ));
    }
    let mut report = BagReport {
        joint_messages: stamps.len(),
        ignored_joints: topics.ignored.clone(),
        chain: chain
            .as_ref()
            .map_or(format!("{palm_frame} (the world frame)"), |c| {
                c.description().to_owned()
            }),
        has_truth: topics.has_truth,
        ..BagReport::default()
    };
    let mut hold = JointHold::new(names);
    let mut merged = 0;
    let mut joints = Vec::new();
    let mut readings = Vec::new();
    for i in step_indices(&stamps, options.rate_hz) {
        // Every message stamped up to the step updates the held joints, in stamp order
        // (partial messages of several publishers with one stamp all count).
        while merged < stamps.len() && stamps[merged] <= stamps[i] {
            let sample = &topics.joints[merged];
            let field = format!(
                "{}: topic '{}' at {:.6} s",
                path.display(),
                options.joints_topic,
                nanos_to_seconds(sample.nanos - origin)
            );
            joints = hold.merge(names, &sample.values, options.hold_missing, &field)?;
            merged += 1;
        }
        let nanos = stamps[i];
        let palm_world = match &chain {
            None => Pose::IDENTITY,
            Some(chain) => match topics.tf.lookup(chain, nanos) {
                Ok(t) => t.to_pose(),
                Err(LookupGap::Before { .. }) => {
                    report.skipped_before_tf += 1;
                    continue;
                }
                Err(LookupGap::After { .. }) => {
                    report.skipped_after_tf += 1;
                    continue;
                }
            },
        };
        let tactile = options
            .tactile
            .iter()
            .map(|(sensor, _)| {
                let active = latest(&topics.tactile[sensor], nanos).unwrap_or(false);
                (sensor.clone(), active)
            })
            .collect();
        readings.push(Reading {
            t: nanos_to_seconds(nanos - origin),
            stamp_ns: nanos,
            joints: joints.clone(),
            palm_world,
            tactile,
            truth: latest(&topics.truth, nanos),
            line: None,
        });
    }
    report.never_received = hold.never_seen_held;
    if readings.is_empty() {
        let range = chain
            .as_ref()
            .and_then(|c| topics.tf.coverage(c))
            .map_or(String::new(), |(a, b)| {
                format!(
                    " (the chain has transforms from {:.6} s to {:.6} s; joints from {:.6} s to {:.6} s)",
                    nanos_to_seconds(a - origin),
                    nanos_to_seconds(b - origin),
                    nanos_to_seconds(stamps[0] - origin),
                    nanos_to_seconds(stamps[stamps.len() - 1] - origin)
                )
            });
        return Err(Error::invalid(
            format!("{}: TF chain {}", path.display(), report.chain),
            format!("no joint message lies within the chain's stamps{range}"),
        ));
    }
    Ok((readings, report))
}
