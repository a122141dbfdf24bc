//! Simulated grasps (paper IV.A): scenarios, measurements, metrics and baselines.
