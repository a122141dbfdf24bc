//! Fig. 15 of the paper: time per filter step against the particle count, for the paper's
//! three experiments and each weighing backend, log-log, drawn from the points
//! [`crate::sim::step_times::measure_step_times`] measured.

use std::path::Path;

use plotters::prelude::*;

use super::font::{ensure_font, FONT_FAMILY};
use crate::sim::step_times::{Experiment, StepTime};
use crate::{Error, Result};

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
