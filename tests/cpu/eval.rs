//! Tests: `inhand evaluate` — conditions as presets of simulate's flags, shared truths, the
//! measurement faults they simulate, and a small matrix end to end (table, CSV, JSON, heat map).

use std::path::{Path, PathBuf};
use std::process::Command;

use inhand::eval::physics::{windowed, DropJudgement, PhysicsCell, RatioWindow, TruthFidelity};
use inhand::eval::{
    parse_conditions, run_matrix, CellResult, Condition, MatrixReport, MatrixSpec,
    DEFAULT_CONDITIONS, PRESETS,
};
use inhand::pose::Pose;
use inhand::sim::figures::RunFigures;
use inhand::sim::metrics::{AnomalySummary, StepError};
use inhand::sim::phases::PhaseFigures;
use inhand::sim::physics::{Events, PhysicsFacts};
use inhand::sim::run::{run_once, RunResult, SimBackend, SimSetup};
use inhand::sim::step::TrackedStep;
use inhand::sim::{MeasurementFaults, Scenario, SimConfig, TactileMode};

fn asset(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

#[test]
fn conditions_are_presets_of_simulate_flags_and_compose() {
    let base = SimConfig::default();
    let noise = Condition::parse("joint-noise-1").unwrap().apply(&base);
    assert_eq!(noise.joint_noise_deg, 1.0);
    let both = Condition::parse("joint-noise-1+large-motion").unwrap();
    let config = both.apply(&base);
    assert_eq!(config.joint_noise_deg, 1.0);
    assert_eq!(config.motion.tilt_deg, 2.0 * base.motion.tilt_deg);
    assert_eq!(config.motion.slide_mm, 2.0 * base.motion.slide_mm);
    assert!(both.description().contains("--joint-noise-deg 1"));
    let faults = Condition::parse("dropouts").unwrap().apply(&base).faults;
    assert_eq!(faults.dropout_fraction, 0.1);
    assert_eq!(faults.timing_jitter, 0.2);
    assert_eq!(
        Condition::parse("fingertip-tactile")
            .unwrap()
            .apply(&base)
            .tactile,
        TactileMode::Hand
    );
    // Every named condition of the issue is there, in the default matrix.
    let names: Vec<&str> = PRESETS.iter().map(|p| p.name).collect();
    for name in [
        "perfect",
        "joint-noise",
        "joint-noise-1",
        "joint-bias",
        "noise-and-bias",
        "large-motion",
        "init-error",
        "wide-init",
        "tactile-faults",
        "dropouts",
        "fingertip-tactile",
    ] {
        assert!(names.contains(&name), "{name} missing");
    }
    // The default matrix: every scripted condition, and each physics scenario alone, with
    // the scripted joint noise and with the scripted joint bias.
    let defaults: Vec<String> = Condition::all().into_iter().map(|c| c.name).collect();
    assert_eq!(defaults.len(), 11 + 5 * 3, "{defaults:?}");
    for name in ["acquire", "pick-place-physics", "slip", "drop"] {
        assert!(names.contains(&name), "{name} missing");
        for variant in [
            name.to_string(),
            format!("{name}+joint-noise"),
            format!("{name}+joint-bias"),
        ] {
            assert!(
                defaults.contains(&variant),
                "{variant} not in the default matrix"
            );
        }
        let bias = Condition::parse(&format!("{name}+joint-bias")).unwrap();
        let config = bias.apply(&base);
        assert!(config.scenario.is_physics(), "{name}");
        assert_eq!(
            config.joint_bias_deg, 2.0,
            "the scripted joint-bias magnitude"
        );
        assert_eq!(
            Condition::parse(&format!("{name}+joint-noise"))
                .unwrap()
                .apply(&base)
                .joint_noise_deg,
            0.5,
            "the scripted joint-noise magnitude"
        );
    }
    let physics = parse_conditions("acquire+joint-noise").unwrap().remove(0);
    let config = physics.apply(&base);
    assert_eq!(config.scenario, inhand::sim::Scenario::Acquire);
    assert_eq!(config.joint_noise_deg, 0.5);
    assert!(config.seconds >= config.physics_seconds() && config.physics_seconds() > 0.0);
    config.validate().unwrap();
    let err = parse_conditions("perfect,no-such").unwrap_err().to_string();
    assert!(
        err.contains("no-such") && err.contains("wide-init"),
        "{err}"
    );
}

#[test]
fn truths_are_shared_exactly_when_the_trajectory_is_the_same() {
    let base = SimConfig::default();
    let key = |name: &str| Condition::parse(name).unwrap().apply(&base).truth_key();
    // Noise, bias, initial error and tactile misfires leave the truth as it is.
    for same in ["joint-noise", "joint-bias", "init-error", "tactile-faults"] {
        assert_eq!(key(same), key("perfect"), "{same}");
    }
    // Motion, timing and the hand's sensors change it.
    for other in ["large-motion", "dropouts", "fingertip-tactile"] {
        assert_ne!(key(other), key("perfect"), "{other}");
    }
    // A physics scenario's three cells of the default matrix share its truths.
    for scenario in ["acquire", "pick-place-physics", "slip", "drop"] {
        for variant in ["joint-noise", "joint-bias"] {
            assert_eq!(
                key(&format!("{scenario}+{variant}")),
                key(scenario),
                "{scenario}"
            );
        }
        assert_ne!(key(scenario), key("perfect"), "{scenario}");
    }
}

#[test]
fn measurement_times_drop_and_jitter_as_asked() {
    let clean = SimConfig {
        seconds: 10.0,
        ..SimConfig::default()
    };
    let times = clean.measurement_times();
    assert_eq!(times.len(), clean.steps());
    for (k, t) in times.iter().enumerate() {
        assert_eq!(*t, k as f32 * clean.dt(), "no faults: exactly k·dt");
    }
    let faulty = SimConfig {
        faults: MeasurementFaults {
            dropout_fraction: 0.1,
            timing_jitter: 0.2,
            ..MeasurementFaults::default()
        },
        ..clean.clone()
    };
    let times = faulty.measurement_times();
    let kept = times.len() as f32 / clean.steps() as f32;
    assert!(
        (0.85..0.95).contains(&kept),
        "kept {kept} of the measurements"
    );
    assert_eq!(times[0], 0.0);
    assert!(times.windows(2).all(|w| w[1] > w[0]), "times must increase");
    let off_grid = times.iter().filter(|t| {
        let k = (*t / clean.dt()).round();
        let u = (*t / clean.dt() - k).abs();
        assert!(u <= 0.2 + 1e-4, "jitter {u} beyond ±20 %");
        u > 0.01
    });
    assert!(
        off_grid.count() > times.len() / 2,
        "most times are jittered"
    );
    assert_eq!(times, faulty.measurement_times(), "deterministic");
}

#[test]
fn a_small_matrix_reports_every_cell_with_its_baselines() {
    let dir = std::env::temp_dir().join(format!("inhand-eval-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let spec = MatrixSpec {
        hands: vec![asset("assets/hands/inhand_hand/inhand_hand.urdf")],
        objects: vec![asset("assets/objects/bottle.obj")],
        conditions: parse_conditions("perfect,init-error,tactile-faults").unwrap(),
        base: SimConfig {
            runs: 2,
            seconds: 1.0,
            particles: 40,
            ..SimConfig::default()
        },
        particles: Vec::new(),
    };
    let report = run_matrix(&spec, &|_, _| {}).unwrap();
    assert_eq!(report.cells.len(), 3);
    assert_eq!(report.truths, 1, "the three conditions share one truth");
    for cell in &report.cells {
        assert_eq!(cell.runs, 2, "{}: {:?}", cell.condition, cell.error);
        assert_eq!(cell.object, "bottle");
        let ratio = cell.ratio.unwrap();
        assert!(
            (ratio
                - cell.figures.mean.tracker.add_s_mm / cell.figures.mean.baseline_static.add_s_mm)
                .abs()
                < 1e-5,
            "ratio of the means"
        );
        assert!(cell.figures.mean.steps_per_second > 0.0);
    }
    // The initial error shows in the no-filter baseline (a guess 10 mm / 10° off).
    let perfect = &report.cells[0];
    let init = &report.cells[1];
    assert!(
        init.figures.mean.baseline_static.add_s_mm
            > perfect.figures.mean.baseline_static.add_s_mm + 2.0,
        "{init:?}"
    );
    let table = report.table();
    assert!(
        table.contains("init-error") && table.contains("wall time"),
        "{table}"
    );
    let csv = report.csv();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    assert!(csv.starts_with("hand,object,condition,particles,runs"));
    let json: serde_json::Value = serde_json::to_value(&report).unwrap();
    assert_eq!(json["cells"].as_array().unwrap().len(), 3);
    let png = dir.join("heat.png");
    inhand::plot::plot_heatmap(&png, &report).unwrap();
    let picture = image_colours(&png);
    assert!(picture > 3, "the heat map has {picture} colours");
    std::fs::remove_dir_all(&dir).ok();
}

/// Number of distinct colours in a PNG (a blank picture has one).
fn image_colours(path: &Path) -> usize {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let bytes = &buf[..info.buffer_size()];
    let channels = info.color_type.samples();
    let mut colours: Vec<&[u8]> = bytes.chunks(channels).collect();
    colours.sort();
    colours.dedup();
    colours.len()
}

#[test]
fn evaluate_refuses_an_unwritable_output_before_it_runs() {
    let out = Command::new(env!("CARGO_BIN_EXE_inhand"))
        .args([
            "evaluate",
            "--conditions",
            "perfect",
            "--csv",
            "/nonexistent-dir/cells.csv",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/nonexistent-dir/cells.csv"), "{err}");
}

#[test]
fn list_conditions_prints_the_default_matrix_with_the_physics() {
    let out = Command::new(env!("CARGO_BIN_EXE_inhand"))
        .args(["evaluate", "--list-conditions"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines, DEFAULT_CONDITIONS,
        "one condition a line, the default matrix's"
    );
    for name in [
        "perfect",
        "fingertip-tactile",
        "acquire",
        "acquire+joint-noise",
        "acquire+joint-bias",
        "hold",
        "hold+joint-bias",
        "pick-place-physics+joint-bias",
        "slip+joint-noise",
        "drop",
        "drop+joint-bias",
    ] {
        assert!(lines.contains(&name), "{name} not listed:\n{text}");
    }
    for line in lines {
        parse_conditions(line).unwrap();
    }
}

/// A tracked step whose tracker and no-filter ADD-S are `tracker` and `no_filter` mm.
fn step(k: usize, tracker: f32, no_filter: f32) -> TrackedStep {
    let error = |add_s_mm: f32| StepError {
        add_s_mm,
        add_mm: add_s_mm,
        observable_position_mm: add_s_mm,
        ..StepError::default()
    };
    TrackedStep {
        t: k as f32 * 0.05,
        estimate: Pose::IDENTITY,
        plausible: true,
        acquired: true,
        error: error(tracker),
        baseline_static: error(no_filter),
        baseline_palm: error(no_filter),
        truth: Pose::IDENTITY,
        palm: Pose::IDENTITY,
    }
}

/// Truth facts with these events.
fn facts_with(events: Events) -> PhysicsFacts {
    PhysicsFacts {
        events,
        ..PhysicsFacts::default()
    }
}

#[test]
fn a_physics_runs_ratio_window_runs_from_first_contact_to_the_release() {
    // Before the contact (steps 0-3) the tracker holds vision's guess as the no-filter
    // baseline does (both 20 mm); from it on the tracker is at 2 mm, the baseline at 10 mm;
    // after the release (step 8 on) both are far off again.
    let steps: Vec<TrackedStep> = (0..12)
        .map(|k| match k {
            0..=3 => step(k, 20.0, 20.0),
            4..=7 => step(k, 2.0, 10.0),
            _ => step(k, 30.0, 5.0),
        })
        .collect();
    let events = Events {
        first_contact: Some(4),
        release: Some(8),
        ..Events::default()
    };
    let window = RatioWindow::of(&facts_with(events), steps.len()).unwrap();
    assert_eq!(window, RatioWindow { from: 4, to: 8 });
    let whole = RunFigures::default();
    let judged = windowed(&whole, &steps, window, 3.0);
    assert!((judged.tracker.add_s_mm - 2.0).abs() < 1e-5, "{judged:?}");
    assert!((judged.baseline_static.add_s_mm - 10.0).abs() < 1e-5);
    // Without a release (acquire, slip) the window runs to the end of the run; a drop's
    // ends where the object left the hand; no contact, no window.
    let to_end = Events {
        first_contact: Some(4),
        ..Events::default()
    };
    assert_eq!(
        RatioWindow::of(&facts_with(to_end), 12),
        Some(RatioWindow { from: 4, to: 12 })
    );
    let dropped = Events {
        first_contact: Some(2),
        left_hand: Some(6),
        ..Events::default()
    };
    assert_eq!(
        RatioWindow::of(&facts_with(dropped), 12),
        Some(RatioWindow { from: 2, to: 6 })
    );
    assert_eq!(RatioWindow::of(&facts_with(Events::default()), 12), None);
}

#[test]
fn a_physics_cells_ratio_is_the_tracker_over_no_filter_from_first_contact_on() {
    let hand = asset("assets/hands/inhand_hand/inhand_hand.urdf");
    let bottle = asset("assets/objects/bottle.obj");
    let base = SimConfig {
        runs: 1,
        seconds: 1.0,
        particles: 20,
        ..SimConfig::default()
    };
    let condition = parse_conditions("acquire").unwrap();
    let spec = MatrixSpec {
        hands: vec![hand.clone()],
        objects: vec![bottle.clone()],
        conditions: condition.clone(),
        base: base.clone(),
        particles: Vec::new(),
    };
    let report = run_matrix(&spec, &|_, _| {}).unwrap();
    let cell = &report.cells[0];
    assert_eq!(cell.runs, 1, "{:?}", cell.error);
    // The same run alone, its steps kept: the cell's ADD-S is the mean from first contact on.
    let setup = SimSetup::load(&hand, &bottle, condition[0].apply(&base)).unwrap();
    let run = run_once(&setup, 0, &SimBackend::Cpu, &mut || {}).unwrap();
    let facts = setup.truth_of(0).physics.clone().unwrap();
    let first = facts.events.first_contact.unwrap();
    assert!(first > 0, "the hand starts away from the object");
    let window = &run.steps[first..];
    let mean = |f: &dyn Fn(&TrackedStep) -> f32| {
        window.iter().map(|s| f64::from(f(s))).sum::<f64>() / window.len() as f64
    };
    let tracker = mean(&|s| s.error.add_s_mm) as f32;
    let no_filter = mean(&|s| s.baseline_static.add_s_mm) as f32;
    let close = |a: f32, b: f32| (a - b).abs() < 1e-3 * b.max(1.0);
    assert!(
        close(cell.figures.mean.tracker.add_s_mm, tracker),
        "{cell:?}"
    );
    assert!(close(cell.ratio.unwrap(), tracker / no_filter), "{cell:?}");
    // ... which is not the whole run's.
    assert!(!close(run.figures.baseline_static.add_s_mm, no_filter));
    let physics = cell.physics.as_ref().unwrap();
    assert_eq!(physics.window_s.unwrap().0, facts.first_contact_s.unwrap());
    assert_eq!(
        physics.truth.max_free_joint_error_deg,
        facts.free_joint_error_max_deg
    );
    assert_eq!(
        physics.truth.min_acquisition_tilt_deg,
        facts.acquisition_tilt_deg
    );
}

/// A finished run whose figures give `ratio` (tracker 1 mm over no-filter `1 / ratio` mm);
/// `detected`: the loss flagged after `Some(latency)` steps.
fn run_with_ratio(ratio: f32, detected: Option<usize>, flags_before: usize) -> RunResult {
    let mut figures = RunFigures::default();
    figures.tracker.add_s_mm = 1.0;
    figures.baseline_static.add_s_mm = 1.0 / ratio;
    figures.flags = AnomalySummary {
        detection_latency_steps: detected,
        ..AnomalySummary::default()
    };
    figures.phases = Some(PhaseFigures {
        flags_before_removal: Some(flags_before),
        ..PhaseFigures::default()
    });
    RunResult {
        run: 0,
        seed: 0,
        figures,
        joint_bias_deg: Vec::new(),
        truth: Default::default(),
        steps: Vec::new(),
        vision: None,
    }
}

/// A cell of `condition` over one run of `ratio`; a physics cell of `scenario` when given.
fn cell(condition: &str, ratio: f32, scenario: Option<Scenario>) -> CellResult {
    let run = run_with_ratio(ratio, Some(3), 0);
    let physics = scenario.map(|scenario| PhysicsCell {
        scenario,
        window_s: Some((2.0, 8.0)),
        truth: TruthFidelity {
            max_p99_mesh_penetration_mm: Some(0.25),
            max_mesh_penetration_mm: Some(1.25),
            max_object_in_link_mm: Some(0.5),
            min_acquisition_tilt_deg: Some(6.5),
            max_free_joint_error_deg: 3.5,
            min_slid_mm: None,
            min_real_time_factor: 7.0,
            runs_without_lift_off: 0,
        },
        drop: (scenario == Scenario::Drop).then(|| DropJudgement::of(&[&run.figures])),
    });
    CellResult::new(
        "hand",
        "bottle",
        &Condition::parse(condition).unwrap(),
        200,
        Some(10),
        &[Ok(run)],
        physics,
    )
}

fn report_of(cells: Vec<CellResult>) -> MatrixReport {
    let spec = MatrixSpec {
        hands: Vec::new(),
        objects: Vec::new(),
        conditions: Vec::new(),
        base: SimConfig::default(),
        particles: Vec::new(),
    };
    MatrixReport::new(&spec, cells, 1, 0.0, 0.0)
}

#[test]
fn drop_cells_are_judged_by_their_flags_and_left_out_of_the_median() {
    let report = report_of(vec![
        cell("perfect", 0.2, None),
        cell("acquire", 0.4, Some(Scenario::Acquire)),
        cell("drop", 5.0, Some(Scenario::Drop)),
        cell("drop+joint-noise", 6.0, Some(Scenario::Drop)),
    ]);
    // Median and worst over perfect and acquire only: a drop's 5 and 6 would move both.
    assert!(
        (report.median_ratio.unwrap() - 0.3).abs() < 1e-6,
        "{report:?}"
    );
    assert!((report.worst_ratio.unwrap() - 0.4).abs() < 1e-6);
    // The drop cells pass on their flags (loss flagged, nothing before it), not their ratio.
    assert!(report.cells[2].passes() && !report.cells[2].in_median());
    assert_eq!(report.cells_passing, 4);
    let flagged_early = run_with_ratio(0.1, Some(3), 2);
    let mut physics = report.cells[2].physics.clone().unwrap();
    physics.drop = Some(DropJudgement::of(&[&flagged_early.figures]));
    let early = CellResult::new(
        "hand",
        "bottle",
        &Condition::parse("drop").unwrap(),
        200,
        Some(10),
        &[Ok(flagged_early)],
        Some(physics),
    );
    assert!(
        !early.passes(),
        "flags before the loss fail a drop cell, whatever its ratio"
    );
    let missed = run_with_ratio(0.1, None, 0);
    assert!(!DropJudgement::of(&[&missed.figures]).passes(1));
    let table = report.table();
    assert!(table.contains("not in the median"), "{table}");
    // The drop cells' ratios are shown.
    assert!(
        table.contains(" 5.00") && table.contains(" 6.00"),
        "{table}"
    );
}

#[test]
fn a_physics_cell_carries_its_truths_fidelity_in_csv_and_json() {
    let report = report_of(vec![
        cell("perfect", 0.2, None),
        cell("acquire", 0.4, Some(Scenario::Acquire)),
    ]);
    let csv = report.csv();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let column = |name: &str| {
        rows[0]
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name}: {csv}"))
    };
    for (name, value) in [
        ("max_p99_mesh_penetration_mm", "0.25"),
        ("max_mesh_penetration_mm", "1.25"),
        ("min_acquisition_tilt_deg", "6.5"),
        ("max_free_joint_error_deg", "3.5"),
        ("min_slid_mm", ""),
        ("min_real_time_factor", "7"),
        ("ratio_from_s", "2"),
        ("in_median", "true"),
    ] {
        assert_eq!(rows[2][column(name)], value, "{name}: {csv}");
        assert_eq!(rows[1][column(name)], "", "a scripted cell has no {name}");
    }
    assert_eq!(rows[1].len(), rows[0].len(), "{csv}");
    assert_eq!(rows[2].len(), rows[0].len(), "{csv}");
    // The free joints miss their 2° target: named in the cell.
    assert!(
        rows[2][column("truth_failures")].contains("free joint error"),
        "{csv}"
    );
    let json = serde_json::to_value(&report).unwrap();
    let truth = &json["cells"][1]["truth"];
    assert_eq!(truth["max_p99_mesh_penetration_mm"], 0.25);
    assert_eq!(truth["min_acquisition_tilt_deg"], 6.5);
    assert!(truth["min_slid_mm"].is_null());
    assert!(
        json["cells"][0].get("truth").is_none(),
        "scripted cells have none"
    );
}
