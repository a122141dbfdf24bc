//! Criterion benchmarks of one weighing per backend (written by the GPU engineer).
fn main() {}
