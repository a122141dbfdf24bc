//! A Fig. 14-like picture: the particle cloud narrowing as the fingers close, drawn from
//! the steps [`crate::sim::cloud::record_cloud`] recorded (the run loop of `inhand simulate`).
//!
//! Each particle is shown by its object centroid, relative to the TRUE centroid at that
//! instant, in world axes (mm). Top row: the cloud on the x-y and x-z planes at a few
//! instants; bottom: the spread (standard deviation per world axis, mm) of the centroids over
//! time, with the first tactile contact marked.

use std::path::Path;

use plotters::prelude::*;

use super::font::{ensure_font, FONT_FAMILY};
use crate::sim::cloud::CloudStep;
use crate::{Error, Result};

fn plot_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::invalid("--out", format!("{}: {e}", path.display()))
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;
type DrawError<'a> = DrawingAreaErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>;

/// Draws the figure into a PNG at `path`: the cloud at `instants` (seconds; the nearest
/// recorded step of each) and the spread over time.
pub fn plot_cloud(path: &Path, title: &str, steps: &[CloudStep], instants: &[f32]) -> Result<()> {
    ensure_font()?;
    if steps.is_empty() || instants.is_empty() {
        return Err(Error::invalid(
            "--at",
            "need at least one step and one instant",
        ));
    }
    let picked: Vec<&CloudStep> = instants
        .iter()
        .map(|&t| {
            steps
                .iter()
                .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
                .expect("steps is not empty")
        })
        .collect();
    // One scale for every scatter panel: the widest cloud shown (robust: 98th percentile).
    let mut extents: Vec<f32> = picked
        .iter()
        .flat_map(|s| s.offsets_mm.iter().map(|o| o.abs().max_element()))
        .collect();
    extents.sort_by(f32::total_cmp);
    let half = extents[(extents.len() * 98) / 100].max(1.0) * 1.1;
    let root =
        BitMapBackend::new(path, (350 * picked.len() as u32 + 100, 1050)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let root = root
        .titled(title, (FONT_FAMILY, 22))
        .map_err(|e| plot_error(path, e))?;
    let (top, bottom) = root.split_vertically(680);
    let rows = top.split_evenly((2, picked.len()));
    for (col, step) in picked.iter().enumerate() {
        for (row, (axes, label)) in [((0usize, 1usize), "y"), ((0, 2), "z")].iter().enumerate() {
            draw_scatter(&rows[row * picked.len() + col], step, *axes, label, half)
                .map_err(|e| plot_error(path, e))?;
        }
    }
    draw_spread(&bottom, steps, &picked).map_err(|e| plot_error(path, e))?;
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(())
}

fn draw_scatter<'a>(
    area: &Area<'a>,
    step: &CloudStep,
    (a, b): (usize, usize),
    b_name: &str,
    half: f32,
) -> std::result::Result<(), DrawError<'a>> {
    let caption = format!(
        "t = {:.2} s{}",
        step.t,
        if step.touching { " (contact)" } else { "" }
    );
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT_FAMILY, 15))
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(40)
        .build_cartesian_2d(-half..half, -half..half)?;
    chart
        .configure_mesh()
        .x_desc("x (mm)")
        .y_desc(format!("{b_name} (mm)"))
        .label_style((FONT_FAMILY, 11))
        .draw()?;
    let colour = RGBColor(31, 119, 180).mix(0.35);
    chart.draw_series(
        step.offsets_mm
            .iter()
            .map(|o| Circle::new((o[a], o[b]), 2, colour.filled())),
    )?;
    chart.draw_series(std::iter::once(Cross::new(
        (0.0, 0.0),
        7,
        RED.stroke_width(2),
    )))?;
    Ok(())
}

fn draw_spread<'a>(
    area: &Area<'a>,
    steps: &[CloudStep],
    picked: &[&CloudStep],
) -> std::result::Result<(), DrawError<'a>> {
    let t_end = steps.last().map_or(1.0, |s| s.t).max(1e-3);
    let top = steps
        .iter()
        .map(|s| s.spread_mm.max_element())
        .fold(0.0f32, f32::max)
        .max(0.1)
        * 1.1;
    let mut chart = ChartBuilder::on(area)
        .caption(
            "spread of the particle centroids (std per world axis)",
            (FONT_FAMILY, 16),
        )
        .margin(12)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(0f32..t_end, 0f32..top)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("mm")
        .label_style((FONT_FAMILY, 12))
        .draw()?;
    if let Some(first) = steps.iter().find(|s| s.touching) {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(first.t, 0.0), (first.t, top)],
                BLACK.stroke_width(1),
            )))?
            .label(format!("first contact, t = {:.2} s", first.t))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    }
    for s in picked {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(s.t, 0.0), (s.t, top * 0.05)],
            RGBColor(120, 120, 120).stroke_width(3),
        )))?;
    }
    let colours = [
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(31, 119, 180),
    ];
    for (k, name) in ["x", "y", "z"].iter().enumerate() {
        let colour = colours[k];
        chart
            .draw_series(LineSeries::new(
                steps.iter().map(|s| (s.t, s.spread_mm[k])),
                colour.stroke_width(2),
            ))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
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
