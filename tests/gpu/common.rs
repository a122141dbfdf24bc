//! The shared GPU device for all GPU tests.
