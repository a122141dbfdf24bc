//! Fuzz target `tracker_config`: the bytes as a JSON tracker configuration; one that
//! validates must step a tracker (bundled hand and box) with finite estimates
//! (`fuzz/harness.rs`).

#![cfg_attr(feature = "libfuzzer", no_main)]

#[path = "../harness.rs"]
mod harness;

/// The repository, where the bundled hand and box are.
fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[cfg(feature = "libfuzzer")]
libfuzzer_sys::fuzz_target!(|data: &[u8]| harness::tracker_config(data, &root()));

/// Without libFuzzer: replays the files (and folders of files) named on the command line.
#[cfg(not(feature = "libfuzzer"))]
fn main() {
    harness::replay_args(|data| harness::tracker_config(data, &root()));
}
