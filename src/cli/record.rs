//! `inhand simulate --record F`: the first run's measurements and truth as a ROS 2 bag or JSON
//! lines (`inhand::io::record`), its tracker configuration beside it, and the `inhand track`
//! command that replays it. A bag also carries how to track it (hand, object, sensors,
//! topics, rate, tracker configuration) in its metadata, so that `inhand track --input F`
//! alone replays it.

use std::path::{Path, PathBuf};

use inhand::io::record::{
    tactile_topics, write_bag_with_meta, write_json_lines, RecordedStep, RecordingMeta,
    JOINTS_TOPIC, TACTILE_PREFIX, TRUTH_TOPIC, WORLD_FRAME,
};
use inhand::sim::run::{run_measurements, run_tracker_config, SimSetup};
use inhand::sim::TactileMode;
use inhand::Error;

/// The tracker configuration's file beside a recording: `run.mcap` -> `run.tracker.json`.
pub fn config_path(recording: &Path) -> PathBuf {
    recording.with_extension("tracker.json")
}

/// The name `inhand track --sensors` takes for `sensors`.
fn sensors_name(sensors: TactileMode) -> &'static str {
    match sensors {
        TactileMode::Skin => "skin",
        TactileMode::Hand => "hand",
    }
}

/// `path` for the metadata: a bundled asset (under the crate's `assets/`) by its name there,
/// which `inhand track` finds again as it finds bundled assets, so that the recording does
/// not depend on where the crate is checked out; any other path as given and absolute.
fn as_given_and_absolute(path: &Path) -> (String, Option<String>) {
    let absolute = std::fs::canonicalize(path).ok();
    let assets = std::fs::canonicalize(Path::new(env!("CARGO_MANIFEST_DIR")).join("assets"));
    if let (Some(absolute), Ok(assets)) = (&absolute, assets) {
        if let Ok(name) = absolute.strip_prefix(&assets) {
            return (Path::new("assets").join(name).display().to_string(), None);
        }
    }
    (
        path.display().to_string(),
        absolute.map(|p| p.display().to_string()),
    )
}

/// Writes the recording of run 0 and its tracker configuration; prints the replay command.
pub fn write(
    path: &Path,
    setup: &SimSetup,
    sensors: TactileMode,
    object: &Path,
) -> inhand::Result<()> {
    let measurements = run_measurements(setup, 0)?;
    let truth = setup.truth.collect()?;
    let steps: Vec<RecordedStep<'_>> = measurements
        .iter()
        .zip(&truth)
        .map(|(measurement, truth)| RecordedStep {
            measurement,
            truth: &truth.object_world,
        })
        .collect();
    let (config, _) = run_tracker_config(setup, 0)?;
    let text = serde_json::to_string_pretty(&config)
        .map_err(|e| Error::invalid("--record", e.to_string()))?;
    // The replay must start from exactly this configuration: refuse a file that would not
    // read back as it (nothing in the config should be lost in its decimal form).
    let back: inhand::filter::TrackerConfig =
        serde_json::from_str(&text).map_err(|e| Error::invalid("--record", e.to_string()))?;
    if back != config {
        return Err(Error::invalid(
            "--record",
            "the tracker configuration does not survive JSON exactly",
        ));
    }
    let sensors = sensors_name(sensors);
    let bag = path.extension().is_some_and(|e| e == "mcap");
    if bag {
        let (hand, hand_absolute) = as_given_and_absolute(&setup.hand.source);
        let (object_given, object_absolute) = as_given_and_absolute(object);
        let meta = RecordingMeta {
            hand,
            hand_absolute,
            object: object_given,
            object_absolute,
            sensors: sensors.to_owned(),
            joints_topic: JOINTS_TOPIC.to_owned(),
            world_frame: WORLD_FRAME.to_owned(),
            truth_topic: TRUTH_TOPIC.to_owned(),
            tactile: tactile_topics(&setup.hand, TACTILE_PREFIX)?,
            rate_hz: 0.0,
            tracker_config: text.clone(),
        };
        write_bag_with_meta(path, &setup.hand, &steps, Some(&meta))?;
    } else {
        write_json_lines(path, &setup.hand, &steps)?;
    }
    let config_file = config_path(path);
    std::fs::write(&config_file, text).map_err(|e| Error::io(&config_file, e))?;
    let mut command = format!(
        "inhand track --hand {} --object {} --input {} --config {} --sensors {sensors} --rate 0",
        setup.hand.source.display(),
        object.display(),
        path.display(),
        config_file.display(),
    );
    if bag {
        command.push_str(&format!(
            " --tactile-prefix {TACTILE_PREFIX} --world-frame {WORLD_FRAME} \
             --joints-topic {JOINTS_TOPIC}"
        ));
    }
    eprintln!(
        "recorded run 0 ({} steps) to {}; replay: {command}",
        steps.len(),
        path.display()
    );
    if bag {
        eprintln!(
            "the bag carries that setup in its metadata: inhand track --input {} replays it \
             alone",
            path.display()
        );
    }
    Ok(())
}
