//! A run's figures, one struct for every report: [`RunFigures`] holds what one tracked run
//! measured (the accuracy of the tracker and of both baselines, the anomaly flags, the speed
//! and, in a physics scenario, the figures over its phases), and [`Aggregate`] the same
//! figures over several runs with their spread.
//!
//! Who uses them:
//! - the run loop ([`super::run::RunResult::figures`]) fills one [`RunFigures`] per run;
//! - `inhand simulate` ([`super::report::SimReport`]) keeps each run's as they are
//!   (`per_run`) and their [`Aggregate`] (accuracy and speed averaged over the runs, flags
//!   totalled, the first flag the earliest, the detection latency the worst);
//! - `inhand evaluate` ([`crate::eval::CellResult`]) keeps the [`Aggregate`] of each cell;
//! - the physics report ([`super::physics_report::PhysicsReport`]) reads
//!   [`RunFigures::phases`].
//!
//! One name per figure in Rust: the tracker is `tracker`, the guess held in the world
//! `baseline_static` (the "no filter" baseline), the guess moved with the palm
//! `baseline_palm`, each with the fields of [`ErrorSummary`] (`add_s_mm`, `rms_position_mm`,
//! ...); the flags are [`AnomalySummary`]'s (`anomaly_steps`, ...).
//!
//! The JSON keys stay those the documents had before these structs were one (they are an
//! interface): `simulate --json` writes `baseline_static_add_s_mm`, `evaluate --json` writes
//! `no_filter_add_s_mm` and `flagged_steps`, the physics report `static_mm`. So each document
//! names its keys, in their old order, in a private serialization view beside it
//! ([`super::report`], [`crate::eval::table`], [`super::phases::Triple`]'s serde renames):
//! the figures are one struct, the documents keep their words and their bytes. The two
//! aggregates also keep their own arithmetic (simulate's means are f64 means rounded once,
//! evaluate's f64 sums rounded then divided), so that no figure changes by a last bit.

use serde::Serialize;

use super::metrics::{AnomalySummary, ErrorSummary};
use super::phases::PhaseFigures;

/// Mean and standard deviation (population) of a series.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    /// Mean.
    pub mean: f32,
    /// Standard deviation over runs.
    pub std: f32,
}

/// Mean and std of `values` (in f64, each rounded once to f32).
pub fn spread(values: impl IntoIterator<Item = f32>) -> Spread {
    let v: Vec<f64> = values.into_iter().map(f64::from).collect();
    if v.is_empty() {
        return Spread::default();
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    Spread {
        mean: mean as f32,
        std: var.sqrt() as f32,
    }
}

/// What one tracked run measured (or, in an [`Aggregate`], several runs together).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RunFigures {
    /// The tracker's errors over the evaluated steps.
    pub tracker: ErrorSummary,
    /// The "no filter" baseline: the initial guess held in the world.
    pub baseline_static: ErrorSummary,
    /// The "attached to the palm" baseline: the initial guess moved with the palm from the
    /// attach step on.
    pub baseline_palm: ErrorSummary,
    /// The anomaly flags.
    #[serde(rename = "anomalies")]
    pub flags: AnomalySummary,
    /// Tracker steps per second (wall clock of `Tracker::step` only).
    pub steps_per_second: f32,
    /// The tracker's figures over the phases of a physics scenario (`None` for a scripted
    /// one).
    #[serde(rename = "physics", skip_serializing_if = "Option::is_none")]
    pub phases: Option<PhaseFigures>,
}

/// The figures of several runs: their means (or totals, as each report says) and the spread
/// of the tracker's accuracy.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Aggregate {
    /// The figures over the runs: accuracy and speed averaged, flags as the report says.
    pub mean: RunFigures,
    /// Standard deviation over the runs of the tracker's accuracy figures.
    pub std: ErrorSummary,
    /// Runs whose tracker ADD-S settled below the convergence threshold
    /// (`mean.tracker.convergence_s` is the mean over those).
    pub converged_runs: usize,
}

impl Aggregate {
    /// The aggregate of `runs`: every accuracy figure and the speed averaged with `mean`, the
    /// tracker's spread by the population standard deviation ([`spread`]), the flags
    /// totalled ([`AnomalySummary::total`]); no phase figures (the physics report aggregates
    /// those with the truths').
    pub fn of(runs: &[&RunFigures], mean: &dyn Fn(Vec<f32>) -> f32) -> Aggregate {
        let summaries = |f: &dyn Fn(&RunFigures) -> &ErrorSummary| -> Vec<&ErrorSummary> {
            runs.iter().map(|r| f(r)).collect()
        };
        let tracker = summaries(&|r| &r.tracker);
        let flags: Vec<&AnomalySummary> = runs.iter().map(|r| &r.flags).collect();
        Aggregate {
            mean: RunFigures {
                tracker: ErrorSummary::combine(&tracker, mean),
                baseline_static: ErrorSummary::combine(&summaries(&|r| &r.baseline_static), mean),
                baseline_palm: ErrorSummary::combine(&summaries(&|r| &r.baseline_palm), mean),
                flags: AnomalySummary::total(&flags),
                steps_per_second: mean(runs.iter().map(|r| r.steps_per_second).collect()),
                phases: None,
            },
            std: ErrorSummary::combine(&tracker, &|v| spread(v).std),
            converged_runs: runs
                .iter()
                .filter(|r| r.tracker.convergence_s.is_some())
                .count(),
        }
    }
}
