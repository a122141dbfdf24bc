//! The tracker's input as both input formats deliver it: one [`Reading`] per tracker step,
//! with the joints already matched by name to the hand's actuated joints ([`JointNames`],
//! [`JointHold`]). The tracker itself only ever sees the [`Measurement`] of a reading.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use crate::filter::{JointReading, Measurement};
use crate::hand::HandModel;
use crate::pose::Pose;
use crate::{Error, Result};

/// One tracker step's input.
#[derive(Clone, Debug, PartialEq)]
pub struct Reading {
    /// Tracker time: seconds since the input's origin (MCAP: the first joint stamp rounded
    /// down to a whole second; JSON lines: 0, the `t` as given).
    pub t: f64,
    /// The absolute stamp, nanoseconds (`origin + t`, exact for MCAP input).
    pub stamp_ns: i64,
    /// Actuated joints in the hand's documented order, radians or metres.
    pub joints: Vec<f32>,
    /// The palm (the hand's root link) in the world.
    pub palm_world: Pose,
    /// Tactile sensors by name: in contact or not.
    pub tactile: BTreeMap<String, bool>,
    /// The object's true pose, when the input knows it (a simulated recording).
    pub truth: Option<Pose>,
    /// 1-based line of a JSON-lines input.
    pub line: Option<usize>,
}

impl Reading {
    /// The tracker's measurement.
    pub fn measurement(&self) -> Measurement {
        Measurement {
            t: self.t,
            joints: JointReading::Ordered(self.joints.clone()),
            palm_world: self.palm_world,
            tactile: self.tactile.clone(),
        }
    }
}

/// What a joint name means for a hand.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointRole {
    /// An actuated joint: its slot in the documented order.
    Actuated(usize),
    /// A mimic joint: computed from the URDF, never read.
    Mimic,
    /// A fixed joint.
    Fixed,
    /// Not a joint of the hand.
    Unknown,
}

/// Joint names of a hand and their roles.
#[derive(Clone, Debug)]
pub struct JointNames {
    roles: HashMap<String, JointRole>,
    actuated: Vec<String>,
    limits: Vec<(f32, f32)>,
}

impl JointNames {
    /// The names of `hand`'s joints.
    pub fn new(hand: &HandModel) -> Self {
        let mut roles = HashMap::new();
        for joint in &hand.joints {
            let role = if joint.mimic.is_some() {
                JointRole::Mimic
            } else if joint.kind == crate::hand::JointKind::Fixed {
                JointRole::Fixed
            } else {
                JointRole::Unknown // replaced below for actuated joints
            };
            roles.insert(joint.name.clone(), role);
        }
        let actuated: Vec<String> = hand.joint_names().iter().map(|s| s.to_string()).collect();
        for (slot, name) in actuated.iter().enumerate() {
            roles.insert(name.clone(), JointRole::Actuated(slot));
        }
        Self {
            roles,
            actuated,
            limits: hand.joint_limits(),
        }
    }

    /// The role of `name`.
    pub fn role(&self, name: &str) -> JointRole {
        self.roles.get(name).copied().unwrap_or(JointRole::Unknown)
    }

    /// The actuated joint names, documented order.
    pub fn actuated(&self) -> &[String] {
        &self.actuated
    }

    /// Names of the slots not set in `given`.
    pub fn missing(&self, given: &[bool]) -> Vec<&str> {
        self.actuated
            .iter()
            .zip(given)
            .filter(|(_, &g)| !g)
            .map(|(n, _)| n.as_str())
            .collect()
    }
}

/// The latest value of every actuated joint, for `--hold-missing` (a joint absent from a
/// message keeps its last value; one never received is held at 0 clamped into its limits).
#[derive(Clone, Debug)]
pub struct JointHold {
    values: Vec<f32>,
    seen: Vec<bool>,
    /// Joints that were held before any value arrived (reported once).
    pub never_seen_held: BTreeSet<String>,
}

impl JointHold {
    /// Nothing received yet.
    pub fn new(names: &JointNames) -> Self {
        Self {
            values: names
                .limits
                .iter()
                .map(|&(lo, hi)| 0f32.clamp(lo, hi))
                .collect(),
            seen: vec![false; names.actuated.len()],
            never_seen_held: BTreeSet::new(),
        }
    }

    /// Merges one message (`Some` where it gave a value) and returns the full vector.
    /// Without `hold`, a missing joint is an error naming every missing one (`field`
    /// names the message).
    pub fn merge(
        &mut self,
        names: &JointNames,
        values: &[Option<f32>],
        hold: bool,
        field: &str,
    ) -> Result<Vec<f32>> {
        let given: Vec<bool> = values.iter().map(Option::is_some).collect();
        if !hold && given.iter().any(|g| !g) {
            return Err(Error::invalid(
                field,
                format!(
                    "missing actuated joints: {} (--hold-missing holds their last values)",
                    names.missing(&given).join(", ")
                ),
            ));
        }
        for (slot, v) in values.iter().enumerate() {
            if let Some(v) = v {
                self.values[slot] = *v;
                self.seen[slot] = true;
            } else if !self.seen[slot] {
                self.never_seen_held.insert(names.actuated[slot].clone());
            }
        }
        Ok(self.values.clone())
    }
}
