//! The physics cells of a matrix: what their ratio is taken over, how a drop is judged and
//! how faithful their truth was.
//!
//! - The ratio window ([`RatioWindow`]): before the first hand-object contact the object
//!   stands on the table where it was and the tracker holds vision's guess, as the no-filter
//!   baseline does; after the release (pick-place-physics) or once the object has left the hand
//!   (drop) the hand no longer says where it is. A whole-run mean would count both as the
//!   tracker's, so a physics run's tracker and baselines are re-summarized over the steps from
//!   the first contact to the release or the leaving, or to the end of the run
//!   ([`windowed`]), and the ratio is taken of those, as for a scripted cell.
//! - A drop cell is judged by whether every run flagged the loss ([`DropJudgement`]) and
//!   raised no flag before it; its ratio is shown, not counted in the matrix's median.
//! - Each cell carries the fidelity of its truths ([`TruthFidelity`]: penetrations through the
//!   tracker's own mesh, the acquisition's tilt, the free joints, the slide, the speed) and the
//!   targets of issue 22 they miss ([`TruthFidelity::failures`]).

use serde::{Deserialize, Deserializer, Serialize};

use crate::sim::figures::RunFigures;
use crate::sim::metrics::ErrorAccumulator;
use crate::sim::physics::PhysicsFacts;
use crate::sim::step::TrackedStep;
use crate::sim::Scenario;

/// Fidelity targets of the physics truth (issue 22), checked in every cell.
pub mod targets {
    /// Largest 99th percentile of the link-in-mesh penetration over the contact steps, mm.
    pub const P99_MESH_PENETRATION_MM: f32 = 0.5;
    /// Deepest link sample inside the object mesh, and object vertex inside a link mesh, mm.
    pub const MAX_MESH_PENETRATION_MM: f32 = 1.5;
    /// Largest free-joint tracking error, degrees.
    pub const FREE_JOINT_ERROR_DEG: f32 = 2.0;
    /// Least tilt of the object in the palm from first contact to lift-off, degrees.
    pub const ACQUISITION_TILT_DEG: f32 = 5.0;
    /// Least slide in the hand (slip), mm.
    pub const SLID_MM: f32 = 5.0;
}

/// An f32 figure that the JSON wrote as `null` (a NaN or an infinity) read back as NaN (the
/// plain figures of [`TruthFidelity`] here, of a cell in [`super::read_back`]).
pub fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    Ok(Option::<f32>::deserialize(d)?.unwrap_or(f32::NAN))
}

/// The tracked steps `[from, to)` a physics run's ratio is taken over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RatioWindow {
    /// The first step with a hand-object contact.
    pub from: usize,
    /// The release (pick-place-physics), the step the object has left the hand (drop), else
    /// the end of the run; exclusive.
    pub to: usize,
}

impl RatioWindow {
    /// The window of a run of `steps` steps whose truth did `facts`; `None` when the hand
    /// never touched the object (or released it at once).
    pub fn of(facts: &PhysicsFacts, steps: usize) -> Option<RatioWindow> {
        let events = &facts.events;
        let from = events.first_contact?;
        let to = events
            .release
            .or(events.left_hand)
            .unwrap_or(steps)
            .min(steps);
        (to > from).then_some(RatioWindow { from, to })
    }
}

/// `figures` with the tracker's and both baselines' errors summarized over `window` of
/// `steps` only (the flags, the speed and the phase figures stay the whole run's).
pub fn windowed(
    figures: &RunFigures,
    steps: &[TrackedStep],
    window: RatioWindow,
    threshold_mm: f32,
) -> RunFigures {
    let mut tracker = ErrorAccumulator::new(threshold_mm);
    let mut baseline_static = ErrorAccumulator::new(threshold_mm);
    let mut baseline_palm = ErrorAccumulator::new(threshold_mm);
    for step in &steps[window.from.min(steps.len())..window.to.min(steps.len())] {
        tracker.push(step.t, &step.error);
        baseline_static.push(step.t, &step.baseline_static);
        baseline_palm.push(step.t, &step.baseline_palm);
    }
    RunFigures {
        tracker: tracker.summary(),
        baseline_static: baseline_static.summary(),
        baseline_palm: baseline_palm.summary(),
        ..figures.clone()
    }
}

/// How the tracker did on a drop cell: the loss flagged in every run, no flag before it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DropJudgement {
    /// Runs that flagged the loss after the object left the hand.
    pub detected_runs: usize,
    /// Mean steps from the object leaving the hand to the first flag, over the runs that
    /// flagged it.
    pub detection_latency_steps: Option<f32>,
    /// Steps flagged before the object left the hand, summed over the runs.
    pub flags_before_removal: usize,
}

impl DropJudgement {
    /// The judgement of a drop cell's runs.
    pub fn of(runs: &[&RunFigures]) -> DropJudgement {
        let latencies: Vec<f32> = runs
            .iter()
            .filter_map(|f| f.flags.detection_latency_steps)
            .map(|s| s as f32)
            .collect();
        DropJudgement {
            detected_runs: latencies.len(),
            detection_latency_steps: (!latencies.is_empty())
                .then(|| latencies.iter().sum::<f32>() / latencies.len() as f32),
            flags_before_removal: runs
                .iter()
                .filter_map(|f| f.phases.as_ref()?.flags_before_removal)
                .sum(),
        }
    }

    /// Whether the cell passes: all of its `runs` flagged the loss, none flagged before it.
    pub fn passes(&self, runs: usize) -> bool {
        runs > 0 && self.detected_runs == runs && self.flags_before_removal == 0
    }
}

/// The fidelity of a cell's truths: the worst of its runs for each figure.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthFidelity {
    /// Largest over the runs of the 99th percentile (over the steps with a hand-object
    /// contact) of the deepest link sample inside the tracker's object mesh, mm
    /// ([`crate::sim::physics::fidelity::Fidelity`]; `None` without runs).
    pub max_p99_mesh_penetration_mm: Option<f32>,
    /// Deepest link sample inside the object mesh over the runs, mm.
    pub max_mesh_penetration_mm: Option<f32>,
    /// Deepest object mesh vertex inside a link mesh over the runs, mm.
    pub max_object_in_link_mm: Option<f32>,
    /// Least tilt of the object in the palm from first contact to lift-off, degrees.
    pub min_acquisition_tilt_deg: Option<f32>,
    /// Largest free-joint tracking error, degrees.
    #[serde(deserialize_with = "nan_if_null")]
    pub max_free_joint_error_deg: f32,
    /// Least slide in the hand, mm (slip).
    pub min_slid_mm: Option<f32>,
    /// Slowest truth, simulated seconds per wall-clock second (under the matrix's load).
    #[serde(deserialize_with = "nan_if_null")]
    pub min_real_time_factor: f32,
    /// Runs whose truth never lifted the object off the table.
    pub runs_without_lift_off: usize,
}

/// The largest of the values, `None` without any.
fn max_of(values: impl Iterator<Item = f32>) -> Option<f32> {
    values.reduce(f32::max)
}

impl TruthFidelity {
    /// The fidelity of the truths `facts` (one per run).
    pub fn of(facts: &[&PhysicsFacts]) -> TruthFidelity {
        let mesh = |f: &dyn Fn(&PhysicsFacts) -> f32| max_of(facts.iter().map(|&x| f(x)));
        TruthFidelity {
            max_p99_mesh_penetration_mm: mesh(&|f| f.fidelity.p99_mesh_penetration_mm),
            max_mesh_penetration_mm: mesh(&|f| f.fidelity.max_mesh_penetration_mm),
            max_object_in_link_mm: mesh(&|f| f.fidelity.max_object_in_link_mm),
            min_acquisition_tilt_deg: facts
                .iter()
                .filter_map(|f| f.acquisition_tilt_deg)
                .reduce(f32::min),
            max_free_joint_error_deg: max_of(facts.iter().map(|f| f.free_joint_error_max_deg))
                .unwrap_or(0.0),
            min_slid_mm: facts.iter().filter_map(|f| f.slid_mm).reduce(f32::min),
            min_real_time_factor: facts
                .iter()
                .map(|f| f.real_time_factor)
                .reduce(f32::min)
                .unwrap_or(0.0),
            runs_without_lift_off: facts.iter().filter(|f| f.lift_off_s.is_none()).count(),
        }
    }

    /// The targets of issue 22 these truths of `scenario` miss, each `target: detail`
    /// (`free joint error: 8.43° > 2°`; empty when every one holds). The speed is not judged
    /// here: the matrix's truths run beside its trackers (the target is measured alone, with
    /// `simulate`). Every scenario starts with an acquisition from the table.
    pub fn failures(&self, scenario: Scenario) -> Vec<String> {
        use targets::*;
        let mut out = Vec::new();
        let mut above = |name: &str, value: Option<f32>, max: f32, unit: &str| {
            if let Some(v) = value.filter(|&v| v > max) {
                out.push(format!("{name}: {v:.2}{unit} > {max}{unit}"));
            }
        };
        above(
            "p99 mesh penetration",
            self.max_p99_mesh_penetration_mm,
            P99_MESH_PENETRATION_MM,
            " mm",
        );
        above(
            "mesh penetration",
            self.max_mesh_penetration_mm,
            MAX_MESH_PENETRATION_MM,
            " mm",
        );
        above(
            "object in link",
            self.max_object_in_link_mm,
            MAX_MESH_PENETRATION_MM,
            " mm",
        );
        above(
            "free joint error",
            Some(self.max_free_joint_error_deg),
            FREE_JOINT_ERROR_DEG,
            "°",
        );
        if self.runs_without_lift_off > 0 {
            out.push(format!(
                "lift-off: {} run(s) never lifted off",
                self.runs_without_lift_off
            ));
        }
        match self.min_acquisition_tilt_deg {
            Some(t) if t < ACQUISITION_TILT_DEG => {
                out.push(format!(
                    "acquisition tilt: {t:.2}° < {ACQUISITION_TILT_DEG}°"
                ));
            }
            None => out.push("acquisition tilt: none".to_string()),
            _ => {}
        }
        if scenario == Scenario::Slip {
            match self.min_slid_mm {
                Some(s) if s < SLID_MM => out.push(format!("slide: {s:.2} mm < {SLID_MM} mm")),
                None => out.push("slide: none".to_string()),
                _ => {}
            }
        }
        out
    }
}

/// What a physics cell adds to its figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PhysicsCell {
    /// The scenario.
    pub scenario: Scenario,
    /// Mean over the runs of the ratio window's start and end, seconds (`None` when no run
    /// had one: those runs are judged over the whole run).
    pub window_s: Option<(f32, f32)>,
    /// The fidelity of the cell's truths.
    pub truth: TruthFidelity,
    /// drop: how the loss was flagged.
    pub drop: Option<DropJudgement>,
}

impl PhysicsCell {
    /// Whether the cell's ratio counts in the matrix's median (not a drop's).
    pub fn in_median(&self) -> bool {
        self.scenario != Scenario::Drop
    }
}
