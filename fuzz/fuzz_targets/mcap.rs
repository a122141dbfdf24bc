//! Fuzz target `mcap`: the bytes as an MCAP bag file (the format told by content) through inhand's bag reader, from memory, checked by `fuzz/harness.rs` (no panic; what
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
libfuzzer_sys::fuzz_target!(|data: &[u8]| harness::mcap(data, root()));

/// Without libFuzzer: replays the files (and folders of files) named on the command line.
#[cfg(not(feature = "libfuzzer"))]
fn main() {
    harness::replay_args(|data| harness::mcap(data, root()));
}
