//! The document of `inhand simulate`: the simulation's figures over its runs and each run's
//! ([`super::figures`]), the JSON of `--json`, the readable summary and the per-step
//! trajectory lines.
//!
//! The JSON keys are an interface and stay those of before the figures were one struct: the
//! document names them in `run_keys` (`per_run`) and `mean_keys` (the figures over the
//! runs), in their old order, from the one [`RunFigures`] / [`Aggregate`].

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Serialize, Serializer};

pub use super::figures::{spread, Spread};
use super::figures::{Aggregate, RunFigures};
use super::metrics::{AnomalySummary, ErrorSummary};
use super::physics_report::PhysicsReport;
use super::run::{RunResult, SimSetup, TruthSummary};
use super::step::TrackedStep;
use super::truth_run::{TrueStep, TrueTrajectory};
use super::vision::FrameCounts;
use crate::pose::Pose;
use crate::{Error, Result};

/// One run's entry in the document (`per_run`): its index, its seed and its figures.
#[derive(Clone, Debug, Serialize)]
pub struct PerRun {
    /// Run index.
    pub run: usize,
    /// Seed of the run.
    pub seed: u64,
    /// Largest slip of a contact over the object while it lasted in this run's truth, mm
    /// (the truth is the same for every run of a scripted scenario).
    pub max_contact_slip_mm: f32,
    /// What the run measured (written under the per-run keys: `run_keys`).
    #[serde(flatten, serialize_with = "run_keys")]
    pub figures: RunFigures,
    /// The camera's figures (`--vision-rate-hz`): `baseline_vision_add_s_mm` and the frame
    /// counts.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub vision: Option<VisionKeys>,
}

/// The camera's keys in `per_run`.
#[derive(Clone, Debug, Serialize)]
pub struct VisionKeys {
    /// The camera alone's mean ADD-S, mm ([`super::vision`]).
    pub baseline_vision_add_s_mm: f32,
    /// The frames and the rejections.
    #[serde(flatten)]
    pub counts: FrameCounts,
}

/// The JSON document: configuration, grasp facts, the figures over the runs (means, with
/// `_std` companions, and flag totals) and the per-run figures.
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
    /// Largest slip of a contact over the object while it lasted, over the truth's steps and
    /// the runs, mm ([`super::measure::ContactSlipMeter`]: how far a touching link point moved
    /// in the object frame from where it first touched; the tracker's grasp model assumes 0).
    pub max_contact_slip_mm: f32,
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
    /// The figures over the runs: accuracy and speed the means over the runs (the convergence
    /// time over those that converged), the flags totalled, the first flag the earliest, the
    /// detection latency the worst (`None` if some run did not detect the removal, or there
    /// was none). Written under the document's keys: `mean_keys`.
    #[serde(flatten, serialize_with = "mean_keys")]
    pub figures: Aggregate,
    /// The camera alone's ADD-S, mm, the mean over the runs (`--vision-rate-hz`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub baseline_vision_add_s_mm: Option<f32>,
    /// Per-run figures.
    pub per_run: Vec<PerRun>,
    /// The physics scenarios: truth facts and the tracker's phase figures.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub physics: Option<PhysicsReport>,
}

/// The keys of both baselines' figures, in the document's order (the old names: the key is
/// the baseline's name and the figure's).
#[derive(Serialize)]
struct BaselineKeys {
    baseline_static_add_s_mm: f32,
    baseline_palm_add_s_mm: f32,
    baseline_static_rms_position_mm: f32,
    baseline_static_rms_rotation_deg: f32,
    baseline_palm_rms_position_mm: f32,
    baseline_palm_rms_rotation_deg: f32,
}

impl BaselineKeys {
    fn of(f: &RunFigures) -> Self {
        Self {
            baseline_static_add_s_mm: f.baseline_static.add_s_mm,
            baseline_palm_add_s_mm: f.baseline_palm.add_s_mm,
            baseline_static_rms_position_mm: f.baseline_static.rms_position_mm,
            baseline_static_rms_rotation_deg: f.baseline_static.rms_rotation_deg,
            baseline_palm_rms_position_mm: f.baseline_palm.rms_position_mm,
            baseline_palm_rms_rotation_deg: f.baseline_palm.rms_rotation_deg,
        }
    }
}

/// A run's figures under the keys of `per_run`: the tracker's as [`ErrorSummary`] names
/// them, the baselines', the flags as [`AnomalySummary`] names them, the speed.
fn run_keys<S: Serializer>(f: &RunFigures, serializer: S) -> std::result::Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    struct Keys<'a> {
        #[serde(flatten)]
        tracker: &'a ErrorSummary,
        #[serde(flatten)]
        baselines: BaselineKeys,
        #[serde(flatten)]
        flags: &'a AnomalySummary,
        steps_per_second: f32,
    }
    Keys {
        tracker: &f.tracker,
        baselines: BaselineKeys::of(f),
        flags: &f.flags,
        steps_per_second: f.steps_per_second,
    }
    .serialize(serializer)
}

/// The figures over the runs under the document's keys: the tracker's means with the `_std`
/// of four of them, the converged runs, the baselines', the flags, the speed.
fn mean_keys<S: Serializer>(a: &Aggregate, serializer: S) -> std::result::Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    struct Keys<'a> {
        rms_position_mm: f32,
        rms_position_mm_std: f32,
        rms_rotation_deg: f32,
        rms_rotation_deg_std: f32,
        add_mm: f32,
        add_s_mm: f32,
        add_s_mm_std: f32,
        final_add_s_mm: f32,
        final_add_s_mm_std: f32,
        convergence_s: Option<f32>,
        converged_runs: usize,
        #[serde(flatten)]
        baselines: BaselineKeys,
        #[serde(flatten)]
        flags: &'a AnomalySummary,
        steps_per_second: f32,
    }
    let (mean, std) = (&a.mean.tracker, &a.std);
    Keys {
        rms_position_mm: mean.rms_position_mm,
        rms_position_mm_std: std.rms_position_mm,
        rms_rotation_deg: mean.rms_rotation_deg,
        rms_rotation_deg_std: std.rms_rotation_deg,
        add_mm: mean.add_mm,
        add_s_mm: mean.add_s_mm,
        add_s_mm_std: std.add_s_mm,
        final_add_s_mm: mean.final_add_s_mm,
        final_add_s_mm_std: std.final_add_s_mm,
        convergence_s: mean.convergence_s,
        converged_runs: a.converged_runs,
        baselines: BaselineKeys::of(&a.mean),
        flags: &a.mean.flags,
        steps_per_second: a.mean.steps_per_second,
    }
    .serialize(serializer)
}

impl SimReport {
    /// Aggregates the runs of a simulation.
    pub fn new(setup: &SimSetup, backend: String, results: &[RunResult]) -> SimReport {
        let c = &setup.config;
        let runs: Vec<&RunFigures> = results.iter().map(|r| &r.figures).collect();
        let truth = &setup.truth;
        // The physics scenarios have one truth per run: the worst of them.
        let truth_facts = results
            .iter()
            .map(|r| r.truth)
            .fold(TruthSummary::default(), |a, b| TruthSummary {
                max_contact_slip: a.max_contact_slip.max(b.max_contact_slip),
                max_ik_residual: a.max_ik_residual.max(b.max_ik_residual),
                max_touch_error: a.max_touch_error.max(b.max_touch_error),
                max_true_penetration: a.max_true_penetration.max(b.max_true_penetration),
            });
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
            max_contact_slip_mm: truth_facts.max_contact_slip * 1e3,
            max_ik_residual_mm: truth_facts.max_ik_residual * 1e3,
            max_touch_error_mm: truth_facts.max_touch_error * 1e3,
            max_true_penetration_mm: truth_facts.max_true_penetration * 1e3,
            symmetry_axis: setup.error_model.symmetry_axis.map(|a| a.to_array()),
            figures: Aggregate::of(&runs, &|v| spread(v).mean),
            baseline_vision_add_s_mm: results
                .iter()
                .map(|r| r.vision.as_ref().map(|v| v.baseline.add_s_mm))
                .collect::<Option<Vec<f32>>>()
                .map(|v| spread(v).mean),
            per_run: results
                .iter()
                .map(|r| PerRun {
                    run: r.run,
                    seed: r.seed,
                    max_contact_slip_mm: r.truth.max_contact_slip * 1e3,
                    figures: r.figures.clone(),
                    vision: r.vision.as_ref().map(|v| VisionKeys {
                        baseline_vision_add_s_mm: v.baseline.add_s_mm,
                        counts: v.counts,
                    }),
                })
                .collect(),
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
            ("max_contact_slip_mm".into(), self.max_contact_slip_mm),
            ("max_ik_residual_mm".into(), self.max_ik_residual_mm),
            ("max_touch_error_mm".into(), self.max_touch_error_mm),
            (
                "max_true_penetration_mm".into(),
                self.max_true_penetration_mm,
            ),
            (
                "steps_per_second".into(),
                self.figures.mean.steps_per_second,
            ),
        ];
        for entry in &self.per_run {
            let named = |name: &str, v: f32| (format!("run {}: {name}", entry.run), v);
            let (r, s, p) = (
                &entry.figures.tracker,
                &entry.figures.baseline_static,
                &entry.figures.baseline_palm,
            );
            figures.extend([
                named("rms_position_mm", r.rms_position_mm),
                named("rms_rotation_deg", r.rms_rotation_deg),
                named("add_mm", r.add_mm),
                named("add_s_mm", r.add_s_mm),
                named("final_add_s_mm", r.final_add_s_mm),
                named("baseline_static_add_s_mm", s.add_s_mm),
                named("baseline_palm_add_s_mm", p.add_s_mm),
                named("baseline_static_rms_position_mm", s.rms_position_mm),
                named("baseline_static_rms_rotation_deg", s.rms_rotation_deg),
                named("baseline_palm_rms_position_mm", p.rms_position_mm),
                named("baseline_palm_rms_rotation_deg", p.rms_rotation_deg),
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
        let (tracker, std) = (&self.figures.mean.tracker, &self.figures.std);
        let (no_filter, palm) = (
            &self.figures.mean.baseline_static,
            &self.figures.mean.baseline_palm,
        );
        let flags = &self.figures.mean.flags;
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
            "  grasp: {} digits touching, {} contact points; truth: contact slip <= {:.2} mm (IK residual {:.2} mm), touch error <= {:.2} mm, link penetration <= {:.2} mm\n",
            self.digits_touching, self.contacts, self.max_contact_slip_mm, self.max_ik_residual_mm, self.max_touch_error_mm, self.max_true_penetration_mm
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
            tracker.rms_position_mm, std.rms_position_mm, tracker.rms_rotation_deg,
            std.rms_rotation_deg, tracker.add_mm, tracker.add_s_mm, std.add_s_mm,
            tracker.final_add_s_mm, self.figures.converged_runs, opt(tracker.convergence_s, "s")
        );
        s += &format!(
            "  baselines: no filter RMS {:.2} mm, {:.2}°, ADD-S {:.2} mm; attached to the palm RMS {:.2} mm, {:.2}°, ADD-S {:.2} mm\n",
            no_filter.rms_position_mm,
            no_filter.rms_rotation_deg,
            no_filter.add_s_mm,
            palm.rms_position_mm,
            palm.rms_rotation_deg,
            palm.add_s_mm
        );
        s += &format!(
            "  anomalies: {} flagged steps ({} while held), first at {}, detection latency {}; \
             {} implausible steps before the object was first found\n",
            flags.anomaly_steps,
            flags.false_alarm_steps,
            opt(flags.first_anomaly_s, "s"),
            flags
                .detection_latency_steps
                .map_or("n/a".to_string(), |l| format!("{l} steps")),
            flags.acquiring_steps
        );
        s += &format!(
            "  speed: {:.1} steps/s\n",
            self.figures.mean.steps_per_second
        );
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
struct TrajectoryLine<'a> {
    t: f32,
    truth: PoseLine,
    estimate: PoseLine,
    palm: PoseLine,
    plausible: bool,
    q_true: &'a [f32],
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
/// the plausibility flag, and `q_true`: the true actuated joints, radians, in the hand's
/// documented order ([`crate::hand::HandModel::actuated_joints`]), before any bias or noise
/// of the measurement; with the palm pose they place every link, so that the truth's figures
/// (penetrations, `physics.per_run[i].truth`) can be rechecked from the file). The file is
/// created by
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

    /// Appends the line of one step: `truth` the true step the tracker was given, `step`
    /// what it made of it.
    ///
    /// # Errors
    /// [`Error::Write`] naming the file.
    pub fn write(&mut self, truth: &TrueStep, step: &TrackedStep) -> Result<()> {
        let line = TrajectoryLine {
            t: step.t,
            truth: pose_line(&step.truth),
            estimate: pose_line(&step.estimate),
            palm: pose_line(&step.palm),
            plausible: step.plausible,
            q_true: &truth.q,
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

/// Writes the lines of [`TrajectoryWriter`] for a run whose steps were kept, against its
/// truth (`truth.steps`, one per tracked step).
///
/// # Errors
/// [`Error::Write`] naming the file; [`Error::InvalidInput`] when the run and the truth do not
/// have the same number of steps.
pub fn write_trajectory(path: &Path, run: &RunResult, truth: &TrueTrajectory) -> Result<()> {
    if truth.steps.len() != run.steps.len() {
        return Err(Error::invalid(
            "trajectory",
            format!(
                "the run kept {} steps, its truth has {}",
                run.steps.len(),
                truth.steps.len()
            ),
        ));
    }
    let mut writer = TrajectoryWriter::create(path)?;
    for (true_step, step) in truth.steps.iter().zip(&run.steps) {
        writer.write(true_step, step)?;
    }
    writer.finish()
}
