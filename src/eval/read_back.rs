//! A matrix report's JSON read back: [`CellResult`] from the keys `evaluate --json` writes
//! ([`super::table`]), so that `inhand evaluate merge` ([`mod@super::merge`]) can put shards'
//! cells together and print the whole as an unsharded run does.
//!
//! A cell read back holds exactly the figures its JSON has (the ones the table, the CSV, the
//! heat map and the summary read); the others of its [`Aggregate`] stay zero. The JSON
//! writes f32 figures exactly (shortest round-trip form) and a NaN as `null`, which reads
//! back as NaN: a cell read back writes the same JSON again. An unknown key is refused, so a
//! key added to the JSON and not read back here fails loudly instead of being dropped by a
//! merge.

use serde::de::IgnoredAny;
use serde::{Deserialize, Deserializer};

use super::conditions::Condition;
use super::physics::{nan_if_null, DropJudgement, PhysicsCell, TruthFidelity};
use super::table::CellResult;
use crate::sim::figures::Aggregate;

/// The tracker's ADD-S over the runs, as the JSON writes it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpreadKeys {
    #[serde(deserialize_with = "nan_if_null")]
    mean: f32,
    #[serde(deserialize_with = "nan_if_null")]
    std: f32,
}

/// The keys of a cell in `evaluate --json` (`CellResult`'s `Serialize`).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CellKeys {
    hand: String,
    object: String,
    condition: String,
    condition_flags: String,
    runs: usize,
    steps: Option<usize>,
    error: Option<String>,
    add_s_mm: SpreadKeys,
    #[serde(deserialize_with = "nan_if_null")]
    no_filter_add_s_mm: f32,
    #[serde(deserialize_with = "nan_if_null")]
    palm_add_s_mm: f32,
    ratio: Option<f32>,
    #[serde(deserialize_with = "nan_if_null")]
    rms_position_mm: f32,
    #[serde(deserialize_with = "nan_if_null")]
    rms_rotation_deg: f32,
    #[serde(deserialize_with = "nan_if_null")]
    no_filter_rms_position_mm: f32,
    #[serde(deserialize_with = "nan_if_null")]
    no_filter_rms_rotation_deg: f32,
    flagged_steps: usize,
    false_alarm_steps: usize,
    acquiring_steps: usize,
    converged_runs: usize,
    convergence_s: Option<f32>,
    #[serde(deserialize_with = "nan_if_null")]
    steps_per_second: f32,
    detection_latency_steps: Option<f32>,
    // The physics keys (absent for a scripted cell); `in_median` and `truth_failures` are
    // derived from the others and the condition's scenario, so they are read and not kept.
    #[serde(default, rename = "in_median")]
    _in_median: Option<IgnoredAny>,
    #[serde(default)]
    ratio_window_s: Option<(f32, f32)>,
    #[serde(default)]
    drop: Option<DropJudgement>,
    #[serde(default)]
    truth: Option<TruthFidelity>,
    #[serde(default, rename = "truth_failures")]
    _truth_failures: Option<IgnoredAny>,
}

impl<'de> Deserialize<'de> for CellResult {
    /// A cell from the keys `evaluate --json` writes; a physics cell (one with `truth`) takes
    /// its scenario from its condition's name.
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let k = CellKeys::deserialize(deserializer)?;
        let physics = match k.truth {
            None => None,
            Some(truth) => {
                let condition = Condition::parse(&k.condition).map_err(|e| {
                    serde::de::Error::custom(format!(
                        "cell {} / {} / {}: {e}",
                        k.hand, k.object, k.condition
                    ))
                })?;
                Some(PhysicsCell {
                    scenario: condition.scenario(),
                    window_s: k.ratio_window_s,
                    truth,
                    drop: k.drop,
                })
            }
        };
        let mut figures = Aggregate::default();
        let mean = &mut figures.mean;
        mean.tracker.add_s_mm = k.add_s_mm.mean;
        mean.tracker.rms_position_mm = k.rms_position_mm;
        mean.tracker.rms_rotation_deg = k.rms_rotation_deg;
        mean.tracker.convergence_s = k.convergence_s;
        mean.baseline_static.add_s_mm = k.no_filter_add_s_mm;
        mean.baseline_static.rms_position_mm = k.no_filter_rms_position_mm;
        mean.baseline_static.rms_rotation_deg = k.no_filter_rms_rotation_deg;
        mean.baseline_palm.add_s_mm = k.palm_add_s_mm;
        mean.flags.anomaly_steps = k.flagged_steps;
        mean.flags.false_alarm_steps = k.false_alarm_steps;
        mean.flags.acquiring_steps = k.acquiring_steps;
        mean.steps_per_second = k.steps_per_second;
        figures.std.add_s_mm = k.add_s_mm.std;
        figures.converged_runs = k.converged_runs;
        Ok(CellResult {
            hand: k.hand,
            object: k.object,
            condition: k.condition,
            condition_flags: k.condition_flags,
            runs: k.runs,
            steps: k.steps,
            error: k.error,
            figures,
            ratio: k.ratio,
            mean_detection_latency_steps: k.detection_latency_steps,
            physics,
        })
    }
}
