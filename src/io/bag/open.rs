//! Opening a bag by its path: a rosbag2 directory ([`super::rosbag2_dir`]) or one bag file
//! ([`super::container`]), told by content ([`super::sniff`]).

use std::path::Path;

use super::message::{Cut, Visit};
use super::sniff::InputFormat;
use crate::{Error, Result};

/// Reads every message of the bag at `path` (any layout of the module docs) in order,
/// calling `visit` on each; returns where the bag was cut, if it was.
pub fn read_messages(path: &Path, visit: &mut Visit<'_>) -> Result<Option<Cut>> {
    let format = super::sniff::input_format(path)?;
    match format {
        InputFormat::Rosbag2Dir => super::rosbag2_dir::read_dir(path, visit),
        InputFormat::BagFile { .. } => super::container::read_file(path, visit),
        InputFormat::JsonLines => Err(Error::invalid(
            path.display().to_string(),
            "is JSON lines, not a ROS 2 bag (leave out --format mcap)",
        )),
    }
}
