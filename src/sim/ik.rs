//! Finger inverse kinematics for the simulation (paper IV.A): the contact points stay fixed on
//! the object while it moves, and the finger joints follow.
//!
//! Damped least squares on a numerical Jacobian: each iteration perturbs every movable
//! actuated joint by [`IkOptions::fd_step`], stacks the world displacements of all contact
//! points into `J` (3m × k), and takes `Δq = (JᵀJ + λ²I)⁻¹ Jᵀ e`, clamped to the joint limits.
//! The initial guess is the previous step's solution, so a few iterations suffice (the
//! paper's footnote 1). A digit with several contacts (one per phalanx) is overdetermined:
//! the least-squares residual is reported, never hidden.

use glam::Vec3;

use crate::hand::HandModel;
use crate::pose::Pose;
use crate::weigh::{PairDistance, SetKind, WeighScene};
use crate::Result;

/// A point of a link that touches the object and stays where it touches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPoint {
    /// Hand link index.
    pub link: usize,
    /// The point in the link frame (one of the link's surface samples), metres.
    pub point_link: Vec3,
    /// The same point in the object frame at the time of the grasp, metres.
    pub point_object: Vec3,
}

/// Settings of the IK.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkOptions {
    /// Gauss-Newton iterations per call.
    pub iterations: usize,
    /// Damping λ (metres: it competes with the joint step times lever arm).
    pub damping: f64,
    /// Finite-difference step of the numerical Jacobian, radians (or metres).
    pub fd_step: f32,
    /// Largest change of one joint per iteration, radians (or metres).
    pub max_step: f32,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            iterations: 6,
            damping: 5e-3,
            fd_step: 1e-4,
            max_step: 0.2,
        }
    }
}

/// The contact points of a grasp: for every link set whose true pair distance is below
/// `touch_distance`, the sample that gave the minimum.
pub fn contacts_from_pairs(
    scene: &WeighScene,
    pairs: &[PairDistance],
    link_poses_world: &[Pose],
    object_world: &Pose,
    touch_distance: f32,
) -> Vec<ContactPoint> {
    let to_object = object_world.inverse();
    scene
        .sets
        .iter()
        .zip(pairs)
        .filter(|(set, pair)| {
            set.kind == SetKind::Link
                && pair.distance < touch_distance
                && pair.sample_index != PairDistance::NO_SAMPLE
        })
        .map(|(set, pair)| {
            let point_link = set.points[pair.sample_index as usize];
            let world = link_poses_world[set.link].transform_point(point_link);
            ContactPoint {
                link: set.link,
                point_link,
                point_object: to_object.transform_point(world),
            }
        })
        .collect()
}

/// Largest distance (metres) between a contact's link point and its object point.
pub fn contact_residual(
    contacts: &[ContactPoint],
    link_poses_world: &[Pose],
    object_world: &Pose,
) -> f32 {
    contacts
        .iter()
        .map(|c| {
            (link_poses_world[c.link].transform_point(c.point_link)
                - object_world.transform_point(c.point_object))
            .length()
        })
        .fold(0.0, f32::max)
}

/// Moves the actuated joints `movable` of `q` so that every contact's link point meets its
/// object point with the object at `object_world` and the palm at `palm_world`. Returns the
/// largest remaining residual (metres).
pub fn follow_contacts(
    hand: &HandModel,
    palm_world: &Pose,
    object_world: &Pose,
    contacts: &[ContactPoint],
    movable: &[usize],
    q: &mut [f32],
    options: &IkOptions,
) -> Result<f32> {
    let limits = hand.joint_limits();
    let targets: Vec<Vec3> = contacts
        .iter()
        .map(|c| object_world.transform_point(c.point_object))
        .collect();
    let points = |poses: &[Pose]| -> Vec<Vec3> {
        contacts
            .iter()
            .map(|c| poses[c.link].transform_point(c.point_link))
            .collect()
    };
    let rows = 3 * contacts.len();
    let k = movable.len();
    if rows == 0 || k == 0 {
        let poses = hand.link_poses_world(palm_world, q)?;
        return Ok(contact_residual(contacts, &poses, object_world));
    }
    let cost = |pts: &[Vec3]| -> f64 {
        pts.iter()
            .zip(&targets)
            .map(|(p, t)| (*p - *t).length_squared() as f64)
            .sum()
    };
    let mut base = points(&hand.link_poses_world(palm_world, q)?);
    for _ in 0..options.iterations {
        let mut jacobian = nalgebra::DMatrix::<f64>::zeros(rows, k);
        for (col, &j) in movable.iter().enumerate() {
            let saved = q[j];
            // Step away from the nearer limit so the perturbed vector stays valid.
            let h = if saved + options.fd_step <= limits[j].1 {
                options.fd_step
            } else {
                -options.fd_step
            };
            q[j] = saved + h;
            let moved = points(&hand.link_poses_world(palm_world, q)?);
            q[j] = saved;
            for (i, (m, b)) in moved.iter().zip(&base).enumerate() {
                let d = (*m - *b) / h;
                jacobian[(3 * i, col)] = d.x as f64;
                jacobian[(3 * i + 1, col)] = d.y as f64;
                jacobian[(3 * i + 2, col)] = d.z as f64;
            }
        }
        let mut error = nalgebra::DVector::<f64>::zeros(rows);
        for (i, (t, b)) in targets.iter().zip(&base).enumerate() {
            let e = *t - *b;
            error[3 * i] = e.x as f64;
            error[3 * i + 1] = e.y as f64;
            error[3 * i + 2] = e.z as f64;
        }
        // Active set: a joint on a limit whose step points out of range is frozen (its column
        // zeroed) and the step solved again, so the other joints take up its share.
        let mut frozen = vec![false; k];
        let mut step = nalgebra::DVector::<f64>::zeros(k);
        for _ in 0..=k {
            let mut active = jacobian.clone();
            for (col, &f) in frozen.iter().enumerate() {
                if f {
                    active.column_mut(col).fill(0.0);
                }
            }
            let jt = active.transpose();
            let normal = &jt * &active
                + nalgebra::DMatrix::<f64>::identity(k, k) * options.damping * options.damping;
            let Some(solved) = normal.cholesky().map(|c| c.solve(&(&jt * &error))) else {
                break;
            };
            step = solved;
            let mut changed = false;
            for (col, &j) in movable.iter().enumerate() {
                let out_low = q[j] <= limits[j].0 && step[col] < 0.0;
                let out_high = q[j] >= limits[j].1 && step[col] > 0.0;
                if !frozen[col] && (out_low || out_high) {
                    frozen[col] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        // Backtracking: accept the step (or a fraction) only if it lowers the squared error.
        let before = cost(&base);
        let saved: Vec<f32> = movable.iter().map(|&j| q[j]).collect();
        let mut scale = 1.0f32;
        let mut accepted = false;
        for _ in 0..4 {
            for (col, &j) in movable.iter().enumerate() {
                let dq = (step[col] as f32 * scale).clamp(-options.max_step, options.max_step);
                q[j] = (saved[col] + dq).clamp(limits[j].0, limits[j].1);
            }
            let moved = points(&hand.link_poses_world(palm_world, q)?);
            if cost(&moved) < before {
                base = moved;
                accepted = true;
                break;
            }
            scale *= 0.5;
        }
        if !accepted {
            for (col, &j) in movable.iter().enumerate() {
                q[j] = saved[col];
            }
            break;
        }
    }
    let poses = hand.link_poses_world(palm_world, q)?;
    Ok(contact_residual(contacts, &poses, object_world))
}
