//! Tactile sensors: the default set any URDF hand gets, sensors from points, and a small
//! sensor file format.
//!
//! Default set ([`HandModel::default_sensors`]): one sensor per fingertip link, named after
//! the link. A fingertip link is a leaf of the tree (no child joints) other than the root;
//! a leaf without geometry (e.g. a tool frame) is replaced by its nearest ancestor with
//! geometry (never the root). Each patch is the link's surface samples on its "inner"
//! face, the pad that meets a grasped object, chosen in a reference posture with every
//! actuated joint at the middle of its range (continuous: 0), where the fingers are half
//! closed:
//! - the inner direction is the direction in which the link's bounding-sphere centre moves
//!   when its nearest moving ancestor joint (the distal flexion joint of a finger) moves:
//!   `axis × (centre − joint position)` for a revolute joint, the axis for a prismatic one;
//! - its sign (closing, not opening) is the one pointing towards the grasp centre: the
//!   centroid of all fingertip centres (two or more fingertips: opposing digits), else the
//!   centroid of all link samples; if the motion is perpendicular to that, or the link has
//!   no moving ancestor, the direction towards the grasp centre itself is used;
//! - a sample is on the pad when its offset from the bounding-sphere centre has a positive
//!   dot product with the inner direction (a half-space through the centre).
//!
//! If that selects nothing the patch is all samples of the link, so a patch is never empty.
//!
//! Sensor file ([`load_sensor_file`]): UTF-8 text, one point per line,
//! `name link_name x y z` (metres, link frame), whitespace separated; `#` starts a comment;
//! blank lines are ignored. Lines with the same name form one sensor's patch (all on one
//! link); sensors keep the order of their first line.

use std::collections::HashMap;
use std::path::Path;

use glam::Vec3;

use super::{HandModel, JointKind, TactileSensor};
use crate::error::{Error, Result};
use crate::limits::{read_text, within, MAX_CONFIG_FILE_BYTES, MAX_COORDINATE_M};
use crate::pose::Pose;

impl TactileSensor {
    /// A sensor from a patch of points (link frame, metres) on link `link`. The name must be
    /// non-empty and the points non-empty and finite; the link index is checked when the
    /// sensor is given to a hand ([`HandModel::with_sensors`]).
    pub fn from_points(
        name: impl Into<String>,
        link: usize,
        points: Vec<Vec3>,
    ) -> Result<TactileSensor> {
        let name = name.into();
        let field = format!("sensor '{name}'");
        if name.trim().is_empty() {
            return Err(Error::invalid("sensor name", "must not be empty"));
        }
        if points.is_empty() {
            return Err(Error::invalid(field, "has no points"));
        }
        if let Some(p) = points.iter().find(|p| !p.is_finite()) {
            return Err(Error::invalid(field, format!("point {p} is not finite")));
        }
        Ok(TactileSensor { name, link, points })
    }
}

impl HandModel {
    /// This hand with `sensors` replacing its sensors. Refuses a sensor on a link index the
    /// hand does not have, an empty or non-finite patch and duplicate names.
    pub fn with_sensors(mut self, sensors: Vec<TactileSensor>) -> Result<HandModel> {
        let mut seen: HashMap<&str, ()> = HashMap::new();
        for s in &sensors {
            let field = format!("sensor '{}'", s.name);
            if s.link >= self.links.len() {
                return Err(Error::invalid(
                    field,
                    format!(
                        "link index {} does not exist (hand '{}' has {} links)",
                        s.link,
                        self.name,
                        self.links.len()
                    ),
                ));
            }
            if s.points.is_empty() || s.points.iter().any(|p| !p.is_finite()) {
                return Err(Error::invalid(
                    field,
                    "needs a non-empty patch of finite points",
                ));
            }
            if seen.insert(&s.name, ()).is_some() {
                return Err(Error::invalid(field, "is given twice"));
            }
        }
        self.sensors = sensors;
        Ok(self)
    }

    /// The fingertip links (indices into `links`, ascending): leaves other than the root,
    /// each leaf without geometry replaced by its nearest non-root ancestor with geometry.
    pub fn fingertip_links(&self) -> Vec<usize> {
        let mut has_child = vec![false; self.links.len()];
        for joint in &self.joints {
            has_child[joint.parent] = true;
        }
        let mut tips = Vec::new();
        for leaf in (1..self.links.len()).filter(|&l| !has_child[l]) {
            let mut link = leaf;
            // Walk up until a link with geometry; stop at the root (never a fingertip).
            while link != 0 && self.links[link].geometry.is_none() {
                link = match self.links[link].parent_joint {
                    Some(j) => self.joints[j].parent,
                    None => 0,
                };
            }
            if link != 0 && !tips.contains(&link) {
                tips.push(link);
            }
        }
        tips.sort_unstable();
        tips
    }

    /// The default sensor set (see the module documentation): one per fingertip link,
    /// named after the link, patch = the link's inner-face samples.
    pub fn default_sensors(&self) -> Vec<TactileSensor> {
        let tips = self.fingertip_links();
        if tips.is_empty() {
            return Vec::new();
        }
        let poses = self.reference_poses();
        let centre_of = |l: usize| -> Vec3 {
            let g = self.links[l].geometry.as_ref();
            poses[l].transform_point(g.map_or(Vec3::ZERO, |g| g.centre))
        };
        let grasp_centre = if tips.len() >= 2 {
            tips.iter().map(|&l| centre_of(l)).sum::<Vec3>() / tips.len() as f32
        } else {
            self.sample_centroid(&poses)
        };
        tips.iter()
            .filter_map(|&l| {
                let geometry = self.links[l].geometry.as_ref()?;
                let towards_centre = grasp_centre - centre_of(l);
                let inner_world = self
                    .closing_direction(l, &poses, centre_of(l), towards_centre)
                    .unwrap_or(towards_centre);
                let inner = poses[l].inverse().transform_vector(inner_world);
                let pad: Vec<Vec3> = geometry
                    .samples
                    .iter()
                    .copied()
                    .filter(|&s| (s - geometry.centre).dot(inner) > 0.0)
                    .collect();
                let points = if pad.is_empty() {
                    geometry.samples.clone()
                } else {
                    pad
                };
                (!points.is_empty()).then(|| TactileSensor {
                    name: self.links[l].name.clone(),
                    link: l,
                    points,
                })
            })
            .collect()
    }

    /// Direction (root frame) in which link `l`'s centre moves when its nearest moving
    /// ancestor joint closes the finger: `axis × (centre − joint)` for a revolute joint,
    /// the axis for a prismatic one, signed to point towards `towards_centre`. `None` when
    /// the link has no moving ancestor or the motion is (nearly) perpendicular to it.
    fn closing_direction(
        &self,
        l: usize,
        poses: &[Pose],
        centre: Vec3,
        towards_centre: Vec3,
    ) -> Option<Vec3> {
        let mut link = l;
        let joint = loop {
            let j = self.links[link].parent_joint?;
            if self.joints[j].kind != JointKind::Fixed {
                break &self.joints[j];
            }
            link = self.joints[j].parent;
        };
        // The joint frame: the parent link pose times the joint origin (motion does not
        // move the axis or the joint position).
        let frame = poses[joint.parent] * joint.origin;
        let axis = frame.transform_vector(joint.axis);
        let velocity = match joint.kind {
            JointKind::Prismatic => axis,
            _ => axis.cross(centre - frame.translation),
        };
        let along = velocity.dot(towards_centre);
        let scale = velocity.length() * towards_centre.length();
        // Nearly perpendicular: the sign would be noise; let the caller use the centre.
        if scale <= 0.0 || along.abs() < 1e-3 * scale {
            return None;
        }
        Some(velocity * along.signum())
    }

    /// Link poses (root frame) with every actuated joint at the middle of its range
    /// (continuous joints at 0): a half-closed posture in which the fingertip pads face
    /// the grasp.
    fn reference_poses(&self) -> Vec<Pose> {
        let q: Vec<f32> = self
            .joint_limits()
            .iter()
            .map(|&(lo, hi)| {
                if lo.is_finite() && hi.is_finite() {
                    0.5 * (lo + hi)
                } else {
                    0.0
                }
            })
            .collect();
        // Within limits by construction; identity poses only if that ever failed.
        self.forward_kinematics(&q)
            .unwrap_or_else(|_| vec![Pose::IDENTITY; self.links.len()])
    }

    /// Centroid of all link samples in the root frame for `poses`.
    fn sample_centroid(&self, poses: &[Pose]) -> Vec3 {
        let (mut sum, mut count) = (Vec3::ZERO, 0usize);
        for (link, pose) in self.links.iter().zip(poses) {
            if let Some(g) = &link.geometry {
                sum += g
                    .samples
                    .iter()
                    .map(|&s| pose.transform_point(s))
                    .sum::<Vec3>();
                count += g.samples.len();
            }
        }
        if count == 0 {
            Vec3::ZERO
        } else {
            sum / count as f32
        }
    }
}

/// Reads a sensor file (format in the module documentation) for `hand`. Errors name the
/// file and line: wrong field count, a malformed or non-finite number, an unknown link, a
/// name used on two links, or no sensor lines at all.
pub fn load_sensor_file(path: &Path, hand: &HandModel) -> Result<Vec<TactileSensor>> {
    let text = read_text(path, MAX_CONFIG_FILE_BYTES, "sensor")?;
    let at = |line: usize| format!("{}:{line}", path.display());
    let mut sensors: Vec<TactileSensor> = Vec::new();
    for (index, raw_line) in text.lines().enumerate() {
        let line = index + 1;
        let content = raw_line.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let fields: Vec<&str> = content.split_whitespace().collect();
        let [name, link_name, x, y, z] = fields[..] else {
            return Err(Error::invalid(
                at(line),
                format!(
                    "expected 5 fields `name link_name x y z`, got {}: \"{content}\"",
                    fields.len()
                ),
            ));
        };
        let Some(link) = hand.link_index(link_name) else {
            return Err(Error::invalid(
                at(line),
                format!("link '{link_name}' is not a link of hand '{}'", hand.name),
            ));
        };
        let mut xyz = [0.0f32; 3];
        for (slot, text) in xyz.iter_mut().zip([x, y, z]) {
            *slot = text
                .parse::<f32>()
                .ok()
                .filter(|v| within(*v, MAX_COORDINATE_M))
                .ok_or_else(|| {
                    Error::invalid(
                        at(line),
                        format!(
                            "coordinate \"{text}\" is not a finite number within \
                             {MAX_COORDINATE_M} m (metres)"
                        ),
                    )
                })?;
        }
        let point = Vec3::from(xyz);
        match sensors.iter_mut().find(|s| s.name == name) {
            Some(s) if s.link != link => {
                return Err(Error::invalid(
                    at(line),
                    format!(
                        "sensor '{name}' is on link '{}' in earlier lines, here on '{link_name}'",
                        hand.links[s.link].name
                    ),
                ))
            }
            Some(s) => s.points.push(point),
            None => sensors.push(TactileSensor {
                name: name.to_owned(),
                link,
                points: vec![point],
            }),
        }
    }
    if sensors.is_empty() {
        return Err(Error::invalid(
            path.display().to_string(),
            "no sensor lines (expected `name link_name x y z` per line)",
        ));
    }
    Ok(sensors)
}
