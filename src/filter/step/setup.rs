//! [`Setup`]: what a tracker is built for, fixed from [`Tracker::with_scene`] on; every
//! phase reads it, none changes it.
//!
//! [`Tracker::with_scene`]: crate::filter::Tracker::with_scene

use std::sync::Arc;

use crate::filter::config::TrackerConfig;
use crate::hand::HandModel;
use crate::object::ObjectModel;
use crate::weigh::WeighScene;

/// The hand, the object, the weighing scene built for both and the configuration.
pub(crate) struct Setup {
    /// The hand (kinematics, joint limits).
    pub hand: Arc<HandModel>,
    /// The tracked object (its centroid is the point noise and twists turn about).
    pub object: Arc<ObjectModel>,
    /// The sample sets (links first, then sensors) and the object's distance field.
    pub scene: Arc<WeighScene>,
    /// The validated configuration.
    pub config: TrackerConfig,
    /// The tactile sensors' names in set order: what a measurement's active sensors name.
    pub sensor_names: Vec<String>,
}

impl Setup {
    /// N, the number of particles.
    pub fn particles(&self) -> usize {
        self.config.particles
    }

    /// The number of sample sets: the width of a row of pairs.
    pub fn sets(&self) -> usize {
        self.scene.sets.len()
    }
}
