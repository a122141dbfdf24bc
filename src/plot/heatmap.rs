//! The heat map of an evaluation matrix (`inhand evaluate --plot`): rows hand / object,
//! columns conditions, each cell coloured by the ratio filter ADD-S / no-filter ADD-S on a
//! log scale (green at <= 0.25, yellow at 0.5, red at >= 1: worse than doing nothing) and
//! labelled with the ratio.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::font::{ensure_font, FONT_FAMILY};
use crate::eval::MatrixReport;
use crate::{Error, Result};

fn plot_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::invalid("--plot", format!("{}: {e}", path.display()))
}

/// The colour of a ratio: green (0.25 or less) through yellow (0.5) to red (1 or more),
/// interpolated in log2 of the ratio; grey for a cell that did not run.
pub fn ratio_colour(ratio: Option<f32>) -> RGBColor {
    let Some(r) = ratio.filter(|r| r.is_finite() && *r > 0.0) else {
        return RGBColor(190, 190, 190);
    };
    let green = (46.0, 160.0, 67.0);
    let yellow = (240.0, 200.0, 40.0);
    let red = (200.0, 40.0, 40.0);
    let x = r.log2().clamp(-2.0, 0.0) + 2.0; // 0 at 0.25, 1 at 0.5, 2 at 1
    let (a, b, f) = if x <= 1.0 {
        (green, yellow, x)
    } else {
        (yellow, red, x - 1.0)
    };
    let mix = |p: f32, q: f32| (p + (q - p) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Draws the heat map of `report` into a PNG at `path`.
pub fn plot_heatmap(path: &Path, report: &MatrixReport) -> Result<()> {
    ensure_font()?;
    if report.cells.is_empty() {
        return Err(Error::invalid("--plot", "the matrix has no cells"));
    }
    let rows: Vec<(String, String)> = report
        .hands
        .iter()
        .flat_map(|h| report.objects.iter().map(move |o| (h.clone(), o.clone())))
        .collect();
    let columns = &report.conditions;
    let (cell_w, cell_h, left, top) = (92i32, 34i32, 290i32, 150i32);
    let width = (left + cell_w * columns.len() as i32 + 20) as u32;
    let height = (top + cell_h * rows.len() as i32 + 60) as u32;
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let title = format!(
        "filter ADD-S / no-filter ADD-S ({} runs x {} s, {} particles)",
        report.runs, report.seconds, report.particles
    );
    root.draw(&Text::new(title, (10, 10), (FONT_FAMILY, 20)))
        .map_err(|e| plot_error(path, e))?;
    let header = TextStyle::from((FONT_FAMILY, 14).into_font()).transform(FontTransform::Rotate270);
    for (c, name) in columns.iter().enumerate() {
        let x = left + c as i32 * cell_w + cell_w / 2;
        root.draw(&Text::new(name.clone(), (x - 7, top - 6), header.clone()))
            .map_err(|e| plot_error(path, e))?;
    }
    let centred =
        TextStyle::from((FONT_FAMILY, 15).into_font()).pos(Pos::new(HPos::Center, VPos::Center));
    for (r, (hand, object)) in rows.iter().enumerate() {
        let y = top + r as i32 * cell_h;
        root.draw(&Text::new(
            format!("{hand} / {object}"),
            (10, y + cell_h / 2 - 8),
            (FONT_FAMILY, 15),
        ))
        .map_err(|e| plot_error(path, e))?;
        for (c, condition) in columns.iter().enumerate() {
            let cell = report
                .cells
                .iter()
                .find(|x| &x.hand == hand && &x.object == object && &x.condition == condition);
            let ratio = cell.and_then(|x| x.ratio);
            let x = left + c as i32 * cell_w;
            root.draw(&Rectangle::new(
                [(x + 1, y + 1), (x + cell_w - 1, y + cell_h - 1)],
                ratio_colour(ratio).filled(),
            ))
            .map_err(|e| plot_error(path, e))?;
            let label = ratio.map_or("-".to_string(), |v| format!("{v:.2}"));
            root.draw(&Text::new(
                label,
                (x + cell_w / 2, y + cell_h / 2),
                centred.clone(),
            ))
            .map_err(|e| plot_error(path, e))?;
        }
    }
    let footer = format!(
        "{} of {} cells <= 0.5; median {}; wall time {:.0} s",
        report.cells_passing,
        report.cells.len(),
        report
            .median_ratio
            .map_or("-".to_string(), |r| format!("{r:.2}")),
        report.wall_seconds
    );
    root.draw(&Text::new(
        footer,
        (10, top + cell_h * rows.len() as i32 + 20),
        (FONT_FAMILY, 15),
    ))
    .map_err(|e| plot_error(path, e))?;
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(())
}
