//! Tests: the outputs of `simulate --json`, `evaluate --json` / `--csv`, `simulate --record`
//! and `track` equal fixtures recorded from main before the restructuring of issue 21
//! (0a9b53d), in every field but the timing ones, with one and with two threads.
//!
//! These are the project's behaviour fixtures: a change meant to change no behaviour keeps
//! them equal. A change that changes behaviour on purpose re-records them with
//! `INHAND_BLESS=1 cargo test --release --test cpu unchanged` and says why in its note.
//!
//! Timing fields (`steps_per_second`, `real_time_factor`, `min_real_time_factor`,
//! `wall_seconds`, `truth_seconds`) differ from run to run and are left out of the
//! comparison; so is the thread count inside a backend's name (`cpu-fast (2 threads)`).

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

use crate::cpu::common::TIMING_KEYS;

/// The thread counts every command is run with (`RAYON_NUM_THREADS`).
const THREADS: [usize; 2] = [1, 2];

const HAND: &str = "assets/hands/inhand_hand/inhand_hand.urdf";
const BOTTLE: &str = "assets/objects/bottle.obj";

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn fixture(name: &str) -> PathBuf {
    root().join("tests/fixtures/unchanged").join(name)
}

fn blessing() -> bool {
    std::env::var("INHAND_BLESS").is_ok_and(|v| v == "1")
}

/// A fresh scratch directory under the target dir.
fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("unchanged")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the binary with `threads` rayon threads in the repository root; asserts success and
/// returns stdout.
fn inhand(args: &[&str], threads: usize, dir: &Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_inhand"))
        .args(args)
        .current_dir(dir)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .output()
        .expect("the inhand binary runs");
    assert!(
        out.status.success(),
        "inhand {} failed: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("stdout is UTF-8")
}

/// `value` without its timing fields, with thread counts cut out of backend names.
fn without_timing(value: &Value) -> Value {
    match value {
        Value::Object(map) => Value::Object(
            map.iter()
                .filter(|(k, _)| !TIMING_KEYS.contains(&k.as_str()))
                .map(|(k, v)| (k.clone(), without_timing(v)))
                .collect(),
        ),
        Value::Array(items) => Value::Array(items.iter().map(without_timing).collect()),
        Value::String(s) => Value::String(without_thread_count(s)),
        other => other.clone(),
    }
}

/// `cpu-fast (2 threads)` -> `cpu-fast`.
fn without_thread_count(s: &str) -> String {
    match s.find(" threads)") {
        Some(end) => match s[..end].rfind(" (") {
            Some(start) if s[start + 2..end].chars().all(|c| c.is_ascii_digit()) => {
                format!("{}{}", &s[..start], &s[end + " threads)".len()..])
            }
            _ => s.to_string(),
        },
        None => s.to_string(),
    }
}

/// The paths (JSON pointers) at which `a` and `b` differ, at most `limit` of them.
fn differences(a: &Value, b: &Value, at: &str, limit: usize, out: &mut Vec<String>) {
    if out.len() >= limit {
        return;
    }
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for key in x.keys().chain(y.keys().filter(|k| !x.contains_key(*k))) {
                match (x.get(key), y.get(key)) {
                    (Some(u), Some(v)) => differences(u, v, &format!("{at}/{key}"), limit, out),
                    (u, v) => out.push(format!("{at}/{key}: {u:?} vs {v:?}")),
                }
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                differences(u, v, &format!("{at}/{i}"), limit, out);
            }
        }
        _ if a == b => {}
        _ => out.push(format!("{at}: {a} vs {b}")),
    }
}

/// Asserts that `got` (one JSON document) equals the fixture `name` but for timing, or
/// re-records the fixture under `INHAND_BLESS=1`.
fn assert_json_fixture(name: &str, got: &str, context: &str) {
    let path = fixture(name);
    if blessing() {
        std::fs::write(&path, got).unwrap();
        return;
    }
    let want: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap())
        .unwrap_or_else(|e| panic!("fixture {}: {e}", path.display()));
    let got: Value = serde_json::from_str(got).expect("the output is one JSON document");
    let mut diffs = Vec::new();
    differences(
        &without_timing(&want),
        &without_timing(&got),
        "",
        20,
        &mut diffs,
    );
    assert!(
        diffs.is_empty(),
        "{context}: differs from {} at:\n{}",
        path.display(),
        diffs.join("\n")
    );
}

/// Asserts that JSON lines `got` equal the fixture `name` line by line but for timing.
fn assert_lines_fixture(name: &str, got: &str, context: &str) {
    let path = fixture(name);
    if blessing() {
        std::fs::write(&path, got).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&path).unwrap();
    let (want, got): (Vec<&str>, Vec<&str>) = (want.lines().collect(), got.lines().collect());
    assert_eq!(want.len(), got.len(), "{context}: line count");
    for (i, (w, g)) in want.iter().zip(&got).enumerate() {
        let (w, g): (Value, Value) = (
            serde_json::from_str(w).unwrap(),
            serde_json::from_str(g).unwrap(),
        );
        let mut diffs = Vec::new();
        differences(&without_timing(&w), &without_timing(&g), "", 10, &mut diffs);
        assert!(
            diffs.is_empty(),
            "{context}: line {} differs from {}:\n{}",
            i + 1,
            path.display(),
            diffs.join("\n")
        );
    }
}

/// Runs `simulate` with `flags` (plus `--json`) at every thread count against fixture `name`.
fn check_simulate(name: &str, flags: &[&str]) {
    let mut args = vec!["simulate", "--json"];
    args.extend_from_slice(flags);
    for threads in THREADS {
        let out = inhand(&args, threads, root());
        assert_json_fixture(
            name,
            &out,
            &format!("{threads} threads: {}", args.join(" ")),
        );
        if blessing() {
            return;
        }
    }
}

const BASE: [&str; 6] = ["--runs", "2", "--seconds", "5", "--particles", "100"];

#[test]
fn unchanged_simulate_default() {
    check_simulate("simulate_default.json", &BASE);
}

#[test]
fn unchanged_simulate_faults() {
    let mut flags = BASE.to_vec();
    flags.extend([
        "--joint-noise-deg",
        "1",
        "--joint-bias-deg",
        "2",
        "--tactile-flip",
        "0.05",
        "--dropouts",
        "0.1",
    ]);
    check_simulate("simulate_faults.json", &flags);
}

#[test]
fn unchanged_simulate_grasp_failure() {
    let mut flags = BASE.to_vec();
    flags.extend(["--scenario", "grasp-failure"]);
    check_simulate("simulate_grasp_failure.json", &flags);
}

#[test]
fn unchanged_simulate_acquire() {
    check_simulate(
        "simulate_acquire.json",
        &[
            "--scenario",
            "acquire",
            "--runs",
            "1",
            "--seconds",
            "8",
            "--particles",
            "50",
        ],
    );
}

/// The CSV without its timing column.
fn csv_without_timing(csv: &str) -> Vec<Vec<String>> {
    let rows: Vec<Vec<String>> = csv
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let timing: Vec<usize> = rows[0]
        .iter()
        .enumerate()
        .filter(|(_, h)| TIMING_KEYS.contains(&h.as_str()))
        .map(|(i, _)| i)
        .collect();
    rows.into_iter()
        .map(|r| {
            r.into_iter()
                .enumerate()
                .filter(|(i, _)| !timing.contains(i))
                .map(|(_, c)| c)
                .collect()
        })
        .collect()
}

#[test]
fn unchanged_evaluate_small_matrix() {
    let dir = scratch("evaluate");
    let csv = dir.join("cells.csv");
    let objects = format!("{BOTTLE},assets/objects/box.obj");
    let args = [
        "evaluate",
        "--hands",
        HAND,
        "--objects",
        &objects,
        "--conditions",
        "perfect,wide-init,acquire",
        "--runs",
        "1",
        "--seconds",
        "5",
        "--particles",
        "50",
        "--json",
        "--csv",
        csv.to_str().unwrap(),
    ];
    for threads in THREADS {
        let out = inhand(&args, threads, root());
        let context = format!("{threads} threads: {}", args.join(" "));
        assert_json_fixture("evaluate_small.json", &out, &context);
        let got = std::fs::read_to_string(&csv).unwrap();
        if blessing() {
            std::fs::write(fixture("evaluate_small.csv"), got).unwrap();
            return;
        }
        let want = std::fs::read_to_string(fixture("evaluate_small.csv")).unwrap();
        assert_eq!(
            csv_without_timing(&want),
            csv_without_timing(&got),
            "{context}: CSV"
        );
    }
}

/// The recording flags of the committed `run.mcap` / `run.jsonl`.
const RECORD: [&str; 7] = [
    "--seconds",
    "2",
    "--particles",
    "30",
    "--joint-bias-deg",
    "1",
    "--tactile-flip",
];

#[test]
fn unchanged_record_and_track() {
    let dir = scratch("track");
    for threads in THREADS {
        // The recording itself: byte for byte (it holds no time of day).
        for name in ["run.mcap", "run.jsonl"] {
            let mut args = vec!["simulate"];
            args.extend_from_slice(&RECORD);
            args.extend(["0.05", "--record", name]);
            inhand(&args, threads, &dir);
            if !blessing() {
                for file in [name, "run.tracker.json"] {
                    let same = std::fs::read(dir.join(file)).unwrap()
                        == std::fs::read(fixture(file)).unwrap();
                    assert!(same, "{threads} threads: {file} differs from its fixture");
                }
            } else {
                for file in [name, "run.tracker.json"] {
                    std::fs::copy(dir.join(file), fixture(file)).unwrap();
                }
            }
        }
        // `track` over the committed recordings (the replay command `simulate` prints).
        let hand = root().join(HAND);
        let object = root().join(BOTTLE);
        let config = fixture("run.tracker.json");
        for (input, extra, estimates) in [
            (
                "run.mcap",
                &["--tactile-prefix", "/tactile", "--world-frame", "world"][..],
                "track_mcap.jsonl",
            ),
            ("run.jsonl", &[][..], "track_jsonl.jsonl"),
        ] {
            let input = fixture(input);
            let mut args = vec![
                "track",
                "--hand",
                hand.to_str().unwrap(),
                "--object",
                object.to_str().unwrap(),
                "--input",
                input.to_str().unwrap(),
                "--config",
                config.to_str().unwrap(),
                "--sensors",
                "skin",
                "--rate",
                "0",
                "--output",
                "-",
            ];
            args.extend_from_slice(extra);
            let out = inhand(&args, threads, &dir);
            assert_lines_fixture(
                estimates,
                &out,
                &format!("{threads} threads: track {input:?}"),
            );
        }
        if blessing() {
            return;
        }
    }
}

/// The comparison itself can fail: a changed figure is found, a changed timing field is not.
#[test]
fn unchanged_comparison_finds_a_changed_figure() {
    let text = std::fs::read_to_string(fixture("simulate_default.json")).unwrap();
    let want: Value = serde_json::from_str(&text).unwrap();
    let mut changed = want.clone();
    let add_s = changed["add_s_mm"].as_f64().unwrap();
    changed["add_s_mm"] = Value::from(add_s + 1e-6);
    let mut diffs = Vec::new();
    differences(
        &without_timing(&want),
        &without_timing(&changed),
        "",
        5,
        &mut diffs,
    );
    assert_eq!(diffs.len(), 1, "{diffs:?}");
    assert!(diffs[0].starts_with("/add_s_mm"), "{diffs:?}");

    let mut timing = want.clone();
    timing["steps_per_second"] = Value::from(1.0);
    timing["per_run"][0]["steps_per_second"] = Value::from(2.0);
    diffs.clear();
    differences(
        &without_timing(&want),
        &without_timing(&timing),
        "",
        5,
        &mut diffs,
    );
    assert!(diffs.is_empty(), "{diffs:?}");

    let mut renamed = want.clone();
    let value = renamed
        .as_object_mut()
        .unwrap()
        .remove("final_add_s_mm")
        .unwrap();
    renamed["final_add_s"] = value;
    diffs.clear();
    differences(
        &without_timing(&want),
        &without_timing(&renamed),
        "",
        5,
        &mut diffs,
    );
    assert_eq!(
        diffs.len(),
        2,
        "a renamed key is two differences: {diffs:?}"
    );
    assert_eq!(without_thread_count("cpu-fast (2 threads)"), "cpu-fast");
    assert_eq!(without_thread_count("gpu (llvmpipe)"), "gpu (llvmpipe)");
}
