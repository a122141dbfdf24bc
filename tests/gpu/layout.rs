//! GPU tests: layout.
