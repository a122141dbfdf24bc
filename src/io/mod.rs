//! Recorded and streamed data in and out: ROS 2 bags (MCAP, CDR), JSON lines, and the 3-D
//! recording of a tracked run in Foxglove's schemas. The tracker never sees a file format:
//! every input becomes [`Reading`]s, whose [`Reading::measurement`] the tracker steps on.
//!
//! - [`time`]: nanosecond stamps <-> the tracker's seconds, exact both ways (the crate's
//!   [`crate::time`], a floor below both `io` and `sim`, re-exported here);
//! - [`cdr`], [`ros`]: the CDR codec and the ROS 2 messages;
//! - [`tf`]: the TF buffer (static and dynamic transforms, chains, slerp);
//! - [`reading`]: the common input form, joints matched by name;
//! - [`bag`]: ROS 2 bag input (MCAP, rosbag2 directories, sqlite3, zstd); [`jsonl`]:
//!   JSON-lines input;
//! - [`replay`]: the loop from readings to the tracker to the sinks;
//! - [`sink`]: the JSON-lines output; [`scene`], [`rosbag2_out`], [`foxglove`]: the MCAP
//!   output (a ROS 2 bag and a Foxglove scene beside it);
//! - [`record`]: a simulated run written as a ROS 2 bag or JSON lines.
//!
//! Tests: `tests/cpu/io/`.

pub mod bag;
pub mod cdr;
pub mod foxglove;
pub mod jsonl;
pub mod reading;
pub mod record;
pub mod replay;
pub mod ros;
pub mod rosbag2_out;
pub mod scene;
pub mod sink;
pub mod tf;
pub use crate::time;

pub use bag::{input_format, read_bag, BagOptions, BagReport, InputFormat};
pub use jsonl::{JsonLinesDecoder, JsonLinesOptions};
pub use reading::Reading;
pub use replay::{track_readings, track_stream, OnError, RunSummary};
pub use sink::{EstimateSink, JsonLinesSink};
