//! Fuzz target `urdf`: the bytes as a URDF file through inhand's loader, checked by
//! `fuzz/harness.rs` (no panic; what loads holds its invariants).

#![cfg_attr(feature = "libfuzzer", no_main)]

#[path = "../harness.rs"]
mod harness;

#[cfg(feature = "libfuzzer")]
libfuzzer_sys::fuzz_target!(|data: &[u8]| harness::urdf(data));

/// Without libFuzzer: replays the files (and folders of files) named on the command line.
#[cfg(not(feature = "libfuzzer"))]
fn main() {
    harness::replay_args(harness::urdf);
}
