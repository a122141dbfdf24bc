//! Simulated grasps (paper IV.A): scenarios, measurements, metrics and baselines.
//!
//! The pieces, in the order a run uses them:
//! - [`scenario`]: the experiment in words (scenario, tactile mode, placement, motion,
//!   faults); [`config`]: its configuration (the flags of `inhand simulate`);
//! - [`digits`]: palm frame and digits inferred from any URDF hand;
//! - [`grasp`]: auto-grasp — place the object against the palm, close every digit on it;
//! - [`motion`]: the true object and palm motion of each scenario;
//! - [`ik`]: the fingers follow their contact points by damped least squares;
//! - [`truth`], [`truth_run`]: true distances and the whole true trajectory;
//! - [`physics`]: the physics truth of the `acquire`, `pick-place-physics`, `slip` and `drop`
//!   scenarios (rapier3d), one trajectory per run;
//! - [`measure`]: biased, noisy joints, palm pose, tactile readings;
//! - [`track`]: feeds the measurements to the [`crate::filter`] tracker;
//! - [`metrics`]: errors, ADD / ADD-S, convergence, anomaly flags;
//! - [`run`]: runs R runs with baselines (an observer sees each step and the tracker);
//! - [`step`]: one tracked step as the run loop hands it on;
//! - [`figures`]: a run's figures, one struct for every report;
//! - [`cloud`]: the particle cloud of a run, step by step (the Fig. 14-like picture);
//! - [`phases`]: the tracker's figures over a physics scenario's phases (lift-off, carry,
//!   release, slide, drop);
//! - [`report`], [`physics_report`]: aggregates, the JSON document, the summary, the
//!   trajectory lines;
//! - [`step_bench`]: the step-level benchmark (`inhand bench --step`) on this simulation;
//! - [`step_times`]: the time per step against the particle count (Fig. 15's points).
//!
//! Plots of the results live in [`crate::plot`].

pub mod cloud;
pub mod config;
pub mod digits;
pub mod figures;
pub mod grasp;
pub mod ik;
pub mod measure;
pub mod metrics;
pub mod motion;
pub mod phases;
pub mod physics;
pub mod physics_report;
pub mod report;
pub mod run;
pub mod scenario;
pub mod step;
pub mod step_bench;
pub mod step_times;
pub mod track;
pub mod truth;
pub mod truth_run;
pub mod vision;

pub use config::SimConfig;
pub use scenario::{MeasurementFaults, MotionSpec, PlacementOverride, Scenario, TactileMode};
