//! The figures of an evaluation matrix: one [`CellResult`] per hand x object x condition
//! (the [`Aggregate`] of its runs' [`crate::sim::figures::RunFigures`]), the whole
//! [`MatrixReport`] with its summary, and its text table and CSV forms.
//!
//! The JSON and CSV keys stay those of before the figures were one struct (an interface):
//! [`CellResult`]'s `Serialize` and [`MatrixReport::csv`] name them (`no_filter_add_s_mm`
//! for the "no filter" baseline's ADD-S, `flagged_steps` for the flags, ...). The JSON reads
//! back into the same report ([`super::read_back`]: how `inhand evaluate merge` reads the
//! shards).

use serde::{Deserialize, Serialize, Serializer};

use super::conditions::Condition;
use super::physics::PhysicsCell;
use super::shard::ShardInfo;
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
    /// A physics cell's window, drop judgement and truth fidelity (`None` for a scripted
    /// one). Its `figures` accuracy is over the ratio window
    /// ([`super::physics::RatioWindow`]).
    pub physics: Option<PhysicsCell>,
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
            #[serde(skip_serializing_if = "Option::is_none")]
            in_median: Option<bool>,
            #[serde(skip_serializing_if = "Option::is_none")]
            ratio_window_s: Option<(f32, f32)>,
            #[serde(skip_serializing_if = "Option::is_none")]
            drop: Option<&'a super::physics::DropJudgement>,
            #[serde(skip_serializing_if = "Option::is_none")]
            truth: Option<&'a super::physics::TruthFidelity>,
            #[serde(skip_serializing_if = "Option::is_none")]
            truth_failures: Option<Vec<String>>,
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
            in_median: self.physics.as_ref().map(PhysicsCell::in_median),
            ratio_window_s: self.physics.as_ref().and_then(|p| p.window_s),
            drop: self.physics.as_ref().and_then(|p| p.drop.as_ref()),
            truth: self.physics.as_ref().map(|p| &p.truth),
            truth_failures: self.truth_failures(),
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
    /// Aggregates the runs of one cell (a physics cell's runs with their figures over the
    /// ratio window already, `physics` what it adds).
    pub fn new(
        hand: &str,
        object: &str,
        condition: &Condition,
        steps: Option<usize>,
        runs: &[std::result::Result<RunResult, String>],
        physics: Option<PhysicsCell>,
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
            physics,
        }
    }

    /// Whether the cell's ratio counts in the matrix's median and worst (every cell but a
    /// drop's, which is judged by its flags).
    pub fn in_median(&self) -> bool {
        self.physics.as_ref().is_none_or(PhysicsCell::in_median)
    }

    /// Whether the cell meets its target: the ratio <= [`CELL_TARGET_RATIO`]; a drop cell,
    /// the loss flagged in every run and no flag before it.
    pub fn passes(&self) -> bool {
        if self.error.is_some() {
            return false;
        }
        match self.physics.as_ref().and_then(|p| p.drop) {
            Some(drop) => drop.passes(self.runs),
            None => self.ratio.is_some_and(|r| r <= CELL_TARGET_RATIO),
        }
    }

    /// The fidelity targets a physics cell's truths miss (`None` for a scripted cell).
    pub fn truth_failures(&self) -> Option<Vec<String>> {
        self.physics.as_ref().map(|p| p.truth.failures(p.scenario))
    }
}

/// The whole matrix (or a shard's share of it: then `shard` says which).
#[derive(Clone, Debug, Serialize, Deserialize)]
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
    /// Median ratio over the cells that ran, but drop cells (judged by their flags).
    pub median_ratio: Option<f32>,
    /// Largest ratio of those cells (the worst cell).
    pub worst_ratio: Option<f32>,
    /// A shard's share of the matrix (`inhand evaluate --shard K/N`); `None`, and no key in
    /// the JSON, for a whole matrix.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<ShardInfo>,
}

/// What a report says of its matrix besides its cells: from its spec, or read back from a
/// shard's report.
#[derive(Clone, Debug, PartialEq)]
pub struct MatrixHeader {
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
}

impl MatrixHeader {
    /// The header of `spec`'s matrix.
    pub fn of(spec: &MatrixSpec) -> MatrixHeader {
        MatrixHeader {
            conditions: spec.conditions.iter().map(|c| c.name.clone()).collect(),
            runs: spec.base.runs,
            seconds: spec.base.seconds,
            particles: spec.base.particles,
            seed: spec.base.seed,
        }
    }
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
        MatrixReport::assemble(
            MatrixHeader::of(spec),
            cells,
            truths,
            truth_seconds,
            wall_seconds,
        )
    }

    /// What the report says of its matrix besides its cells.
    pub fn header(&self) -> MatrixHeader {
        MatrixHeader {
            conditions: self.conditions.clone(),
            runs: self.runs,
            seconds: self.seconds,
            particles: self.particles,
            seed: self.seed,
        }
    }

    /// Collects the cells of the matrix `header` describes and their summary (a whole
    /// matrix: no shard).
    pub fn assemble(
        header: MatrixHeader,
        cells: Vec<CellResult>,
        truths: usize,
        truth_seconds: f64,
        wall_seconds: f64,
    ) -> MatrixReport {
        let mut ratios: Vec<f32> = cells
            .iter()
            .filter(|c| c.in_median())
            .filter_map(|c| c.ratio)
            .collect();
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
            conditions: header.conditions,
            runs: header.runs,
            seconds: header.seconds,
            particles: header.particles,
            seed: header.seed,
            cells_passing: cells.iter().filter(|c| c.passes()).count(),
            worst_ratio: ratios.last().copied(),
            median_ratio,
            cells,
            truths,
            truth_seconds,
            wall_seconds,
            shard: None,
        }
    }

    /// The readable table: one line per cell (a physics cell's truth, and a drop cell's
    /// flags, on lines of their own under it), then the summary.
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
            out.push_str(&table_row(c));
            if let Some(physics) = &c.physics {
                out.push_str(&physics_lines(c, physics));
            }
            if let Some(e) = &c.error {
                out.push_str(&format!("    (some runs failed: {e})\n"));
            }
        }
        out.push_str(&self.summary());
        out
    }

    /// The summary lines: cells passing, median and worst ratio, the drop cells, the physics
    /// truths' fidelity, wall time.
    pub fn summary(&self) -> String {
        let ran = self.cells.iter().filter(|c| c.runs > 0).count();
        let judged: Vec<&CellResult> = self.cells.iter().filter(|c| c.in_median()).collect();
        let worst = judged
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
            judged.iter().filter(|c| c.passes()).count(),
            judged.len(),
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
        out.push_str(&self.physics_summary());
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

    /// The summary's lines on the drop cells and the physics truths (none without physics
    /// cells).
    fn physics_summary(&self) -> String {
        let mut out = String::new();
        let drops: Vec<&CellResult> = self.cells.iter().filter(|c| !c.in_median()).collect();
        if !drops.is_empty() {
            out.push_str(&format!(
                "drop (judged by its flags, not in the median): {} of {} cells flagged the loss in every run with no flag before it\n",
                drops.iter().filter(|c| c.passes()).count(),
                drops.len()
            ));
        }
        let physics: Vec<(&CellResult, Vec<String>)> = self
            .cells
            .iter()
            .filter_map(|c| Some((c, c.truth_failures()?)))
            .collect();
        if physics.is_empty() {
            return out;
        }
        let failing: Vec<&(&CellResult, Vec<String>)> =
            physics.iter().filter(|(_, f)| !f.is_empty()).collect();
        out.push_str(&format!(
            "physics truths: {} of {} cells meet the fidelity targets\n",
            physics.len() - failing.len(),
            physics.len(),
        ));
        // Per target missed, the cells; then the truths that miss one (a scenario's cells
        // share its truths), per hand and object.
        let mut targets: Vec<(String, usize)> = Vec::new();
        let mut truths: Vec<(String, Vec<String>)> = Vec::new();
        for (cell, failures) in &failing {
            for failure in failures {
                let target = failure.split(':').next().unwrap_or(failure).to_string();
                match targets.iter_mut().find(|(t, _)| *t == target) {
                    Some((_, n)) => *n += 1,
                    None => targets.push((target, 1)),
                }
            }
            let pair = format!("{} / {}", cell.hand, cell.object);
            let scenario = cell.physics.as_ref().map_or("", |p| p.scenario.name());
            match truths.iter_mut().find(|(p, _)| *p == pair) {
                Some((_, s)) if s.iter().any(|x| x == scenario) => {}
                Some((_, s)) => s.push(scenario.to_string()),
                None => truths.push((pair, vec![scenario.to_string()])),
            }
        }
        if !failing.is_empty() {
            let list = |v: Vec<String>, sep: &str| v.join(sep);
            out.push_str(&format!(
                "  targets missed (cells): {}\n  truths that miss one: {}\n",
                list(
                    targets
                        .into_iter()
                        .map(|(t, n)| format!("{t} {n}"))
                        .collect(),
                    ", "
                ),
                list(
                    truths
                        .into_iter()
                        .map(|(p, s)| format!("{p}: {}", s.join(", ")))
                        .collect(),
                    "; "
                ),
            ));
        }
        out
    }

    /// The cells as CSV (a header line, then one line per cell; the physics columns are
    /// empty for a scripted cell).
    pub fn csv(&self) -> String {
        let mut out = String::from(
            "hand,object,condition,runs,steps,add_s_mm,add_s_std_mm,no_filter_add_s_mm,palm_add_s_mm,ratio,rms_position_mm,rms_rotation_deg,no_filter_rms_position_mm,no_filter_rms_rotation_deg,flagged_steps,false_alarm_steps,acquiring_steps,converged_runs,convergence_s,steps_per_second,",
        );
        out.push_str(PHYSICS_COLUMNS);
        out.push_str(",error\n");
        let opt = |v: Option<f32>| v.map_or(String::new(), |x| format!("{x}"));
        for c in &self.cells {
            let f = &c.figures.mean;
            out.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},\"{}\"\n",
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
                physics_csv(c),
                c.error.as_deref().unwrap_or("").replace('"', "'"),
            ));
        }
        out
    }
}

/// The CSV columns of a physics cell, in [`physics_csv`]'s order: the ratio window, the
/// drop judgement, the truth's fidelity (the keys of `truth` in the JSON) and the targets it
/// misses (`; ` between them).
const PHYSICS_COLUMNS: &str = "in_median,ratio_from_s,ratio_to_s,detected_runs,detection_latency_steps,flags_before_removal,max_p99_mesh_penetration_mm,max_mesh_penetration_mm,max_object_in_link_mm,min_acquisition_tilt_deg,max_free_joint_error_deg,min_slid_mm,min_real_time_factor,runs_without_lift_off,truth_failures";

/// A cell's values of [`PHYSICS_COLUMNS`], comma separated (empty for a scripted cell).
fn physics_csv(c: &CellResult) -> String {
    let opt = |v: Option<f32>| v.map_or(String::new(), |x| format!("{x}"));
    let Some(p) = &c.physics else {
        return ",".repeat(PHYSICS_COLUMNS.matches(',').count());
    };
    let t = &p.truth;
    let drop = p.drop.as_ref();
    [
        c.in_median().to_string(),
        opt(p.window_s.map(|w| w.0)),
        opt(p.window_s.map(|w| w.1)),
        drop.map_or(String::new(), |d| d.detected_runs.to_string()),
        opt(drop.and_then(|d| d.detection_latency_steps)),
        drop.map_or(String::new(), |d| d.flags_before_removal.to_string()),
        opt(t.max_p99_mesh_penetration_mm),
        opt(t.max_mesh_penetration_mm),
        opt(t.max_object_in_link_mm),
        opt(t.min_acquisition_tilt_deg),
        t.max_free_joint_error_deg.to_string(),
        opt(t.min_slid_mm),
        t.min_real_time_factor.to_string(),
        t.runs_without_lift_off.to_string(),
        format!("\"{}\"", p.truth.failures(p.scenario).join("; ")),
    ]
    .join(",")
}

/// A cell's line of the table.
fn table_row(c: &CellResult) -> String {
    let f = &c.figures.mean;
    let converged = c.figures.converged_runs;
    let conv = match f.tracker.convergence_s {
        Some(t) => format!("{converged}/{} {t:.1}s", c.runs),
        None => format!("{converged}/{}", c.runs),
    };
    let mark = if c.passes() { ' ' } else { '*' };
    format!(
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
    )
}

/// The lines under a physics cell: its ratio window, a drop's flags, its truth's fidelity
/// and the targets that truth misses.
fn physics_lines(c: &CellResult, p: &PhysicsCell) -> String {
    let mm = |v: Option<f32>| v.map_or("n/a".to_string(), |v| format!("{v:.2} mm"));
    let window = p
        .window_s
        .map_or("whole run".to_string(), |(a, b)| format!("{a:.1}-{b:.1} s"));
    let mut out = String::new();
    if let Some(d) = &p.drop {
        out.push_str(&format!(
            "    drop (not in the median): loss flagged in {}/{} runs, latency {} steps, {} flag(s) before it\n",
            d.detected_runs,
            c.runs,
            d.detection_latency_steps
                .map_or("n/a".to_string(), |l| format!("{l:.1}")),
            d.flags_before_removal,
        ));
    }
    let t = &p.truth;
    let failures = p.truth.failures(p.scenario);
    out.push_str(&format!(
        "    truth: mesh penetration p99 {} (max {}), object in link {}, acquisition tilt >= {}, free joints <= {:.2}°, slid >= {}, {:.1}x real time{}; ratio over {window}; {}\n",
        mm(t.max_p99_mesh_penetration_mm),
        mm(t.max_mesh_penetration_mm),
        mm(t.max_object_in_link_mm),
        t.min_acquisition_tilt_deg
            .map_or("n/a".to_string(), |v| format!("{v:.1}°")),
        t.max_free_joint_error_deg,
        mm(t.min_slid_mm),
        t.min_real_time_factor,
        if t.runs_without_lift_off > 0 {
            format!(", {} run(s) without lift-off", t.runs_without_lift_off)
        } else {
            String::new()
        },
        if failures.is_empty() {
            "targets met".to_string()
        } else {
            format!("FAILS: {}", failures.join("; "))
        },
    ));
    out
}
