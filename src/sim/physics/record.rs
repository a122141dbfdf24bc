//! Runs one physics scenario and records, at every measurement instant, what the world is:
//! the palm and object poses, the simulated joints, the object's contacts. The record
//! depends on the scenario, the physics settings, the measurement rate and the guess only,
//! not on the tactile sensors or the tracker, so one record serves every tracker run and
//! every sensor layout (see [`super::cache`]).

use std::time::Instant;

use super::config::PhysicsConfig;
use super::hold::{HoldDisturbance, HoldOutcome};
use super::plan::Plan;
use super::slip::SlipControl;
use super::world::{LinkContact, SimWorld};
use crate::hand::HandModel;
use crate::pose::Pose;
use crate::sim::scenario::Scenario;
use crate::Result;

/// The world at one measurement instant.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedStep {
    /// Time, seconds.
    pub t: f32,
    /// Palm pose, world.
    pub palm_world: Pose,
    /// Object pose, world.
    pub object_world: Pose,
    /// Simulated actuated joints (documented order).
    pub q: Vec<f32>,
    /// The joint targets commanded (documented order).
    pub targets: Vec<f32>,
    /// The object's contact points with the hand that carry force.
    pub contacts: Vec<LinkContact>,
    /// Normal force of the table on the object, N.
    pub table_force: f32,
    /// Object linear speed, m/s.
    pub speed: f32,
    /// Object angular speed, rad/s.
    pub angular_speed: f32,
    /// Deepest hand-object collider penetration, metres ([`SimWorld::penetrations`]).
    pub hand_penetration: f32,
    /// Deepest object-table penetration, metres.
    pub table_penetration: f32,
    /// Largest distance between a link's origin as simulated and as forward kinematics puts
    /// it from the palm pose and the joints of this step, metres (the joints are read right;
    /// a mimic joint's coupling is loose by this much).
    pub kinematic_error: f32,
}

/// One physics run.
#[derive(Clone, Debug, PartialEq)]
pub struct PhysicsRecord {
    /// Every measurement instant.
    pub steps: Vec<RecordedStep>,
    /// slip: when the object started to slide in the hand, seconds.
    pub slide_start: Option<f32>,
    /// slip: when the grip closed again, seconds.
    pub regrip_start: Option<f32>,
    /// slip: how far the object slid in the hand, metres.
    pub slid_m: f32,
    /// hold: what the push did.
    pub hold: Option<HoldOutcome>,
    /// Wall-clock seconds the physics took.
    pub wall_s: f64,
}

/// Simulates `plan` for `seconds` with measurements every `dt_measure` seconds, the object
/// starting at rest at `object_start`.
pub fn simulate(
    hand: &HandModel,
    world: &mut SimWorld,
    plan: &Plan,
    scenario: Scenario,
    config: &PhysicsConfig,
    steps: usize,
    dt_measure: f32,
) -> Result<PhysicsRecord> {
    let started = Instant::now();
    let dt = world.dt;
    let mut slip = (scenario == Scenario::Slip)
        .then(|| SlipControl::new(plan.timeline.event, &config.phases, plan.grip_torque()));
    let mut hold = (scenario == Scenario::Hold)
        .then(|| HoldDisturbance::new(plan.timeline.event, plan.grip_torque(), plan.normal_world));
    let mut physics_steps = 0u64;
    let mut out = Vec::with_capacity(steps);
    let mut pressed = PressedLinks::new(hand.links.len());
    for k in 0..steps {
        let t_measure = k as f32 * dt_measure;
        // Step the physics up to the measurement instant.
        while (physics_steps as f32) * dt < t_measure - 0.5 * dt {
            let t = physics_steps as f32 * dt;
            let command = plan.command(t);
            let caps = match (slip.as_mut(), hold.as_mut()) {
                (_, Some(push)) => plan.caps(push.grip_cap(t)),
                (Some(control), _) => {
                    let palm = world.hand.palm_world(&world.world);
                    let in_palm = palm
                        .inverse()
                        .transform_point(world.object_world().translation);
                    plan.caps(control.cap(t, in_palm))
                }
                (None, None) => command.caps,
            };
            let velocities: Vec<f32> = plan
                .targets(t + dt)
                .iter()
                .zip(&command.targets)
                .map(|(next, now)| (next - now) / dt)
                .collect();
            world
                .hand
                .set_targets(&mut world.world, &command.targets, &velocities, &caps);
            let next = plan.palm_world(t + dt);
            world.hand.drive_palm(&mut world.world, &next, dt);
            if let Some(push) = hold.as_mut() {
                push.apply(t, world);
            }
            world.step();
            pressed.note(&world.contacts().hand);
            physics_steps += 1;
        }
        let contacts = world.contacts();
        let (hand_penetration, table_penetration) = world.penetrations();
        let palm_world = world.hand.palm_world(&world.world);
        let q = clamp_to(hand, world.hand.joints(&world.world));
        let simulated = world.hand.link_poses_world(&world.world);
        let kinematic_error = hand
            .link_poses_world(&palm_world, &q)?
            .iter()
            .zip(&simulated)
            .map(|(a, b)| a.translation.distance(b.translation))
            .fold(0.0, f32::max);
        let (speed, angular_speed) = world.object_speed();
        out.push(RecordedStep {
            t: t_measure,
            palm_world,
            object_world: world.object_world(),
            q,
            targets: plan.targets(t_measure),
            contacts: pressed.take(contacts.hand),
            table_force: contacts.table_force,
            speed,
            angular_speed,
            hand_penetration,
            table_penetration,
            kinematic_error,
        });
    }
    Ok(PhysicsRecord {
        steps: out,
        slide_start: slip.as_ref().and_then(|s| s.slide_start),
        regrip_start: slip.as_ref().and_then(|s| s.regrip_start),
        slid_m: slip.as_ref().map_or(0.0, |s| s.slid_m),
        hold: hold.as_ref().map(HoldDisturbance::outcome),
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// The links that pressed on the object during one measurement interval: a link's contact
/// carries force in one physics step and none in the next now and then (its manifold point
/// changes while it keeps pressing), so the contacts of the interval's last step alone drop a
/// pressing finger for a measurement (a squeezed joint then reads as a free one that lags
/// its target by tens of degrees). A link pressing at some step of the interval keeps the
/// contacts of the last step it pressed.
struct PressedLinks {
    /// Per URDF link, its force-carrying contacts of the last physics step it had some.
    latest: Vec<Vec<LinkContact>>,
}

impl PressedLinks {
    fn new(links: usize) -> Self {
        Self {
            latest: vec![Vec::new(); links],
        }
    }

    /// Notes the contacts of one physics step.
    fn note(&mut self, contacts: &[LinkContact]) {
        let mut fresh = vec![false; self.latest.len()];
        for c in contacts.iter().filter(|c| c.force > 0.0) {
            if !fresh[c.link] {
                fresh[c.link] = true;
                self.latest[c.link].clear();
            }
            self.latest[c.link].push(*c);
        }
    }

    /// The interval's contacts: those of its last step that carry force, and for each link
    /// without one there, its latest of the interval; then a new interval starts.
    fn take(&mut self, last: Vec<LinkContact>) -> Vec<LinkContact> {
        let mut out: Vec<LinkContact> = last.into_iter().filter(|c| c.force > 0.0).collect();
        for (link, latest) in self.latest.iter_mut().enumerate() {
            if !out.iter().any(|c| c.link == link) {
                out.append(latest);
            }
            latest.clear();
        }
        out
    }
}

/// The simulated joints within their limits: the solver lets a joint press past its limit by
/// a hair, and a hand's encoder reports within its range.
fn clamp_to(hand: &HandModel, q: Vec<f32>) -> Vec<f32> {
    hand.clamp_to_limits(&q)
}
