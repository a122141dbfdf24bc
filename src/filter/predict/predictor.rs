//! The [`Predictor`] trait: a motion model of the object between two measurements.

use super::context::PredictContext;
use crate::pose::Pose;
use crate::Result;

/// A prediction model: moves every particle (object pose in the world) from `t_before` to
/// `t_now`. Deterministic; the tracker adds the process noise.
pub trait Predictor: Send {
    /// A short name for logs, e.g. "grasp-matrix".
    fn name(&self) -> &str;

    /// Moves `particles` (particle `i` has pairs `ctx.pairs[i * sets ..]`); returns the number
    /// of contacts of each particle into `contacts` (resized), 0 where none were used.
    fn predict(
        &mut self,
        ctx: &PredictContext<'_>,
        particles: &mut [Pose],
        contacts: &mut Vec<u32>,
    ) -> Result<()>;
}
