//! Errors of an estimated object trajectory against the truth (paper IV.A, Fig. 11, 13).
//!
//! - Per-axis errors in the TRUE object frame about the object centroid: position
//!   `R_trueᵀ(T_est·c − T_true·c)` in millimetres, rotation the rotation vector of
//!   `R_trueᵀ R_est` in degrees. (About the centroid, so a rotation error does not show up as a
//!   translation error when the mesh origin is far from the object, as in the YCB scans.)
//! - Observable coordinates: for an object symmetric about an axis (a bottle), translation
//!   along and rotation about that axis cannot be observed from contacts (paper IV.A); the
//!   RMS figures `rms_position_mm` / `rms_rotation_deg` leave them out. The axis is found
//!   from the object's principal moments (two within [`SYMMETRY_TOLERANCE`] of each other).
//! - ADD: mean distance of model points under the two poses; ADD-S: mean distance from each
//!   estimated model point to the true object's surface (symmetric objects: a bottle turned
//!   about its axis has ADD-S 0). The surface distance comes from the object's distance field,
//!   not from the nearest of the sampled model points: those lie ~10 mm apart on a bottle, so
//!   the nearest one is usually the point itself and such an "ADD-S" counts a turn about the
//!   axis almost like ADD does (the definition takes the minimum over the whole model).
//! - Convergence time: the first time from which ADD-S stays below the threshold.

use std::sync::Arc;

use glam::Vec3;
use serde::Serialize;

use super::digits::principal_axes;
use crate::distance::DistanceField;
use crate::object::ObjectModel;
use crate::pose::Pose;

/// Two principal moments within this relative difference make the object symmetric about the
/// third axis.
pub const SYMMETRY_TOLERANCE: f32 = 0.08;

/// Model points used for ADD / ADD-S (a deterministic subset of the mesh vertices).
pub const ADD_POINTS: usize = 400;

/// Facts about the object the metrics need.
#[derive(Clone, Debug)]
pub struct ErrorModel {
    /// Volume centroid, object frame.
    pub centroid: Vec3,
    /// Unit symmetry axis in the object frame, if the object has one.
    pub symmetry_axis: Option<Vec3>,
    /// Model points, object frame.
    pub points: Vec<Vec3>,
    /// The object's surface (distances for ADD-S), object frame.
    surface: Arc<DistanceField>,
}

/// One step's errors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StepError {
    /// Position error per object axis, mm.
    pub position_mm: [f32; 3],
    /// Rotation error per object axis, degrees.
    pub rotation_deg: [f32; 3],
    /// Position error norm on the observable coordinates, mm.
    pub observable_position_mm: f32,
    /// Rotation error norm on the observable coordinates, degrees.
    pub observable_rotation_deg: f32,
    /// ADD, mm.
    pub add_mm: f32,
    /// ADD-S, mm.
    pub add_s_mm: f32,
}

impl ErrorModel {
    /// Derives the error model of an object whose distance field is `surface` (any
    /// `d_max`: ADD-S uses unbounded queries).
    pub fn new(object: &ObjectModel, surface: Arc<DistanceField>) -> Self {
        let positions = &object.mesh.positions;
        let (_, axes, moments) = principal_axes(positions);
        let close = |a: f32, b: f32| (a - b).abs() <= SYMMETRY_TOLERANCE * a.max(b);
        let symmetry_axis = if close(moments[0], moments[1]) && !close(moments[1], moments[2]) {
            Some(axes[2])
        } else if close(moments[1], moments[2]) && !close(moments[0], moments[1]) {
            Some(axes[0])
        } else {
            None
        };
        let stride = (positions.len() / ADD_POINTS).max(1);
        let points = positions.iter().step_by(stride).copied().collect();
        Self {
            centroid: object.centroid,
            symmetry_axis,
            points,
            surface,
        }
    }

    /// The errors of `estimate` against `truth` (object poses in the world).
    pub fn error(&self, truth: &Pose, estimate: &Pose) -> StepError {
        let to_object = truth.rotation.conjugate();
        let dp = to_object
            * (estimate.transform_point(self.centroid) - truth.transform_point(self.centroid));
        let dr = (to_object * estimate.rotation).normalize();
        let dr = if dr.w < 0.0 { -dr } else { dr };
        let rv = dr.to_scaled_axis();
        let (op, or) = match self.symmetry_axis {
            Some(a) => ((dp - dp.dot(a) * a).length(), (rv - rv.dot(a) * a).length()),
            None => (dp.length(), rv.length()),
        };
        let mut add = 0.0f64;
        let mut add_s = 0.0f64;
        // A model point under the estimate, seen in the true object frame.
        let to_true = truth.inverse() * *estimate;
        for p in &self.points {
            let moved = to_true.transform_point(*p);
            let shift = (moved - *p).length();
            add += shift as f64;
            // The point's own true position bounds its distance to the true surface.
            let to_surface = self
                .surface
                .closest(moved, shift + 1e-6)
                .map_or(shift, |(sd, _)| sd.abs().min(shift));
            add_s += to_surface as f64;
        }
        let n = self.points.len().max(1) as f64;
        StepError {
            position_mm: (dp * 1e3).to_array(),
            rotation_deg: (rv * (180.0 / std::f32::consts::PI)).to_array(),
            observable_position_mm: op * 1e3,
            observable_rotation_deg: or.to_degrees(),
            add_mm: (add / n * 1e3) as f32,
            add_s_mm: (add_s / n * 1e3) as f32,
        }
    }
}

/// Summary of a series of step errors: the accuracy figures of one estimate (the tracker's
/// or a baseline's) over a run, in the order `inhand simulate --json` writes them per run
/// ([`super::figures`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ErrorSummary {
    /// RMS of the observable position error, mm.
    pub rms_position_mm: f32,
    /// RMS of the observable rotation error, degrees.
    pub rms_rotation_deg: f32,
    /// RMS per object axis of the position error, mm.
    pub rms_position_axes_mm: [f32; 3],
    /// RMS per object axis of the rotation error, degrees.
    pub rms_rotation_axes_deg: [f32; 3],
    /// Mean ADD, mm.
    pub add_mm: f32,
    /// Mean ADD-S, mm.
    pub add_s_mm: f32,
    /// ADD-S of the last evaluated step, mm.
    pub final_add_s_mm: f32,
    /// First time (s) from which ADD-S stays below the threshold; `None` if it never settles.
    pub convergence_s: Option<f32>,
}

/// Summarises errors at times `t` (seconds); `threshold_mm` is the convergence threshold.
pub fn summarize(times: &[f32], errors: &[StepError], threshold_mm: f32) -> ErrorSummary {
    let mut acc = ErrorAccumulator::new(threshold_mm);
    for (t, e) in times.iter().zip(errors) {
        acc.push(*t, e);
    }
    acc.summary()
}

/// [`summarize`] one step at a time: sums of squares and of values (f64, in step order, so
/// the figures equal the batch ones bit for bit), the last ADD-S and the start of the
/// current run of converged steps. Constant memory, however long the run.
#[derive(Clone, Debug)]
pub struct ErrorAccumulator {
    threshold_mm: f32,
    count: usize,
    squares_position: [f64; 3],
    squares_rotation: [f64; 3],
    squares_observable: [f64; 2],
    sum_add: f64,
    sum_add_s: f64,
    last_add_s: Option<f32>,
    converged_since: Option<f32>,
}

impl ErrorAccumulator {
    /// An empty accumulator; ADD-S at or below `threshold_mm` counts as converged.
    pub fn new(threshold_mm: f32) -> Self {
        Self {
            threshold_mm,
            count: 0,
            squares_position: [0.0; 3],
            squares_rotation: [0.0; 3],
            squares_observable: [0.0; 2],
            sum_add: 0.0,
            sum_add_s: 0.0,
            last_add_s: None,
            converged_since: None,
        }
    }

    /// Adds the errors of the step at time `t`.
    pub fn push(&mut self, t: f32, e: &StepError) {
        let sq = |v: f32| (v as f64).powi(2);
        self.count += 1;
        for k in 0..3 {
            self.squares_position[k] += sq(e.position_mm[k]);
            self.squares_rotation[k] += sq(e.rotation_deg[k]);
        }
        self.squares_observable[0] += sq(e.observable_position_mm);
        self.squares_observable[1] += sq(e.observable_rotation_deg);
        self.sum_add += e.add_mm as f64;
        self.sum_add_s += e.add_s_mm as f64;
        self.last_add_s = Some(e.add_s_mm);
        if e.add_s_mm <= self.threshold_mm {
            self.converged_since.get_or_insert(t);
        } else {
            self.converged_since = None;
        }
    }

    /// The summary of the steps pushed so far.
    pub fn summary(&self) -> ErrorSummary {
        let n = self.count.max(1) as f64;
        let rms = |sum: f64| (sum / n).sqrt() as f32;
        ErrorSummary {
            rms_position_axes_mm: self.squares_position.map(rms),
            rms_rotation_axes_deg: self.squares_rotation.map(rms),
            rms_position_mm: rms(self.squares_observable[0]),
            rms_rotation_deg: rms(self.squares_observable[1]),
            add_mm: (self.sum_add / n) as f32,
            add_s_mm: (self.sum_add_s / n) as f32,
            final_add_s_mm: self.last_add_s.unwrap_or(0.0),
            convergence_s: self.converged_since,
        }
    }
}

/// Anomaly flags against the truth. A flag is a step the tracker reports implausible after it
/// had found the object (`acquired`); implausible steps before that are the search of a cloud
/// started far from the object, counted apart as `acquiring_steps`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct AnomalySummary {
    /// Steps flagged implausible.
    pub anomaly_steps: usize,
    /// Implausible steps before the tracker first found a plausible pose.
    pub acquiring_steps: usize,
    /// Time of the first flag, seconds.
    pub first_anomaly_s: Option<f32>,
    /// Flags raised while the object was truly held (false alarms).
    pub false_alarm_steps: usize,
    /// Steps from the removal of the object to the first flag at or after it (grasp-failure).
    pub detection_latency_steps: Option<usize>,
}

/// Counts anomaly flags: `plausible[k]` and `acquired[k]` from the tracker, `held[k]` the
/// truth, `removal_step` the first step without the object (grasp-failure).
pub fn anomalies(
    times: &[f32],
    plausible: &[bool],
    acquired: &[bool],
    held: &[bool],
    removal_step: Option<usize>,
) -> AnomalySummary {
    let mut acc = AnomalyAccumulator::new(removal_step);
    for k in 0..plausible.len() {
        acc.push(times[k], plausible[k], acquired[k], held[k]);
    }
    acc.summary()
}

/// [`anomalies`] one step at a time, in constant memory.
#[derive(Clone, Debug)]
pub struct AnomalyAccumulator {
    removal_step: Option<usize>,
    step: usize,
    summary: AnomalySummary,
}

impl AnomalyAccumulator {
    /// An empty accumulator for a run whose object leaves the hand at `removal_step`.
    pub fn new(removal_step: Option<usize>) -> Self {
        Self {
            removal_step,
            step: 0,
            summary: AnomalySummary::default(),
        }
    }

    /// Adds the next step (time, the tracker's flags, whether the object is truly held).
    pub fn push(&mut self, t: f32, plausible: bool, acquired: bool, held: bool) {
        let k = self.step;
        self.step += 1;
        let s = &mut self.summary;
        if plausible {
            return;
        }
        if !acquired {
            s.acquiring_steps += 1;
            return;
        }
        s.anomaly_steps += 1;
        s.first_anomaly_s.get_or_insert(t);
        s.false_alarm_steps += usize::from(held);
        if let Some(r) = self.removal_step.filter(|&r| k >= r) {
            s.detection_latency_steps.get_or_insert(k - r);
        }
    }

    /// The summary of the steps pushed so far.
    pub fn summary(&self) -> AnomalySummary {
        self.summary.clone()
    }
}

impl ErrorSummary {
    /// The summaries of several runs combined figure by figure with `rule` (a mean, a
    /// standard deviation); the convergence time over the runs that converged (`None` if
    /// none did).
    pub fn combine(summaries: &[&ErrorSummary], rule: &dyn Fn(Vec<f32>) -> f32) -> ErrorSummary {
        let of = |f: &dyn Fn(&ErrorSummary) -> f32| rule(summaries.iter().map(|s| f(s)).collect());
        let converged: Vec<f32> = summaries.iter().filter_map(|s| s.convergence_s).collect();
        ErrorSummary {
            rms_position_mm: of(&|s| s.rms_position_mm),
            rms_rotation_deg: of(&|s| s.rms_rotation_deg),
            rms_position_axes_mm: [0, 1, 2].map(|k| of(&|s| s.rms_position_axes_mm[k])),
            rms_rotation_axes_deg: [0, 1, 2].map(|k| of(&|s| s.rms_rotation_axes_deg[k])),
            add_mm: of(&|s| s.add_mm),
            add_s_mm: of(&|s| s.add_s_mm),
            final_add_s_mm: of(&|s| s.final_add_s_mm),
            convergence_s: (!converged.is_empty()).then(|| rule(converged)),
        }
    }
}

impl AnomalySummary {
    /// The flags of several runs together: counts summed, the first flag the earliest, the
    /// detection latency the worst (`None` when some run never detected the removal, or
    /// there was none).
    pub fn total(flags: &[&AnomalySummary]) -> AnomalySummary {
        AnomalySummary {
            anomaly_steps: flags.iter().map(|f| f.anomaly_steps).sum(),
            acquiring_steps: flags.iter().map(|f| f.acquiring_steps).sum(),
            first_anomaly_s: flags
                .iter()
                .filter_map(|f| f.first_anomaly_s)
                .reduce(f32::min),
            false_alarm_steps: flags.iter().map(|f| f.false_alarm_steps).sum(),
            detection_latency_steps: flags
                .iter()
                .map(|f| f.detection_latency_steps)
                .collect::<Option<Vec<usize>>>()
                .and_then(|v| v.into_iter().max()),
        }
    }
}
