//! GPU tests: crosscheck.
