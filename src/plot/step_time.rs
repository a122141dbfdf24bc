//! Fig. 15 of the paper: time per filter step against the particle count, for the paper's
//! three experiments (E1 perfect initial guess + unbiased joints, E2 perfect guess + biased
//! joints, E3 inaccurate guess + biased joints) and each weighing backend, log-log.
//!
//! Each point is one short tracked run of the simulation (same truth for every point): the
//! time per step is the wall clock of `Tracker::step` only, averaged over the run (see
//! [`crate::sim::figures::RunFigures::steps_per_second`]).

use std::path::Path;

use plotters::prelude::*;
use serde::Serialize;

use super::font::{ensure_font, FONT_FAMILY};
use crate::sim::run::{run_once, SimBackend, SimSetup};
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

fn plot_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::invalid("--out", format!("{}: {e}", path.display()))
}

/// The particle counts' and the times' (ms) smallest and largest values.
fn extents(points: &[StepTime]) -> ((f64, f64), (f64, f64)) {
    let (mut n_lo, mut n_hi) = (f64::INFINITY, 0f64);
    let (mut t_lo, mut t_hi) = (f64::INFINITY, 0f64);
    for p in points {
        n_lo = n_lo.min(p.particles as f64);
        n_hi = n_hi.max(p.particles as f64);
        t_lo = t_lo.min(p.seconds_per_step * 1e3);
        t_hi = t_hi.max(p.seconds_per_step * 1e3);
    }
    ((n_lo, n_hi), (t_lo, t_hi))
}

/// The backends of `points`, in the order they first appear.
fn backends_of(points: &[StepTime]) -> Vec<&str> {
    let mut backends: Vec<&str> = Vec::new();
    for p in points {
        if !backends.contains(&p.backend.as_str()) {
            backends.push(&p.backend);
        }
    }
    backends
}

/// Draws the figure (log-log, milliseconds per step vs particles; one colour per
/// experiment, solid for the first backend, dashed for the others) into a PNG at `path`.
pub fn plot_step_times(
    path: &Path,
    title: &str,
    experiments: &[Experiment],
    points: &[StepTime],
) -> Result<()> {
    ensure_font()?;
    if points.is_empty() {
        return Err(Error::invalid("--out", "no timing points to plot"));
    }
    let ((n_lo, n_hi), (t_lo, t_hi)) = extents(points);
    let backends = backends_of(points);
    let root = BitMapBackend::new(path, (1000, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT_FAMILY, 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (n_lo / 1.5..n_hi * 1.5).log_scale(),
            (t_lo / 2.0..t_hi * 2.0).log_scale(),
        )
        .map_err(|e| plot_error(path, e))?;
    chart
        .configure_mesh()
        .x_desc("particles")
        .y_desc("time per step (ms)")
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&|n| format!("{n:.0}"))
        .y_label_formatter(&|t| format!("{t}"))
        .label_style((FONT_FAMILY, 14))
        .draw()
        .map_err(|e| plot_error(path, e))?;
    let palette = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
    ];
    for (e, experiment) in experiments.iter().enumerate() {
        let colour = palette[e % palette.len()];
        for (b, backend) in backends.iter().enumerate() {
            let mut series: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| p.experiment == experiment.name && p.backend == *backend)
                .map(|p| (p.particles as f64, p.seconds_per_step * 1e3))
                .collect();
            if series.is_empty() {
                continue;
            }
            series.sort_by(|a, b| a.0.total_cmp(&b.0));
            let label = format!(
                "{} ({}) — {backend}",
                experiment.name, experiment.description
            );
            let style = colour.stroke_width(2);
            let drawn = if b == 0 {
                chart.draw_series(LineSeries::new(series.clone(), style))
            } else {
                chart.draw_series(DashedLineSeries::new(series.clone(), 8, 5, style))
            };
            drawn
                .map_err(|e| plot_error(path, e))?
                .label(label)
                .legend(move |(x, y)| {
                    // Solid for the first backend, two dashes for the others.
                    let gap = if b == 0 { 0 } else { 6 };
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (8, 0)], style)
                        + PathElement::new(vec![(8 + gap, 0), (20, 0)], style)
                });
            chart
                .draw_series(
                    series
                        .iter()
                        .map(|&(n, t)| Circle::new((n, t), 4, colour.filled())),
                )
                .map_err(|e| plot_error(path, e))?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT_FAMILY, 14))
        .draw()
        .map_err(|e| plot_error(path, e))?;
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(())
}
