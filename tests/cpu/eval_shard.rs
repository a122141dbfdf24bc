//! Tests: `inhand evaluate --shard K/N` and `inhand evaluate merge` — `K/N` parsed and its
//! errors, the split keeps every truth (and so every cell) whole in one shard and is the same
//! every time, a report's JSON reads back into the same report, and three shards of a small
//! matrix merge into the unsharded run's JSON, table, CSV and heat map (timing aside), while
//! missing, overlapping, mismatched, edited and unsharded files are refused by name.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use inhand::eval::physics::{DropJudgement, PhysicsCell, TruthFidelity};
use inhand::eval::shard::assign;
use inhand::eval::{CellResult, Condition, MatrixReport, MatrixSpec, Shard, ShardPlan};
use inhand::sim::figures::Aggregate;
use inhand::sim::{Scenario, SimConfig};
use serde_json::Value;

use crate::cpu::common::TIMING_KEYS;

/// The small matrix of the end-to-end tests: one hand, three objects (three truths, one per
/// object: `perfect` and `joint-noise` share theirs), 1 run of 1 s, 30 particles.
const MATRIX: &[&str] = &[
    "evaluate",
    "--hands",
    "assets/hands/inhand_hand/inhand_hand.urdf",
    "--objects",
    "assets/objects/bottle.obj,assets/objects/box.obj,assets/objects/cup.obj",
    "--conditions",
    "perfect,joint-noise",
    "--runs",
    "1",
    "--seconds",
    "1",
    "--particles",
    "30",
];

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

/// Runs `inhand ARGS`, asserts it failed and returns its stderr.
fn refusal(args: &[&str]) -> String {
    let out = inhand(args);
    assert!(
        !out.status.success(),
        "inhand {} should fail: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8(out.stderr).unwrap()
}

/// `MATRIX` with `more` after it.
fn matrix_with(more: &[&str]) -> Vec<String> {
    MATRIX.iter().chain(more).map(|s| s.to_string()).collect()
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn shard_parses_k_of_n_and_refuses_the_rest() {
    for (text, index, count) in [("0/1", 0, 1), ("2/3", 2, 3), ("9/10", 9, 10)] {
        let shard: Shard = text.parse().unwrap();
        assert_eq!((shard.index, shard.count), (index, count), "{text}");
        assert_eq!(shard.to_string(), text);
    }
    let error = |text: &str| text.parse::<Shard>().unwrap_err().to_string();
    for malformed in [
        "", "3", "1/", "/3", "a/3", "1/b", "-1/3", "+1/3", " 1/3", "1/3/4",
    ] {
        let e = error(malformed);
        assert!(e.contains("is not K/N"), "{malformed:?}: {e}");
        assert!(e.starts_with("--shard"), "{e}");
    }
    let e = error("0/0");
    assert!(e.contains("N is 0"), "{e}");
    for (text, k) in [("3/3", "K = 3"), ("7/2", "K = 7")] {
        let e = error(text);
        assert!(e.contains(k) && e.contains("not below"), "{e}");
    }
    assert!(error("3/3").contains("--array=0-2"), "{}", error("3/3"));
    // The command line refuses it before anything runs, with the same words.
    let err = refusal(&strs(&matrix_with(&["--shard", "3/3"])));
    assert!(
        err.contains("--shard: '3/3': K = 3 is not below N = 3"),
        "{err}"
    );
    let err = refusal(&strs(&matrix_with(&["--shard", "0/3", "--plot", "x.png"])));
    assert!(err.contains("inhand evaluate merge"), "{err}");
}

#[test]
fn assign_balances_whole_truths_largest_first() {
    let costs = [50, 10, 40, 30, 30, 20, 20, 5];
    for count in 1..=9 {
        let shard_of = assign(&costs, count);
        assert_eq!(shard_of, assign(&costs, count), "deterministic");
        assert!(shard_of.iter().all(|&s| s < count));
        let mut load = vec![0u64; count];
        for (t, &s) in shard_of.iter().enumerate() {
            load[s] += costs[t];
        }
        // Each truth goes to the least loaded shard: no two shards differ by more than the
        // largest truth (and with at least as many truths as shards, none is empty).
        let (max, min) = (*load.iter().max().unwrap(), *load.iter().min().unwrap());
        assert!(max - min <= 50, "{count} shards: {load:?}");
        if count <= costs.len() {
            assert!(min > 0, "{count} shards: {load:?}");
        }
    }
    // Largest first: the two largest truths go to different shards.
    let two = assign(&costs, 2);
    assert_ne!(two[0], two[2]);
}

/// The default matrix's shape (2 hands x 5 objects x every default condition, 3 runs): the
/// files are not read by the plan.
fn default_spec() -> MatrixSpec {
    MatrixSpec {
        hands: vec![PathBuf::from("a.urdf"), PathBuf::from("b.urdf")],
        objects: (0..5).map(|i| PathBuf::from(format!("o{i}.obj"))).collect(),
        conditions: Condition::all(),
        base: SimConfig {
            runs: 3,
            ..SimConfig::default()
        },
    }
}

#[test]
fn the_split_keeps_every_truth_whole_in_one_shard_and_is_deterministic() {
    let spec = default_spec();
    let conditions = spec.conditions.len();
    // The truths, from the configurations' own keys: cell index -> (hand, object, key).
    let mut keys = Vec::new();
    for hand in 0..spec.hands.len() {
        for object in 0..spec.objects.len() {
            for condition in &spec.conditions {
                keys.push((hand, object, condition.apply(&spec.base).truth_key()));
            }
        }
    }
    let distinct: std::collections::BTreeSet<_> = keys.iter().collect();
    for count in [1, 2, 3, 7, 90, 200] {
        let plan = ShardPlan::new(&spec, count).unwrap();
        assert_eq!(plan, ShardPlan::new(&spec, count).unwrap(), "deterministic");
        assert_eq!(
            plan.shard_of_truth.len(),
            distinct.len(),
            "one truth per key"
        );
        let mut shard_of_cell = vec![None; keys.len()];
        for k in 0..count {
            for c in plan.cells_of(k) {
                assert!(shard_of_cell[c].is_none(), "cell {c} in two shards");
                shard_of_cell[c] = Some(k);
            }
        }
        let shard_of_cell: Vec<usize> = shard_of_cell
            .into_iter()
            .map(|s| s.expect("every cell in a shard"))
            .collect();
        let mut shard_of_key = BTreeMap::new();
        for (c, key) in keys.iter().enumerate() {
            let first = *shard_of_key.entry(key).or_insert(shard_of_cell[c]);
            assert_eq!(
                first, shard_of_cell[c],
                "{count} shards: a truth split: {key:?}"
            );
        }
        let busy = (0..count).filter(|&k| !plan.cells_of(k).is_empty()).count();
        assert_eq!(busy, count.min(distinct.len()), "{count} shards");
    }
    // A physics scenario's three cells (alone, with noise, with bias) share its truths.
    let plan = ShardPlan::new(&spec, 7).unwrap();
    let column = |name: &str| spec.conditions.iter().position(|c| c.name == name).unwrap();
    for cell in 0..keys.len() / conditions {
        let truth = |name: &str| plan.truth_of_cell[cell * conditions + column(name)];
        assert_eq!(truth("slip"), truth("slip+joint-noise"));
        assert_eq!(truth("slip"), truth("slip+joint-bias"));
        assert_ne!(truth("slip"), truth("drop"));
        assert_eq!(truth("perfect"), truth("joint-bias"));
    }
}

/// A cell with every figure the JSON has set to its own value; a physics cell of
/// `condition`'s scenario when `physics`.
fn full_cell(condition: &str, physics: bool, seed: f32) -> CellResult {
    let mut figures = Aggregate::default();
    let m = &mut figures.mean;
    m.tracker.add_s_mm = 1.1 + seed;
    m.tracker.rms_position_mm = 1.3 + seed;
    m.tracker.rms_rotation_deg = 0.7 + seed;
    m.tracker.convergence_s = Some(0.25 + seed);
    m.baseline_static.add_s_mm = 3.3 + seed;
    m.baseline_static.rms_position_mm = 2.9 + seed;
    m.baseline_static.rms_rotation_deg = 1.9 + seed;
    m.baseline_palm.add_s_mm = 2.2 + seed;
    m.flags.anomaly_steps = 4;
    m.flags.false_alarm_steps = 1;
    m.flags.acquiring_steps = 6;
    m.steps_per_second = 123.4;
    figures.std.add_s_mm = 0.1 / 3.0;
    figures.converged_runs = 2;
    let scenario = Condition::parse(condition).unwrap().scenario();
    CellResult {
        hand: "hand".into(),
        object: format!("object{seed}"),
        condition: condition.into(),
        condition_flags: Condition::parse(condition).unwrap().description(),
        runs: 2,
        steps: Some(301),
        error: (seed > 0.5).then(|| "a run failed: \"no grasp\"".to_string()),
        ratio: Some((1.1 + seed) / (3.3 + seed)),
        mean_detection_latency_steps: Some(2.5),
        figures,
        physics: physics.then(|| PhysicsCell {
            scenario,
            window_s: Some((0.75, 9.5)),
            truth: TruthFidelity {
                max_p99_mesh_penetration_mm: Some(0.31),
                max_mesh_penetration_mm: Some(1.7),
                max_object_in_link_mm: None,
                min_acquisition_tilt_deg: Some(4.2),
                max_free_joint_error_deg: 2.5,
                min_slid_mm: Some(3.3),
                // Written as null, read back as NaN, written as null again.
                min_real_time_factor: f32::NAN,
                runs_without_lift_off: 1,
            },
            drop: (scenario == Scenario::Drop).then_some(DropJudgement {
                detected_runs: 1,
                detection_latency_steps: Some(7.0),
                flags_before_removal: 2,
            }),
        }),
    }
}

#[test]
fn a_reports_json_reads_back_into_the_same_report() {
    let spec = MatrixSpec {
        hands: Vec::new(),
        objects: Vec::new(),
        conditions: ["perfect", "slip+joint-bias", "drop+joint-noise"]
            .iter()
            .map(|c| Condition::parse(c).unwrap())
            .collect(),
        base: SimConfig::default(),
    };
    let cells = vec![
        full_cell("perfect", false, 0.0),
        full_cell("slip+joint-bias", true, 0.125),
        full_cell("drop+joint-noise", true, 0.75),
    ];
    let report = MatrixReport::new(&spec, cells, 2, 1.5, 9.25);
    let text = serde_json::to_string_pretty(&report).unwrap();
    assert!(text.contains("\"min_real_time_factor\": null"), "{text}");
    let back: MatrixReport = serde_json::from_str(&text).unwrap();
    assert_eq!(serde_json::to_string_pretty(&back).unwrap(), text);
    assert_eq!(back.table(), report.table());
    assert_eq!(back.csv(), report.csv());
    assert_eq!(
        back.cells[2].physics.as_ref().unwrap().scenario,
        Scenario::Drop
    );
    assert!(back.shard.is_none() && !text.contains("\"shard\""));
    // A key the reader does not know is refused, not dropped.
    let mut value: Value = serde_json::from_str(&text).unwrap();
    value["cells"][0]["new_figure_mm"] = Value::from(1.0);
    let e = serde_json::from_value::<MatrixReport>(value).unwrap_err();
    assert!(e.to_string().contains("new_figure_mm"), "{e}");
}

/// `value` without its timing fields.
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

/// The table without its timing: a cell row's last column (steps/s) and the summary's
/// seconds.
fn table_without_timing(table: &str) -> Vec<String> {
    table
        .lines()
        .map(|line| {
            if let Some(at) = line.find(" simulated in ") {
                line[..at].to_string()
            } else if line.starts_with("inhand_hand ") {
                // steps/s is right-aligned: cut it and the spaces before it.
                let cut = line.trim_end().rfind(' ').unwrap();
                line[..cut].trim_end().to_string()
            } else {
                line.to_string()
            }
        })
        .collect()
}

/// The CSV without its timing columns.
fn csv_without_timing(csv: &str) -> Vec<Vec<String>> {
    let rows: Vec<Vec<String>> = csv
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let keep: Vec<usize> = (0..rows[0].len())
        .filter(|&i| !TIMING_KEYS.contains(&rows[0][i].as_str()))
        .collect();
    rows.iter()
        .map(|r| keep.iter().map(|&i| r[i].clone()).collect())
        .collect()
}

/// A PNG's size and pixel rows.
fn pixels(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The files of the end-to-end tests, made once: the unsharded run (JSON, CSV, heat map),
/// its three shards and two shards of other runs.
struct Runs {
    dir: PathBuf,
    whole: String,
}

impl Runs {
    fn path(&self, name: &str) -> String {
        self.dir.join(name).display().to_string()
    }
}

fn runs() -> &'static Runs {
    static RUNS: OnceLock<Runs> = OnceLock::new();
    RUNS.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("eval_shard");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let runs = Runs {
            dir: dir.clone(),
            whole: String::new(),
        };
        let (csv, plot) = (runs.path("whole.csv"), runs.path("whole.png"));
        let whole = stdout_of(&strs(&matrix_with(&[
            "--json", "--csv", &csv, "--plot", &plot,
        ])));
        let write = |name: &str, more: &[&str]| {
            let text = stdout_of(&strs(&matrix_with(more)));
            std::fs::write(dir.join(name), text).unwrap();
        };
        for k in 0..3 {
            write(
                &format!("s{k}.json"),
                &["--json", "--shard", &format!("{k}/3")],
            );
        }
        write("seed2.json", &["--json", "--shard", "2/3", "--seed", "2"]);
        write("half.json", &["--json", "--shard", "1/2"]);
        Runs { whole, ..runs }
    })
}

#[test]
fn three_shards_merge_into_the_unsharded_run() {
    let r = runs();
    let whole: Value = serde_json::from_str(&r.whole).unwrap();
    assert!(
        whole.get("shard").is_none(),
        "an unsharded run has no shard key"
    );
    // Each shard holds one object's truth and both of its cells, and says so.
    let mut held = Vec::new();
    for k in 0..3 {
        let shard: Value =
            serde_json::from_str(&std::fs::read_to_string(r.path(&format!("s{k}.json"))).unwrap())
                .unwrap();
        let info = &shard["shard"];
        assert_eq!(
            (info["index"].as_u64(), info["count"].as_u64()),
            (Some(k), Some(3))
        );
        assert_eq!(info["total_cells"], 6);
        assert_eq!(info["total_truths"], 3);
        assert_eq!(info["truths"].as_array().unwrap().len(), 1, "{info}");
        assert_eq!(info["fingerprint"].as_str().unwrap().len(), 16);
        assert_eq!(info["matrix"]["conditions"], whole["conditions"]);
        assert_eq!(info["matrix"]["base"]["particles"], 30);
        let cells = shard["cells"].as_array().unwrap();
        assert_eq!(cells.len(), 2);
        assert_eq!(cells[0]["object"], cells[1]["object"], "a truth split");
        for (c, index) in cells.iter().zip(info["cells"].as_array().unwrap()) {
            let i = index.as_u64().unwrap() as usize;
            assert_eq!(without_timing(c), without_timing(&whole["cells"][i]));
            held.push(i);
        }
    }
    held.sort();
    assert_eq!(held, (0..6).collect::<Vec<_>>());
    // In any order, the merge is the unsharded run but for timing.
    let (s0, s1, s2) = (r.path("s0.json"), r.path("s1.json"), r.path("s2.json"));
    let merged = stdout_of(&["evaluate", "merge", &s2, &s0, &s1, "--json"]);
    let merged: Value = serde_json::from_str(&merged).unwrap();
    assert_eq!(without_timing(&merged), without_timing(&whole));
    assert_eq!(merged["truths"], 3);
    let (csv, plot) = (r.path("merged.csv"), r.path("merged.png"));
    let table = stdout_of(&[
        "evaluate", "merge", &s0, &s1, &s2, "--csv", &csv, "--plot", &plot,
    ]);
    let whole_table = stdout_of(&strs(&matrix_with(&[])));
    assert_eq!(
        table_without_timing(&table),
        table_without_timing(&whole_table)
    );
    assert!(table.contains("cells: 1 x 3 x 2 = 6, 6 ran"), "{table}");
    let read = |p: &str| std::fs::read_to_string(p).unwrap();
    assert_eq!(
        csv_without_timing(&read(&csv)),
        csv_without_timing(&read(&r.path("whole.csv")))
    );
    // The heat map: the same picture but for the footer's wall time.
    let (w, h, got) = pixels(Path::new(&plot));
    let (w0, h0, want) = pixels(&r.dir.join("whole.png"));
    assert_eq!((w, h), (w0, h0));
    let above_footer = (got.len() / h as usize) * (h as usize - 42);
    assert!(
        got[..above_footer] == want[..above_footer],
        "the heat maps differ"
    );
}

#[test]
fn merge_refuses_missing_overlapping_and_mismatched_shards_by_name() {
    let r = runs();
    let (s0, s1, s2) = (r.path("s0.json"), r.path("s1.json"), r.path("s2.json"));
    let merge = |files: &[&str]| {
        let mut args = vec!["evaluate", "merge"];
        args.extend(files);
        refusal(&args)
    };
    let err = merge(&[&s0, &s2]);
    assert!(err.contains("missing shard(s) 1/3 of 3"), "{err}");
    assert!(err.contains(&s0) && err.contains(&s2), "{err}");
    let copy = r.path("s1-again.json");
    std::fs::copy(&s1, &copy).unwrap();
    let err = merge(&[&s0, &s1, &copy, &s2]);
    assert!(err.contains("overlapping shards"), "{err}");
    assert!(
        err.contains(&s1) && err.contains(&copy) && err.contains("1/3"),
        "{err}"
    );
    let seed2 = r.path("seed2.json");
    let err = merge(&[&s0, &s1, &seed2]);
    assert!(err.contains("another matrix"), "{err}");
    assert!(err.contains(&seed2) && err.contains(&s0), "{err}");
    assert!(err.contains("base.seed: 1 vs 2"), "{err}");
    let half = r.path("half.json");
    let err = merge(&[&s0, &s1, &s2, &half]);
    assert!(
        err.contains(&half) && err.contains("1/2") && err.contains("one N"),
        "{err}"
    );
    // Not a shard: an unsharded run's JSON, and a file edited after its run.
    let whole = r.path("whole.json");
    std::fs::write(&whole, &r.whole).unwrap();
    let err = merge(&[&whole]);
    assert!(err.contains(&whole) && err.contains("not a shard"), "{err}");
    let mut edited: Value = serde_json::from_str(&std::fs::read_to_string(&s2).unwrap()).unwrap();
    edited["shard"]["matrix"]["base"]["runs"] = Value::from(3);
    let edited_path = r.path("s2-edited.json");
    std::fs::write(&edited_path, edited.to_string()).unwrap();
    let err = merge(&[&s0, &s1, &edited_path]);
    assert!(
        err.contains(&edited_path) && err.contains("edited"),
        "{err}"
    );
}
