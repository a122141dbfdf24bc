//! Robot hands: URDF loading, forward kinematics and tactile sensors.
//!
//! This module holds the types only; the code lives in private submodules: `urdf` parses
//! the XML (after `xml_depth` bounded its nesting), `tree` orders links and joints, `resolve` finds mesh files, `geometry` builds
//! the link surfaces, `loader` puts them together ([`HandModel::load_urdf`]), `kinematics`
//! computes link poses ([`HandModel::forward_kinematics`]), `sensors` builds tactile
//! sensors and `options` holds the loader's settings ([`HandOptions`]).

use std::path::PathBuf;

use glam::Vec3;

use crate::mesh::TriMesh;
use crate::pose::Pose;

mod geometry;
mod kinematics;
mod loader;
mod options;
mod resolve;
mod sensors;
mod tree;
mod urdf;
mod xml_depth;

pub use geometry::{CYLINDER_SEGMENTS, SPHERE_SUBDIVISIONS};
pub use kinematics::JOINT_LIMIT_TOLERANCE;
pub use options::{GeometrySource, HandOptions, DEFAULT_SAMPLE_SPACING};
pub use sensors::load_sensor_file;

/// A robot hand: a kinematic tree of links joined by joints, rooted at the base (palm) link.
#[derive(Clone, Debug)]
pub struct HandModel {
    /// The URDF `<robot name>`.
    pub name: String,
    /// The URDF file it was loaded from.
    pub source: PathBuf,
    /// Links; index 0 is the root (the base / palm frame all link poses are given in).
    pub links: Vec<Link>,
    /// Joints in topological order (a joint's parent link is reached before its child).
    pub joints: Vec<Joint>,
    /// Tactile sensors.
    pub sensors: Vec<TactileSensor>,
    /// The actuated joints (non-fixed, without mimic) as indices into `joints`, in URDF
    /// document order: the order of every joint vector `q` ("documented order").
    pub actuated: Vec<usize>,
}

/// One rigid link.
#[derive(Clone, Debug)]
pub struct Link {
    /// URDF link name.
    pub name: String,
    /// Index into `HandModel::joints` of the joint whose child this link is; `None` for the root.
    pub parent_joint: Option<usize>,
    /// Surface geometry in the link frame; `None` for a link without visual/collision geometry.
    pub geometry: Option<LinkGeometry>,
}

/// A link's surface, in the link frame (every `<origin>` and `scale` already applied).
#[derive(Clone, Debug)]
pub struct LinkGeometry {
    /// All of the link's meshes and primitives merged, welded.
    pub mesh: TriMesh,
    /// Whether the welded mesh is closed (edge-manifold with no open edges).
    pub closed: bool,
    /// Surface samples used for distances (link frame).
    pub samples: Vec<Vec3>,
    /// Bounding sphere centre of `mesh` and `samples`.
    pub centre: Vec3,
    /// Bounding sphere radius.
    pub radius: f32,
}

/// The kind of a URDF joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// Rotation about `axis` within limits.
    Revolute,
    /// Rotation about `axis` without limits.
    Continuous,
    /// Translation along `axis` within limits.
    Prismatic,
    /// No motion.
    Fixed,
}

/// One URDF joint.
#[derive(Clone, Debug)]
pub struct Joint {
    /// URDF joint name.
    pub name: String,
    /// Joint type.
    pub kind: JointKind,
    /// Parent link index.
    pub parent: usize,
    /// Child link index.
    pub child: usize,
    /// `<origin>`: child joint frame in the parent link frame at q = 0.
    pub origin: Pose,
    /// Unit axis in the joint frame (`+x` for fixed joints, where it is unused).
    pub axis: Vec3,
    /// Lower limit (rad or m); `-inf` for continuous, 0 for fixed.
    pub lower: f32,
    /// Upper limit (rad or m); `+inf` for continuous, 0 for fixed.
    pub upper: f32,
    /// `<mimic>`: this joint's position is `multiplier * q[joint] + offset`.
    pub mimic: Option<Mimic>,
    /// `<limit effort>`: the largest torque (N·m) or force (N) the joint's actuator exerts,
    /// when the URDF gives one (the physics simulation's controllers use it).
    pub effort: Option<f32>,
}

/// A mimic relation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mimic {
    /// Index into `HandModel::joints` of the joint followed.
    pub joint: usize,
    /// Multiplier.
    pub multiplier: f32,
    /// Offset (rad or m).
    pub offset: f32,
}

/// A tactile sensor: a named patch of points on one link that reports contact on/off.
#[derive(Clone, Debug)]
pub struct TactileSensor {
    /// Sensor name; the default sensors are named after their link, e.g. "link_3.0_tip".
    pub name: String,
    /// Index of the link that carries it.
    pub link: usize,
    /// The patch, link frame, metres.
    pub points: Vec<Vec3>,
}
