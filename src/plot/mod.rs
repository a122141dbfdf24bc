//! Plots of simulation results (plotters, PNG): the paper's Fig. 11 / Fig. 13 style
//! estimated-vs-true trajectories per axis, Fig. 15 (time per step vs particle count), a
//! Fig. 14-like picture of the particle cloud narrowing as the fingers close, the heat map
//! of an evaluation matrix, and the Fig. 12 situation of a physics run (the object moving in
//! the palm, truth, estimate, baselines), and acquisition's accuracy against the particle count
//! and the step time.

mod cloud;
mod coords;
mod font;
mod heatmap;
mod in_palm;
mod particles;
mod step_time;
mod trajectory;

pub use cloud::plot_cloud;
pub use font::ensure_font;
pub use heatmap::{plot_heatmap, ratio_colour};
pub use in_palm::plot_in_palm;
pub use particles::{median_seconds, plot_particles, ParticlePoint, LIFT_OFF_TARGET_MM};
pub use step_time::plot_step_times;
pub use trajectory::{plot_trajectories, trajectory_series, AxisSeries};
