//! Plots of simulation results (plotters, PNG): the paper's Fig. 11 / Fig. 13 style
//! estimated-vs-true trajectories per axis.

mod font;
mod trajectory;

pub use font::ensure_font;
pub use trajectory::{plot_trajectories, trajectory_series, AxisSeries};
