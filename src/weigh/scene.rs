//! The fixed part of a weighing: the object's distance structure and the hand's sample sets.
//!
//! Built once per (hand, object, parameters); every backend reads it, checks its per-step
//! input with [`WeighScene::check_input`] and sums log-weights with [`WeighScene::log_weight`].

use super::WeighInput;
use crate::distance::{DistanceField, PairDistance, SampleSet, SetKind};
use crate::hand::HandModel;
use crate::model::{link_term_sigma, sensor_term_sigma, widened_sigma, ModelParams, SensorMixture};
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

    /// The σ of every set's term this step, into `out` (set order): σ_l for a link set, σ_s
    /// for an active sensor set, each widened by the set's position uncertainty
    /// (`input.set_sigmas`, if given), and 0 for an inactive sensor (its term is skipped).
    /// Every backend weighs with these values, so they agree bit for bit on them.
    pub fn step_sigmas(&self, input: &WeighInput<'_>, out: &mut Vec<f32>) {
        out.clear();
        let mut sensor = 0;
        for (j, set) in self.sets.iter().enumerate() {
            let extra = input.set_sigmas.get(j).copied().unwrap_or(0.0);
            let sigma = match set.kind {
                SetKind::Link => widened_sigma(self.params.sigma_link, extra),
                SetKind::Sensor => {
                    sensor += 1;
                    if input.active_sensors[sensor - 1] {
                        widened_sigma(self.params.sigma_sensor, extra)
                    } else {
                        0.0
                    }
                }
            };
            out.push(sigma);
        }
    }

    /// The sensor term's mixture constants ([`SensorMixture`]) of this scene's model.
    pub fn mixture(&self) -> SensorMixture {
        SensorMixture::new(&self.params)
    }

    /// The term of one pair of set `j` with this step's σ (`sigmas` from
    /// [`WeighScene::step_sigmas`]) and the scene's [`WeighScene::mixture`]; 0 for an
    /// inactive sensor.
    #[inline]
    pub fn pair_term(&self, j: usize, distance: f32, sigma: f32, mixture: &SensorMixture) -> f32 {
        if sigma <= 0.0 {
            return 0.0;
        }
        match self.sets[j].kind {
            SetKind::Link => link_term_sigma(distance, sigma),
            SetKind::Sensor => sensor_term_sigma(distance, sigma, mixture),
        }
    }

    /// The log-weight of one particle from its pair distances (one per set, in set order)
    /// and this step's σ ([`WeighScene::step_sigmas`]): `Σ_link sets log Φ(d/σ_l) +
    /// Σ_active sensor sets` the sensor term, summed in f32 in set order.
    pub fn log_weight_with(&self, pairs: &[PairDistance], sigmas: &[f32]) -> f32 {
        let mixture = self.mixture();
        let mut sum = 0.0f32;
        for (j, (pair, &sigma)) in pairs.iter().zip(sigmas).enumerate() {
            if sigma > 0.0 {
                sum += self.pair_term(j, pair.distance, sigma, &mixture);
            }
        }
        sum
    }

    /// [`WeighScene::log_weight_with`] without position uncertainty: the model's σ_l, σ_s.
    pub fn log_weight(&self, pairs: &[PairDistance], active_sensors: &[bool]) -> f32 {
        let mut sigmas = Vec::with_capacity(self.sets.len());
        self.step_sigmas(
            &WeighInput {
                particles: &[],
                link_poses_world: &[],
                active_sensors,
                set_sigmas: &[],
            },
            &mut sigmas,
        );
        self.log_weight_with(pairs, &sigmas)
    }
}
