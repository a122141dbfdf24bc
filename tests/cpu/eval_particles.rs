//! Tests: the particle count — one default (`TrackerConfig::default().particles`) for
//! `simulate`, `evaluate`, `bench --step` and the library's configurations; `evaluate
//! --particles A,B` (the particle axis: every cell at each count, the truths shared, one
//! table and heat map block per count, the count in every cell of the JSON and CSV, each
//! count's cells as a matrix of that count alone gives them, shards that merge into the
//! whole); and `inhand figures particles` (acquisition's ADD-S at lift-off against the
//! count and the step time).

use std::path::PathBuf;
use std::process::{Command, Output};

use inhand::eval::{parse_conditions, run_matrix, MatrixReport, MatrixSpec};
use inhand::filter::TrackerConfig;
use inhand::sim::SimConfig;
use serde_json::Value;

use crate::cpu::common::TIMING_KEYS;

fn asset(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// Runs `inhand ARGS` in the repository root.
fn inhand(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_inhand"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

/// Runs `inhand ARGS`, asserts it succeeded and returns its stdout.
fn stdout_of(args: &[&str]) -> String {
    let out = inhand(args);
    assert!(
        out.status.success(),
        "inhand {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The default in `inhand CMD --help`'s text of `--particles`.
fn help_default(command: &str) -> String {
    let help = stdout_of(&[command, "--help"]);
    let at = help.find("--particles <").expect("--particles in the help");
    let rest = &help[at..];
    let start = rest.find("[default: ").expect("a default") + "[default: ".len();
    let end = start + rest[start..].find(']').unwrap();
    rest[start..end].to_string()
}

#[test]
fn one_default_particle_count_for_every_command() {
    let n = TrackerConfig::default().particles;
    assert_eq!(SimConfig::default().particles, n, "simulation configs");
    assert_eq!(SimConfig::default().tracker.particles, n);
    for command in ["simulate", "evaluate"] {
        assert_eq!(help_default(command), n.to_string(), "inhand {command}");
    }
    // `bench --step` without --particles times the default count (and the weighing bench
    // keeps its sweep).
    let out = stdout_of(&[
        "bench",
        "--step",
        "--cases",
        "converged",
        "--steps",
        "1",
        "--warmup",
        "0",
        "--json",
    ]);
    let value: Value = serde_json::from_str(&out).unwrap();
    let counts: Vec<u64> = value["results"]
        .as_array()
        .unwrap_or_else(|| panic!("results in {value}"))
        .iter()
        .map(|r| r["particles"].as_u64().unwrap())
        .collect();
    assert!(
        !counts.is_empty() && counts.iter().all(|&c| c == n as u64),
        "{counts:?}"
    );
}

/// A matrix of one hand, one object, two conditions, 1 run of 1 s at `counts`.
fn spec(counts: &[usize]) -> MatrixSpec {
    MatrixSpec {
        hands: vec![asset("assets/hands/inhand_hand/inhand_hand.urdf")],
        objects: vec![asset("assets/objects/bottle.obj")],
        conditions: parse_conditions("perfect,init-error").unwrap(),
        base: SimConfig {
            runs: 1,
            seconds: 1.0,
            particles: counts[0],
            ..SimConfig::default()
        },
        particles: counts.to_vec(),
    }
}

/// A cell's JSON without its timing keys.
fn cell_json(report: &MatrixReport, k: usize) -> Value {
    let mut v = serde_json::to_value(&report.cells[k]).unwrap();
    for key in TIMING_KEYS {
        v.as_object_mut().unwrap().remove(key);
    }
    v
}

#[test]
fn a_particle_axis_runs_every_cell_at_each_count_on_shared_truths() {
    let report = run_matrix(&spec(&[20, 80]), &|_, _| {}).unwrap();
    assert_eq!(report.cells.len(), 4);
    assert_eq!(
        report.truths, 1,
        "the counts share the conditions' one truth"
    );
    assert_eq!(report.particle_counts, vec![20, 80]);
    let counts: Vec<usize> = report.cells.iter().map(|c| c.particles).collect();
    assert_eq!(counts, vec![20, 20, 80, 80], "count-major");
    // Each count's cells are those of a matrix of that count alone.
    for (k, n) in [(0, 20), (2, 80)] {
        let alone = run_matrix(&spec(&[n]), &|_, _| {}).unwrap();
        for c in 0..2 {
            assert_eq!(
                cell_json(&report, k + c),
                cell_json(&alone, c),
                "{n} particles"
            );
        }
        assert!(
            alone.by_particles.is_empty(),
            "no axis, no per-count summary"
        );
    }
    // The count is applied: the same cell at 20 and 80 particles differs.
    assert_ne!(
        report.cells[1].figures.mean.tracker.add_s_mm,
        report.cells[3].figures.mean.tracker.add_s_mm
    );
    // One summary, one table per count.
    assert_eq!(report.by_particles.len(), 2);
    for (summary, n) in report.by_particles.iter().zip([20, 80]) {
        assert_eq!((summary.particles, summary.cells), (n, 2));
        assert_eq!(summary.median_ratio, report.of_count(n).median_ratio);
    }
    let table = report.table();
    for n in [20, 80] {
        assert!(table.contains(&format!("== {n} particles ==")), "{table}");
        assert!(
            table.contains(&format!("1 runs each, 1 s, {n} particles")),
            "{table}"
        );
    }
    assert!(table.contains("particle axis"), "{table}");
    // The CSV and JSON carry the count per cell; the JSON reads back into the same report.
    let csv = report.csv();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "particles").unwrap();
    let per_row: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap())
        .collect();
    assert_eq!(per_row, vec!["20", "20", "80", "80"]);
    let text = serde_json::to_string(&report).unwrap();
    let back: MatrixReport = serde_json::from_str(&text).unwrap();
    assert_eq!(back.table(), report.table());
    assert_eq!(back.csv(), csv);
    assert_eq!(back.by_particles, report.by_particles);
}

#[test]
fn a_count_given_twice_is_refused() {
    let e = run_matrix(&spec(&[20, 30, 20]), &|_, _| {}).unwrap_err();
    assert!(e.to_string().contains("20 is given twice"), "{e}");
}

/// The CLI matrix of the shard test: two objects (two truths), two counts.
const AXIS: &[&str] = &[
    "evaluate",
    "--hands",
    "assets/hands/inhand_hand/inhand_hand.urdf",
    "--objects",
    "assets/objects/bottle.obj,assets/objects/box.obj",
    "--conditions",
    "perfect",
    "--runs",
    "1",
    "--seconds",
    "1",
    "--particles",
    "20,40",
];

/// `value` without its timing fields, anywhere.
fn without_timing(value: &Value) -> Value {
    match value {
        Value::Object(map) => Value::Object(
            map.iter()
                .filter(|(k, _)| !TIMING_KEYS.contains(&k.as_str()))
                .map(|(k, v)| (k.clone(), without_timing(v)))
                .collect(),
        ),
        Value::Array(items) => Value::Array(items.iter().map(without_timing).collect()),
        other => other.clone(),
    }
}

#[test]
fn shards_of_a_particle_axis_merge_into_the_whole() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("eval_particles");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let with = |more: &[&str]| -> String {
        let mut args = AXIS.to_vec();
        args.extend_from_slice(more);
        stdout_of(&args)
    };
    let plot = dir.join("whole.png");
    let whole = with(&["--json", "--plot", plot.to_str().unwrap()]);
    let mut files = Vec::new();
    for k in 0..2 {
        let path = dir.join(format!("s{k}.json"));
        std::fs::write(&path, with(&["--json", "--shard", &format!("{k}/2")])).unwrap();
        let shard: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        // A shard holds one object's truth, with its cells at both counts.
        let held: Vec<u64> = shard["cells"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["particles"].as_u64().unwrap())
            .collect();
        assert_eq!(held, vec![20, 40], "shard {k}");
        assert_eq!(
            shard["shard"]["matrix"]["particles"],
            serde_json::json!([20, 40])
        );
        files.push(path.display().to_string());
    }
    let mut args = vec!["evaluate", "merge", "--json"];
    args.extend(files.iter().map(String::as_str));
    let merged: Value = serde_json::from_str(&stdout_of(&args)).unwrap();
    let whole: Value = serde_json::from_str(&whole).unwrap();
    assert_eq!(without_timing(&merged), without_timing(&whole));
    assert_eq!(whole["particle_counts"], serde_json::json!([20, 40]));
    assert_eq!(whole["by_particles"].as_array().unwrap().len(), 2);
    // The heat map has one block per count: twice the height of one count's.
    let one = dir.join("one.png");
    stdout_of(&[
        "evaluate",
        "--hands",
        AXIS[2],
        "--objects",
        AXIS[4],
        "--conditions",
        "perfect",
        "--runs",
        "1",
        "--seconds",
        "1",
        "--particles",
        "20",
        "--plot",
        one.to_str().unwrap(),
    ]);
    let (h_axis, h_one) = (png_height(&plot), png_height(&one));
    assert_eq!(h_axis, 2 * h_one, "two blocks");
}

fn png_height(path: &std::path::Path) -> u32 {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    decoder.read_info().unwrap().info().height
}

#[test]
fn figures_particles_draws_lift_off_against_count_and_step_time() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("figures_particles");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("particles.png");
    let _ = std::fs::remove_file(&out);
    let text = stdout_of(&[
        "figures",
        "particles",
        "--hands",
        "assets/hands/inhand_hand/inhand_hand.urdf",
        "--objects",
        "assets/objects/bottle.obj",
        "--particles",
        "10,30",
        "--runs",
        "1",
        "--seconds",
        "8",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let points: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(points.len(), 2, "{text}");
    for (p, n) in points.iter().zip([10, 30]) {
        assert_eq!(p["particles"], n);
        assert_eq!(p["pair"], "inhand_hand / bottle.obj");
        let lifted = p["lift_off_mm"].as_array().unwrap().len() as u64;
        assert_eq!(lifted + p["runs_without_lift_off"].as_u64().unwrap(), 1);
        assert!(p["median_step_seconds"].as_f64().unwrap() > 0.0, "{p}");
    }
    // The no-filter baseline does not depend on the count; the same truth is shared.
    assert_eq!(
        points[0]["no_filter_lift_off_mm"],
        points[1]["no_filter_lift_off_mm"]
    );
    assert!(png_height(&out) > 0);
    // A hand without its object is refused before any run.
    let refused = inhand(&[
        "figures",
        "particles",
        "--objects",
        "assets/objects/bottle.obj",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!refused.status.success());
    let e = String::from_utf8_lossy(&refused.stderr);
    assert!(e.contains("one object per hand"), "{e}");
}
