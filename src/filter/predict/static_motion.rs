//! [`StaticPredictor`]: the object assumed immobile in the world.

use super::context::PredictContext;
use super::predictor::Predictor;
use crate::pose::Pose;
use crate::Result;

/// No motion: the object is assumed immobile in the world.
#[derive(Clone, Copy, Debug, Default)]
pub struct StaticPredictor;

impl Predictor for StaticPredictor {
    fn name(&self) -> &str {
        "static"
    }

    fn predict(
        &mut self,
        _ctx: &PredictContext<'_>,
        particles: &mut [Pose],
        contacts: &mut Vec<u32>,
    ) -> Result<()> {
        contacts.clear();
        contacts.resize(particles.len(), 0);
        Ok(())
    }
}
