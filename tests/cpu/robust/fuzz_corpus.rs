//! The fuzz targets' regression corpus: every input under `tests/fuzz_corpus/<target>/` (the
//! crashes and slow inputs the fuzzers found, and seeds of each defect of issue 16) runs
//! through the same checks as the fuzz target (`fuzz/harness.rs`).

use std::path::Path;

#[path = "../../../fuzz/harness.rs"]
mod harness;

fn replay(target: &str, check: impl Fn(&[u8])) {
    let dir = Path::new("tests/fuzz_corpus").join(target);
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check(&data)));
        assert!(result.is_ok(), "{} fails its fuzz check", path.display());
        count += 1;
    }
    assert!(count > 0, "no inputs in {}", dir.display());
}

#[test]
fn obj_fuzz_corpus_replays_without_a_crash() {
    replay("obj", harness::obj);
}

#[test]
fn stl_fuzz_corpus_replays_without_a_crash() {
    replay("stl", harness::stl);
}

#[test]
fn urdf_fuzz_corpus_replays_without_a_crash() {
    replay("urdf", harness::urdf);
}

#[test]
fn tracker_config_fuzz_corpus_replays_without_a_crash() {
    replay("tracker_config", |d| {
        harness::tracker_config(d, Path::new(env!("CARGO_MANIFEST_DIR")))
    });
}

#[test]
fn measurements_fuzz_corpus_replays_without_a_crash() {
    replay("measurements", |d| {
        harness::measurements(d, Path::new(env!("CARGO_MANIFEST_DIR")))
    });
}

#[test]
fn mcap_fuzz_corpus_replays_without_a_crash() {
    replay("mcap", |d| {
        harness::mcap(d, Path::new(env!("CARGO_MANIFEST_DIR")))
    });
}

#[test]
fn rosbag2_fuzz_corpus_replays_without_a_crash() {
    replay("rosbag2", |d| {
        harness::rosbag2(d, Path::new(env!("CARGO_MANIFEST_DIR")))
    });
}

#[test]
fn sqlite3_fuzz_corpus_replays_without_a_crash() {
    replay("sqlite3", |d| {
        harness::sqlite3(d, Path::new(env!("CARGO_MANIFEST_DIR")))
    });
}
