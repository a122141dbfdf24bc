//! Runs an evaluation matrix: every hand x object x condition, R runs each, in parallel over
//! the cores.
//!
//! The true trajectory depends on the hand, the object and the condition's motion, timing
//! and tactile mode, not on its measurement noise or initial error
//! ([`SimConfig::truth_key`]): it is simulated once per distinct key and shared by every run
//! of every cell that has it. Then every (cell, run) is one job of a parallel loop; a run is
//! deterministic whatever the thread it lands on, so the figures do not depend on the
//! number of cores, only the steps/s do (they are measured under the matrix's own load).
//!
//! A physics cell's runs are judged over their ratio window ([`super::physics`]) as they
//! finish, and their steps dropped; the cell carries its truths' fidelity.
//!
//! A shard ([`run_shard`]) runs the cells of its truths only ([`ShardPlan`]): the same jobs
//! on the same truths, so each of its cells has the figures it has in the whole matrix.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use rayon::prelude::*;

use super::physics::{windowed, DropJudgement, PhysicsCell, RatioWindow, TruthFidelity};
use super::shard::{assign, MatrixRecord, Shard, ShardInfo};
use super::spec::MatrixSpec;
use super::table::{CellResult, MatrixReport};
use crate::hand::{HandModel, HandOptions};
use crate::object::ObjectModel;
use crate::sim::run::{run_once, RunResult, SimBackend, SimSetup};
use crate::sim::{Scenario, SimConfig};
use crate::Result;

/// An object's name in the table: its file stem (`bottle`, `mustard_bottle`).
fn display_name(path: &std::path::Path) -> String {
    path.file_stem().map_or_else(
        || path.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// One cell of the matrix.
#[derive(Clone, Debug)]
struct Cell {
    hand: usize,
    object: usize,
    condition: usize,
    config: SimConfig,
}

/// A truth shared by the cells with the same hand, object and truth key; `Err` when the
/// simulation cannot be set up (e.g. no grasp of this object by this hand).
type SharedTruth = std::result::Result<Arc<SimSetup>, String>;

/// A run's outcome: its result, or why it could not run.
type Outcome = std::result::Result<RunResult, String>;

/// Runs the matrix; `progress(done, total)` is called after every finished run (from any
/// thread). Cells whose truth cannot be simulated are reported with their error, not
/// dropped.
pub fn run_matrix(
    spec: &MatrixSpec,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<MatrixReport> {
    run_share(spec, None, progress)
}

/// Runs shard `shard` of the matrix ([`super::shard`]): the cells of its truths, every run
/// of each, with their figures as the whole matrix has them; the report holds those cells
/// (in the matrix's order) and says which they are ([`MatrixReport::shard`]).
pub fn run_shard(
    spec: &MatrixSpec,
    shard: Shard,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<MatrixReport> {
    // The fields are public: a shard built by hand is checked as `K/N` text is.
    let shard = Shard::new(shard.index, shard.count)?;
    run_share(spec, Some(shard), progress)
}

/// Runs the cells of `shard` (all of them for `None`).
fn run_share(
    spec: &MatrixSpec,
    shard: Option<Shard>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<MatrixReport> {
    let start = Instant::now();
    spec.base.validate()?;
    let hands: Vec<Arc<HandModel>> = spec
        .hands
        .iter()
        .map(|p| HandModel::load_urdf(p, &HandOptions::default()).map(Arc::new))
        .collect::<Result<_>>()?;
    let objects: Vec<Arc<ObjectModel>> = spec
        .objects
        .iter()
        .map(|p| ObjectModel::load(p, glam::Vec3::ONE).map(Arc::new))
        .collect::<Result<_>>()?;
    let all = matrix_cells(spec, hands.len(), objects.len())?;
    let plan = ShardPlan::of(&all, shard.map_or(1, |s| s.count));
    let held = plan.cells_of(shard.map_or(0, |s| s.index));
    let cells: Vec<Cell> = held.iter().map(|&c| all[c].clone()).collect();
    let (truths, truth_of_cell) = shared_truths(&cells, &hands, &objects);
    let truth_seconds = start.elapsed().as_secs_f64();
    let per_cell = run_cells(&cells, &truths, &truth_of_cell, progress);
    let cell_results = cells
        .iter()
        .zip(per_cell)
        .enumerate()
        .map(|(c, (cell, runs))| {
            let setup = truths[truth_of_cell[c]].as_ref().ok();
            CellResult::new(
                &hands[cell.hand].name,
                &display_name(&spec.objects[cell.object]),
                &spec.conditions[cell.condition],
                setup.map(|s| s.truth.len),
                &runs,
                setup.and_then(|s| physics_cell(s, &runs)),
            )
        })
        .collect();
    let mut report = MatrixReport::new(
        spec,
        cell_results,
        truths.len(),
        truth_seconds,
        start.elapsed().as_secs_f64(),
    );
    if let Some(shard) = shard {
        let matrix = MatrixRecord::of(spec)?;
        report.shard = Some(ShardInfo {
            index: shard.index,
            count: shard.count,
            fingerprint: matrix.fingerprint(),
            matrix,
            truths: plan.truths_of(shard.index),
            total_truths: plan.shard_of_truth.len(),
            cells: held,
            total_cells: all.len(),
        });
    }
    Ok(report)
}

/// How a matrix splits into shards ([`super::shard`]): the truth of every cell and the
/// shard of every truth.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShardPlan {
    /// Every cell's truth (hand-major, then object, then condition): its index among the
    /// matrix's truths, numbered in the order of their first cell.
    pub truth_of_cell: Vec<usize>,
    /// Every truth's shard.
    pub shard_of_truth: Vec<usize>,
}

impl ShardPlan {
    /// The plan of `spec` in `count` shards, from the matrix alone (nothing is loaded or
    /// simulated; every configuration is validated).
    pub fn new(spec: &MatrixSpec, count: usize) -> Result<ShardPlan> {
        spec.base.validate()?;
        let cells = matrix_cells(spec, spec.hands.len(), spec.objects.len())?;
        Ok(ShardPlan::of(&cells, count))
    }

    /// The plan of `cells` in `count` shards: whole truths dealt by [`assign`] on their
    /// estimated work.
    fn of(cells: &[Cell], count: usize) -> ShardPlan {
        let truth_of_cell = truth_groups(cells);
        let truths = truth_of_cell.iter().max().map_or(0, |&t| t + 1);
        // The work of a truth, in tracked steps: every run of every cell sharing it, and a
        // physics truth's own simulation (one per run), about one tracked run's worth.
        let mut costs = vec![0u64; truths];
        let mut simulated = vec![false; truths];
        for (cell, &t) in cells.iter().zip(&truth_of_cell) {
            let steps = cell.config.steps() as u64;
            let runs = cell.config.runs as u64;
            costs[t] += runs * steps;
            if cell.config.scenario.is_physics() && !simulated[t] {
                simulated[t] = true;
                costs[t] += runs * steps;
            }
        }
        ShardPlan {
            shard_of_truth: assign(&costs, count),
            truth_of_cell,
        }
    }

    /// The truths of shard `index`, in order.
    pub fn truths_of(&self, index: usize) -> Vec<usize> {
        (0..self.shard_of_truth.len())
            .filter(|&t| self.shard_of_truth[t] == index)
            .collect()
    }

    /// The cells of shard `index`, in the matrix's order.
    pub fn cells_of(&self, index: usize) -> Vec<usize> {
        (0..self.truth_of_cell.len())
            .filter(|&c| self.shard_of_truth[self.truth_of_cell[c]] == index)
            .collect()
    }
}

/// Every cell, hand-major, then object, then condition, each configuration validated.
fn matrix_cells(spec: &MatrixSpec, hands: usize, objects: usize) -> Result<Vec<Cell>> {
    let mut cells = Vec::new();
    for hand in 0..hands {
        for object in 0..objects {
            for (condition, c) in spec.conditions.iter().enumerate() {
                let config = c.apply(&spec.base);
                config.validate()?;
                cells.push(Cell {
                    hand,
                    object,
                    condition,
                    config,
                });
            }
        }
    }
    Ok(cells)
}

/// One truth per distinct (hand, object, truth key), simulated in parallel, and the truth
/// of each cell (an index into the first).
fn shared_truths(
    cells: &[Cell],
    hands: &[Arc<HandModel>],
    objects: &[Arc<ObjectModel>],
) -> (Vec<SharedTruth>, Vec<usize>) {
    let truth_of_cell = truth_groups(cells);
    let truths = truth_of_cell.iter().max().map_or(0, |&t| t + 1);
    let mut first_cell = vec![0usize; truths];
    for (c, &t) in truth_of_cell.iter().enumerate().rev() {
        first_cell[t] = c;
    }
    let truths = first_cell
        .par_iter()
        .map(|&c| {
            let cell = &cells[c];
            // Every run of every cell with this truth replays it: compute it once.
            SimSetup::new(
                hands[cell.hand].clone(),
                objects[cell.object].clone(),
                cell.config.clone(),
            )
            .and_then(|mut setup| {
                setup.truth.cache()?;
                Ok(Arc::new(setup))
            })
            .map_err(|e| e.to_string())
        })
        .collect();
    (truths, truth_of_cell)
}

/// The truth of each cell: one per distinct (hand, object, truth key), numbered in the order
/// of their first cell.
fn truth_groups(cells: &[Cell]) -> Vec<usize> {
    let mut keys: BTreeMap<(usize, usize, String), usize> = BTreeMap::new();
    cells
        .iter()
        .map(|cell| {
            let next = keys.len();
            let key = (cell.hand, cell.object, cell.config.truth_key());
            *keys.entry(key).or_insert(next)
        })
        .collect()
}

/// Every (cell, run) as one job of a parallel loop; the outcomes gathered per cell, in run
/// order.
fn run_cells(
    cells: &[Cell],
    truths: &[SharedTruth],
    truth_of_cell: &[usize],
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Vec<Vec<Outcome>> {
    let jobs: Vec<(usize, usize)> = cells
        .iter()
        .enumerate()
        .flat_map(|(c, cell)| (0..cell.config.runs).map(move |r| (c, r)))
        .collect();
    let total = jobs.len();
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Outcome>>> = Mutex::new(vec![None; total]);
    jobs.par_iter().enumerate().for_each(|(k, &(c, run))| {
        let outcome = match &truths[truth_of_cell[c]] {
            Err(e) => Err(e.clone()),
            Ok(shared) => shared
                .sharing_truth(cells[c].config.clone())
                .and_then(|setup| run_once(&setup, run, &SimBackend::Cpu, &mut || {}))
                .map(|result| judged(shared, result))
                .map_err(|e| e.to_string()),
        };
        results.lock().unwrap_or_else(|p| p.into_inner())[k] = Some(outcome);
        progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
    });
    let results = results.into_inner().unwrap_or_else(|p| p.into_inner());
    let mut per_cell: Vec<Vec<Outcome>> = vec![Vec::new(); cells.len()];
    for ((c, _), outcome) in jobs.iter().zip(results) {
        if let Some(outcome) = outcome {
            per_cell[*c].push(outcome);
        }
    }
    per_cell
}

/// A finished run as its cell judges it: a physics run's accuracy over its ratio window
/// ([`RatioWindow`]; the whole run when the hand never touched the object); no steps kept.
fn judged(setup: &SimSetup, mut result: RunResult) -> RunResult {
    let threshold_mm = setup.config.convergence_threshold_m * 1e3;
    let facts = setup.truth_of(result.run).physics.as_deref();
    if let Some(window) = facts.and_then(|f| RatioWindow::of(f, result.steps.len())) {
        result.figures = windowed(&result.figures, &result.steps, window, threshold_mm);
    }
    result.steps = Vec::new();
    result
}

/// What a physics cell adds to its figures (`None` for a scripted cell): the mean ratio
/// window, a drop's judgement and the fidelity of the truths of its finished runs.
fn physics_cell(setup: &SimSetup, runs: &[Outcome]) -> Option<PhysicsCell> {
    let scenario = setup.config.scenario;
    if !scenario.is_physics() {
        return None;
    }
    let ok: Vec<&RunResult> = runs.iter().filter_map(|r| r.as_ref().ok()).collect();
    let facts: Vec<_> = ok
        .iter()
        .filter_map(|r| setup.truth_of(r.run).physics.as_deref())
        .collect();
    let windows: Vec<(f32, f32)> = facts
        .iter()
        .filter_map(|f| {
            let to = f
                .release_s
                .or(f.left_hand_s)
                .unwrap_or(setup.config.seconds);
            Some((f.first_contact_s?, to))
        })
        .collect();
    let n = windows.len() as f32;
    let figures: Vec<_> = ok.iter().map(|r| &r.figures).collect();
    Some(PhysicsCell {
        scenario,
        window_s: (!windows.is_empty()).then(|| {
            (
                windows.iter().map(|w| w.0).sum::<f32>() / n,
                windows.iter().map(|w| w.1).sum::<f32>() / n,
            )
        }),
        truth: TruthFidelity::of(&facts),
        drop: (scenario == Scenario::Drop).then(|| DropJudgement::of(&figures)),
    })
}
