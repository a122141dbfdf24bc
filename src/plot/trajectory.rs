//! Fig. 11 / Fig. 13 of the paper: the object pose per axis over time, true (black, dashed)
//! and estimated (run 0, solid). Up to [`OVERLAY_MAX_RUNS`] runs every run is drawn as a thin
//! line over the others (Fig. 13's overlay of 20 repeats); beyond, the spread of the estimates
//! is shaded (mean ± one standard deviation per step, Fig. 11's 50 biased runs).
//!
//! Coordinates: the object pose relative to its TRUE pose at t = 0, in that initial object
//! frame — translation of the centroid in mm, rotation vector in degrees — so the six panels
//! read as "how far the object moved", and the symmetry axis of a bottle is one of them.

use std::path::Path;

use plotters::prelude::*;

use super::coords::coordinates;
use super::font::{ensure_font, FONT_FAMILY};
use crate::sim::run::{RunResult, SimSetup};
use crate::{Error, Result};

/// Up to this many runs, each run is drawn as its own line; more are summarised as a band.
pub const OVERLAY_MAX_RUNS: usize = 20;

/// One panel: time, the true values and each run's estimated values.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisSeries {
    /// Panel title, e.g. "x (mm)".
    pub label: String,
    /// Times, seconds.
    pub t: Vec<f32>,
    /// True values.
    pub truth: Vec<f32>,
    /// Estimated values, one vector per run.
    pub runs: Vec<Vec<f32>>,
}

/// The six panels of a simulation's results (whose steps were kept:
/// [`crate::sim::run::RunOptions::keep_steps`]; the truth is the first run's record of it).
pub fn trajectory_series(setup: &SimSetup, results: &[RunResult]) -> Vec<AxisSeries> {
    let truth = results.first().map_or(&[][..], |r| &r.steps[..]);
    let Some(reference) = truth.first().map(|s| s.truth) else {
        return Vec::new();
    };
    let centroid = setup.object.centroid;
    let labels = [
        "x (mm)", "y (mm)", "z (mm)", "rx (deg)", "ry (deg)", "rz (deg)",
    ];
    let t: Vec<f32> = truth.iter().map(|s| s.t).collect();
    let true_coords: Vec<[f32; 6]> = truth
        .iter()
        .map(|s| coordinates(&reference, &s.truth, centroid))
        .collect();
    let run_coords: Vec<Vec<[f32; 6]>> = results
        .iter()
        .map(|r| {
            r.steps
                .iter()
                .map(|s| coordinates(&reference, &s.estimate, centroid))
                .collect()
        })
        .collect();
    (0..6)
        .map(|k| AxisSeries {
            label: labels[k].to_string(),
            t: t.clone(),
            truth: true_coords.iter().map(|c| c[k]).collect(),
            runs: run_coords
                .iter()
                .map(|run| run.iter().map(|c| c[k]).collect())
                .collect(),
        })
        .collect()
}

fn plot_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::invalid("--plot", format!("{}: {e}", path.display()))
}

/// Draws the six panels into a PNG at `path`.
pub fn plot_trajectories(path: &Path, setup: &SimSetup, results: &[RunResult]) -> Result<()> {
    ensure_font()?;
    let series = trajectory_series(setup, results);
    let root = BitMapBackend::new(path, (1500, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let title = format!(
        "{} — {} in {} ({} runs, joint bias σ {}°)",
        setup.config.scenario.name(),
        setup.object_label(),
        setup.hand.name,
        results.len(),
        setup.config.joint_bias_deg
    );
    let root = root
        .titled(&title, (FONT_FAMILY, 24))
        .map_err(|e| plot_error(path, e))?;
    let panels = root.split_evenly((2, 3));
    for (panel, s) in panels.iter().zip(&series) {
        draw_panel(panel, s).map_err(|e| plot_error(path, e))?;
    }
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(())
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

type DrawError<'a> = DrawingAreaErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>;

fn draw_panel<'a>(area: &Area<'a>, s: &AxisSeries) -> std::result::Result<(), DrawError<'a>> {
    let steps = s.t.len();
    let runs = s.runs.len().max(1) as f32;
    let mean: Vec<f32> = (0..steps)
        .map(|k| s.runs.iter().map(|r| r[k]).sum::<f32>() / runs)
        .collect();
    let std: Vec<f32> = (0..steps)
        .map(|k| (s.runs.iter().map(|r| (r[k] - mean[k]).powi(2)).sum::<f32>() / runs).sqrt())
        .collect();
    let mut lo = f32::INFINITY;
    let mut hi = f32::NEG_INFINITY;
    for k in 0..steps {
        let overlaid = s.runs.len() <= OVERLAY_MAX_RUNS;
        let drawn_runs = s.runs.iter().take(if overlaid { s.runs.len() } else { 1 });
        for v in [s.truth[k], mean[k] - std[k], mean[k] + std[k]]
            .into_iter()
            .chain(drawn_runs.map(|r| r[k]))
        {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    let pad = ((hi - lo) * 0.1).max(0.5);
    let t_end = *s.t.last().unwrap_or(&1.0);
    let mut chart = ChartBuilder::on(area)
        .caption(&s.label, (FONT_FAMILY, 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(0f32..t_end, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .label_style((FONT_FAMILY, 12))
        .draw()?;
    let colour = RGBColor(31, 119, 180);
    if s.runs.len() > 1 && s.runs.len() <= OVERLAY_MAX_RUNS {
        for run in &s.runs[1..] {
            chart.draw_series(LineSeries::new(
                s.t.iter().copied().zip(run.iter().copied()),
                colour.mix(0.45).stroke_width(1),
            ))?;
        }
    } else if s.runs.len() > 1 {
        let mut band: Vec<(f32, f32)> = (0..steps).map(|k| (s.t[k], mean[k] + std[k])).collect();
        band.extend((0..steps).rev().map(|k| (s.t[k], mean[k] - std[k])));
        chart.draw_series(std::iter::once(Polygon::new(
            band,
            colour.mix(0.25).filled(),
        )))?;
    }
    if let Some(first) = s.runs.first() {
        chart.draw_series(LineSeries::new(
            s.t.iter().copied().zip(first.iter().copied()),
            colour.stroke_width(2),
        ))?;
    }
    chart.draw_series(DashedLineSeries::new(
        s.t.iter().copied().zip(s.truth.iter().copied()),
        6,
        4,
        BLACK.stroke_width(2),
    ))?;
    Ok(())
}
