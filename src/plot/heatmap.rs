//! The heat map of an evaluation matrix (`inhand evaluate --plot`): rows hand / object,
//! columns conditions, each cell coloured by the ratio filter ADD-S / no-filter ADD-S on a
//! log scale (green at <= 0.25, yellow at 0.5, red at >= 1: worse than doing nothing) and
//! labelled with the ratio; with a particle axis (`evaluate --particles 200,1000,5000`), one
//! such block per count.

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

/// Draws the heat map of `report` into a PNG at `path`: with a particle axis, one block per
/// count, one under the other, each with its title and summary.
pub fn plot_heatmap(path: &Path, report: &MatrixReport) -> Result<()> {
    ensure_font()?;
    if report.cells.is_empty() {
        return Err(Error::invalid("--plot", "the matrix has no cells"));
    }
    let counts = report.counts();
    let blocks: Vec<MatrixReport> = if counts.len() < 2 {
        vec![report.clone()]
    } else {
        counts.iter().map(|&n| report.of_count(n)).collect()
    };
    // Every count has the same rows and columns: the blocks are of one size.
    let rows = report.hands.len() * report.objects.len();
    let columns = report.conditions.len();
    let (cell_w, cell_h, left, top) = (92i32, 34i32, 290i32, 150i32);
    let width = (left + cell_w * columns as i32 + 20) as u32;
    let block_height = (top + cell_h * rows as i32 + 60) as u32;
    let height = block_height * blocks.len() as u32;
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let areas = root.split_evenly((blocks.len(), 1));
    for (area, block) in areas.iter().zip(&blocks) {
        draw_block(area, block, (cell_w, cell_h, left, top)).map_err(|e| plot_error(path, e))?;
    }
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(())
}

/// Draws the heat map of one count's `report` on `area` (cells `cell_w` x `cell_h` pixels,
/// the grid `left` and `top` from its corner).
fn draw_block<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    report: &MatrixReport,
    (cell_w, cell_h, left, top): (i32, i32, i32, i32),
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let rows: Vec<(String, String)> = report
        .hands
        .iter()
        .flat_map(|h| report.objects.iter().map(move |o| (h.clone(), o.clone())))
        .collect();
    let columns = &report.conditions;
    let title = format!(
        "filter ADD-S / no-filter ADD-S ({} runs x {} s, {} particles)",
        report.runs, report.seconds, report.particles
    );
    area.draw(&Text::new(title, (10, 10), (FONT_FAMILY, 20)))?;
    let header = TextStyle::from((FONT_FAMILY, 14).into_font()).transform(FontTransform::Rotate270);
    for (c, name) in columns.iter().enumerate() {
        let x = left + c as i32 * cell_w + cell_w / 2;
        area.draw(&Text::new(name.clone(), (x - 7, top - 6), header.clone()))?;
    }
    let centred =
        TextStyle::from((FONT_FAMILY, 15).into_font()).pos(Pos::new(HPos::Center, VPos::Center));
    for (r, (hand, object)) in rows.iter().enumerate() {
        let y = top + r as i32 * cell_h;
        area.draw(&Text::new(
            format!("{hand} / {object}"),
            (10, y + cell_h / 2 - 8),
            (FONT_FAMILY, 15),
        ))?;
        for (c, condition) in columns.iter().enumerate() {
            let cell = report
                .cells
                .iter()
                .find(|x| &x.hand == hand && &x.object == object && &x.condition == condition);
            let ratio = cell.and_then(|x| x.ratio);
            let x = left + c as i32 * cell_w;
            area.draw(&Rectangle::new(
                [(x + 1, y + 1), (x + cell_w - 1, y + cell_h - 1)],
                ratio_colour(ratio).filled(),
            ))?;
            let label = ratio.map_or("-".to_string(), |v| format!("{v:.2}"));
            area.draw(&Text::new(
                label,
                (x + cell_w / 2, y + cell_h / 2),
                centred.clone(),
            ))?;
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
    area.draw(&Text::new(
        footer,
        (10, top + cell_h * rows.len() as i32 + 20),
        (FONT_FAMILY, 15),
    ))?;
    Ok(())
}
