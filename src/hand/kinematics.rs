//! Forward kinematics: joint vectors to link poses.
//!
//! Joint vector order ("documented order"): a joint vector `q` holds one value per actuated
//! joint — every non-fixed joint without `<mimic>` — in URDF document order, radians for
//! revolute/continuous joints and metres for prismatic ones. [`HandModel::joint_names`] lists
//! that order; [`HandModel::actuated`] holds the same joints as indices into `joints`.
//!
//! Each link pose is given in the root (base/palm) frame: `T_root_child = T_root_parent ·
//! origin · motion(value)` with `motion` the rotation about `axis` by the value (revolute,
//! continuous) or the translation along `axis` by it (prismatic).
//!
//! Validation: a value beyond its limits by more than [`JOINT_LIMIT_TOLERANCE`] is refused;
//! one within the tolerance is used as given (not clamped), so sensor noise at a limit does
//! not fail a measurement. Mimic joints take `multiplier · value(followed) + offset`
//! (chains of mimics are followed to the actuated joint). Their result is NOT checked
//! against the mimic joint's own limits: it is fully determined by an actuated value the
//! caller already keeps within limits, and the two ranges in real URDFs often disagree
//! slightly; refusing would make valid actuated vectors unusable.

use std::borrow::Borrow;

use glam::Quat;

use super::{HandModel, Joint, JointKind};
use crate::error::{Error, Result};
use crate::pose::Pose;

/// How far (rad or m) an actuated joint value may lie beyond its limits and still be
/// accepted: 1e-3 (about 0.06°, or 1 mm for a prismatic joint).
pub const JOINT_LIMIT_TOLERANCE: f32 = 1e-3;

impl Joint {
    /// The joint's motion at `value`: rotation about `axis` (revolute, continuous),
    /// translation along `axis` (prismatic), identity (fixed).
    pub fn motion(&self, value: f32) -> Pose {
        match self.kind {
            JointKind::Revolute | JointKind::Continuous => {
                Pose::from_rotation(Quat::from_axis_angle(self.axis, value))
            }
            JointKind::Prismatic => Pose::from_translation(self.axis * value),
            JointKind::Fixed => Pose::IDENTITY,
        }
    }

    /// The unit of the joint's value, for messages: "rad" or "m".
    pub fn unit(&self) -> &'static str {
        if self.kind == JointKind::Prismatic {
            "m"
        } else {
            "rad"
        }
    }
}

impl HandModel {
    /// Indices into `joints` of the actuated joints, in the documented order.
    pub fn actuated_joints(&self) -> &[usize] {
        &self.actuated
    }

    /// The number of actuated joints (the length of every joint vector).
    pub fn dof(&self) -> usize {
        self.actuated.len()
    }

    /// Names of the actuated joints, in the documented order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.actuated
            .iter()
            .map(|&j| self.joints[j].name.as_str())
            .collect()
    }

    /// `(lower, upper)` limits of the actuated joints, in the documented order
    /// (`(-inf, inf)` for continuous joints).
    pub fn joint_limits(&self) -> Vec<(f32, f32)> {
        self.actuated
            .iter()
            .map(|&j| (self.joints[j].lower, self.joints[j].upper))
            .collect()
    }

    /// Index into `joints` of the joint named `name` (any kind).
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Index into `links` of the link named `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Index into `sensors` of the sensor named `name`.
    pub fn sensor_index(&self, name: &str) -> Option<usize> {
        self.sensors.iter().position(|s| s.name == name)
    }

    /// `q` with every value clamped into its joint's limits (documented order). A helper for
    /// planners: it does not validate; values past the end of the actuated joints are kept,
    /// and NaN stays NaN, so [`HandModel::forward_kinematics`] still refuses them.
    pub fn clamp_to_limits(&self, q: &[f32]) -> Vec<f32> {
        q.iter()
            .enumerate()
            .map(|(i, &v)| match self.actuated.get(i) {
                Some(&j) => v.clamp(self.joints[j].lower, self.joints[j].upper),
                None => v,
            })
            .collect()
    }

    /// Checks an actuated joint vector: its length, finite values, limits within
    /// [`JOINT_LIMIT_TOLERANCE`].
    pub fn check_joint_vector(&self, q: &[f32]) -> Result<()> {
        if q.len() != self.actuated.len() {
            return Err(Error::invalid(
                "joint vector",
                format!(
                    "expected {} values (actuated joints in URDF document order: {}), got {}",
                    self.actuated.len(),
                    self.joint_names().join(", "),
                    q.len()
                ),
            ));
        }
        for (&v, &j) in q.iter().zip(&self.actuated) {
            let joint = &self.joints[j];
            if !v.is_finite() {
                return Err(Error::invalid(
                    format!("joint '{}'", joint.name),
                    format!("value {v} is not a finite number"),
                ));
            }
            if v < joint.lower - JOINT_LIMIT_TOLERANCE || v > joint.upper + JOINT_LIMIT_TOLERANCE {
                return Err(Error::invalid(
                    format!("joint '{}'", joint.name),
                    format!(
                        "value {v} {unit} is outside its limits [{}, {}] {unit} \
                         (tolerance {JOINT_LIMIT_TOLERANCE})",
                        joint.lower,
                        joint.upper,
                        unit = joint.unit()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The value of every joint (indexed like `joints`) for the actuated vector `q`: actuated
    /// values as given, mimic joints expanded, fixed joints 0. Validates `q` like
    /// [`HandModel::forward_kinematics`].
    pub fn joint_positions_full(&self, q: &[f32]) -> Result<Vec<f32>> {
        self.check_joint_vector(q)?;
        let mut full = vec![0.0; self.joints.len()];
        for (&v, &j) in q.iter().zip(&self.actuated) {
            full[j] = v;
        }
        for (j, joint) in self.joints.iter().enumerate() {
            if joint.mimic.is_some() {
                full[j] = self.mimic_value(j, &full);
            }
        }
        Ok(full)
    }

    /// The value of mimic joint `j`, following chains of mimics (acyclic: checked at load)
    /// down to the actuated joint, whose value is in `full`.
    fn mimic_value(&self, j: usize, full: &[f32]) -> f32 {
        // Compose the chain's affine maps: v_j = m · v_next + o.
        let (mut multiplier, mut offset) = (1.0f32, 0.0f32);
        let mut current = j;
        for _ in 0..self.joints.len() {
            let Some(m) = self.joints[current].mimic else {
                break;
            };
            offset += multiplier * m.offset;
            multiplier *= m.multiplier;
            current = m.joint;
        }
        multiplier * full[current] + offset
    }

    /// The actuated joint vector (documented order) from values by joint name. Every
    /// actuated joint must be given once; an unknown name, or the name of a fixed or mimic
    /// joint, is an error.
    pub fn joint_vector_named<'a, I, K, V>(&self, named: I) -> Result<Vec<f32>>
    where
        I: IntoIterator<Item = (&'a K, &'a V)>,
        K: Borrow<str> + 'a + ?Sized,
        V: Borrow<f32> + 'a,
    {
        let mut q = vec![f32::NAN; self.actuated.len()];
        let mut given = vec![false; self.actuated.len()];
        for (name, value) in named {
            let name: &str = name.borrow();
            let Some(slot) = self
                .actuated
                .iter()
                .position(|&j| self.joints[j].name == name)
            else {
                let reason = match self.joint_index(name) {
                    Some(j) if self.joints[j].mimic.is_some() => {
                        "is a mimic joint: give only actuated joints".to_owned()
                    }
                    Some(_) => "is a fixed joint: give only actuated joints".to_owned(),
                    None => format!(
                        "is not a joint of hand '{}' (actuated joints: {})",
                        self.name,
                        self.joint_names().join(", ")
                    ),
                };
                return Err(Error::invalid(format!("joint '{name}'"), reason));
            };
            q[slot] = *value.borrow();
            given[slot] = true;
        }
        let missing: Vec<&str> = self
            .actuated
            .iter()
            .zip(&given)
            .filter(|(_, &g)| !g)
            .map(|(&j, _)| self.joints[j].name.as_str())
            .collect();
        if !missing.is_empty() {
            return Err(Error::invalid(
                "joint values",
                format!("missing actuated joints: {}", missing.join(", ")),
            ));
        }
        Ok(q)
    }

    /// Pose of every link (indexed like `links`) in the root frame for the actuated joint
    /// vector `q` (documented order). Errors: wrong length (naming the expected order), a
    /// non-finite value or one beyond its limits by more than [`JOINT_LIMIT_TOLERANCE`]
    /// (naming the joint, value and limits).
    pub fn forward_kinematics(&self, q: &[f32]) -> Result<Vec<Pose>> {
        let full = self.joint_positions_full(q)?;
        let mut poses = vec![Pose::IDENTITY; self.links.len()];
        // Joints are topologically ordered: a parent's pose is final before its children.
        for (joint, &value) in self.joints.iter().zip(&full) {
            poses[joint.child] = poses[joint.parent] * joint.origin * joint.motion(value);
        }
        Ok(poses)
    }

    /// [`HandModel::forward_kinematics`] from values by joint name (a `&HashMap<String, f32>`
    /// or `&BTreeMap<String, f32>`); see [`HandModel::joint_vector_named`].
    pub fn forward_kinematics_named<'a, I, K, V>(&self, named: I) -> Result<Vec<Pose>>
    where
        I: IntoIterator<Item = (&'a K, &'a V)>,
        K: Borrow<str> + 'a + ?Sized,
        V: Borrow<f32> + 'a,
    {
        self.forward_kinematics(&self.joint_vector_named(named)?)
    }

    /// World pose of every link, `T_WL = palm_world · FK(q)`, where `palm_world` is the root
    /// link's pose in the world.
    pub fn link_poses_world(&self, palm_world: &Pose, q: &[f32]) -> Result<Vec<Pose>> {
        if !palm_world.is_finite() {
            return Err(Error::invalid(
                "palm_world",
                format!("pose {palm_world:?} is not finite"),
            ));
        }
        Ok(self
            .forward_kinematics(q)?
            .into_iter()
            .map(|p| *palm_world * p)
            .collect())
    }
}
