//! The accuracy-vs-particles curve of acquisition (`inhand figures particles`): the tracker's
//! ADD-S at lift-off in the `acquire` scenario against the particle count (left) and against
//! the time per step of the same runs (right), one line per hand + object, the runs as dots,
//! the no-filter baseline dashed and the 3 mm target dotted. The figure peers in the field
//! report: what a particle count buys, and what it costs per step.

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::font::{ensure_font, FONT_FAMILY};
use crate::{Error, Result};

/// The target ADD-S at lift-off, mm (issue 23: <= 3 mm).
pub const LIFT_OFF_TARGET_MM: f64 = 3.0;

/// One point of the curve: the runs of one hand + object at one particle count.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParticlePoint {
    /// `hand / object`.
    pub pair: String,
    /// Particles of the tracker.
    pub particles: usize,
    /// The tracker's ADD-S at lift-off of each run that lifted off, mm.
    pub lift_off_mm: Vec<f32>,
    /// The no-filter baseline's ADD-S at lift-off of the same runs, mm.
    pub no_filter_lift_off_mm: Vec<f32>,
    /// Runs whose object never lifted off (not in the figures).
    pub runs_without_lift_off: usize,
    /// The median over the runs of each run's mean time per tracker step, s.
    pub median_step_seconds: f64,
}

impl ParticlePoint {
    /// The mean tracker ADD-S at lift-off over the runs, mm (`None` when none lifted off).
    pub fn mean_lift_off_mm(&self) -> Option<f64> {
        mean(&self.lift_off_mm)
    }

    /// The mean no-filter ADD-S at lift-off over the runs, mm.
    pub fn mean_no_filter_mm(&self) -> Option<f64> {
        mean(&self.no_filter_lift_off_mm)
    }
}

fn mean(values: &[f32]) -> Option<f64> {
    (!values.is_empty())
        .then(|| values.iter().map(|&v| f64::from(v)).sum::<f64>() / values.len() as f64)
}

/// The median of `values` (the mean of the middle two for an even count); 0 when empty.
pub fn median_seconds(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    match n {
        0 => 0.0,
        _ if n % 2 == 1 => values[n / 2],
        _ => 0.5 * (values[n / 2 - 1] + values[n / 2]),
    }
}

fn plot_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::invalid("--out", format!("{}: {e}", path.display()))
}

/// The pairs of `points`, in the order they first appear.
fn pairs_of<'a>(points: &[&'a ParticlePoint]) -> Vec<&'a str> {
    let mut pairs: Vec<&str> = Vec::new();
    for p in points {
        if !pairs.contains(&p.pair.as_str()) {
            pairs.push(&p.pair);
        }
    }
    pairs
}

/// Which quantity a panel has on its x axis.
#[derive(Clone, Copy)]
enum Axis {
    /// The particle count.
    Particles,
    /// The median time per step, ms.
    StepMs,
}

impl Axis {
    fn of(self, p: &ParticlePoint) -> f64 {
        match self {
            Axis::Particles => p.particles as f64,
            Axis::StepMs => p.median_step_seconds * 1e3,
        }
    }

    fn label(self) -> &'static str {
        match self {
            Axis::Particles => "particles",
            Axis::StepMs => "median time per step (ms)",
        }
    }
}

const PALETTE: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// Draws the figure into a PNG at `path`: two panels (ADD-S at lift-off vs particles, vs
/// the median step time), both x axes logarithmic. Points without a run that lifted off
/// are left out; refuses when none is left.
pub fn plot_particles(path: &Path, title: &str, points: &[ParticlePoint]) -> Result<()> {
    ensure_font()?;
    let drawn: Vec<&ParticlePoint> = points
        .iter()
        .filter(|p| !p.lift_off_mm.is_empty() && p.median_step_seconds > 0.0)
        .collect();
    if drawn.is_empty() {
        return Err(Error::invalid(
            "--out",
            "no point to plot: no run lifted the object off",
        ));
    }
    let y_hi = drawn
        .iter()
        .flat_map(|p| p.lift_off_mm.iter().chain(&p.no_filter_lift_off_mm))
        .fold(LIFT_OFF_TARGET_MM, |m, &v| m.max(f64::from(v)))
        * 1.1;
    let root = BitMapBackend::new(path, (1400, 620)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let (head, body) = root.split_vertically(40);
    head.draw(&Text::new(title.to_string(), (15, 10), (FONT_FAMILY, 22)))
        .map_err(|e| plot_error(path, e))?;
    let panels = body.split_evenly((1, 2));
    for (panel, axis) in panels.iter().zip([Axis::Particles, Axis::StepMs]) {
        draw_panel(panel, axis, &drawn, y_hi).map_err(|e| plot_error(path, e))?;
    }
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(())
}

/// One panel: ADD-S at lift-off against `axis`.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    axis: Axis,
    points: &[&ParticlePoint],
    y_hi: f64,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (lo, hi) = points
        .iter()
        .map(|p| axis.of(p))
        .fold((f64::INFINITY, 0f64), |(lo, hi), x| (lo.min(x), hi.max(x)));
    let mut chart = ChartBuilder::on(area)
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((lo / 1.5..hi * 1.5).log_scale(), 0.0..y_hi)?;
    chart
        .configure_mesh()
        .x_desc(axis.label())
        .y_desc("acquire: ADD-S at lift-off (mm)")
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .label_style((FONT_FAMILY, 14))
        .draw()?;
    let target = [
        (lo / 1.5, LIFT_OFF_TARGET_MM),
        (hi * 1.5, LIFT_OFF_TARGET_MM),
    ];
    chart
        .draw_series(DashedLineSeries::new(target, 3, 4, BLACK.stroke_width(1)))?
        .label(format!("target {LIFT_OFF_TARGET_MM} mm"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1)));
    for (k, pair) in pairs_of(points).into_iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let mut series: Vec<&ParticlePoint> =
            points.iter().copied().filter(|p| p.pair == pair).collect();
        series.sort_by(|a, b| axis.of(a).total_cmp(&axis.of(b)));
        let line: Vec<(f64, f64)> = series
            .iter()
            .filter_map(|p| Some((axis.of(p), p.mean_lift_off_mm()?)))
            .collect();
        chart
            .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))?
            .label(format!("{pair}: tracker (mean of runs)"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        chart.draw_series(line.iter().map(|&p| Circle::new(p, 5, colour.filled())))?;
        let runs = series
            .iter()
            .flat_map(|p| p.lift_off_mm.iter().map(|&v| (axis.of(p), f64::from(v))));
        chart.draw_series(runs.map(|p| Circle::new(p, 3, colour.mix(0.5).stroke_width(1))))?;
        let baseline: Vec<f64> = series
            .iter()
            .filter_map(|p| p.mean_no_filter_mm())
            .collect();
        if let Some(b) =
            (!baseline.is_empty()).then(|| baseline.iter().sum::<f64>() / baseline.len() as f64)
        {
            chart
                .draw_series(DashedLineSeries::new(
                    [(lo / 1.5, b), (hi * 1.5, b)],
                    8,
                    5,
                    colour.mix(0.7).stroke_width(1),
                ))?
                .label(format!("{pair}: no filter {b:.1} mm"))
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (8, 0)], colour.stroke_width(1))
                        + PathElement::new(vec![(13, 0), (20, 0)], colour.stroke_width(1))
                });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT_FAMILY, 13))
        .draw()?;
    Ok(())
}
