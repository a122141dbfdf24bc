//! Tests: hand.
