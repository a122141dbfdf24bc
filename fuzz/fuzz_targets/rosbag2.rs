//! Fuzz target `rosbag2`: the bytes as a rosbag2 directory's `metadata.yaml` (beside fixed split files) through inhand's bag reader, checked by `fuzz/harness.rs` (no panic; what
//! reads holds its invariants).

#![cfg_attr(feature = "libfuzzer", no_main)]

use std::path::Path;

#[path = "../harness.rs"]
mod harness;

/// The repository (for the bundled hand and the fixtures).
fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

#[cfg(feature = "libfuzzer")]
libfuzzer_sys::fuzz_target!(|data: &[u8]| harness::rosbag2(data, root()));

/// Without libFuzzer: replays the files (and folders of files) named on the command line.
#[cfg(not(feature = "libfuzzer"))]
fn main() {
    harness::replay_args(|data| harness::rosbag2(data, root()));
}
