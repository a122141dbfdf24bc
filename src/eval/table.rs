//! The figures of an evaluation matrix: one [`CellResult`] per hand x object x condition
//! (the [`Aggregate`] of its runs' [`crate::sim::figures::RunFigures`]), the whole
//! [`MatrixReport`] with its summary, and its text table and CSV forms.
//!
//! The JSON and CSV keys stay those of before the figures were one struct (an interface):
//! [`CellResult`]'s `Serialize` and [`MatrixReport::csv`] name them (`no_filter_add_s_mm`
//! for the "no filter" baseline's ADD-S, `flagged_steps` for the flags, ...).

use serde::{Serialize, Serializer};

use super::conditions::Condition;
use super::spec::MatrixSpec;
use crate::sim::figures::{spread, Aggregate, RunFigures, Spread};
use crate::sim::run::RunResult;

/// A cell is "better than doing nothing" by this much at least (filter ADD-S over the
/// no-filter ADD-S; the target for every cell).
pub const CELL_TARGET_RATIO: f32 = 0.5;

/// The median cell's target ratio.
pub const MEDIAN_TARGET_RATIO: f32 = 0.25;

/// One cell: the figures over its runs.
#[derive(Clone, Debug)]
pub struct CellResult {
    /// Hand name.
    pub hand: String,
    /// Object name.
    pub object: String,
    /// Condition name.
    pub condition: String,
    /// The simulate flags of the condition.
    pub condition_flags: String,
    /// Runs that finished.
    pub runs: usize,
    /// Tracker steps per run (measurements that arrived).
    pub steps: Option<usize>,
    /// Why the cell (or some of its runs) could not run; `None` when every run finished.
    pub error: Option<String>,
    /// The figures over the runs that finished: accuracy and speed their means (steps/s
    /// under the matrix's load), the flags totalled, the tracker's spread.
    pub figures: Aggregate,
    /// `figures.mean.tracker.add_s_mm / figures.mean.baseline_static.add_s_mm` (`None`
    /// without runs).
    pub ratio: Option<f32>,
    /// Mean detection latency of a removal over the runs that detected it, steps
    /// (grasp-failure cells).
    pub mean_detection_latency_steps: Option<f32>,
}

impl Serialize for CellResult {
    /// The cell under the keys of `evaluate --json`, in their old order (the "no filter"
    /// baseline is `no_filter_*`, the palm baseline `palm_*`, the flags `flagged_steps`).
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Keys<'a> {
            hand: &'a str,
            object: &'a str,
            condition: &'a str,
            condition_flags: &'a str,
            runs: usize,
            steps: Option<usize>,
            error: Option<&'a str>,
            add_s_mm: Spread,
            no_filter_add_s_mm: f32,
            palm_add_s_mm: f32,
            ratio: Option<f32>,
            rms_position_mm: f32,
            rms_rotation_deg: f32,
            no_filter_rms_position_mm: f32,
            no_filter_rms_rotation_deg: f32,
            flagged_steps: usize,
            false_alarm_steps: usize,
            acquiring_steps: usize,
            converged_runs: usize,
            convergence_s: Option<f32>,
            steps_per_second: f32,
            detection_latency_steps: Option<f32>,
        }
        let mean = &self.figures.mean;
        let (tracker, no_filter, flags) = (&mean.tracker, &mean.baseline_static, &mean.flags);
        Keys {
            hand: &self.hand,
            object: &self.object,
            condition: &self.condition,
            condition_flags: &self.condition_flags,
            runs: self.runs,
            steps: self.steps,
            error: self.error.as_deref(),
            add_s_mm: Spread {
                mean: tracker.add_s_mm,
                std: self.figures.std.add_s_mm,
            },
            no_filter_add_s_mm: no_filter.add_s_mm,
            palm_add_s_mm: mean.baseline_palm.add_s_mm,
            ratio: self.ratio,
            rms_position_mm: tracker.rms_position_mm,
            rms_rotation_deg: tracker.rms_rotation_deg,
            no_filter_rms_position_mm: no_filter.rms_position_mm,
            no_filter_rms_rotation_deg: no_filter.rms_rotation_deg,
            flagged_steps: flags.anomaly_steps,
            false_alarm_steps: flags.false_alarm_steps,
            acquiring_steps: flags.acquiring_steps,
            converged_runs: self.figures.converged_runs,
            convergence_s: tracker.convergence_s,
            steps_per_second: mean.steps_per_second,
            detection_latency_steps: self.mean_detection_latency_steps,
        }
        .serialize(serializer)
    }
}

/// The mean of a cell's figure: an f64 sum rounded to f32, then divided (evaluate's
/// arithmetic, kept so that no figure moves by a last bit); `None` without values.
fn mean(values: impl IntoIterator<Item = f32>) -> Option<f32> {
    let v: Vec<f32> = values.into_iter().collect();
    (!v.is_empty()).then(|| v.iter().map(|&x| f64::from(x)).sum::<f64>() as f32 / v.len() as f32)
}

impl CellResult {
    /// Aggregates the runs of one cell.
    pub fn new(
        hand: &str,
        object: &str,
        condition: &Condition,
        steps: Option<usize>,
        runs: &[std::result::Result<RunResult, String>],
    ) -> CellResult {
        let ok: Vec<&RunResult> = runs.iter().filter_map(|r| r.as_ref().ok()).collect();
        let error = runs.iter().find_map(|r| r.as_ref().err()).cloned();
        let figures: Vec<&RunFigures> = ok.iter().map(|r| &r.figures).collect();
        let mut aggregate = Aggregate::of(&figures, &|v| mean(v).unwrap_or(0.0));
        // The tracker's ADD-S has always been averaged as a spread (f64 mean, one rounding).
        aggregate.mean.tracker.add_s_mm = spread(figures.iter().map(|f| f.tracker.add_s_mm)).mean;
        let (add_s, no_filter) = (
            aggregate.mean.tracker.add_s_mm,
            aggregate.mean.baseline_static.add_s_mm,
        );
        CellResult {
            hand: hand.to_string(),
            object: object.to_string(),
            condition: condition.name.clone(),
            condition_flags: condition.description(),
            runs: ok.len(),
            steps,
            error,
            ratio: (!ok.is_empty()).then(|| add_s / no_filter.max(1e-6)),
            mean_detection_latency_steps: mean(
                figures
                    .iter()
                    .filter_map(|f| f.flags.detection_latency_steps)
                    .map(|s| s as f32),
            ),
            figures: aggregate,
        }
    }

    /// Whether the cell meets the per-cell target (ratio <= [`CELL_TARGET_RATIO`]).
    pub fn passes(&self) -> bool {
        self.error.is_none() && self.ratio.is_some_and(|r| r <= CELL_TARGET_RATIO)
    }
}

/// The whole matrix.
#[derive(Clone, Debug, Serialize)]
pub struct MatrixReport {
    /// Hands (names), in row order.
    pub hands: Vec<String>,
    /// Objects (names), in row order.
    pub objects: Vec<String>,
    /// Conditions (names), in column order.
    pub conditions: Vec<String>,
    /// Runs per cell.
    pub runs: usize,
    /// Simulated seconds per run.
    pub seconds: f32,
    /// Particles of the tracker.
    pub particles: usize,
    /// Master seed.
    pub seed: u64,
    /// Every cell, hand-major, then object, then condition.
    pub cells: Vec<CellResult>,
    /// Distinct true trajectories simulated.
    pub truths: usize,
    /// Wall time of the truths, s.
    pub truth_seconds: f64,
    /// Wall time of the whole matrix, s.
    pub wall_seconds: f64,
    /// Cells meeting the per-cell target.
    pub cells_passing: usize,
    /// Median ratio over the cells that ran.
    pub median_ratio: Option<f32>,
    /// Largest ratio (the worst cell).
    pub worst_ratio: Option<f32>,
}

impl MatrixReport {
    /// Collects the cells and their summary.
    pub fn new(
        spec: &MatrixSpec,
        cells: Vec<CellResult>,
        truths: usize,
        truth_seconds: f64,
        wall_seconds: f64,
    ) -> MatrixReport {
        let mut ratios: Vec<f32> = cells.iter().filter_map(|c| c.ratio).collect();
        ratios.sort_by(f32::total_cmp);
        let median_ratio = (!ratios.is_empty()).then(|| {
            let n = ratios.len();
            if n % 2 == 1 {
                ratios[n / 2]
            } else {
                0.5 * (ratios[n / 2 - 1] + ratios[n / 2])
            }
        });
        let names = |f: &dyn Fn(&CellResult) -> &str| {
            let mut v: Vec<String> = Vec::new();
            for c in &cells {
                if !v.iter().any(|x| x == f(c)) {
                    v.push(f(c).to_string());
                }
            }
            v
        };
        let hands = names(&|c| &c.hand);
        let objects = names(&|c| &c.object);
        MatrixReport {
            hands,
            objects,
            conditions: spec.conditions.iter().map(|c| c.name.clone()).collect(),
            runs: spec.base.runs,
            seconds: spec.base.seconds,
            particles: spec.base.particles,
            seed: spec.base.seed,
            cells_passing: cells.iter().filter(|c| c.passes()).count(),
            worst_ratio: ratios.last().copied(),
            median_ratio,
            cells,
            truths,
            truth_seconds,
            wall_seconds,
        }
    }

    /// The readable table: one line per cell, then the summary.
    pub fn table(&self) -> String {
        let mut out = String::new();
        out.push_str(&format!(
            "{:<16} {:<16} {:<30} {:>11} {:>9} {:>8} {:>6} {:>15} {:>9} {:>9} {:>7}\n",
            "hand",
            "object",
            "condition",
            "ADD-S mm",
            "no-filt",
            "palm",
            "ratio",
            "obs mm / deg",
            "flag(FA)",
            "conv",
            "steps/s"
        ));
        for c in &self.cells {
            if c.runs == 0 {
                out.push_str(&format!(
                    "{:<16} {:<16} {:<30} did not run: {}\n",
                    c.hand,
                    c.object,
                    c.condition,
                    c.error.as_deref().unwrap_or("no runs")
                ));
                continue;
            }
            let f = &c.figures.mean;
            let converged = c.figures.converged_runs;
            let conv = match f.tracker.convergence_s {
                Some(t) => format!("{converged}/{} {t:.1}s", c.runs),
                None => format!("{converged}/{}", c.runs),
            };
            let mark = if c.passes() { ' ' } else { '*' };
            out.push_str(&format!(
                "{:<16} {:<16} {:<30} {:>5.2}±{:<5.2} {:>9.2} {:>8.2} {:>5.2}{} {:>7.2}/{:<7.2} {:>4}({:>3}) {:>9} {:>7.0}\n",
                c.hand,
                c.object,
                c.condition,
                f.tracker.add_s_mm,
                c.figures.std.add_s_mm,
                f.baseline_static.add_s_mm,
                f.baseline_palm.add_s_mm,
                c.ratio.unwrap_or(f32::NAN),
                mark,
                f.tracker.rms_position_mm,
                f.tracker.rms_rotation_deg,
                f.flags.anomaly_steps,
                f.flags.false_alarm_steps,
                conv,
                f.steps_per_second,
            ));
            if let Some(e) = &c.error {
                out.push_str(&format!("    (some runs failed: {e})\n"));
            }
        }
        out.push_str(&self.summary());
        out
    }

    /// The summary lines: cells passing, median and worst ratio, wall time.
    pub fn summary(&self) -> String {
        let ran = self.cells.iter().filter(|c| c.runs > 0).count();
        let worst = self
            .cells
            .iter()
            .filter(|c| c.ratio.is_some())
            .max_by(|a, b| a.ratio.unwrap_or(0.0).total_cmp(&b.ratio.unwrap_or(0.0)));
        let mut out = format!(
            "cells: {} x {} x {} = {}, {ran} ran, {} runs each, {} s, {} particles, seed {}\n",
            self.hands.len(),
            self.objects.len(),
            self.conditions.len(),
            self.cells.len(),
            self.runs,
            self.seconds,
            self.particles,
            self.seed
        );
        out.push_str(&format!(
            "filter/no-filter ADD-S: {} of {} cells <= {CELL_TARGET_RATIO} (* marks the others); median {}; worst {}\n",
            self.cells_passing,
            self.cells.len(),
            self.median_ratio
                .map_or("-".to_string(), |r| format!("{r:.3}")),
            worst.map_or("-".to_string(), |c| format!(
                "{:.3} ({} / {} / {})",
                c.ratio.unwrap_or(0.0),
                c.hand,
                c.object,
                c.condition
            )),
        ));
        let flagged: usize = self
            .cells
            .iter()
            .map(|c| c.figures.mean.flags.false_alarm_steps)
            .sum();
        out.push_str(&format!(
            "false alarms: {flagged} steps; truths: {} simulated in {:.1} s; wall time {:.1} s\n",
            self.truths, self.truth_seconds, self.wall_seconds
        ));
        out
    }

    /// The cells as CSV (a header line, then one line per cell).
    pub fn csv(&self) -> String {
        let mut out = String::from(
            "hand,object,condition,runs,steps,add_s_mm,add_s_std_mm,no_filter_add_s_mm,palm_add_s_mm,ratio,rms_position_mm,rms_rotation_deg,no_filter_rms_position_mm,no_filter_rms_rotation_deg,flagged_steps,false_alarm_steps,acquiring_steps,converged_runs,convergence_s,steps_per_second,error\n",
        );
        let opt = |v: Option<f32>| v.map_or(String::new(), |x| format!("{x}"));
        for c in &self.cells {
            let f = &c.figures.mean;
            out.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},\"{}\"\n",
                c.hand,
                c.object,
                c.condition,
                c.runs,
                c.steps.map_or(String::new(), |s| s.to_string()),
                f.tracker.add_s_mm,
                c.figures.std.add_s_mm,
                f.baseline_static.add_s_mm,
                f.baseline_palm.add_s_mm,
                opt(c.ratio),
                f.tracker.rms_position_mm,
                f.tracker.rms_rotation_deg,
                f.baseline_static.rms_position_mm,
                f.baseline_static.rms_rotation_deg,
                f.flags.anomaly_steps,
                f.flags.false_alarm_steps,
                f.flags.acquiring_steps,
                c.figures.converged_runs,
                opt(f.tracker.convergence_s),
                f.steps_per_second,
                c.error.as_deref().unwrap_or("").replace('"', "'"),
            ));
        }
        out
    }
}
