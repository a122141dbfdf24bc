//! The fixed part of a weighing: the object's distance structure and the hand's sample sets.
//!
//! Built once per (hand, object, parameters); every backend reads it.

use glam::Vec3;

use crate::distance::DistanceField;
use crate::model::ModelParams;

/// Whether a sample set contributes the link term or the sensor term.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetKind {
    /// A hand link: `log Φ(d/σ_l)` (paper eq. 8).
    Link,
    /// A tactile sensor patch: `−½(d/σ_s)²` while active (paper eq. 10), nothing otherwise.
    Sensor,
}

/// Points rigidly attached to one hand link.
#[derive(Clone, Debug)]
pub struct SampleSet {
    /// Link or sensor name.
    pub name: String,
    /// Link term or sensor term.
    pub kind: SetKind,
    /// Index of the hand link that carries the points (`HandModel::links`).
    pub link: usize,
    /// The points in the link frame, metres.
    pub points: Vec<Vec3>,
    /// Bounding sphere centre of `points` in the link frame.
    pub centre: Vec3,
    /// Bounding sphere radius of `points`.
    pub radius: f32,
}

/// Everything a backend needs besides the per-step input.
#[derive(Clone, Debug)]
pub struct WeighScene {
    /// The object's signed-distance structure (BVH, triangles with pseudo-normals, bounds grid).
    pub field: DistanceField,
    /// Link sets first (in hand link order), then sensor sets (in hand sensor order).
    pub sets: Vec<SampleSet>,
    /// Measurement-model parameters.
    pub params: ModelParams,
}
