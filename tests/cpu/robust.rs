//! Tests: hostile input (issue 16). Each test is named after the defect it guards against:
//! special and oversized files, deeply nested or out-of-range URDFs, concave and non-planar
//! OBJ faces, self-intersecting meshes, configurations that would break later steps, the
//! plausibility flag of a lost tracker, absurd simulation flags, output paths, memory
//! estimates, and the crash corpus the fuzz targets found (`tests/fuzz_corpus/`).

mod files;
mod fuzz_corpus;
mod meshes;
mod outputs;
mod simulate;
mod tracker;
mod urdf;

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh, empty folder for one test.
pub fn temp_dir(tag: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("inhand_robust_{}_{tag}_{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The `inhand` binary with `args`: (exit code, stdout, stderr).
pub fn inhand(args: &[&str]) -> (Option<i32>, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_inhand"))
        .args(args)
        .output()
        .expect("the inhand binary runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
