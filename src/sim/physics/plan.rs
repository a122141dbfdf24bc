//! What the robot does in each physics scenario: the arm's palm trajectory and the hand's
//! joint targets over time, planned from the object pose that vision reported (the guess),
//! never from the truth.
//!
//! The object stands on the table with its own +z axis up (the bundled objects and the YCB
//! scans are modelled that way). The grasp is the auto-grasp ([`crate::sim::grasp`]) planned
//! for the guess: the palm pose that puts the guessed object where the power-grasp placement
//! wants it, and the joints that close (towards which limit). The fingers close like a
//! current-limited hand: each closing joint's target moves to its closing limit over the
//! closing phase with its torque capped at [`super::PhysicsConfig::grip_torque_nm`], so each
//! phalanx presses on whatever it meets and the fingers wrap the object until it stops them;
//! the other joints (abduction) hold the open hand's values. Phases (durations in [`super::Phases`]):
//!
//! | scenario | phases |
//! |---|---|
//! | `acquire` | settle, approach (the open hand from the pre-grasp pose to the planned grasp pose), close, hold, lift 10 cm, hold |
//! | `pick-place-physics` | acquire's, then carry 20 cm, lower by the lift, open, retreat, rest |
//! | `slip` | acquire's, then carry; mid-carry the grip's effort limit ramps down until the object slides, then closes again ([`super::slip::SlipControl`]) |
//! | `drop` | acquire's, then carry 20 cm while rising 15 cm; mid-carry the fingers open, the object falls, the fingers close again on nothing |
//! | `hold` | acquire's, then the grip relaxes to a holding grip, a push on the held object for [`super::hold::PUSH_S`] (and its fade-out), hold ([`super::hold::HoldDisturbance`]) |
//!
//! The carry goes horizontally, away from the palm's side of the object (the arm pulls the
//! object back towards itself).

use glam::Vec3;

use super::config::Phases;
use super::hold::{PUSH_S, RELAX_S, RELEASE_S};
use crate::hand::HandModel;
use crate::pose::Pose;
use crate::sim::grasp::Grasp;
use crate::sim::scenario::Scenario;
use crate::{Error, Result};

/// The least height above the table of any link of the closing hand at the grasp pose, m.
pub const TABLE_CLEARANCE_M: f32 = 0.01;

/// Which joints of `grasp` close (their closing limit differs from the open hand).
fn closing_joints(grasp: &Grasp) -> Vec<bool> {
    grasp
        .closing_limit
        .iter()
        .zip(&grasp.layout.q_open)
        .map(|(limit, open)| (limit - open).abs() > 1e-6)
        .collect()
}

/// The grip targets of `grasp`: each closing joint at its closing limit, the others open.
fn grip_targets(grasp: &Grasp) -> Vec<f32> {
    grasp
        .closing_limit
        .iter()
        .zip(&grasp.layout.q_open)
        .zip(closing_joints(grasp))
        .map(|((&limit, &open), c)| if c { limit } else { open })
        .collect()
}

/// The lowest world height of any link vertex of `hand` with its palm at `palm` while the
/// joints blend from `from` to `to` (five samples).
fn lowest_point(hand: &HandModel, palm: &Pose, from: &[f32], to: &[f32]) -> Result<f32> {
    let mut lowest = f32::INFINITY;
    for k in 0..=4 {
        let s = k as f32 / 4.0;
        let q: Vec<f32> = from.iter().zip(to).map(|(a, b)| a + s * (b - a)).collect();
        let poses = hand.link_poses_world(palm, &q)?;
        for (link, pose) in hand.links.iter().zip(&poses) {
            if let Some(g) = &link.geometry {
                for p in &g.mesh.positions {
                    lowest = lowest.min(pose.transform_point(*p).z);
                }
            }
        }
    }
    Ok(lowest)
}

fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The start times of the phases, seconds from the start of the run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timeline {
    /// The palm starts to approach.
    pub approach: f32,
    /// The fingers start to close.
    pub close: f32,
    /// The fingers are closed (the grasp is commanded).
    pub closed: f32,
    /// The arm starts to lift.
    pub lift: f32,
    /// The lift ends.
    pub lifted: f32,
    /// The carry ends (pick-place-physics, slip, drop).
    pub carried: f32,
    /// The lowering ends (pick-place-physics).
    pub lowered: f32,
    /// The fingers are open (pick-place-physics).
    pub opened: f32,
    /// The retreat ends (pick-place-physics).
    pub retreated: f32,
    /// slip: the grip starts to weaken; drop: the fingers start to open (mid-carry); hold:
    /// the grip starts to relax (after acquire's last hold; the push follows).
    pub event: f32,
    /// The least run length that holds every phase, seconds.
    pub end: f32,
}

impl Timeline {
    /// The timeline of `scenario`.
    pub fn new(scenario: Scenario, p: &Phases) -> Timeline {
        let approach = p.settle_s;
        let close = approach + p.approach_s;
        let closed = close + p.close_s;
        let lift = closed + p.hold_s;
        let lifted = lift + p.lift_s;
        let carried = lifted + p.carry_s;
        let lowered = carried + p.lower_s;
        let opened = lowered + p.open_s;
        let retreated = opened + p.retreat_s;
        let event = match scenario {
            Scenario::Hold => lifted + p.hold_s,
            _ => lifted + 0.5 * p.carry_s,
        };
        let end = match scenario {
            Scenario::PickPlacePhysics => retreated + p.hold_s,
            Scenario::Slip => (event + p.slip_ramp_s + 2.0 * p.hold_s).max(carried),
            Scenario::Drop => (event + 2.0 * p.drop_open_s + p.hold_s).max(carried),
            Scenario::Hold => event + RELAX_S + PUSH_S + RELEASE_S + p.hold_s,
            _ => lifted + p.hold_s,
        };
        Timeline {
            approach,
            close,
            closed,
            lift,
            lifted,
            carried,
            lowered,
            opened,
            retreated,
            event,
            end,
        }
    }
}

/// The robot's command at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Command {
    /// Palm pose in the world.
    pub palm_world: Pose,
    /// Actuated joint targets (documented order).
    pub targets: Vec<f32>,
    /// Per actuated joint, the torque cap (N·m or N; `f32::INFINITY`: the joint's own limit).
    pub caps: Vec<f32>,
}

/// The plan of one run.
#[derive(Clone, Debug)]
pub struct Plan {
    scenario: Scenario,
    phases: Phases,
    /// When each phase starts.
    pub timeline: Timeline,
    /// The palm pose of the grasp planned for the guess, world.
    pub palm_grasp: Pose,
    /// The palm pose before the approach, world.
    pub palm_pre: Pose,
    /// The open hand (documented order).
    pub q_open: Vec<f32>,
    /// The planned contact configuration: every digit touching the guessed object.
    pub q_contact: Vec<f32>,
    /// The grip targets: each closing joint at its closing limit, the others open.
    pub q_grip: Vec<f32>,
    /// Which joints close.
    pub closing: Vec<bool>,
    /// Index of the grasp used among those given to [`Plan::new`].
    pub grasp: usize,
    grip_torque: f32,
    /// Horizontal unit direction of the carry, world.
    pub carry_dir: Vec3,
    /// The palm normal of the grasp, world (the palm only translates).
    pub normal_world: Vec3,
}

impl Plan {
    /// Plans `scenario` for the object guessed at `guess_world`, with `grasps` the
    /// auto-grasps planned for it in the palm frame (one of them is used: the one whose
    /// closing hand keeps clearest of the table) and `grip_torque` the closing joints' torque
    /// cap. If some link of the hand would come nearer the table than [`TABLE_CLEARANCE_M`]
    /// while it closes at the grasp pose (a thumb hanging below the palm), the grasp moves up
    /// by the difference: the hand takes the object higher.
    pub fn new(
        scenario: Scenario,
        phases: &Phases,
        hand: &HandModel,
        grasps: &[Grasp],
        guess_world: &Pose,
        grip_torque: f32,
    ) -> Result<Plan> {
        let mut best: Option<(usize, f32)> = None;
        for (i, grasp) in grasps.iter().enumerate() {
            let palm = *guess_world * grasp.object_in_palm.inverse();
            let lowest = lowest_point(hand, &palm, &grasp.layout.q_open, &grip_targets(grasp))?;
            if best.is_none_or(|(_, b)| lowest > b + 1e-4) {
                best = Some((i, lowest));
            }
        }
        let (chosen, lowest) =
            best.ok_or_else(|| Error::invalid("placement", "no grasp to plan"))?;
        let grasp = &grasps[chosen];
        let mut palm_grasp = *guess_world * grasp.object_in_palm.inverse();
        let normal_world = palm_grasp.rotation * grasp.layout.normal;
        let q_open = grasp.layout.q_open.clone();
        let closing = closing_joints(grasp);
        let q_grip = grip_targets(grasp);
        if lowest < TABLE_CLEARANCE_M {
            palm_grasp =
                Pose::from_translation(Vec3::Z * (TABLE_CLEARANCE_M - lowest)) * palm_grasp;
        }
        let palm_pre =
            Pose::from_translation(-phases.approach_distance_m * normal_world) * palm_grasp;
        let back = Vec3::new(-normal_world.x, -normal_world.y, 0.0);
        let carry_dir = if back.length() > 1e-3 {
            back.normalize()
        } else {
            Vec3::X
        };
        Ok(Plan {
            scenario,
            phases: phases.clone(),
            timeline: Timeline::new(scenario, phases),
            palm_grasp,
            palm_pre,
            q_open,
            q_contact: grasp.q.clone(),
            q_grip,
            closing,
            grip_torque,
            carry_dir,
            normal_world,
            grasp: chosen,
        })
    }

    fn blend(&self, from: &[f32], to: &[f32], s: f32) -> Vec<f32> {
        let s = smoothstep(s);
        from.iter().zip(to).map(|(a, b)| a + s * (b - a)).collect()
    }

    /// The arm's palm pose at `t`.
    pub fn palm_world(&self, t: f32) -> Pose {
        let tl = &self.timeline;
        let p = &self.phases;
        if t < tl.close {
            let s = smoothstep((t - tl.approach) / p.approach_s);
            let a = self.palm_pre.translation;
            let b = self.palm_grasp.translation;
            return Pose::new(self.palm_grasp.rotation, a + s * (b - a));
        }
        let up = Vec3::Z * p.lift_m * smoothstep((t - tl.lift) / p.lift_s);
        let mut shift = up;
        if !matches!(self.scenario, Scenario::Acquire | Scenario::Hold) {
            let s = smoothstep((t - tl.lifted) / p.carry_s);
            shift += self.carry_dir * p.carry_m * s;
            if self.scenario == Scenario::Drop {
                shift += Vec3::Z * p.drop_rise_m * s;
            }
        }
        if self.scenario == Scenario::PickPlacePhysics {
            shift -= Vec3::Z * p.lift_m * smoothstep((t - tl.carried) / p.lower_s);
            let normal = self.palm_grasp.translation - self.palm_pre.translation;
            shift -= normal * smoothstep((t - tl.opened) / p.retreat_s);
        }
        Pose::from_translation(shift) * self.palm_grasp
    }

    /// The joint targets at `t` (slip's weakening is a lower torque cap, see
    /// [`super::slip::SlipControl`]): from open to the grip over the closing phase.
    pub fn targets(&self, t: f32) -> Vec<f32> {
        let tl = &self.timeline;
        let mut q = self.blend(
            &self.q_open,
            &self.q_grip,
            (t - tl.close) / self.phases.close_s,
        );
        match self.scenario {
            Scenario::PickPlacePhysics if t >= tl.lowered => {
                q = self.blend(
                    &self.q_grip,
                    &self.q_open,
                    (t - tl.lowered) / self.phases.open_s,
                );
            }
            Scenario::Drop if t >= tl.event => {
                let d = self.phases.drop_open_s;
                q = if t < tl.event + d {
                    self.blend(&self.q_grip, &self.q_open, (t - tl.event) / d)
                } else {
                    self.blend(&self.q_open, &self.q_grip, (t - tl.event - d) / d)
                };
            }
            _ => {}
        }
        q
    }

    /// The torque caps with the closing joints capped at `grip` (N·m).
    pub fn caps(&self, grip: f32) -> Vec<f32> {
        self.closing
            .iter()
            .map(|&c| if c { grip } else { f32::INFINITY })
            .collect()
    }

    /// The closing joints' torque cap of the plan, N·m.
    pub fn grip_torque(&self) -> f32 {
        self.grip_torque
    }

    /// The command at `t` (the grip at its full torque).
    pub fn command(&self, t: f32) -> Command {
        Command {
            palm_world: self.palm_world(t),
            targets: self.targets(t),
            caps: self.caps(self.grip_torque),
        }
    }
}
