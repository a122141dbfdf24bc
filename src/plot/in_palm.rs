//! The paper's Fig. 12 situation (the bottle grasped lower than expected and tilting in the
//! hand) from a physics run: the object pose in the PALM frame over time for the truth, the
//! tracker's estimate and both baselines, and their ADD-S.
//!
//! Coordinates: the object pose in the palm frame relative to the TRUE pose in the palm at
//! the closure of the grasp (the attach step), in that frame — translation of the centroid
//! in mm, rotation vector in degrees. In the palm frame the "attached to the palm" baseline
//! is a flat line from the closure on, so every move of the truth away from it is the object
//! moving in the hand; the "no filter" baseline climbs with the arm. Dotted verticals: first
//! contact, lift-off (and release, the slide's end or the drop where they happen).

use std::path::Path;

use plotters::prelude::*;

use super::coords::coordinates;
use super::font::{ensure_font, FONT_FAMILY};
use crate::pose::Pose;
use crate::sim::run::{RunResult, SimSetup};
use crate::sim::truth_run::TrueStep;
use crate::{Error, Result};

/// One drawn series.
struct Series {
    label: &'static str,
    colour: RGBColor,
    dashed: bool,
    values: Vec<[f32; 7]>,
}

fn plot_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::invalid("--plot", format!("{}: {e}", path.display()))
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;
type DrawError<'a> = DrawingAreaErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>;

/// Draws run `run` of a physics simulation into a PNG at `path` (see the module docs).
pub fn plot_in_palm(path: &Path, setup: &SimSetup, run: &RunResult) -> Result<()> {
    ensure_font()?;
    let truth = setup.truth_of(run.run);
    let steps = truth
        .cached_steps()
        .ok_or_else(|| Error::invalid("--plot", "the truth is not a physics record"))?;
    if steps.is_empty() || run.steps.len() != steps.len() {
        return Err(Error::invalid("--plot", "the run has no steps to plot"));
    }
    let (_, guess) = crate::sim::run::run_tracker_config(setup, run.run)?;
    let attach = truth.attach_step.min(steps.len() - 1);
    let series = palm_series(steps, run, attach, guess, setup.object.centroid);
    let mut events: Vec<f32> = Vec::new();
    if let Some(facts) = &truth.physics {
        events.extend(
            [
                facts.first_contact_s,
                facts.lift_off_s,
                facts.release_s,
                facts.slide_settled_s,
                facts.left_hand_s,
            ]
            .into_iter()
            .flatten(),
        );
    }
    let t: Vec<f32> = steps.iter().map(|s| s.t).collect();
    draw_figure(path, &title(setup, run.run), &t, &series, &events)
}

/// The figure's title: scenario, object, hand, run.
fn title(setup: &SimSetup, run: usize) -> String {
    format!(
        "{} — {} in {}: object in the palm frame (run {}), relative to the truth at closure",
        setup.config.scenario.name(),
        setup.object_label(),
        setup.hand.name,
        run
    )
}

/// The four series in the palm frame (truth, tracker, both baselines), each step's six
/// coordinates relative to the truth at the attach step and its ADD-S.
fn palm_series(
    steps: &[TrueStep],
    run: &RunResult,
    attach: usize,
    guess: Pose,
    centroid: glam::Vec3,
) -> [Series; 4] {
    let palm_attach = steps[attach].palm_world;
    let reference = palm_attach.inverse() * steps[attach].object_world;
    let in_palm = |k: usize, world: &Pose| steps[k].palm_world.inverse() * *world;
    let series_of = |f: &dyn Fn(usize) -> (Pose, f32)| -> Vec<[f32; 7]> {
        (0..steps.len())
            .map(|k| {
                let (pose, add_s) = f(k);
                let c = coordinates(&reference, &in_palm(k, &pose), centroid);
                [c[0], c[1], c[2], c[3], c[4], c[5], add_s]
            })
            .collect()
    };
    [
        Series {
            label: "truth",
            colour: BLACK,
            dashed: true,
            values: series_of(&|k| (steps[k].object_world, 0.0)),
        },
        Series {
            label: "tracker",
            colour: RGBColor(31, 119, 180),
            dashed: false,
            values: series_of(&|k| (run.steps[k].estimate, run.steps[k].error.add_s_mm)),
        },
        Series {
            label: "no filter (guess held in the world)",
            colour: RGBColor(255, 127, 14),
            dashed: false,
            values: series_of(&|k| (guess, run.steps[k].baseline_static.add_s_mm)),
        },
        Series {
            label: "attached to the palm at closure",
            colour: RGBColor(44, 160, 44),
            dashed: false,
            values: series_of(&|k| {
                let attached = if k >= attach {
                    steps[k].palm_world * palm_attach.inverse() * guess
                } else {
                    guess
                };
                (attached, run.steps[k].baseline_palm.add_s_mm)
            }),
        },
    ]
}

/// Draws the seven panels (six coordinates, ADD-S without the truth) and the legend.
fn draw_figure(
    path: &Path,
    title: &str,
    t: &[f32],
    series: &[Series],
    events: &[f32],
) -> Result<()> {
    let root = BitMapBackend::new(path, (1800, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let root = root
        .titled(title, (FONT_FAMILY, 22))
        .map_err(|e| plot_error(path, e))?;
    let panels = root.split_evenly((2, 4));
    let labels = [
        "x in palm (mm)",
        "y in palm (mm)",
        "z in palm (mm)",
        "rx in palm (deg)",
        "ry in palm (deg)",
        "rz in palm (deg)",
        "ADD-S (mm)",
    ];
    for (k, label) in labels.iter().enumerate() {
        let drawn: Vec<&Series> = if k == 6 {
            series[1..].iter().collect()
        } else {
            series.iter().collect()
        };
        draw_panel(&panels[k], label, t, &drawn, k, events).map_err(|e| plot_error(path, e))?;
    }
    draw_legend(&panels[7], series).map_err(|e| plot_error(path, e))?;
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(())
}

fn draw_panel<'a>(
    area: &Area<'a>,
    label: &str,
    t: &[f32],
    series: &[&Series],
    k: usize,
    events: &[f32],
) -> std::result::Result<(), DrawError<'a>> {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for s in series {
        for v in &s.values {
            lo = lo.min(v[k]);
            hi = hi.max(v[k]);
        }
    }
    let pad = ((hi - lo) * 0.1).max(0.5);
    let t_end = *t.last().unwrap_or(&1.0);
    let mut chart = ChartBuilder::on(area)
        .caption(label, (FONT_FAMILY, 17))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(0f32..t_end, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .label_style((FONT_FAMILY, 12))
        .draw()?;
    for &e in events {
        chart.draw_series(DashedLineSeries::new(
            [(e, lo - pad), (e, hi + pad)],
            3,
            3,
            RGBColor(150, 150, 150).stroke_width(1),
        ))?;
    }
    for s in series {
        let points = t.iter().copied().zip(s.values.iter().map(|v| v[k]));
        if s.dashed {
            chart.draw_series(DashedLineSeries::new(
                points,
                6,
                4,
                s.colour.stroke_width(2),
            ))?;
        } else {
            chart.draw_series(LineSeries::new(points, s.colour.stroke_width(2)))?;
        }
    }
    Ok(())
}

fn draw_legend<'a>(area: &Area<'a>, series: &[Series]) -> std::result::Result<(), DrawError<'a>> {
    let style = (FONT_FAMILY, 17).into_font();
    for (i, s) in series.iter().enumerate() {
        let y = 60 + 40 * i as i32;
        area.draw(&PathElement::new(
            vec![(30, y), (80, y)],
            s.colour.stroke_width(3),
        ))?;
        area.draw(&Text::new(s.label, (95, y - 9), style.clone()))?;
    }
    let y = 60 + 40 * series.len() as i32;
    area.draw(&Text::new(
        "dotted: first contact, lift-off, release / slide settled / left the hand",
        (30, y),
        (FONT_FAMILY, 14).into_font(),
    ))?;
    Ok(())
}
