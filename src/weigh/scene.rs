//! The fixed part of a weighing: the object's distance structure and the hand's sample sets.
//!
//! Built once per (hand, object, parameters); every backend reads it and checks its per-step
//! input with [`WeighScene::check_input`]. The log-weight of a particle from its pairs (the
//! CPU port of the second pass) is in `particle_weight.rs`.

use super::WeighInput;
use crate::distance::{DistanceField, SampleSet, SetKind};
use crate::hand::HandModel;
use crate::model::ModelParams;
use crate::object::ObjectModel;
use crate::{Error, Result};

/// Largest accepted deviation of a pose quaternion's norm from 1.
const UNIT_QUAT_TOLERANCE: f32 = 1e-3;

/// Everything a backend needs besides the per-step input.
#[derive(Clone, Debug)]
pub struct WeighScene {
    /// The object's signed-distance structure (BVH, triangles with pseudo-normals, bounds grid).
    pub field: DistanceField,
    /// Link sets first (in hand link order), then sensor sets (in hand sensor order).
    pub sets: Vec<SampleSet>,
    /// Measurement-model parameters.
    pub params: ModelParams,
    /// Number of hand links: the length every `WeighInput::link_poses_world` must have.
    pub link_count: usize,
}

impl WeighScene {
    /// Builds the scene: one link set per hand link with geometry (its surface samples, in
    /// link order), then one sensor set per tactile sensor (its patch), and the object's
    /// distance field for `params.d_max`.
    pub fn new(hand: &HandModel, object: &ObjectModel, params: ModelParams) -> Result<Self> {
        params.validate()?;
        let mut sets = Vec::new();
        for (index, link) in hand.links.iter().enumerate() {
            if let Some(geometry) = &link.geometry {
                sets.push(SampleSet::new(
                    &link.name,
                    SetKind::Link,
                    index,
                    geometry.samples.clone(),
                )?);
            }
        }
        for sensor in &hand.sensors {
            if sensor.link >= hand.links.len() {
                return Err(Error::invalid(
                    format!("sensor '{}'", sensor.name),
                    format!(
                        "is on link {} but the hand has {} links",
                        sensor.link,
                        hand.links.len()
                    ),
                ));
            }
            sets.push(SampleSet::new(
                &sensor.name,
                SetKind::Sensor,
                sensor.link,
                sensor.points.clone(),
            )?);
        }
        if sets.is_empty() {
            return Err(Error::invalid(
                format!("hand '{}'", hand.name),
                "has no link geometry and no tactile sensor: nothing to weigh",
            ));
        }
        let field = DistanceField::build(object, params.d_max)?;
        Ok(Self {
            field,
            sets,
            params,
            link_count: hand.links.len(),
        })
    }

    /// The link sets (a prefix of `sets`).
    pub fn link_sets(&self) -> &[SampleSet] {
        &self.sets[..self.sets.len() - self.sensor_count()]
    }

    /// The sensor sets (a suffix of `sets`), in `WeighInput::active_sensors` order.
    pub fn sensor_sets(&self) -> &[SampleSet] {
        &self.sets[self.sets.len() - self.sensor_count()..]
    }

    /// Number of sensor sets.
    pub fn sensor_count(&self) -> usize {
        self.sets
            .iter()
            .rev()
            .take_while(|s| s.kind == SetKind::Sensor)
            .count()
    }

    /// Checks a per-step input against this scene: at least one particle, one link pose per
    /// hand link, one flag per sensor set, finite poses with unit quaternions.
    pub fn check_input(&self, input: &WeighInput<'_>) -> Result<()> {
        if input.particles.is_empty() {
            return Err(Error::invalid(
                "particles",
                "at least one particle is needed",
            ));
        }
        if input.link_poses_world.len() != self.link_count {
            return Err(Error::invalid(
                "link_poses_world",
                format!(
                    "{} poses given, the hand has {} links",
                    input.link_poses_world.len(),
                    self.link_count
                ),
            ));
        }
        if input.active_sensors.len() != self.sensor_count() {
            return Err(Error::invalid(
                "active_sensors",
                format!(
                    "{} flags given, the scene has {} sensors",
                    input.active_sensors.len(),
                    self.sensor_count()
                ),
            ));
        }
        let poses = [
            ("particles", input.particles),
            ("link_poses_world", input.link_poses_world),
        ];
        for (field, list) in poses {
            for (i, pose) in list.iter().enumerate() {
                if !pose.is_finite() {
                    return Err(Error::invalid(
                        format!("{field}[{i}]"),
                        "pose is not finite",
                    ));
                }
                let norm = pose.rotation.length();
                if (norm - 1.0).abs() > UNIT_QUAT_TOLERANCE {
                    return Err(Error::invalid(
                        format!("{field}[{i}]"),
                        format!("rotation quaternion has norm {norm}, expected 1"),
                    ));
                }
            }
        }
        Ok(())
    }
}
