//! A simulated run recorded as a ROS 2 bag or JSON lines and tracked again gives the
//! in-process run's estimates bit for bit (CPU backend, same seed); the streaming loop's
//! policies for bad lines; the `inhand track` command end to end.

use std::io::Cursor;
use std::process::Command;
use std::sync::Arc;

use inhand::filter::{BackendChoice, Estimate, Tracker};
use inhand::io::record::{tactile_topics, write_bag, write_json_lines, RecordedStep};
use inhand::io::sink::Step;
use inhand::io::{
    read_bag, track_readings, track_stream, BagOptions, EstimateSink, JsonLinesDecoder,
    JsonLinesOptions, JsonLinesSink, OnError, Reading,
};
use inhand::sim::run::{run_measurements, run_once, run_tracker_config, SimBackend, SimSetup};
use inhand::sim::track::to_measurement;
use inhand::sim::SimConfig;

use super::{bottle, bundled_hand, root, scratch};

/// Keeps every estimate.
#[derive(Default)]
struct Collect(Vec<Estimate>);

impl EstimateSink for Collect {
    fn write(&mut self, step: &Step<'_>) -> inhand::Result<()> {
        self.0.push(step.estimate.clone());
        Ok(())
    }
    fn finish(&mut self) -> inhand::Result<()> {
        Ok(())
    }
}

fn setup() -> SimSetup {
    let config = SimConfig {
        seconds: 2.0,
        particles: 30,
        joint_bias_deg: 2.0,
        joint_noise_deg: 0.2,
        init_error_mm: 5.0,
        init_error_deg: 5.0,
        ..SimConfig::default()
    };
    SimSetup::new(Arc::new(bundled_hand()), Arc::new(bottle()), config).unwrap()
}

fn bits(e: &Estimate) -> Vec<u32> {
    let p = e.pose;
    let mut out: Vec<u32> = p
        .translation
        .to_array()
        .iter()
        .map(|x| x.to_bits())
        .collect();
    out.extend(p.rotation.to_array().iter().map(|x| x.to_bits()));
    out.extend(e.covariance.iter().flatten().map(|x| x.to_bits()));
    out.push(e.ess.to_bits());
    out
}

fn tracker(setup: &SimSetup, seed_offset: u64) -> Tracker {
    let (mut config, _) = run_tracker_config(setup, 0).unwrap();
    config.seed += seed_offset;
    Tracker::new(
        setup.hand.clone(),
        setup.object.clone(),
        config,
        BackendChoice::Cpu,
    )
    .unwrap()
}

fn replay_bag(setup: &SimSetup, dir: &std::path::Path) -> Vec<Reading> {
    let measurements = run_measurements(setup, 0).unwrap();
    let truth = setup.truth.collect().unwrap();
    let steps: Vec<RecordedStep<'_>> = measurements
        .iter()
        .zip(&truth)
        .map(|(measurement, t)| RecordedStep {
            measurement,
            truth: &t.object_world,
        })
        .collect();
    let path = dir.join("run.mcap");
    write_bag(&path, &setup.hand, &steps).unwrap();
    let options = BagOptions {
        tactile: tactile_topics(&setup.hand, "/tactile").unwrap(),
        rate_hz: 20.0,
        ..BagOptions::default()
    };
    let (readings, report) = read_bag(&path, &setup.hand, &options).unwrap();
    assert!(report.ignored_joints.is_empty() && report.has_truth);
    // The times the tracker gets back are exactly the in-process ones (a conversion that
    // gave f64::from(f32 t) would fail here: 0.05f32 is not on the nanosecond grid).
    assert_eq!(readings.len(), measurements.len());
    for (r, m) in readings.iter().zip(&measurements) {
        let inprocess = to_measurement(m);
        assert_eq!(r.t.to_bits(), inprocess.t.to_bits(), "t = {}", m.t);
        assert_eq!(
            r.measurement(),
            inprocess,
            "everything the tracker sees, at t = {}",
            m.t
        );
    }
    readings
}

#[test]
fn a_recorded_run_replays_bit_for_bit_from_a_bag_and_from_json_lines() {
    let setup = setup();
    let dir = scratch("replay");
    let inprocess = run_once(&setup, 0, &SimBackend::Cpu, &mut || {}).unwrap();

    let readings = replay_bag(&setup, &dir);
    let mut collect = Collect::default();
    track_readings(&mut tracker(&setup, 0), &readings, &mut [&mut collect]).unwrap();
    assert_eq!(collect.0.len(), inprocess.steps.len());
    for (e, s) in collect.0.iter().zip(&inprocess.steps) {
        assert_eq!(e.pose, s.estimate, "bag replay at t = {}", s.t);
    }

    // JSON lines: the same estimates, covariance and ESS included.
    let measurements = run_measurements(&setup, 0).unwrap();
    let truth = setup.truth.collect().unwrap();
    let steps: Vec<RecordedStep<'_>> = measurements
        .iter()
        .zip(&truth)
        .map(|(measurement, t)| RecordedStep {
            measurement,
            truth: &t.object_world,
        })
        .collect();
    let path = dir.join("run.jsonl");
    write_json_lines(&path, &setup.hand, &steps).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut decoder = JsonLinesDecoder::new(
        &setup.hand,
        "run.jsonl",
        JsonLinesOptions {
            hold_missing: false,
            tactile_threshold: 0.5,
        },
    );
    let mut from_lines = Collect::default();
    track_stream(
        &mut tracker(&setup, 0),
        Cursor::new(text),
        &mut decoder,
        &mut [&mut from_lines],
        OnError::Stop,
        &mut |e| panic!("{e}"),
        "run.jsonl",
    )
    .unwrap();
    assert_eq!(from_lines.0.len(), collect.0.len());
    for (a, b) in from_lines.0.iter().zip(&collect.0) {
        assert_eq!(bits(a), bits(b), "JSON-lines replay at t = {}", a.t);
    }

    // The comparison is not vacuous: another seed tracks differently.
    let mut other = Collect::default();
    track_readings(&mut tracker(&setup, 1), &readings, &mut [&mut other]).unwrap();
    assert!(other
        .0
        .iter()
        .zip(&collect.0)
        .any(|(a, b)| bits(a) != bits(b)));
}

/// Three valid lines with a bad one (line 3) between them: a joint beyond its limits, which
/// only the tracker refuses.
fn lines_with_a_bad_one() -> (String, String) {
    let hand = bundled_hand();
    let names = hand.joint_names();
    let at = |t: f64, value: f64| {
        let joints: serde_json::Map<String, serde_json::Value> = names
            .iter()
            .map(|n| (n.to_string(), serde_json::json!(value)))
            .collect();
        serde_json::json!({"t": t, "joints": joints}).to_string()
    };
    let good = [at(0.0, 0.2), at(0.05, 0.25), at(0.1, 0.3)];
    let with_bad = format!("{}\n{}\n{}\n{}\n", good[0], good[1], at(0.07, 5.0), good[2]);
    let clean = format!("{}\n{}\n{}\n", good[0], good[1], good[2]);
    (with_bad, clean)
}

fn stream(text: &str, on_error: OnError) -> (inhand::Result<usize>, Vec<String>, Vec<String>) {
    let hand = Arc::new(bundled_hand());
    let config = inhand::filter::TrackerConfig {
        particles: 16,
        init: inhand::filter::InitialGuess::single(
            inhand::Pose::from_translation(glam::Vec3::new(0.05, 0.0, 0.06)),
            inhand::filter::Spread::isotropic(0.005, 0.05),
        ),
        ..Default::default()
    };
    let mut tracker =
        Tracker::new(hand.clone(), Arc::new(bottle()), config, BackendChoice::Cpu).unwrap();
    let mut decoder = JsonLinesDecoder::new(
        &hand,
        "stdin",
        JsonLinesOptions {
            hold_missing: false,
            tactile_threshold: 0.5,
        },
    );
    let mut out = Vec::new();
    let mut reported = Vec::new();
    let result = {
        let mut sink = JsonLinesSink::new(&mut out, "stdout");
        track_stream(
            &mut tracker,
            Cursor::new(text.to_owned()),
            &mut decoder,
            &mut [&mut sink],
            on_error,
            &mut |e| reported.push(e.to_owned()),
            "stdin",
        )
        .map(|s| s.skipped)
    };
    let lines = String::from_utf8(out)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    (result, lines, reported)
}

#[test]
fn bad_lines_are_answered_in_step_and_skip_or_stop() {
    let (with_bad, clean) = lines_with_a_bad_one();
    let (skipped, lines, reported) = stream(&with_bad, OnError::Skip);
    assert_eq!(skipped.unwrap(), 1);
    assert_eq!(lines.len(), 4, "one output line per input line: {lines:?}");
    assert!(
        lines[2].starts_with("{\"line\":3,\"error\":\"stdin:3: joint 'thumb_abd'"),
        "{}",
        lines[2]
    );
    assert!(reported[0].contains("outside its limits"), "{reported:?}");
    // The skipped line left no trace: the estimates equal a run without it.
    let (_, clean_lines, _) = stream(&clean, OnError::Skip);
    let strip = |l: &str| l.split_once(",\"t\"").unwrap().1.to_owned();
    assert_eq!(strip(&lines[3]), strip(&clean_lines[2]));
    assert_eq!(strip(&lines[1]), strip(&clean_lines[1]));

    let (stopped, lines, _) = stream(&with_bad, OnError::Stop);
    assert!(stopped.unwrap_err().to_string().starts_with("stdin:3"));
    assert_eq!(lines.len(), 3, "two estimates and the error: {lines:?}");
}

fn inhand(args: &[&str], stdin: Option<&str>) -> std::process::Output {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_inhand"))
        .args(args)
        .current_dir(root())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut input = child.stdin.take().unwrap();
    input.write_all(stdin.unwrap_or("").as_bytes()).unwrap();
    drop(input);
    child.wait_with_output().unwrap()
}

#[test]
fn track_command_replays_simulate_record_and_streams_stdin() {
    let dir = scratch("cli_track");
    let bag = dir.join("run.mcap");
    let traj = dir.join("traj.jsonl");
    let out = inhand(
        &[
            "simulate",
            "--seconds",
            "1.5",
            "--particles",
            "20",
            "--joint-bias-deg",
            "1",
            "--record",
            bag.to_str().unwrap(),
            "--trajectory",
            traj.to_str().unwrap(),
        ],
        None,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("replay: inhand track"), "{stderr}");
    let estimates = dir.join("est.jsonl");
    let config = dir.join("run.tracker.json");
    let out = inhand(
        &[
            "track",
            "--input",
            bag.to_str().unwrap(),
            "--config",
            config.to_str().unwrap(),
            "--sensors",
            "skin",
            "--tactile-prefix",
            "/tactile",
            "--output",
            estimates.to_str().unwrap(),
            "--output",
            dir.join("scene.mcap").to_str().unwrap(),
        ],
        None,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let parse = |path: &std::path::Path| -> Vec<serde_json::Value> {
        std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    };
    let (sim, tracked) = (parse(&traj), parse(&estimates));
    assert_eq!(sim.len(), 31);
    assert_eq!(sim.len(), tracked.len());
    for (s, t) in sim.iter().zip(&tracked) {
        assert_eq!(s["estimate"], t["pose"], "at t = {}", s["t"]);
        assert_eq!(s["truth"], t["truth"]);
    }

    // Streaming from stdin with a bad line: stderr names it, exit status 1 with skip.
    let (with_bad, _) = lines_with_a_bad_one();
    let args = [
        "track",
        "--input",
        "-",
        "--init",
        "0.05 0 0.06 0 0 0 1",
        "--particles",
        "8",
    ];
    let mut skip = args.to_vec();
    skip.extend(["--on-error", "skip"]);
    let out = inhand(&skip, Some(&with_bad));
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 4);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("error: stdin:3: joint 'thumb_abd'"),
        "{stderr}"
    );
    let out = inhand(&args, Some(&with_bad));
    assert_eq!(out.status.code(), Some(2), "--on-error stop is the default");

    let out = inhand(&["track", "--input", "-"], Some(""));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--init: is required"));
    let help = inhand(&["track", "--help"], None);
    let help = String::from_utf8_lossy(&help.stdout);
    for words in [
        "JSON-lines input",
        "\"joints\"",
        "--on-error skip|stop",
        "foxglove.SceneUpdate",
    ] {
        assert!(help.contains(words), "--help lacks {words}");
    }
}

/// The replay command `simulate --record` printed on stderr, as arguments.
fn printed_replay(stderr: &str) -> Vec<String> {
    let line = stderr
        .lines()
        .find_map(|l| l.split_once("replay: inhand ").map(|(_, c)| c))
        .unwrap_or_else(|| panic!("no replay command in {stderr}"));
    line.split_whitespace().map(str::to_owned).collect()
}

#[test]
fn a_recorded_bag_alone_replays_from_its_metadata_and_flags_override_it() {
    // Issue 25, defect 7.
    let dir = scratch("cli_meta");
    let bag = dir.join("run.mcap");
    let bag_arg = bag.to_str().unwrap();
    let out = inhand(
        &[
            "simulate",
            "--seconds",
            "1.5",
            "--particles",
            "20",
            "--joint-bias-deg",
            "1",
            "--record",
            bag_arg,
        ],
        None,
    );
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    let run = |args: &[String], name: &str| {
        let estimates = dir.join(name);
        let mut args = args.to_vec();
        args.extend(["--output".to_owned(), estimates.display().to_string()]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = inhand(&args, None);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success(), "{args:?}: {stderr}");
        (std::fs::read_to_string(&estimates).unwrap(), stderr)
    };
    let (printed, _) = run(&printed_replay(&stderr), "printed.jsonl");
    let alone = ["track".to_owned(), "--input".to_owned(), bag_arg.to_owned()];
    let (from_meta, said) = run(&alone, "alone.jsonl");
    assert_eq!(printed.lines().count(), 31);
    assert_eq!(
        from_meta, printed,
        "track --input run.mcap alone: bit for bit"
    );
    assert!(
        said.contains("from the recording's metadata") && said.contains("tracker configuration"),
        "{said}"
    );
    assert!(!said.contains("no sensor reads"), "{said}");
    // A flag overrides the metadata: another seed tracks otherwise.
    let mut seeded = alone.to_vec();
    seeded.extend(["--seed".to_owned(), "99".to_owned()]);
    let (reseeded, _) = run(&seeded, "seeded.jsonl");
    assert_ne!(reseeded, printed);
    // The hand's own pads instead of the recorded skin: the skin's topics are read by no
    // sensor, and stderr says so.
    let mut pads = alone.to_vec();
    pads.extend(["--sensors".to_owned(), "hand".to_owned()]);
    let (_, said) = run(&pads, "pads.jsonl");
    assert!(
        said.contains("tactile-like topics that no sensor reads")
            && said.contains("/tactile/skin_index_distal (std_msgs/msg/Bool)"),
        "{said}"
    );
    // A bag whose joint names match no joint: exit status 2, also with --hold-missing.
    let prefixed = root().join("tests/fixtures/io/steps/prefixed.mcap");
    for hold in [false, true] {
        let mut args = vec![
            "track",
            "--input",
            prefixed.to_str().unwrap(),
            "--init",
            "0.05 0 0.06 0 0 0 1",
        ];
        if hold {
            args.push("--hold-missing");
        }
        let out = inhand(&args, None);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains("never received: thumb_abd") && stderr.contains("--joint-prefix rh_"),
            "{stderr}"
        );
        assert_eq!(
            String::from_utf8_lossy(&out.stdout),
            "",
            "no step was taken"
        );
    }
}
