//! Shared helpers for the CPU tests.

use std::ffi::OsStr;
use std::path::Path;

/// Runs `inhand ARGS` in the repository root (where the bundled assets' relative paths
/// resolve), fails the test with its stderr if it did not succeed, and returns its stdout
/// parsed as the `--json` object.
pub fn inhand_json<I, S>(args: I) -> serde_json::Value
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_inhand"))
        .args(args)
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The fields of `simulate --json` and `evaluate --json` that measure time, not behaviour:
/// what the comparisons of two runs (fixtures, shards against the whole) leave out.
pub const TIMING_KEYS: [&str; 5] = [
    "steps_per_second",
    "real_time_factor",
    "min_real_time_factor",
    "wall_seconds",
    "truth_seconds",
];
