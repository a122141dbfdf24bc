//! What the hand reports at one instant: the tracker's input, a serde type.
//!
//! JSON example (joints in the hand's documented order, [`crate::hand::HandModel::joint_names`]):
//! `{"t": 0.05, "joints": [0.0, 0.1, ...], "palm_world": {"rotation": [0, 0, 0, 1],
//! "translation": [0.4, 0, 0.3]}, "tactile": {"index_tip": true}}`; or joints by name:
//! `"joints": {"index_0": 0.0, ...}`. Sensors missing from `tactile` are inactive.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::hand::HandModel;
use crate::pose::Pose;
use crate::{Error, Result};

/// Joint positions: radians (revolute) or metres (prismatic), actuated joints only.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum JointReading {
    /// One value per actuated joint in the hand's documented order (a JSON array).
    Ordered(Vec<f32>),
    /// Values by joint name, every actuated joint once (a JSON object).
    Named(BTreeMap<String, f32>),
}

impl JointReading {
    /// The joint vector in the documented order. Unknown or missing names are errors; the
    /// length, finiteness and limits are checked by forward kinematics.
    pub fn to_vector(&self, hand: &HandModel) -> Result<Vec<f32>> {
        match self {
            JointReading::Ordered(q) => Ok(q.clone()),
            JointReading::Named(named) => hand.joint_vector_named(named),
        }
    }
}

/// One measurement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// Time, seconds; must not decrease from one step to the next.
    pub t: f64,
    /// Joint positions.
    pub joints: JointReading,
    /// Pose of the hand's root (palm) link in the world, `T_WP` (from the arm).
    pub palm_world: Pose,
    /// Tactile readings: sensor name -> in contact. Absent sensors are inactive.
    #[serde(default)]
    pub tactile: BTreeMap<String, bool>,
}

impl Measurement {
    /// The active flag of every sensor set, in `sensor_names` order (the scene's sensor
    /// sets), into `out`. A name that is not a sensor is an error naming it.
    pub fn active_sensors(&self, sensor_names: &[&str], out: &mut Vec<bool>) -> Result<()> {
        out.clear();
        out.resize(sensor_names.len(), false);
        for (name, &active) in &self.tactile {
            let Some(k) = sensor_names.iter().position(|s| s == name) else {
                return Err(Error::invalid(
                    format!("tactile '{name}'"),
                    format!(
                        "is not a tactile sensor of this hand (sensors: {})",
                        sensor_names.join(", ")
                    ),
                ));
            };
            out[k] = active;
        }
        Ok(())
    }
}
