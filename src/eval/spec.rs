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
    /// The particle axis (`evaluate --particles 200,1000,5000`): every cell is run at each
    /// of these counts, in this order; empty: at `base.particles` alone.
    pub particles: Vec<usize>,
}

impl MatrixSpec {
    /// The particle counts of the matrix, in order: the axis, or `base.particles` alone.
    pub fn particle_counts(&self) -> Vec<usize> {
        if self.particles.is_empty() {
            vec![self.base.particles]
        } else {
            self.particles.clone()
        }
    }
}
