//! Tests: `inhand evaluate` — conditions as presets of simulate's flags, shared truths, the
//! measurement faults they simulate, and a small matrix end to end (table, CSV, JSON, heat map).

use std::path::{Path, PathBuf};
use std::process::Command;

use inhand::eval::{parse_conditions, run_matrix, Condition, MatrixSpec, PRESETS};
use inhand::sim::{MeasurementFaults, SimConfig, TactileMode};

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
    // The default matrix: every scripted condition; the physics scenarios are named.
    let defaults: Vec<String> = Condition::all().into_iter().map(|c| c.name).collect();
    assert_eq!(defaults.len(), 11, "{defaults:?}");
    for name in ["acquire", "pick-place-physics", "slip", "drop"] {
        assert!(names.contains(&name), "{name} missing");
        assert!(
            !defaults.iter().any(|d| d == name),
            "{name} in the default matrix"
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
    assert!(csv.starts_with("hand,object,condition,runs"));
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
