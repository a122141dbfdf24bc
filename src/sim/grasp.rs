//! Auto-grasp: place the object against the palm from the hand's geometry, then close every
//! digit until it touches the TRUE object.
//!
//! Placement (palm frame, from [`HandLayout`]):
//! - orientation: the object's longest principal axis along the palm width `w`, its shortest
//!   along the palm normal `n` (a bottle lies across the palm, a box lies flat);
//! - power grasp: the object rests on the palm surface (1 mm gap) with its centroid a quarter
//!   of its own extent beyond the finger bases (the mean position of each digit's first
//!   actuated joint, thumb included) along the finger direction `f`, centred on the finger
//!   bases along `w`. Beyond, not behind: an opposable thumb based near the wrist then rises
//!   behind the object and touches its side, opposing the fingers, which wrap it with their
//!   proximal and distal phalanges. (A quarter behind, as before, put the bundled bottle right
//!   above the thumb, which could then only touch its end face: a contact that constrains
//!   nothing observable and that the thumb, its flexion joints at their lower limit, could
//!   not follow.);
//! - precision grasp: the object floats in front of the palm, its centroid 35 % of the mean
//!   finger length beyond the finger bases along `f` and as far above the palm surface, so
//!   the fingertips pinch it;
//! - if a link of the open hand (a thumb base beside the palm) would already penetrate the
//!   object there, the object rises along the normal until the open hand is clear;
//! - [`PlacementOverride`] shifts or replaces the result (`--normal-offset-mm`,
//!   `--finger-offset-mm`, `--width-offset-mm`, `--yaw-deg`).
//!
//! Closing: a digit's closing joints (the closing sign of a joint is the one that brings the
//! fingertip nearer the object) turn together, each from its value to its limit in
//! proportion, until a link first touches the object (a coarse sweep, then bisection on the
//! true pair distance down to [`CONTACT_TOLERANCE`], stopping on the free side). Then the
//! joints beyond the touching link wrap on the same way, until the fingertip touches or the
//! joints reach their limits: a digit ends with its tip (where the tactile sensors are) and
//! often more phalanges on the object. Joints whose axis is nearly parallel to the palm
//! normal (abduction) are not closed. The axis test is judged with the digit's proximal
//! closing joints at their targets, and so is the closing sign of a joint that cannot close
//! at all seen from the open hand (it sits at its limit on the near side): an
//! opposable thumb lies beside the open palm with its flexion axes along the normal, so seen
//! from the open hand they look like abduction; once the thumb opposes they flex it onto the
//! object. (Judged from the open hand only, the bundled thumb touched with its opposition
//! joint alone, its flexion joints stuck at their lower limit.)

use glam::{Quat, Vec3};

use super::digits::{principal_axes, Digit, HandLayout};
use super::scenario::{PlacementOverride, Scenario};
use super::truth::TruthProbe;
use crate::hand::HandModel;
use crate::object::ObjectModel;
use crate::pose::Pose;
use crate::{Error, Result};

/// Bisection stops when the bracket on the true pair distance is this tight (metres).
pub const CONTACT_TOLERANCE: f32 = 5e-5;

/// A link counts as touching when its true pair distance is below this (metres).
pub const TOUCH_DISTANCE: f32 = 5e-4;

/// Gap left between the object and the palm surface at placement (metres).
const PALM_GAP: f32 = 0.001;

/// A closed grasp.
#[derive(Clone, Debug)]
pub struct Grasp {
    /// The object pose in the palm frame.
    pub object_in_palm: Pose,
    /// Actuated joint values of the closed hand.
    pub q: Vec<f32>,
    /// Number of digits with a link touching the object.
    pub digits_touching: usize,
    /// Per digit (layout order), the links touching the object.
    pub touching_links: Vec<Vec<usize>>,
    /// Per actuated joint, the limit it closes towards (its grasp value for joints that do
    /// not close: abduction, other chains).
    pub closing_limit: Vec<f32>,
    /// The inferred hand layout.
    pub layout: HandLayout,
}

/// Where the object goes in the palm frame (see the module documentation).
pub fn place_object(
    hand: &HandModel,
    layout: &HandLayout,
    object: &ObjectModel,
    scenario: Scenario,
    overrides: &PlacementOverride,
) -> Result<Pose> {
    if let Some(pose) = overrides.object_in_palm {
        return Ok(pose);
    }
    let (_, axes, _) = principal_axes(&object.mesh.positions);
    // Object axes: shortest to the normal, longest to the width; right-handed.
    let long = axes[2];
    let short = axes[0];
    let mid = long.cross(short).normalize(); // (mid, long, short) right-handed
                                             // Rotation mapping object (mid, long, short) to layout (f, w, n).
    let object_axes = glam::Mat3::from_cols(mid, long, short);
    let layout_axes = glam::Mat3::from_cols(layout.finger_dir, layout.width_dir, layout.normal);
    let mut rotation = Quat::from_mat3(&(layout_axes * object_axes.transpose())).normalize();
    rotation = Quat::from_axis_angle(layout.normal, overrides.yaw_deg.to_radians()) * rotation;

    let rotated: Vec<Vec3> = object
        .mesh
        .positions
        .iter()
        .map(|p| rotation * (*p - object.centroid))
        .collect();
    let extent = |axis: Vec3| {
        rotated
            .iter()
            .map(|p| p.dot(axis))
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    let (below, _) = extent(layout.normal);
    let (f_lo, f_hi) = extent(layout.finger_dir);

    let q_open = &layout.q_open;
    let poses = hand.forward_kinematics(q_open)?;
    let actuated = hand.actuated_joints();
    let mut base_sum = Vec3::ZERO;
    let mut length_sum = 0.0;
    for digit in &layout.digits {
        let first_joint = actuated[digit.joints[0]];
        let base = poses[hand.joints[first_joint].child].translation;
        base_sum += base;
        length_sum += (poses[digit.tip_link].translation - base).length();
    }
    let count = layout.digits.len() as f32;
    let base = base_sum / count - layout.palm_centre;
    let finger_length = length_sum / count;
    let base_f = base.dot(layout.finger_dir);
    let base_w = base.dot(layout.width_dir);

    let (along_f, along_n) = match scenario {
        Scenario::PrecisionGrasp => (
            base_f + 0.35 * finger_length,
            layout.palm_surface - below + 0.35 * finger_length,
        ),
        _ => (
            base_f + 0.25 * (f_hi - f_lo),
            layout.palm_surface - below + PALM_GAP,
        ),
    };
    let centre = layout.point(
        along_f + overrides.finger_offset_m,
        base_w + overrides.width_offset_m,
        along_n + overrides.normal_offset_m,
    );
    // The centroid goes to `centre`: translation = centre − R·centroid.
    Ok(Pose::new(rotation, centre - rotation * object.centroid))
}

/// What the user can do about a placement the auto-grasp refuses.
const FIX: &str =
    "move the object with --normal-offset-mm, --finger-offset-mm, --width-offset-mm or --yaw-deg";

/// Places the object and closes every digit on it (see the module documentation).
pub fn auto_grasp(
    hand: &HandModel,
    object: &ObjectModel,
    probe: &mut TruthProbe,
    scenario: Scenario,
    overrides: &PlacementOverride,
) -> Result<Grasp> {
    let layout = HandLayout::infer(hand)?;
    let mut object_in_palm = place_object(hand, &layout, object, scenario, overrides)?;
    let mut q = layout.q_open.clone();
    let mut closing_limit = q.clone();
    let open_poses = hand.link_poses_world(&Pose::IDENTITY, &q)?;
    if overrides.object_in_palm.is_none() {
        object_in_palm = clear_open_hand(hand, &layout, probe, object_in_palm, &open_poses)?;
    }
    check_palm_clearance(&layout, probe, &object_in_palm, &open_poses)?;
    let closer = DigitCloser {
        hand,
        object_in_palm,
        centre: object_in_palm.transform_point(object.centroid),
        actuated: hand.actuated_joints().to_vec(),
    };
    let mut touching_links = Vec::new();
    for digit in &layout.digits {
        let closing = closer.closing_joints(&layout, digit, &q)?;
        for &(j, target) in &closing {
            closing_limit[j] = target;
        }
        closer.close(probe, digit, &closing, &mut q)?;
        touching_links.push(closer.touching(probe, digit, &q)?);
    }
    let digits_touching = touching_links.iter().filter(|t| !t.is_empty()).count();
    if digits_touching == 0 {
        return Err(Error::invalid(
            "placement",
            format!(
                "auto-grasp: no digit of hand '{}' reaches object '{}' when closed: {FIX}",
                hand.name, object.name
            ),
        ));
    }
    Ok(Grasp {
        object_in_palm,
        q,
        digits_touching,
        touching_links,
        closing_limit,
        layout,
    })
}

/// A hand whose open digits reach over the palm (a thumb base beside it) may already hold
/// the placed object: lifts it along the normal until the open hand is clear (automatic
/// placements only; at most 5 cm).
fn clear_open_hand(
    hand: &HandModel,
    layout: &HandLayout,
    probe: &mut TruthProbe,
    mut object_in_palm: Pose,
    open_poses: &[Pose],
) -> Result<Pose> {
    let every_link: Vec<usize> = (0..hand.links.len()).collect();
    let mut lifted = 0.0;
    loop {
        let d = probe.min_link_distance(&object_in_palm, open_poses, &every_link)?;
        if d > 0.0 || lifted > 0.05 {
            return Ok(object_in_palm);
        }
        let step = -d + PALM_GAP;
        lifted += step;
        object_in_palm = Pose::from_translation(step * layout.normal) * object_in_palm;
    }
}

/// Refuses an object that the palm itself (not a digit link) penetrates in the open hand.
fn check_palm_clearance(
    layout: &HandLayout,
    probe: &mut TruthProbe,
    object_in_palm: &Pose,
    open_poses: &[Pose],
) -> Result<()> {
    let all_links: Vec<usize> = layout.digits.iter().flat_map(|d| d.links.clone()).collect();
    let mut palm_links = vec![layout.palm_link];
    palm_links.retain(|l| !all_links.contains(l));
    let palm_clearance = probe.min_link_distance(object_in_palm, open_poses, &palm_links)?;
    if palm_clearance < -TOUCH_DISTANCE {
        return Err(Error::invalid(
            "placement",
            format!(
                "the placed object penetrates the palm by {:.1} mm: {FIX}",
                -palm_clearance * 1e3
            ),
        ));
    }
    Ok(())
}

/// Closes the digits of one hand on the placed object (palm at the identity).
struct DigitCloser<'a> {
    hand: &'a HandModel,
    object_in_palm: Pose,
    /// The object's centroid in the palm frame.
    centre: Vec3,
    /// The actuated joints (documented order -> joint index).
    actuated: Vec<usize>,
}

impl DigitCloser<'_> {
    /// The closing joints of `digit`, proximal first, with the limit each closes to
    /// (abduction joints, whose axis lies along the palm normal, stay open).
    fn closing_joints(
        &self,
        layout: &HandLayout,
        digit: &Digit,
        q: &[f32],
    ) -> Result<Vec<(usize, f32)>> {
        let hand = self.hand;
        let limits = hand.joint_limits();
        let mut closing: Vec<(usize, f32)> = Vec::new();
        // The digit with its proximal closing joints already at their targets: a joint that
        // cannot close at all seen from the open hand (it sits at the limit on the near side,
        // like a thumb's flexion joints before the thumb opposes) is judged from there.
        let mut q_closed = q.to_vec();
        for &j in &digit.joints {
            let joint = &hand.joints[self.actuated[j]];
            // Judged with the proximal closing joints closed: a thumb's flexion axes lie
            // along the palm normal while it lies open beside the palm, across it once the
            // thumb opposes.
            let poses_closed = hand.forward_kinematics(&q_closed)?;
            let axis_palm =
                poses_closed[joint.parent].rotation * joint.origin.rotation * joint.axis;
            if axis_palm.dot(layout.normal).abs() > 0.7 {
                continue; // abduction: keep open
            }
            let mut target = self.closing_target(digit, j, limits[j], q)?;
            if (target - q[j]).abs() < 1e-6 {
                target = self.closing_target(digit, j, limits[j], &q_closed)?;
            }
            q_closed[j] = target;
            closing.push((j, target));
        }
        Ok(closing)
    }

    /// The limit of joint `j` (bounds `(lower, upper)`) that brings the tip of `digit`
    /// towards the object's centre from `from`, within a turn of it.
    fn closing_target(
        &self,
        digit: &Digit,
        j: usize,
        (lower, upper): (f32, f32),
        from: &[f32],
    ) -> Result<f32> {
        let tip_distance = |value: f32| -> Result<f32> {
            let mut qq = from.to_vec();
            qq[j] = value;
            let poses = self.hand.forward_kinematics(&qq)?;
            Ok((poses[digit.tip_link].translation - self.centre).length())
        };
        let step = 1e-3;
        let q0 = from[j];
        let up = tip_distance((q0 + step).min(upper))?;
        let down = tip_distance((q0 - step).max(lower))?;
        let target = if up <= down { upper } else { lower };
        Ok(target.clamp(q0 - std::f32::consts::PI, q0 + std::f32::consts::PI))
    }

    /// Closes `digit`'s `closing` joints together until a link touches, then wraps on: the
    /// joints beyond the link that touched keep closing (`q` moves to the closed digit).
    fn close(
        &self,
        probe: &mut TruthProbe,
        digit: &Digit,
        closing: &[(usize, f32)],
        q: &mut Vec<f32>,
    ) -> Result<()> {
        let hand = self.hand;
        let mut first = 0;
        while first < closing.len() {
            let moving = &closing[first..];
            let first_joint = &hand.joints[self.actuated[moving[0].0]];
            let below: Vec<usize> = digit
                .links
                .iter()
                .copied()
                .filter(|&l| link_below(hand, l, first_joint.child))
                .collect();
            if below.is_empty() {
                break;
            }
            let from: Vec<f32> = moving.iter().map(|&(j, _)| q[j]).collect();
            let at = |s: f32| -> Vec<f32> {
                let mut qq = q.clone();
                for (&(j, target), &start) in moving.iter().zip(&from) {
                    qq[j] = start + s * (target - start);
                }
                qq
            };
            let mut distance_at = |s: f32| -> Result<f32> {
                let poses = hand.link_poses_world(&Pose::IDENTITY, &at(s))?;
                probe.min_link_distance(&self.object_in_palm, &poses, &below)
            };
            let d_start = distance_at(0.0)?;
            if d_start <= 0.0 {
                if first == 0 {
                    return Err(Error::invalid(
                        "placement",
                        format!(
                            "the placed object already penetrates link '{}' of the open hand ({:.1} mm): {FIX}",
                            hand.links[below[0]].name,
                            -d_start * 1e3
                        ),
                    ));
                }
                break;
            }
            let Some(free) = first_touch(&mut distance_at)? else {
                *q = at(1.0);
                break; // closed to the limits without touching
            };
            *q = at(free);
            let touched = self.nearest_link(probe, q, &below)?;
            match closing[first..]
                .iter()
                .position(|&(j, _)| link_below(hand, hand.joints[self.actuated[j]].parent, touched))
            {
                Some(offset) => first += offset,
                None => break,
            }
        }
        Ok(())
    }

    /// The link of `links` nearest the object with the hand at `q`.
    fn nearest_link(&self, probe: &mut TruthProbe, q: &[f32], links: &[usize]) -> Result<usize> {
        let poses = self.hand.link_poses_world(&Pose::IDENTITY, q)?;
        let mut touched = links[0];
        let mut nearest = f32::INFINITY;
        for &l in links {
            let d = probe.min_link_distance(&self.object_in_palm, &poses, &[l])?;
            if d < nearest {
                nearest = d;
                touched = l;
            }
        }
        Ok(touched)
    }

    /// The links of `digit` touching the object with the hand at `q`.
    fn touching(&self, probe: &mut TruthProbe, digit: &Digit, q: &[f32]) -> Result<Vec<usize>> {
        let poses = self.hand.link_poses_world(&Pose::IDENTITY, q)?;
        let mut touching = Vec::new();
        for &l in &digit.links {
            if probe.min_link_distance(&self.object_in_palm, &poses, &[l])? < TOUCH_DISTANCE {
                touching.push(l);
            }
        }
        Ok(touching)
    }
}

/// The last free closing fraction before the first touch along a closing sweep
/// (`distance_at(s)`: the digit's clearance at fraction `s`; positive at 0): a coarse sweep
/// for the first touch, then bisection inside that bracket. `None` when the digit closes to
/// its limits without touching.
fn first_touch(distance_at: &mut dyn FnMut(f32) -> Result<f32>) -> Result<Option<f32>> {
    const SWEEP: usize = 32;
    let mut bracket = None;
    let mut previous = 0.0;
    for k in 1..=SWEEP {
        let s = k as f32 / SWEEP as f32;
        if distance_at(s)? <= 0.0 {
            bracket = Some((previous, s));
            break;
        }
        previous = s;
    }
    let Some((mut free, mut hit)) = bracket else {
        return Ok(None);
    };
    for _ in 0..40 {
        let mid = 0.5 * (free + hit);
        let d = distance_at(mid)?;
        if d <= 0.0 {
            hit = mid;
        } else {
            free = mid;
            if d < CONTACT_TOLERANCE {
                break;
            }
        }
    }
    Ok(Some(free))
}

/// True when `link` is `ancestor` or below it in the tree.
fn link_below(hand: &HandModel, link: usize, ancestor: usize) -> bool {
    let mut current = link;
    loop {
        if current == ancestor {
            return true;
        }
        match hand.links[current].parent_joint {
            Some(j) => current = hand.joints[j].parent,
            None => return false,
        }
    }
}
