//! The shader's traversal, in Rust, parallel over particles: the fast CPU backend.
