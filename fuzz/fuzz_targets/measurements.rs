//! Fuzz target `measurements`: the bytes as JSON-lines measurement input of `inhand track`,
//! decoded line by line for the bundled hand; whatever decodes holds the documented
//! invariants and every error names its line (`fuzz/harness.rs`).

#![cfg_attr(feature = "libfuzzer", no_main)]

#[path = "../harness.rs"]
mod harness;

/// The repository, where the bundled hand is.
fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[cfg(feature = "libfuzzer")]
libfuzzer_sys::fuzz_target!(|data: &[u8]| harness::measurements(data, &root()));

/// Without libFuzzer: replays the files (and folders of files) named on the command line.
#[cfg(not(feature = "libfuzzer"))]
fn main() {
    harness::replay_args(|data| harness::measurements(data, &root()));
}
