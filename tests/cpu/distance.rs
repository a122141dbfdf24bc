//! Tests: distance.
