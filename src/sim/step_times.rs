//! The points of Fig. 15 of the paper ([`crate::plot::plot_step_times`] draws them): time
//! per filter step against the particle count, for the paper's three experiments (E1
//! perfect initial guess + unbiased joints, E2 perfect guess + biased joints, E3 inaccurate
//! guess + biased joints) and each weighing backend.
//!
//! Each point is one short tracked run of the simulation (same truth for every point): the
//! time per step is the wall clock of `Tracker::step` only, averaged over the run (see
//! [`super::figures::RunFigures::steps_per_second`]).

use serde::Serialize;

use super::run::{run_once, SimBackend, SimSetup};
use crate::{Error, Result};

/// One of the paper's experiments: the error sources of the run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Experiment {
    /// Short name, e.g. "E1".
    pub name: String,
    /// What it is, for the legend.
    pub description: String,
    /// σ of the per-joint bias, degrees.
    pub joint_bias_deg: f32,
    /// Initial guess position error, millimetres.
    pub init_error_mm: f32,
    /// Initial guess rotation error, degrees.
    pub init_error_deg: f32,
}

impl Experiment {
    /// The paper's E1, E2, E3 with joint bias σ `bias_deg` and an initial error of
    /// `init_mm` millimetres / `init_deg` degrees for E3.
    pub fn paper(bias_deg: f32, init_mm: f32, init_deg: f32) -> Vec<Experiment> {
        let e = |name: &str, description: String, bias: f32, mm: f32, deg: f32| Experiment {
            name: name.to_string(),
            description,
            joint_bias_deg: bias,
            init_error_mm: mm,
            init_error_deg: deg,
        };
        vec![
            e("E1", "perfect init, unbiased".into(), 0.0, 0.0, 0.0),
            e(
                "E2",
                format!("perfect init, bias {bias_deg}°"),
                bias_deg,
                0.0,
                0.0,
            ),
            e(
                "E3",
                format!("init {init_mm} mm / {init_deg}°, bias {bias_deg}°"),
                bias_deg,
                init_mm,
                init_deg,
            ),
        ]
    }
}

/// One measured point of the figure.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StepTime {
    /// Experiment name ("E1", ...).
    pub experiment: String,
    /// Backend label ("cpu", "gpu (llvmpipe ...)").
    pub backend: String,
    /// Particles of the tracker.
    pub particles: usize,
    /// Mean wall-clock seconds per tracker step.
    pub seconds_per_step: f64,
}

/// Runs one tracked run per (experiment, backend, particle count) on the truth of `base`
/// (whose config gives scenario, duration, rate and seed) and returns the time per step.
/// `backends` pairs a label with a backend and that backend's particle counts (lavapipe is
/// slow, so the GPU gets fewer). `progress(done, total)` is called after every run.
pub fn measure_step_times(
    base: &SimSetup,
    experiments: &[Experiment],
    backends: &[(String, SimBackend, Vec<usize>)],
    mut progress: impl FnMut(usize, usize),
) -> Result<Vec<StepTime>> {
    let total: usize = experiments.len() * backends.iter().map(|b| b.2.len()).sum::<usize>();
    let mut points = Vec::with_capacity(total);
    // Every run replays one truth: compute it once (these runs are seconds long).
    let mut base = base.sharing_truth(base.config.clone())?;
    base.truth.cache()?;
    for experiment in experiments {
        for (label, backend, counts) in backends {
            for &particles in counts {
                if particles == 0 {
                    return Err(Error::invalid("--particles", "counts must be at least 1"));
                }
                let mut config = base.config.clone();
                config.particles = particles;
                config.runs = 1;
                config.joint_bias_deg = experiment.joint_bias_deg;
                config.init_error_mm = experiment.init_error_mm;
                config.init_error_deg = experiment.init_error_deg;
                // The truth does not depend on these settings: share it.
                let setup = base.sharing_truth(config)?;
                let result = run_once(&setup, 0, backend, &mut || {})?;
                points.push(StepTime {
                    experiment: experiment.name.clone(),
                    backend: label.clone(),
                    particles,
                    seconds_per_step: 1.0 / f64::from(result.figures.steps_per_second),
                });
                progress(points.len(), total);
            }
        }
    }
    Ok(points)
}
