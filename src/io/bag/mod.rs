//! ROS 2 bags in MCAP: the joint, TF, tactile and truth topics of a recording, turned into
//! one [`Reading`] per tracker step.
//!
//! - Joints: `sensor_msgs/msg/JointState` on `joints_topic`, matched by name to the hand's
//!   actuated joints (any order, after `joint_renames`); other names (extra joints, mimic
//!   joints, which the hand model computes) are ignored and listed in
//!   [`BagReport::ignored_joints`]. A message carrying none of the hand's joints (another
//!   publisher's, e.g. an arm's) is skipped; messages carrying subsets are merged by name
//!   ([`StepOptions`]); an actuated joint that no message gives is an error before the first
//!   step, naming it and the names the messages carry.
//! - Palm: the TF chain from `world_frame` to `palm_frame` ([`super::tf`]), looked up at each
//!   joint stamp; steps before or after the chain's stamps are skipped and counted.
//! - Tactile: per sensor a topic of `std_msgs/msg/Bool` (true: contact),
//!   `std_msgs/msg/Float32|Float64` or `geometry_msgs/msg/WrenchStamped` (contact when the
//!   value, or the force's norm, exceeds `tactile_threshold`). A wrench counts from its
//!   header stamp (the latest at or before the step); the header-less types by their MCAP
//!   log time less a latency, for the step nearest it within a window ([`StepOptions`]).
//! - Truth (optional): `geometry_msgs/msg/PoseStamped` on `truth_topic`, the latest at or
//!   before the step.
//! - Rate: the tracker steps once per tick of a `rate_hz` clock started at the first joint
//!   stamp, on the joint message nearest the tick (earlier on a tie; a message is used at
//!   most once); `rate_hz = 0` steps on every stamp of a message carrying the hand's joints.
//!   Times are header stamps.
//!
//! The file is read in one pass; the decoded topics are held in memory (about 100 bytes
//! per joint message), then sorted by stamp.
//!
//! Containers ([`open`], [`container`]): an MCAP file, a rosbag2 sqlite3 `.db3` ([`sqlite3`]), either
//! zstd-compressed whole (`.mcap.zstd`, `.db3.zstd`), a rosbag2 directory with its
//! `metadata.yaml` and split files ([`rosbag2_dir`]); messages zstd-compressed one by one
//! are decompressed. The format is told by content ([`sniff`]): a renamed bag reads, and any
//! other file is an error saying what it looks like. A bag cut short (a crashed recorder)
//! is read up to the cut: [`BagReport::truncated`] says what was read.
//!
//! `decode` reads the topics, `steps` chooses the steps and assembles the readings.

pub mod container;
mod decode;
pub mod message;
pub mod open;
pub mod rosbag2_dir;
pub mod sniff;
pub mod sqlite3;
mod steps;

use std::collections::BTreeSet;
use std::path::Path;

use super::reading::{JointNames, JointRenames, Reading};
use crate::hand::HandModel;
use crate::{Error, Result};

pub use message::Cut;
pub use sniff::{input_format, InputFormat};
pub use steps::{step_indices, StepOptions, StepReport};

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
    /// Hold stale joints at their last values (and joints not received yet at rest) instead
    /// of an error; a joint that no message gives is an error all the same.
    pub hold_missing: bool,
    /// Renames of the incoming joint names (`--joint-map`, `--joint-prefix`).
    pub joint_renames: JointRenames,
    /// How joint subsets merge and when header-less tactile readings count ([`StepOptions`]).
    pub steps: StepOptions,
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
            joint_renames: JointRenames::default(),
            steps: StepOptions::default(),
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
    /// What choosing the steps skipped and found ([`StepReport`]).
    pub steps: StepReport,
    /// Where the bag was cut short (read up to there), with the span of the steps read.
    pub truncated: Option<Truncated>,
}

/// A bag read up to a cut: what the steps span and where the file ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Truncated {
    /// Tracker time of the first step read, seconds.
    pub first_s: f64,
    /// Tracker time of the last step read, seconds.
    pub last_s: f64,
    /// Where the file ended.
    pub cut: Cut,
}

impl std::fmt::Display for Truncated {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "read {:.2}-{:.2} s of the recording, truncated at byte {} of {} ({})",
            self.first_s,
            self.last_s,
            self.cut.at_byte,
            self.cut.file.display(),
            self.cut.reason
        )
    }
}

/// Reads a bag (any container of the module docs) and returns its steps; a bag cut short
/// gives the steps before the cut and [`BagReport::truncated`]. Errors name the file, topic, message and field: a
/// missing topic (listing the file's topics), a topic of another type, undecodable CDR, a
/// missing actuated joint, a NaN joint, an unknown tactile sensor, no TF chain.
pub fn read_bag(
    path: &Path,
    hand: &HandModel,
    options: &BagOptions,
) -> Result<(Vec<Reading>, BagReport)> {
    let names = JointNames::new(hand).renamed(options.joint_renames.clone());
    check_sensors(hand, options)?;
    let (topics, cut) = decode::decode_topics(path, &names, options)?;
    assemble(path, hand, &names, options, topics, cut)
}

/// Refuses a tactile topic for a sensor the hand lacks.
fn check_sensors(hand: &HandModel, options: &BagOptions) -> Result<()> {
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
    Ok(())
}

/// [`read_bag`] on a bag file held in memory (MCAP or db3, plain or zstd-compressed);
/// `path` names it in errors. The fuzz targets' entry.
pub fn read_bag_bytes(
    path: &Path,
    data: &[u8],
    hand: &HandModel,
    options: &BagOptions,
) -> Result<(Vec<Reading>, BagReport)> {
    let names = JointNames::new(hand).renamed(options.joint_renames.clone());
    check_sensors(hand, options)?;
    let (topics, cut) = decode::decode_with(path, &names, options, |visit| {
        container::read_bytes(path, data, visit)
    })?;
    assemble(path, hand, &names, options, topics, cut)
}

/// The steps of the decoded topics, and the cut in the report.
fn assemble(
    path: &Path,
    hand: &HandModel,
    names: &JointNames,
    options: &BagOptions,
    topics: decode::Topics,
    cut: Option<Cut>,
) -> Result<(Vec<Reading>, BagReport)> {
    let (readings, mut report) = steps::choose_steps(path, hand, names, options, topics)?;
    if let Some(cut) = cut {
        report.truncated = Some(Truncated {
            first_s: readings.first().map_or(0.0, |r| r.t),
            last_s: readings.last().map_or(0.0, |r| r.t),
            cut,
        });
    }
    Ok((readings, report))
}
