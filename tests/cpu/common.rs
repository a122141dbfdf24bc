//! Shared helpers for the CPU tests.
