//! The figures of an evaluation matrix: one [`CellResult`] per hand x object x condition
//! (means over its runs), the whole [`MatrixReport`] with its summary, and its text table
//! and CSV forms.

use serde::Serialize;

use super::conditions::Condition;
use super::matrix::MatrixSpec;
use crate::sim::report::{spread, Spread};
use crate::sim::run::RunResult;

/// A cell is "better than doing nothing" by this much at least (filter ADD-S over the
/// no-filter ADD-S; the target for every cell).
pub const CELL_TARGET_RATIO: f32 = 0.5;

/// The median cell's target ratio.
pub const MEDIAN_TARGET_RATIO: f32 = 0.25;

/// One cell: means over its runs.
#[derive(Clone, Debug, Serialize)]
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
    /// Tracker mean ADD-S, mm (mean and std over runs).
    pub add_s_mm: Spread,
    /// "No filter" (the initial guess held) mean ADD-S, mm.
    pub no_filter_add_s_mm: f32,
    /// "Attached to the palm" mean ADD-S, mm.
    pub palm_add_s_mm: f32,
    /// `add_s_mm.mean / no_filter_add_s_mm` (`None` without runs).
    pub ratio: Option<f32>,
    /// Tracker RMS of the observable position error, mm.
    pub rms_position_mm: f32,
    /// Tracker RMS of the observable rotation error, degrees.
    pub rms_rotation_deg: f32,
    /// "No filter" RMS of the observable position error, mm.
    pub no_filter_rms_position_mm: f32,
    /// "No filter" RMS of the observable rotation error, degrees.
    pub no_filter_rms_rotation_deg: f32,
    /// Steps flagged implausible (all runs).
    pub flagged_steps: usize,
    /// Of those, while the object was held (false alarms).
    pub false_alarm_steps: usize,
    /// Implausible steps before the object was first found (all runs).
    pub acquiring_steps: usize,
    /// Runs whose ADD-S settled below the convergence threshold.
    pub converged_runs: usize,
    /// Mean convergence time of the converged runs, s.
    pub convergence_s: Option<f32>,
    /// Mean tracker steps per second (under the matrix's load).
    pub steps_per_second: f32,
    /// Mean detection latency of a removal, steps (grasp-failure cells).
    pub detection_latency_steps: Option<f32>,
}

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
        let add_s = spread(ok.iter().map(|r| r.tracker.add_s_mm));
        let no_filter = mean(ok.iter().map(|r| r.baseline_static.add_s_mm)).unwrap_or(0.0);
        let converged: Vec<f32> = ok.iter().filter_map(|r| r.tracker.convergence_s).collect();
        CellResult {
            hand: hand.to_string(),
            object: object.to_string(),
            condition: condition.name.clone(),
            condition_flags: condition.description(),
            runs: ok.len(),
            steps,
            error,
            add_s_mm: add_s,
            no_filter_add_s_mm: no_filter,
            palm_add_s_mm: mean(ok.iter().map(|r| r.baseline_palm.add_s_mm)).unwrap_or(0.0),
            ratio: (!ok.is_empty()).then(|| add_s.mean / no_filter.max(1e-6)),
            rms_position_mm: mean(ok.iter().map(|r| r.tracker.rms_position_mm)).unwrap_or(0.0),
            rms_rotation_deg: mean(ok.iter().map(|r| r.tracker.rms_rotation_deg)).unwrap_or(0.0),
            no_filter_rms_position_mm: mean(ok.iter().map(|r| r.baseline_static.rms_position_mm))
                .unwrap_or(0.0),
            no_filter_rms_rotation_deg: mean(ok.iter().map(|r| r.baseline_static.rms_rotation_deg))
                .unwrap_or(0.0),
            flagged_steps: ok.iter().map(|r| r.anomalies.anomaly_steps).sum(),
            false_alarm_steps: ok.iter().map(|r| r.anomalies.false_alarm_steps).sum(),
            acquiring_steps: ok.iter().map(|r| r.anomalies.acquiring_steps).sum(),
            converged_runs: converged.len(),
            convergence_s: mean(converged),
            steps_per_second: mean(ok.iter().map(|r| r.steps_per_second)).unwrap_or(0.0),
            detection_latency_steps: mean(
                ok.iter()
                    .filter_map(|r| r.anomalies.detection_latency_steps)
                    .map(|s| s as f32),
            ),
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
            let conv = match c.convergence_s {
                Some(t) => format!("{}/{} {:.1}s", c.converged_runs, c.runs, t),
                None => format!("{}/{}", c.converged_runs, c.runs),
            };
            let mark = if c.passes() { ' ' } else { '*' };
            out.push_str(&format!(
                "{:<16} {:<16} {:<30} {:>5.2}±{:<5.2} {:>9.2} {:>8.2} {:>5.2}{} {:>7.2}/{:<7.2} {:>4}({:>3}) {:>9} {:>7.0}\n",
                c.hand,
                c.object,
                c.condition,
                c.add_s_mm.mean,
                c.add_s_mm.std,
                c.no_filter_add_s_mm,
                c.palm_add_s_mm,
                c.ratio.unwrap_or(f32::NAN),
                mark,
                c.rms_position_mm,
                c.rms_rotation_deg,
                c.flagged_steps,
                c.false_alarm_steps,
                conv,
                c.steps_per_second,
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
        let flagged: usize = self.cells.iter().map(|c| c.false_alarm_steps).sum();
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
            out.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},\"{}\"\n",
                c.hand,
                c.object,
                c.condition,
                c.runs,
                c.steps.map_or(String::new(), |s| s.to_string()),
                c.add_s_mm.mean,
                c.add_s_mm.std,
                c.no_filter_add_s_mm,
                c.palm_add_s_mm,
                opt(c.ratio),
                c.rms_position_mm,
                c.rms_rotation_deg,
                c.no_filter_rms_position_mm,
                c.no_filter_rms_rotation_deg,
                c.flagged_steps,
                c.false_alarm_steps,
                c.acquiring_steps,
                c.converged_runs,
                opt(c.convergence_s),
                c.steps_per_second,
                c.error.as_deref().unwrap_or("").replace('"', "'"),
            ));
        }
        out
    }
}
