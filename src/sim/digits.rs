//! What the simulator infers from ANY URDF hand: its palm frame and its digits.
//!
//! No hand-specific table: everything comes from the kinematic tree and the link meshes.
//! - Palm link: the root if it has geometry, else the first link with geometry reached from
//!   the root through fixed joints.
//! - Digits: one per leaf link whose chain from the root holds at least one actuated joint;
//!   a digit's links are the links of that chain below its first actuated joint.
//! - Palm normal `n`: the axis of least extent of the palm mesh (principal axes of its
//!   vertices), signed towards the side the fingertips reach when their joints sweep their
//!   ranges (fingers flex towards the palm side, far more than they hyper-extend).
//! - Finger direction `f`: the mean direction from the palm centre to the fingertips at the
//!   reference (open) configuration, in the plane orthogonal to `n`, leaving out digits more
//!   than 30° off the others (an opposed thumb); the width axis is `w = n × f`.
//!
//! The open configuration is every actuated joint at 0 clamped into its limits.

use glam::{Mat3, Quat, Vec3};

use crate::hand::HandModel;
use crate::pose::Pose;
use crate::{Error, Result};

/// One finger or thumb.
#[derive(Clone, Debug)]
pub struct Digit {
    /// The leaf link that ends the chain (the fingertip).
    pub tip_link: usize,
    /// Links of the chain below its first actuated joint, proximal first.
    pub links: Vec<usize>,
    /// Indices into the actuated-joint vector of the chain's actuated joints, proximal first.
    pub joints: Vec<usize>,
}

/// The palm frame and digits of a hand (all in the root / palm frame, metres).
#[derive(Clone, Debug)]
pub struct HandLayout {
    /// The link whose mesh is the palm.
    pub palm_link: usize,
    /// Centre of the palm mesh's bounding box.
    pub palm_centre: Vec3,
    /// Unit palm normal, pointing to the side the fingers close towards.
    pub normal: Vec3,
    /// Unit finger direction (palm towards the fingertips), orthogonal to `normal`.
    pub finger_dir: Vec3,
    /// Unit width axis `normal × finger_dir`.
    pub width_dir: Vec3,
    /// Height of the palm surface above `palm_centre` along `normal`.
    pub palm_surface: f32,
    /// The digits, in leaf-link order.
    pub digits: Vec<Digit>,
    /// The open (reference) configuration: every actuated joint at 0, clamped to its limits.
    pub q_open: Vec<f32>,
}

/// Principal axes (columns, ascending variance) of a point set about its mean.
pub fn principal_axes(points: &[Vec3]) -> (Vec3, [Vec3; 3], [f32; 3]) {
    let n = points.len().max(1) as f64;
    let mean = points
        .iter()
        .fold(glam::DVec3::ZERO, |a, p| a + p.as_dvec3())
        / n;
    let mut c = nalgebra::Matrix3::<f64>::zeros();
    for p in points {
        let d = p.as_dvec3() - mean;
        let v = nalgebra::Vector3::new(d.x, d.y, d.z);
        c += v * v.transpose() / n;
    }
    let eig = nalgebra::SymmetricEigen::new(c);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let axis = |i: usize| {
        let col = eig.eigenvectors.column(order[i]);
        Vec3::new(col[0] as f32, col[1] as f32, col[2] as f32).normalize()
    };
    (
        mean.as_vec3(),
        [axis(0), axis(1), axis(2)],
        [
            eig.eigenvalues[order[0]] as f32,
            eig.eigenvalues[order[1]] as f32,
            eig.eigenvalues[order[2]] as f32,
        ],
    )
}

/// The chain of joint indices from the root to `link` (root first).
fn chain_joints(hand: &HandModel, link: usize) -> Vec<usize> {
    let mut chain = Vec::new();
    let mut current = link;
    while let Some(j) = hand.links[current].parent_joint {
        chain.push(j);
        current = hand.joints[j].parent;
    }
    chain.reverse();
    chain
}

impl HandLayout {
    /// Infers the layout of `hand` (see the module documentation).
    pub fn infer(hand: &HandModel) -> Result<HandLayout> {
        let actuated = hand.actuated_joints().to_vec();
        let q_open = hand.clamp_to_limits(&vec![0.0; actuated.len()]);
        let link_poses = hand.forward_kinematics(&q_open)?;

        let palm_link = Self::find_palm(hand)?;
        let palm_points: Vec<Vec3> = {
            let geometry = hand.links[palm_link]
                .geometry
                .as_ref()
                .expect("palm has geometry");
            geometry
                .mesh
                .positions
                .iter()
                .map(|p| link_poses[palm_link].transform_point(*p))
                .collect()
        };
        let (lo, hi) = palm_points.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        let palm_centre = 0.5 * (lo + hi);
        let (_, axes, _) = principal_axes(&palm_points);
        let thin_axis = axes[0];

        let digits = Self::find_digits(hand, &actuated);
        if digits.is_empty() {
            return Err(Error::invalid(
                "--hand",
                format!(
                    "hand '{}' has no digit: no leaf link is moved by an actuated joint",
                    hand.name
                ),
            ));
        }

        let normal = Self::palm_normal(hand, &digits, &q_open, palm_centre, thin_axis)?;
        let finger_dir =
            Self::finger_direction(&digits, &link_poses, palm_centre, normal).unwrap_or(axes[2]);
        let width_dir = normal.cross(finger_dir).normalize();
        let palm_surface = palm_points
            .iter()
            .map(|p| (*p - palm_centre).dot(normal))
            .fold(f32::NEG_INFINITY, f32::max);

        Ok(HandLayout {
            palm_link,
            palm_centre,
            normal,
            finger_dir,
            width_dir,
            palm_surface,
            digits,
            q_open,
        })
    }

    /// The palm normal: `thin_axis` signed towards where the digits reach (each digit joint
    /// swept over its range, the tips' heights over the palm compared both ways).
    fn palm_normal(
        hand: &HandModel,
        digits: &[Digit],
        q_open: &[f32],
        palm_centre: Vec3,
        thin_axis: Vec3,
    ) -> Result<Vec3> {
        let limits = hand.joint_limits();
        let (mut reach_pos, mut reach_neg) = (0.0f32, 0.0f32);
        for digit in digits {
            for &j in &digit.joints {
                let (lower, upper) = limits[j];
                let (lower, upper) = (
                    lower.max(-std::f32::consts::PI),
                    upper.min(std::f32::consts::PI),
                );
                for k in 0..=8 {
                    let mut q = q_open.to_vec();
                    q[j] = lower + (upper - lower) * k as f32 / 8.0;
                    let poses = hand.forward_kinematics(&q)?;
                    let h = (poses[digit.tip_link].translation - palm_centre).dot(thin_axis);
                    reach_pos = reach_pos.max(h);
                    reach_neg = reach_neg.max(-h);
                }
            }
        }
        Ok(if reach_pos >= reach_neg {
            thin_axis
        } else {
            -thin_axis
        })
    }

    /// Mean tip direction in the palm plane; digits more than 30° off the mean of the others
    /// (an opposed thumb) are dropped one by one while two or more remain. `None` when the
    /// tips give no direction.
    fn finger_direction(
        digits: &[Digit],
        link_poses: &[Pose],
        palm_centre: Vec3,
        normal: Vec3,
    ) -> Option<Vec3> {
        let mut directions: Vec<Vec3> = digits
            .iter()
            .map(|digit| {
                let d = link_poses[digit.tip_link].translation - palm_centre;
                (d - d.dot(normal) * normal).normalize_or_zero()
            })
            .filter(|d| *d != Vec3::ZERO)
            .collect();
        let mean_of = |v: &[Vec3]| v.iter().fold(Vec3::ZERO, |a, d| a + *d).normalize_or_zero();
        while directions.len() > 2 {
            let mean = mean_of(&directions);
            let (worst, cos) = directions
                .iter()
                .enumerate()
                .map(|(i, d)| (i, d.dot(mean)))
                .fold((0, f32::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
            if cos >= 30f32.to_radians().cos() {
                break;
            }
            directions.remove(worst);
        }
        Some(mean_of(&directions)).filter(|d| *d != Vec3::ZERO)
    }

    fn find_palm(hand: &HandModel) -> Result<usize> {
        let mut frontier = vec![0usize];
        while let Some(link) = frontier.first().copied() {
            frontier.remove(0);
            if hand.links[link].geometry.is_some() {
                return Ok(link);
            }
            for joint in &hand.joints {
                if joint.parent == link && joint.kind == crate::hand::JointKind::Fixed {
                    frontier.push(joint.child);
                }
            }
        }
        Err(Error::invalid(
            "--hand",
            format!(
                "hand '{}': neither the root link '{}' nor a link fixed to it has geometry, so there is no palm to place the object against",
                hand.name, hand.links[0].name
            ),
        ))
    }

    fn find_digits(hand: &HandModel, actuated: &[usize]) -> Vec<Digit> {
        let mut digits = Vec::new();
        for (link, _) in hand.links.iter().enumerate() {
            let is_leaf = !hand.joints.iter().any(|j| j.parent == link);
            if !is_leaf || link == 0 {
                continue;
            }
            let chain = chain_joints(hand, link);
            let joints: Vec<usize> = chain
                .iter()
                .filter_map(|j| actuated.iter().position(|a| a == j))
                .collect();
            // Mimic joints move too: count a chain as a digit when any joint in it moves.
            let first_moving = chain
                .iter()
                .position(|&j| hand.joints[j].kind != crate::hand::JointKind::Fixed);
            let Some(first_moving) = first_moving else {
                continue;
            };
            if joints.is_empty() {
                continue;
            }
            let links: Vec<usize> = chain[first_moving..]
                .iter()
                .map(|&j| hand.joints[j].child)
                .filter(|&l| hand.links[l].geometry.is_some())
                .collect();
            if links.is_empty() {
                continue;
            }
            digits.push(Digit {
                tip_link: link,
                links,
                joints,
            });
        }
        digits
    }

    /// The rotation whose columns are (finger_dir, width_dir, normal): palm-layout axes in the
    /// palm frame.
    pub fn basis(&self) -> Quat {
        Quat::from_mat3(&Mat3::from_cols(
            self.finger_dir,
            self.width_dir,
            self.normal,
        ))
    }

    /// A point given in layout coordinates (along f, w, n from the palm centre) in the palm frame.
    pub fn point(&self, along_finger: f32, along_width: f32, along_normal: f32) -> Vec3 {
        self.palm_centre
            + along_finger * self.finger_dir
            + along_width * self.width_dir
            + along_normal * self.normal
    }

    /// Pose of the layout frame (origin at the palm centre, axes f, w, n) in the palm frame.
    pub fn frame(&self) -> Pose {
        Pose::new(self.basis(), self.palm_centre)
    }
}
