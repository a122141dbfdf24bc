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
