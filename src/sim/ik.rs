//! Finger inverse kinematics for the simulation (paper IV.A): the contact points stay fixed on
//! the object while it moves, and the finger joints follow.
//!
//! Damped least squares on a numerical Jacobian ([`damped_least_squares`]): each iteration
//! perturbs every movable actuated joint by [`IkOptions::fd_step`], stacks the residuals'
//! changes into `J`, and takes `Δq = (JᵀJ + λ²I)⁻¹ Jᵀ e`, clamped to the joint limits (an
//! active set frees the other joints from one stuck on a limit) with a backtracking line
//! search. The initial guess is the previous step's solution, so a few iterations suffice (the
//! paper's footnote 1).
//!
//! Two problems use it:
//! - [`follow_contacts`]: every contact point meets its object point (3 rows per contact). A
//!   digit touching with one fingertip follows exactly; a digit that wraps the object with
//!   several phalanges is overdetermined (three conditions per phalanx, one joint or two).
//! - [`follow_object`], what the simulation uses: every phalanx that touched the object at
//!   the grasp keeps touching it (its true signed distance stays at its grasp value, 1 row),
//!   no other phalanx of the digit enters it (1 row, active when it would), and, with weight
//!   [`SLIP_WEIGHT`], the contact points stay where they were on the object (3 rows). A wrap
//!   can follow a tilt or a slide this way: its contacts slide on the surface instead of
//!   leaving it, as a real compliant finger's would. They do slide: 8.9 mm at the default
//!   motion (`max_contact_slip_mm` in the report), since a wrapped phalanx cannot keep its
//!   point fixed on a moving object (a proximal phalanx has two joints for three conditions).

use glam::Vec3;

use super::truth::TruthProbe;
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

/// Weight of the contact-point rows against the touch rows in [`follow_object`]: keeping a
/// phalanx on the surface comes first, keeping its contact point where it was second.
pub const SLIP_WEIGHT: f64 = 0.2;

/// Damped least squares on `movable` joints of `q`, minimising `|residual(q)|²`.
/// `residual` maps a full joint vector to a residual vector of fixed length (metres).
/// Returns the final residual vector.
pub fn damped_least_squares(
    hand: &HandModel,
    movable: &[usize],
    q: &mut [f32],
    options: &IkOptions,
    residual: &mut dyn FnMut(&[f32]) -> Result<Vec<f64>>,
) -> Result<Vec<f64>> {
    let limits = hand.joint_limits();
    let mut base = residual(q)?;
    let rows = base.len();
    let k = movable.len();
    if rows == 0 || k == 0 {
        return Ok(base);
    }
    let cost = |r: &[f64]| -> f64 { r.iter().map(|v| v * v).sum() };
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
            let moved = residual(q)?;
            q[j] = saved;
            for (i, (m, b)) in moved.iter().zip(&base).enumerate() {
                jacobian[(i, col)] = (m - b) / h as f64;
            }
        }
        let error = nalgebra::DVector::<f64>::from_iterator(rows, base.iter().map(|v| -v));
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
            let moved = residual(q)?;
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
        // Converged: another iteration could not move a contact by a micrometre.
        if before - cost(&base) < 1e-14 {
            break;
        }
    }
    Ok(base)
}

/// The world position of every contact's link point.
fn link_points(contacts: &[ContactPoint], poses: &[Pose]) -> Vec<Vec3> {
    contacts
        .iter()
        .map(|c| poses[c.link].transform_point(c.point_link))
        .collect()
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
    let targets: Vec<Vec3> = contacts
        .iter()
        .map(|c| object_world.transform_point(c.point_object))
        .collect();
    let mut residual = |q: &[f32]| -> Result<Vec<f64>> {
        let poses = hand.link_poses_world(palm_world, q)?;
        Ok(link_points(contacts, &poses)
            .iter()
            .zip(&targets)
            .flat_map(|(p, t)| (*p - *t).to_array().map(f64::from))
            .collect())
    };
    damped_least_squares(hand, movable, q, options, &mut residual)?;
    let poses = hand.link_poses_world(palm_world, q)?;
    Ok(contact_residual(contacts, &poses, object_world))
}

/// What one digit keeps while the object moves (see [`follow_object`]).
#[derive(Clone, Debug, PartialEq)]
pub struct DigitGrip {
    /// The digit's actuated joints (indices into the actuated-joint vector).
    pub joints: Vec<usize>,
    /// Its contact points at the grasp.
    pub contacts: Vec<ContactPoint>,
    /// Link sets (scene indices) touching the object at the grasp, with their distance then.
    pub touching: Vec<(usize, f32)>,
    /// The digit's other link sets: they must not enter the object.
    pub clear: Vec<usize>,
}

/// How well a digit followed the object at one step (metres).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FollowError {
    /// Largest distance of a contact point from where it was on the object (slip).
    pub slip: f32,
    /// Largest |distance − grasp distance| of a phalanx that touched at the grasp.
    pub touch: f32,
}

/// Moves the digit's joints of `q` so that it keeps its grip on the object at `object_world`
/// (the palm at `palm_world`): its touching phalanges stay on the surface, its other links
/// stay out, its contact points slip as little as they can (see the module documentation).
#[allow(clippy::too_many_arguments)]
pub fn follow_object(
    hand: &HandModel,
    probe: &mut TruthProbe,
    palm_world: &Pose,
    object_world: &Pose,
    grip: &DigitGrip,
    q: &mut [f32],
    options: &IkOptions,
) -> Result<FollowError> {
    let targets: Vec<Vec3> = grip
        .contacts
        .iter()
        .map(|c| object_world.transform_point(c.point_object))
        .collect();
    let mut residual = |q: &[f32]| -> Result<Vec<f64>> {
        let poses = hand.link_poses_world(palm_world, q)?;
        let pairs = probe.link_pairs(object_world, &poses)?;
        let mut r = Vec::with_capacity(grip.touching.len() + grip.clear.len() + 3 * targets.len());
        r.extend(
            grip.touching
                .iter()
                .map(|&(set, d0)| f64::from(pairs[set].distance - d0)),
        );
        r.extend(
            grip.clear
                .iter()
                .map(|&set| f64::from(pairs[set].distance.min(0.0))),
        );
        for (p, t) in link_points(&grip.contacts, &poses).iter().zip(&targets) {
            r.extend((*p - *t).to_array().map(|v| SLIP_WEIGHT * f64::from(v)));
        }
        Ok(r)
    };
    let r = damped_least_squares(hand, &grip.joints, q, options, &mut residual)?;
    let touch = r[..grip.touching.len()]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs())) as f32;
    let poses = hand.link_poses_world(palm_world, q)?;
    Ok(FollowError {
        slip: contact_residual(&grip.contacts, &poses, object_world),
        touch,
    })
}
