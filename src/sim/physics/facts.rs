//! Facts of one physics truth, computed from its record: when things happened (first contact,
//! lift-off, release, the slide, the object leaving the hand), how much the object moved in
//! the hand while the grasp settled, and checks of the simulation itself (the object's speed
//! at rest, penetration depths, how well the joints follow their controllers).

use glam::Vec3;
use serde::Serialize;

use super::fidelity::{percentile, Fidelity};
use super::hold::HoldFacts;
use super::plan::Timeline;
use super::record::PhysicsRecord;
use crate::hand::HandModel;
use crate::pose::Pose;
use crate::sim::scenario::Scenario;

/// Clearance from every link beyond which a dropped object has left the hand, metres.
pub const LEFT_HAND_CLEARANCE: f32 = 0.005;

/// Step indices of the events of a physics run (measurement steps).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Events {
    /// First step with a hand-object contact.
    pub first_contact: Option<usize>,
    /// First step after the lift started at which the table no longer carries the object.
    pub lift_off: Option<usize>,
    /// pick-place-physics: first step after the fingers opened at which no link touches.
    pub release: Option<usize>,
    /// slip: first step after the grip closed again and the object came to rest in the hand.
    pub slide_settled: Option<usize>,
    /// drop: first step, after the fingers opened, at which the object is farther than
    /// [`LEFT_HAND_CLEARANCE`] from every link.
    pub left_hand: Option<usize>,
    /// Last step of the carry (the object held in the air), exclusive.
    pub carry_end: usize,
}

/// What the physics truth did and how well it was simulated (printed by `simulate`).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PhysicsFacts {
    /// Object mass, kg.
    pub object_mass_kg: f32,
    /// Convex parts of the object's collider (1: its hull).
    pub object_parts: usize,
    /// The vision error of this run: horizontal shift (mm) and turn about the vertical (deg).
    pub vision_error_mm: f32,
    /// See `vision_error_mm`.
    pub vision_error_deg: f32,
    /// The object's speed at the end of the settle phase (alone on the table), mm/s.
    pub settled_speed_mm_s: f32,
    /// Its angular speed then, deg/s.
    pub settled_angular_deg_s: f32,
    /// The object's speed relative to the palm at the end of the hold after closing, mm/s.
    pub grasp_settled_speed_mm_s: f32,
    /// Deepest hand-object collider penetration over the steps, mm (parry's exact query on
    /// the colliders; a single step now and then reads tens of mm where its EPA fails on a
    /// decomposed object while the solver's contacts there are 2 mm deep: see the p99).
    pub max_hand_penetration_mm: f32,
    /// 99th percentile over the steps of the deepest hand-object collider penetration, mm.
    pub p99_hand_penetration_mm: f32,
    /// Deepest object-table collider penetration, mm.
    pub max_table_penetration_mm: f32,
    /// RMS over the steps and joints of |simulated − commanded| for joints of digits that
    /// touch nothing and have touched nothing for [`RELEASE_S`] (how well the controllers
    /// track in free motion), degrees.
    pub free_joint_error_rms_deg: f32,
    /// Largest such error, degrees.
    pub free_joint_error_max_deg: f32,
    /// Largest |simulated − commanded| of a joint within [`RELEASE_S`] after its digit last
    /// pressed on the object, degrees: a grip joint let go by the object runs to its closing
    /// limit at its torque cap, a transient of a torque-limited motor, not a tracking error.
    pub released_joint_error_max_deg: f32,
    /// Largest |simulated − commanded| of a joint pressing on the object (the grip's
    /// squeeze: the object stops the finger), degrees.
    pub blocked_joint_error_max_deg: f32,
    /// Largest distance between a link origin as simulated and as forward kinematics of the
    /// reported joints puts it, mm (0 but for a mimic coupling's slack).
    pub max_kinematic_error_mm: f32,
    /// Tilt of the object relative to the palm between first contact and lift-off, degrees
    /// (the turn of its long axis).
    pub acquisition_tilt_deg: Option<f32>,
    /// Displacement of its centroid relative to the palm over the same span, mm.
    pub acquisition_translation_mm: Option<f32>,
    /// slip: how far the object slid in the hand, mm.
    pub slid_mm: Option<f32>,
    /// Event times, seconds.
    pub first_contact_s: Option<f32>,
    /// See `first_contact_s`.
    pub lift_off_s: Option<f32>,
    /// See `first_contact_s`.
    pub release_s: Option<f32>,
    /// See `first_contact_s`.
    pub slide_settled_s: Option<f32>,
    /// See `first_contact_s`.
    pub left_hand_s: Option<f32>,
    /// hold: the push's figures (absent in the other scenarios).
    #[serde(flatten)]
    pub hold: Option<HoldFacts>,
    /// Simulated seconds per wall-clock second of the physics.
    pub real_time_factor: f32,
    /// How faithful the truth is to the tracker's model: penetrations measured on the
    /// tracker's meshes and tactile consistency ([`super::fidelity`]).
    #[serde(flatten)]
    pub fidelity: Fidelity,
    /// The event steps.
    #[serde(skip)]
    pub events: Events,
}

/// The turn of `axis` (object frame) between two object poses in the palm frame, degrees.
fn axis_turn_deg(a: &Pose, b: &Pose, axis: Vec3) -> f32 {
    let (u, v) = (a.rotation * axis, b.rotation * axis);
    u.dot(v).clamp(-1.0, 1.0).acos().to_degrees()
}

/// Inputs of [`facts`] besides the record.
pub struct FactsInput<'a> {
    /// The hand.
    pub hand: &'a HandModel,
    /// The scenario.
    pub scenario: Scenario,
    /// The plan's phases.
    pub timeline: &'a Timeline,
    /// Object volume centroid, object frame.
    pub centroid: Vec3,
    /// The object's longest principal axis, object frame.
    pub long_axis: Vec3,
    /// Per step, the smallest true distance from the object to any link (full meshes).
    pub clearance: &'a [f32],
    /// Per actuated joint, the digit links it moves (to tell free from blocked joints).
    pub joint_links: &'a [Vec<usize>],
}

/// The facts of `record`.
pub fn facts(record: &PhysicsRecord, input: &FactsInput) -> PhysicsFacts {
    let steps = &record.steps;
    let tl = input.timeline;
    let first_after =
        |t: f32, f: &dyn Fn(usize) -> bool| (0..steps.len()).find(|&k| steps[k].t >= t && f(k));
    let touching = |k: usize| !steps[k].contacts.is_empty();
    let first_contact = first_after(0.0, &|k| touching(k));
    let lift_off = first_after(tl.lift, &|k| steps[k].table_force <= 0.0);
    let release = (input.scenario == Scenario::PickPlacePhysics)
        .then(|| first_after(tl.lowered, &|k| !touching(k)))
        .flatten();
    let left_hand = (input.scenario == Scenario::Drop)
        .then(|| first_after(tl.event, &|k| input.clearance[k] > LEFT_HAND_CLEARANCE))
        .flatten();
    let in_palm = |k: usize| steps[k].palm_world.inverse() * steps[k].object_world;
    let slide_settled = record.regrip_start.and_then(|t| {
        first_after(t, &|k| {
            k > 0 && {
                let (a, b) = (in_palm(k - 1), in_palm(k));
                let dt = steps[k].t - steps[k - 1].t;
                (b.transform_point(input.centroid) - a.transform_point(input.centroid)).length()
                    / dt
                    < 0.002
            }
        })
    });
    let carry_end = match input.scenario {
        Scenario::PickPlacePhysics => first_after(tl.carried, &|_| true),
        Scenario::Drop => first_after(tl.event, &|_| true),
        _ => None,
    }
    .unwrap_or(steps.len());
    let at = |t: f32| first_after(t, &|_| true).unwrap_or(steps.len() - 1);
    let settled = at(tl.approach.max(0.0));
    let grasp_settled = at(tl.lift).max(1);
    let speed_in_palm = |k: usize| {
        let dt = (steps[k].t - steps[k - 1].t).max(1e-6);
        (in_palm(k).transform_point(input.centroid)
            - in_palm(k - 1).transform_point(input.centroid))
        .length()
            / dt
    };
    let (acquisition_tilt_deg, acquisition_translation_mm) = match (first_contact, lift_off) {
        (Some(a), Some(b)) if b > a => (
            Some(axis_turn_deg(&in_palm(a), &in_palm(b), input.long_axis)),
            Some(
                (in_palm(b).transform_point(input.centroid)
                    - in_palm(a).transform_point(input.centroid))
                .length()
                    * 1e3,
            ),
        ),
        _ => (None, None),
    };
    let (free_rms, free_max, released_max, blocked_max) = joint_errors(record, input.joint_links);
    let time = |k: Option<usize>| k.map(|k| steps[k].t);
    let seconds = steps.last().map_or(0.0, |s| s.t);
    PhysicsFacts {
        settled_speed_mm_s: steps[settled].speed * 1e3,
        settled_angular_deg_s: steps[settled].angular_speed.to_degrees(),
        grasp_settled_speed_mm_s: speed_in_palm(grasp_settled) * 1e3,
        max_hand_penetration_mm: steps.iter().map(|s| s.hand_penetration).fold(0.0, f32::max) * 1e3,
        max_table_penetration_mm: steps
            .iter()
            .map(|s| s.table_penetration)
            .fold(0.0, f32::max)
            * 1e3,
        p99_hand_penetration_mm: percentile(steps.iter().map(|s| s.hand_penetration), 0.99) * 1e3,
        max_kinematic_error_mm: steps.iter().map(|s| s.kinematic_error).fold(0.0, f32::max) * 1e3,
        free_joint_error_rms_deg: free_rms,
        free_joint_error_max_deg: free_max,
        blocked_joint_error_max_deg: blocked_max,
        released_joint_error_max_deg: released_max,
        acquisition_tilt_deg,
        acquisition_translation_mm,
        slid_mm: (input.scenario == Scenario::Slip).then_some(record.slid_m * 1e3),
        hold: record
            .hold
            .map(|h| HoldFacts::new(&h, steps.iter().map(|s| s.t))),
        first_contact_s: time(first_contact),
        lift_off_s: time(lift_off),
        release_s: time(release),
        slide_settled_s: time(slide_settled),
        left_hand_s: time(left_hand),
        real_time_factor: (f64::from(seconds) / record.wall_s.max(1e-9)) as f32,
        events: Events {
            first_contact,
            lift_off,
            release,
            slide_settled,
            left_hand,
            carry_end,
        },
        ..PhysicsFacts::default()
    }
}

/// How long after its digit last pressed on the object a joint counts as released rather
/// than free, seconds: a grip joint (target at its closing limit, torque capped) let go runs
/// there at its cap against its damping (0.5 N·m / 0.1 N·m·s = 5 rad/s: a 90° gap closes
/// in 0.3 s).
pub const RELEASE_S: f32 = 0.35;

/// Joint tracking over the record, degrees: the RMS and largest error of the free joints
/// (those that move only links touching nothing, and touching nothing for [`RELEASE_S`];
/// `joint_links`: per actuated joint, the links it moves), the largest error of a released
/// one and that of a blocked one.
fn joint_errors(record: &PhysicsRecord, joint_links: &[Vec<usize>]) -> (f32, f32, f32, f32) {
    let (mut free_sq, mut free_n) = (0.0f64, 0usize);
    let (mut free_max, mut released_max, mut blocked_max) = (0.0f32, 0.0f32, 0.0f32);
    let mut last_blocked = vec![f32::NEG_INFINITY; joint_links.len()];
    for s in &record.steps {
        for (j, (q, target)) in s.q.iter().zip(&s.targets).enumerate() {
            let e = (q - target).abs().to_degrees();
            if s.contacts.iter().any(|c| joint_links[j].contains(&c.link)) {
                last_blocked[j] = s.t;
                blocked_max = blocked_max.max(e);
            } else if s.t - last_blocked[j] <= RELEASE_S {
                released_max = released_max.max(e);
            } else {
                free_sq += f64::from(e * e);
                free_n += 1;
                free_max = free_max.max(e);
            }
        }
    }
    (
        (free_sq / free_n.max(1) as f64).sqrt() as f32,
        free_max,
        released_max,
        blocked_max,
    )
}

/// Per actuated joint (documented order), the links its motion moves.
pub fn links_moved_by(hand: &HandModel) -> Vec<Vec<usize>> {
    hand.actuated_joints()
        .iter()
        .map(|&j| {
            let start = hand.joints[j].child;
            (0..hand.links.len())
                .filter(|&l| {
                    let mut current = l;
                    loop {
                        if current == start {
                            return true;
                        }
                        match hand.links[current].parent_joint {
                            Some(p) => current = hand.joints[p].parent,
                            None => return false,
                        }
                    }
                })
                .collect()
        })
        .collect()
}
