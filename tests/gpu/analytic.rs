//! GPU tests: analytic.
