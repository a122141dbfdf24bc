//! The particle filter: initial cloud, prediction, weighing, estimate, resampling.
