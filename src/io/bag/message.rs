//! One message of a bag whatever its container, and where a bag file was cut short: what
//! the containers ([`super::container`], [`super::sqlite3`], [`super::rosbag2_dir`]) deliver
//! to the decoder.

use std::path::PathBuf;

use crate::Result;

/// One message of a bag, whatever its container.
pub struct RawMessage<'a> {
    /// The topic.
    pub topic: &'a str,
    /// The ROS type name (`sensor_msgs/msg/JointState`): MCAP's schema name, a db3's
    /// `topics.type`.
    pub type_name: &'a str,
    /// The serialization (`cdr`).
    pub encoding: &'a str,
    /// The serialized message (possibly zstd-compressed: rosbag2's message compression).
    pub data: &'a [u8],
    /// Receive (log) time, nanoseconds since the Unix epoch.
    pub log_time: u64,
}

/// Where a bag file ended before its end: the messages before the cut were read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cut {
    /// The file that ends early.
    pub file: PathBuf,
    /// Its length, bytes: where it was cut.
    pub at_byte: u64,
    /// What the reader found there.
    pub reason: String,
}

/// Called with every message in container order.
pub type Visit<'v> = dyn FnMut(&RawMessage<'_>) -> Result<()> + 'v;
