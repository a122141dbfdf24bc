//! Aggregate figures of a simulation over its runs, the JSON document of
//! `inhand simulate --json`, the readable summary and the per-step trajectory lines.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::physics_report::PhysicsReport;
use super::run::{RunResult, SimSetup, TrackedStep};
use crate::pose::Pose;
use crate::{Error, Result};

/// Mean and standard deviation (population) of a series.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    /// Mean.
    pub mean: f32,
    /// Standard deviation over runs.
    pub std: f32,
}

/// Mean and std of `values`.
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

/// One run's figures in the JSON document.
#[derive(Clone, Debug, Serialize)]
pub struct RunFigures {
    /// Run index.
    pub run: usize,
    /// Seed of the run.
    pub seed: u64,
    /// RMS observable position error, mm.
    pub rms_position_mm: f32,
    /// RMS observable rotation error, degrees.
    pub rms_rotation_deg: f32,
    /// RMS position error per object axis, mm.
    pub rms_position_axes_mm: [f32; 3],
    /// RMS rotation error per object axis, degrees.
    pub rms_rotation_axes_deg: [f32; 3],
    /// Mean ADD, mm.
    pub add_mm: f32,
    /// Mean ADD-S, mm.
    pub add_s_mm: f32,
    /// Last ADD-S, mm.
    pub final_add_s_mm: f32,
    /// Time from which ADD-S stays below the threshold, s.
    pub convergence_s: Option<f32>,
    /// "No filter" mean ADD-S, mm.
    pub baseline_static_add_s_mm: f32,
    /// "Attached to the palm" mean ADD-S, mm.
    pub baseline_palm_add_s_mm: f32,
    /// "No filter" RMS of the observable position error, mm.
    pub baseline_static_rms_position_mm: f32,
    /// "No filter" RMS of the observable rotation error, degrees.
    pub baseline_static_rms_rotation_deg: f32,
    /// "Attached to the palm" RMS of the observable position error, mm.
    pub baseline_palm_rms_position_mm: f32,
    /// "Attached to the palm" RMS of the observable rotation error, degrees.
    pub baseline_palm_rms_rotation_deg: f32,
    /// Steps flagged implausible (after the tracker had found the object).
    pub anomaly_steps: usize,
    /// Implausible steps before the tracker first found a plausible pose.
    pub acquiring_steps: usize,
    /// First flag, s.
    pub first_anomaly_s: Option<f32>,
    /// Flags while the object was held.
    pub false_alarm_steps: usize,
    /// Steps from removal to the first flag (grasp-failure).
    pub detection_latency_steps: Option<usize>,
    /// Tracker steps per second.
    pub steps_per_second: f32,
}

impl From<&RunResult> for RunFigures {
    fn from(r: &RunResult) -> Self {
        Self {
            run: r.run,
            seed: r.seed,
            rms_position_mm: r.tracker.rms_position_mm,
            rms_rotation_deg: r.tracker.rms_rotation_deg,
            rms_position_axes_mm: r.tracker.rms_position_axes_mm,
            rms_rotation_axes_deg: r.tracker.rms_rotation_axes_deg,
            add_mm: r.tracker.add_mm,
            add_s_mm: r.tracker.add_s_mm,
            final_add_s_mm: r.tracker.final_add_s_mm,
            convergence_s: r.tracker.convergence_s,
            baseline_static_add_s_mm: r.baseline_static.add_s_mm,
            baseline_palm_add_s_mm: r.baseline_palm.add_s_mm,
            baseline_static_rms_position_mm: r.baseline_static.rms_position_mm,
            baseline_static_rms_rotation_deg: r.baseline_static.rms_rotation_deg,
            baseline_palm_rms_position_mm: r.baseline_palm.rms_position_mm,
            baseline_palm_rms_rotation_deg: r.baseline_palm.rms_rotation_deg,
            anomaly_steps: r.anomalies.anomaly_steps,
            acquiring_steps: r.anomalies.acquiring_steps,
            first_anomaly_s: r.anomalies.first_anomaly_s,
            false_alarm_steps: r.anomalies.false_alarm_steps,
            detection_latency_steps: r.anomalies.detection_latency_steps,
            steps_per_second: r.steps_per_second,
        }
    }
}

/// The JSON document: configuration, grasp facts, aggregates (means over runs, with `_std`
/// companions) and the per-run figures.
#[derive(Clone, Debug, Serialize)]
pub struct SimReport {
    /// Scenario name.
    pub scenario: String,
    /// Hand name.
    pub hand: String,
    /// Object name.
    pub object: String,
    /// Number of runs.
    pub runs: usize,
    /// Particles per tracker.
    pub particles: usize,
    /// Backend description.
    pub backend: String,
    /// Steps per run.
    pub steps: usize,
    /// Seconds simulated.
    pub seconds: f32,
    /// Measurement rate, Hz.
    pub rate_hz: f32,
    /// Joint bias σ, degrees.
    pub joint_bias_deg: f32,
    /// Joint noise σ, degrees.
    pub joint_noise_deg: f32,
    /// Initial error, mm.
    pub init_error_mm: f32,
    /// Initial error, degrees.
    pub init_error_deg: f32,
    /// Master seed.
    pub seed: u64,
    /// Digits touching the object after the auto-grasp.
    pub digits_touching: usize,
    /// Contact points the IK follows.
    pub contacts: usize,
    /// Largest IK residual over the truth, mm.
    pub max_ik_residual_mm: f32,
    /// Largest |distance − grasp distance| of a wrapped phalanx over the run, mm (how far the
    /// IK let a touching phalanx leave or enter the surface).
    pub max_touch_error_mm: f32,
    /// Deepest true link penetration over the held steps, mm (0 if none).
    pub max_true_penetration_mm: f32,
    /// Symmetry axis of the object (object frame), if any: its translation and rotation are
    /// left out of the observable figures.
    pub symmetry_axis: Option<[f32; 3]>,
    /// Mean over runs of the RMS observable position error, mm.
    pub rms_position_mm: f32,
    /// Std over runs of it.
    pub rms_position_mm_std: f32,
    /// Mean over runs of the RMS observable rotation error, degrees.
    pub rms_rotation_deg: f32,
    /// Std over runs of it.
    pub rms_rotation_deg_std: f32,
    /// Mean ADD, mm.
    pub add_mm: f32,
    /// Mean ADD-S, mm.
    pub add_s_mm: f32,
    /// Std over runs of the mean ADD-S.
    pub add_s_mm_std: f32,
    /// Mean final ADD-S, mm.
    pub final_add_s_mm: f32,
    /// Std over runs of the final ADD-S, mm.
    pub final_add_s_mm_std: f32,
    /// Mean convergence time over the runs that converged, s.
    pub convergence_s: Option<f32>,
    /// Runs that converged.
    pub converged_runs: usize,
    /// "No filter" baseline mean ADD-S, mm.
    pub baseline_static_add_s_mm: f32,
    /// "Attached to the palm" baseline mean ADD-S, mm.
    pub baseline_palm_add_s_mm: f32,
    /// "No filter" RMS of the observable position error, mm.
    pub baseline_static_rms_position_mm: f32,
    /// "No filter" RMS of the observable rotation error, degrees.
    pub baseline_static_rms_rotation_deg: f32,
    /// "Attached to the palm" RMS of the observable position error, mm.
    pub baseline_palm_rms_position_mm: f32,
    /// "Attached to the palm" RMS of the observable rotation error, degrees.
    pub baseline_palm_rms_rotation_deg: f32,
    /// Flagged steps over all runs (implausible after the tracker had found the object).
    pub anomaly_steps: usize,
    /// Implausible steps before the tracker first found a plausible pose, over all runs.
    pub acquiring_steps: usize,
    /// Earliest first flag over the runs, s.
    pub first_anomaly_s: Option<f32>,
    /// Flags while the object was held, over all runs.
    pub false_alarm_steps: usize,
    /// Worst detection latency over the runs (grasp-failure), steps; `None` if not detected
    /// in some run or not a grasp failure.
    pub detection_latency_steps: Option<usize>,
    /// Mean tracker steps per second.
    pub steps_per_second: f32,
    /// Per-run figures.
    pub per_run: Vec<RunFigures>,
    /// The physics scenarios: truth facts and the tracker's phase figures.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub physics: Option<PhysicsReport>,
}

impl SimReport {
    /// Aggregates the runs of a simulation.
    pub fn new(setup: &SimSetup, backend: String, results: &[RunResult]) -> SimReport {
        let c = &setup.config;
        let figures: Vec<RunFigures> = results.iter().map(RunFigures::from).collect();
        let s = |f: &dyn Fn(&RunFigures) -> f32| spread(figures.iter().map(f));
        let converged: Vec<f32> = figures.iter().filter_map(|f| f.convergence_s).collect();
        let truth = &setup.truth;
        // The physics scenarios have one truth per run: the worst of them.
        let truth_facts =
            results
                .iter()
                .map(|r| r.truth)
                .fold(super::run::TruthSummary::default(), |a, b| {
                    super::run::TruthSummary {
                        max_ik_residual: a.max_ik_residual.max(b.max_ik_residual),
                        max_touch_error: a.max_touch_error.max(b.max_touch_error),
                        max_true_penetration: a.max_true_penetration.max(b.max_true_penetration),
                    }
                });
        let removal = setup.truths().iter().any(|t| t.removal_step.is_some());
        let latency = if removal {
            figures
                .iter()
                .map(|f| f.detection_latency_steps)
                .collect::<Option<Vec<usize>>>()
                .and_then(|v| v.into_iter().max())
        } else {
            None
        };
        SimReport {
            scenario: c.scenario.name().to_string(),
            hand: setup.hand.name.clone(),
            object: setup.object.name.clone(),
            runs: results.len(),
            particles: c.particles,
            backend,
            steps: c.steps(),
            seconds: c.seconds,
            rate_hz: c.rate_hz,
            joint_bias_deg: c.joint_bias_deg,
            joint_noise_deg: c.joint_noise_deg,
            init_error_mm: c.init_error_mm,
            init_error_deg: c.init_error_deg,
            seed: c.seed,
            digits_touching: truth.grasp.digits_touching,
            contacts: truth.contacts.len(),
            max_ik_residual_mm: truth_facts.max_ik_residual * 1e3,
            max_touch_error_mm: truth_facts.max_touch_error * 1e3,
            max_true_penetration_mm: truth_facts.max_true_penetration * 1e3,
            symmetry_axis: setup.error_model.symmetry_axis.map(|a| a.to_array()),
            rms_position_mm: s(&|f| f.rms_position_mm).mean,
            rms_position_mm_std: s(&|f| f.rms_position_mm).std,
            rms_rotation_deg: s(&|f| f.rms_rotation_deg).mean,
            rms_rotation_deg_std: s(&|f| f.rms_rotation_deg).std,
            add_mm: s(&|f| f.add_mm).mean,
            add_s_mm: s(&|f| f.add_s_mm).mean,
            add_s_mm_std: s(&|f| f.add_s_mm).std,
            final_add_s_mm: s(&|f| f.final_add_s_mm).mean,
            final_add_s_mm_std: s(&|f| f.final_add_s_mm).std,
            convergence_s: (!converged.is_empty()).then(|| spread(converged.clone()).mean),
            converged_runs: converged.len(),
            baseline_static_add_s_mm: s(&|f| f.baseline_static_add_s_mm).mean,
            baseline_palm_add_s_mm: s(&|f| f.baseline_palm_add_s_mm).mean,
            baseline_static_rms_position_mm: s(&|f| f.baseline_static_rms_position_mm).mean,
            baseline_static_rms_rotation_deg: s(&|f| f.baseline_static_rms_rotation_deg).mean,
            baseline_palm_rms_position_mm: s(&|f| f.baseline_palm_rms_position_mm).mean,
            baseline_palm_rms_rotation_deg: s(&|f| f.baseline_palm_rms_rotation_deg).mean,
            anomaly_steps: figures.iter().map(|f| f.anomaly_steps).sum(),
            acquiring_steps: figures.iter().map(|f| f.acquiring_steps).sum(),
            first_anomaly_s: figures
                .iter()
                .filter_map(|f| f.first_anomaly_s)
                .reduce(f32::min),
            false_alarm_steps: figures.iter().map(|f| f.false_alarm_steps).sum(),
            detection_latency_steps: latency,
            steps_per_second: s(&|f| f.steps_per_second).mean,
            per_run: figures,
            physics: PhysicsReport::new(setup, results),
        }
    }

    /// Refuses a report with a figure that is not finite (a NaN or infinite error): an
    /// absurd input the checks let through must fail loudly, not print `inf` and succeed.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] naming the figure (and the run).
    pub fn check_finite(&self) -> Result<()> {
        let mut figures: Vec<(String, f32)> = vec![
            ("max_ik_residual_mm".into(), self.max_ik_residual_mm),
            ("max_touch_error_mm".into(), self.max_touch_error_mm),
            (
                "max_true_penetration_mm".into(),
                self.max_true_penetration_mm,
            ),
            ("steps_per_second".into(), self.steps_per_second),
        ];
        for r in &self.per_run {
            let named = |name: &str, v: f32| (format!("run {}: {name}", r.run), v);
            figures.extend([
                named("rms_position_mm", r.rms_position_mm),
                named("rms_rotation_deg", r.rms_rotation_deg),
                named("add_mm", r.add_mm),
                named("add_s_mm", r.add_s_mm),
                named("final_add_s_mm", r.final_add_s_mm),
                named("baseline_static_add_s_mm", r.baseline_static_add_s_mm),
                named("baseline_palm_add_s_mm", r.baseline_palm_add_s_mm),
                named(
                    "baseline_static_rms_position_mm",
                    r.baseline_static_rms_position_mm,
                ),
                named(
                    "baseline_static_rms_rotation_deg",
                    r.baseline_static_rms_rotation_deg,
                ),
                named(
                    "baseline_palm_rms_position_mm",
                    r.baseline_palm_rms_position_mm,
                ),
                named(
                    "baseline_palm_rms_rotation_deg",
                    r.baseline_palm_rms_rotation_deg,
                ),
            ]);
            for k in 0..3 {
                figures.push(named("rms_position_axes_mm", r.rms_position_axes_mm[k]));
                figures.push(named("rms_rotation_axes_deg", r.rms_rotation_axes_deg[k]));
            }
        }
        match figures.into_iter().find(|(_, v)| !v.is_finite()) {
            Some((name, v)) => Err(Error::invalid(
                name,
                format!("is {v}: the simulation produced a non-finite figure"),
            )),
            None => Ok(()),
        }
    }

    /// The readable summary printed without `--json`.
    pub fn summary(&self) -> String {
        let opt = |v: Option<f32>, unit: &str| {
            v.map_or("never".to_string(), |x| format!("{x:.2} {unit}"))
        };
        let mut s = String::new();
        s += &format!(
            "simulate {}: hand '{}', object '{}', {} run(s) x {} steps ({} s at {} Hz), {} particles, backend {}\n",
            self.scenario, self.hand, self.object, self.runs, self.steps, self.seconds,
            self.rate_hz, self.particles, self.backend
        );
        s +=
            &format!(
            "  noise: joint bias σ {}°, joint noise σ {}°, initial error {} mm / {}°, seed {}\n",
            self.joint_bias_deg, self.joint_noise_deg, self.init_error_mm, self.init_error_deg,
            self.seed
        );
        s += &format!(
            "  grasp: {} digits touching, {} contact points; truth: contact slip <= {:.2} mm, touch error <= {:.2} mm, link penetration <= {:.2} mm\n",
            self.digits_touching, self.contacts, self.max_ik_residual_mm, self.max_touch_error_mm, self.max_true_penetration_mm
        );
        let axis = self
            .symmetry_axis
            .map_or("none (all 6 coordinates)".to_string(), |a| {
                format!(
                    "[{:.2}, {:.2}, {:.2}] (its translation and rotation left out)",
                    a[0], a[1], a[2]
                )
            });
        s += &format!("  observable coordinates: symmetry axis {axis}\n");
        s += &format!(
            "  tracker:  RMS {:.2} ± {:.2} mm, {:.2} ± {:.2}°; ADD {:.2} mm; ADD-S {:.2} ± {:.2} mm, final {:.2} mm; converged ({} runs) at {}\n",
            self.rms_position_mm, self.rms_position_mm_std, self.rms_rotation_deg,
            self.rms_rotation_deg_std, self.add_mm, self.add_s_mm, self.add_s_mm_std,
            self.final_add_s_mm, self.converged_runs, opt(self.convergence_s, "s")
        );
        s += &format!(
            "  baselines: no filter RMS {:.2} mm, {:.2}°, ADD-S {:.2} mm; attached to the palm RMS {:.2} mm, {:.2}°, ADD-S {:.2} mm\n",
            self.baseline_static_rms_position_mm,
            self.baseline_static_rms_rotation_deg,
            self.baseline_static_add_s_mm,
            self.baseline_palm_rms_position_mm,
            self.baseline_palm_rms_rotation_deg,
            self.baseline_palm_add_s_mm
        );
        s += &format!(
            "  anomalies: {} flagged steps ({} while held), first at {}, detection latency {}; \
             {} implausible steps before the object was first found\n",
            self.anomaly_steps,
            self.false_alarm_steps,
            opt(self.first_anomaly_s, "s"),
            self.detection_latency_steps
                .map_or("n/a".to_string(), |l| format!("{l} steps")),
            self.acquiring_steps
        );
        s += &format!("  speed: {:.1} steps/s\n", self.steps_per_second);
        if let Some(physics) = &self.physics {
            s += &physics.summary();
        }
        s
    }
}

#[derive(Serialize)]
struct PoseLine {
    p: [f32; 3],
    q: [f32; 4],
}

#[derive(Serialize)]
struct TrajectoryLine {
    t: f32,
    truth: PoseLine,
    estimate: PoseLine,
    palm: PoseLine,
    plausible: bool,
}

fn pose_line(p: &Pose) -> PoseLine {
    PoseLine {
        p: p.translation.to_array(),
        q: p.rotation.to_array(),
    }
}

/// Writes the trajectory file of `inhand simulate --trajectory` as the run goes: one JSON
/// line per step (time, true and estimated object poses and the palm pose in the world,
/// metres, quaternion `[x, y, z, w]` (the object's motion in the palm is `palm⁻¹ · truth`),
/// and the plausibility flag). The file is created by
/// [`TrajectoryWriter::create`], before the run, so a path that cannot be written fails at
/// once.
pub struct TrajectoryWriter {
    path: PathBuf,
    out: std::io::BufWriter<std::fs::File>,
}

impl TrajectoryWriter {
    /// Creates (or truncates) the file.
    ///
    /// # Errors
    /// [`Error::Write`] naming the file.
    pub fn create(path: &Path) -> Result<Self> {
        let file = std::fs::File::create(path).map_err(|e| Error::write(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            out: std::io::BufWriter::new(file),
        })
    }

    /// Appends the line of one step.
    ///
    /// # Errors
    /// [`Error::Write`] naming the file.
    pub fn write(&mut self, step: &TrackedStep) -> Result<()> {
        let line = TrajectoryLine {
            t: step.t,
            truth: pose_line(&step.truth),
            estimate: pose_line(&step.estimate),
            palm: pose_line(&step.palm),
            plausible: step.plausible,
        };
        let text = serde_json::to_string(&line)
            .map_err(|e| Error::invalid("--trajectory", e.to_string()))?;
        writeln!(self.out, "{text}").map_err(|e| Error::write(&self.path, e))
    }

    /// Flushes the file.
    ///
    /// # Errors
    /// [`Error::Write`] naming the file.
    pub fn finish(mut self) -> Result<()> {
        self.out.flush().map_err(|e| Error::write(&self.path, e))
    }
}

/// Writes the lines of [`TrajectoryWriter`] for a run whose steps were kept.
///
/// # Errors
/// [`Error::Write`] naming the file.
pub fn write_trajectory(path: &Path, run: &RunResult) -> Result<()> {
    let mut writer = TrajectoryWriter::create(path)?;
    for step in &run.steps {
        writer.write(step)?;
    }
    writer.finish()
}
