//! Streaming simulation: the figures of a run that keeps nothing equal those of a run that
//! keeps every step, lockstep groups give each run what it gives alone, and the trajectory
//! file is written as the run goes.

use std::path::Path;
use std::sync::Arc;

use glam::Vec3;
use inhand::hand::{HandModel, HandOptions};
use inhand::object::ObjectModel;
use inhand::sim::report::{SimReport, TrajectoryWriter};
use inhand::sim::run::{run_all, run_with, RunOptions, RunResult, SimBackend, SimSetup};
use inhand::sim::{Scenario, SimConfig};

fn setup(config: SimConfig) -> SimSetup {
    let hand = HandModel::load_urdf(
        Path::new("assets/hands/inhand_hand/inhand_hand.urdf"),
        &HandOptions::default(),
    )
    .unwrap();
    let object = ObjectModel::load(Path::new("assets/objects/bottle.obj"), Vec3::ONE).unwrap();
    SimSetup::new(Arc::new(hand), Arc::new(object), config).unwrap()
}

/// The JSON of a report without its timing figures (they differ from run to run).
fn figures(setup: &SimSetup, results: &[RunResult]) -> serde_json::Value {
    let mut v = serde_json::to_value(SimReport::new(setup, "cpu".into(), results)).unwrap();
    v["steps_per_second"] = 0.into();
    for run in v["per_run"].as_array_mut().unwrap() {
        run["steps_per_second"] = 0.into();
    }
    v
}

#[test]
fn streamed_runs_equal_kept_runs_and_groups_equal_lone_runs() {
    let config = SimConfig {
        scenario: Scenario::GraspFailure,
        seconds: 1.5,
        particles: 16,
        runs: 3,
        joint_bias_deg: 1.0,
        init_error_mm: 3.0,
        ..SimConfig::default()
    };
    let all = setup(config.clone());
    let kept = run_all(&all, &SimBackend::Cpu, |_, _| {}).unwrap();
    assert_eq!(kept[0].steps.len(), all.truth.len);
    let mut lines = Vec::new();
    let streamed = run_with(
        &all,
        &SimBackend::Cpu,
        &RunOptions { keep_steps: false },
        |_, _| {},
        |run, _, step| {
            if run == 1 {
                lines.push(*step);
            }
            Ok(())
        },
    )
    .unwrap();
    assert!(streamed.iter().all(|r| r.steps.is_empty()));
    assert_eq!(figures(&all, &kept), figures(&all, &streamed));
    // The observer saw run 1's steps in order, as kept.
    assert_eq!(lines, kept[1].steps);
    // A budget for one tracker at a time: three groups of one, the same figures.
    let per_run = inhand::filter::MemoryEstimate::tracker(16, all.scene.sets.len(), false);
    let mut tight = config;
    tight.tracker.memory_budget_bytes = Some(per_run.host_bytes * 3 / 2);
    let alone = SimSetup {
        config: tight,
        ..all
    };
    let one_by_one = run_all(&alone, &SimBackend::Cpu, |_, _| {}).unwrap();
    assert_eq!(figures(&alone, &kept), figures(&alone, &one_by_one));
}

#[test]
fn the_trajectory_is_written_as_the_run_goes() {
    let path = super::temp_dir("trajectory").join("t.jsonl");
    let mut writer = TrajectoryWriter::create(&path).unwrap();
    let s = setup(SimConfig {
        seconds: 0.5,
        particles: 8,
        ..SimConfig::default()
    });
    let results = run_with(
        &s,
        &SimBackend::Cpu,
        &RunOptions::default(),
        |_, _| {},
        |_, truth, step| writer.write(truth, step),
    )
    .unwrap();
    writer.finish().unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().count(), s.truth.len);
    let first: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    for key in ["t", "truth", "estimate", "plausible", "q_true"] {
        assert!(first.get(key).is_some(), "{first}");
    }
    assert!(results[0].steps.is_empty());
}
