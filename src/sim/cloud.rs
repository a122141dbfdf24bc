//! The particle cloud of one tracked run, step by step, for the Fig. 14-like picture
//! ([`crate::plot::plot_cloud`] draws it): run 0 is tracked by the run loop `inhand simulate`
//! uses ([`super::run::run_observed`], measurement faults included) and the particles are
//! read after each step.
//!
//! Each particle is kept as its object centroid relative to the TRUE centroid at that
//! instant, in world axes (mm), with the spread (standard deviation per world axis) of those
//! offsets.

use glam::Vec3;

use super::run::{run_observed, SimBackend, SimSetup, StepView};
use crate::Result;

/// The cloud of one step.
#[derive(Clone, Debug, PartialEq)]
pub struct CloudStep {
    /// Time, seconds.
    pub t: f32,
    /// Particle centroids minus the true centroid, world axes, millimetres.
    pub offsets_mm: Vec<Vec3>,
    /// Standard deviation of `offsets_mm` per axis, millimetres.
    pub spread_mm: Vec3,
    /// Any tactile sensor truly touches the object at this step.
    pub touching: bool,
}

/// The cloud after one step of the run loop.
fn cloud_of(view: &StepView, centroid: Vec3) -> CloudStep {
    let true_centroid = view.truth.object_world.transform_point(centroid);
    let offsets_mm: Vec<Vec3> = view
        .tracker
        .particles()
        .iter()
        .map(|p| (p.transform_point(centroid) - true_centroid) * 1e3)
        .collect();
    let n = offsets_mm.len().max(1) as f32;
    let mean = offsets_mm.iter().copied().sum::<Vec3>() / n;
    let var = offsets_mm
        .iter()
        .map(|o| (*o - mean) * (*o - mean))
        .sum::<Vec3>()
        / n;
    CloudStep {
        t: view.truth.t,
        offsets_mm,
        spread_mm: Vec3::new(var.x.sqrt(), var.y.sqrt(), var.z.sqrt()),
        touching: view.truth.tactile.iter().any(|(_, on)| *on),
    }
}

/// Runs run 0 of `setup` on the fast CPU backend and records the cloud after every step.
pub fn record_cloud(setup: &SimSetup) -> Result<Vec<CloudStep>> {
    let centroid = setup.object.centroid;
    let mut steps = Vec::with_capacity(setup.truth_of(0).len);
    run_observed(setup, 0, &SimBackend::Cpu, &mut |view| {
        steps.push(cloud_of(view, centroid));
        Ok(())
    })?;
    Ok(steps)
}
