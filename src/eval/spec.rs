//! What an evaluation matrix covers ([`MatrixSpec`]): read by the runner
//! ([`super::matrix`]) and the report ([`super::table`]), so neither depends on the other.

use std::path::PathBuf;

use super::conditions::Condition;
use crate::sim::SimConfig;

/// What to evaluate.
#[derive(Clone, Debug)]
pub struct MatrixSpec {
    /// URDF hands.
    pub hands: Vec<PathBuf>,
    /// Object meshes (OBJ or STL, metres).
    pub objects: Vec<PathBuf>,
    /// Conditions (columns).
    pub conditions: Vec<Condition>,
    /// The configuration every condition starts from (runs, seconds, particles, seed, the
    /// tracker's parameters).
    pub base: SimConfig,
}
