//! The physics truth of one run: vision's guess of the standing object, the plan for it, the
//! simulation (or its cached record), and the record turned into the [`TrueTrajectory`] the
//! tracker runs are measured against.
//!
//! From the record: the true palm, object and joints of each step; tactile readings from the
//! contact graph (a sensor is active when a contact point pressing with at least
//! [`PhysicsConfig::tactile_force_n`] lies within [`PhysicsConfig::tactile_radius_m`] of its
//! patch); the object is held while some link presses on it; errors are evaluated until a
//! dropped object has left the hand (the removal step of the anomaly figures).

use std::sync::Arc;

use glam::{Quat, Vec3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use super::cache::{object_body_cached, record_key, TruthCache};
use super::config::PhysicsConfig;
use super::facts::{facts, links_moved_by, FactsInput, PhysicsFacts};
use super::fidelity::{FidelityMeter, FidelityStep};
use super::object_body::ObjectBody;
use super::plan::Plan;
use super::record::{simulate, PhysicsRecord};
use super::world::{LinkContact, SimWorld};
use crate::hand::HandModel;
use crate::object::ObjectModel;
use crate::pose::Pose;
use crate::sim::config::SimConfig;
use crate::sim::digits::principal_axes;
use crate::sim::grasp::{auto_grasp, Grasp};
use crate::sim::scenario::{PlacementOverride, Scenario};
use crate::sim::truth::TruthProbe;
use crate::sim::truth_run::{TrueStep, TrueTrajectory};
use crate::weigh::{SetKind, WeighScene};
use crate::Result;

/// Gap left under the standing object at the start, metres.
const TABLE_GAP: f32 = 1e-4;

/// What every run of a physics simulation shares: the object's collider and mass, where it
/// stands, and the grasp planned in the palm frame.
pub struct PhysicsScene {
    /// The object's physics description (shared between setups: [`object_body_cached`]).
    pub body: Arc<ObjectBody>,
    /// The object's true pose at the start: standing, +z up, centroid above the origin.
    pub start: Pose,
    /// The auto-grasps for the object in the palm frame (applied to each run's guess): the
    /// placement's, and the same turned 180° about the palm normal unless the placement is
    /// given (a hand whose open thumb hangs below the palm takes the object the other way
    /// up; [`Plan::new`] picks).
    pub grasps: Vec<Grasp>,
    /// The object's longest principal axis, object frame.
    pub long_axis: Vec3,
}

impl PhysicsScene {
    /// Builds the shared parts for `object` in `hand` (the scene the tracker weighs).
    pub fn new(
        hand: &HandModel,
        object: &ObjectModel,
        scene: &Arc<WeighScene>,
        config: &SimConfig,
    ) -> Result<PhysicsScene> {
        let body = object_body_cached(object, &config.physics)?;
        let min_z = object
            .mesh
            .positions
            .iter()
            .map(|p| p.z)
            .fold(f32::INFINITY, f32::min);
        let c = object.centroid;
        let start = Pose::from_translation(Vec3::new(-c.x, -c.y, TABLE_GAP - min_z));
        let mut probe = TruthProbe::new(scene.clone());
        let mut grasps = vec![auto_grasp(
            hand,
            object,
            &mut probe,
            Scenario::PowerGrasp,
            &config.placement,
        )?];
        if config.placement.object_in_palm.is_none() {
            let turned = PlacementOverride {
                yaw_deg: config.placement.yaw_deg + 180.0,
                ..config.placement.clone()
            };
            if let Ok(g) = auto_grasp(hand, object, &mut probe, Scenario::PowerGrasp, &turned) {
                grasps.push(g);
            }
        }
        let (_, axes, _) = principal_axes(&object.mesh.positions);
        Ok(PhysicsScene {
            body,
            start,
            grasps,
            long_axis: axes[2],
        })
    }
}

/// Vision's guess of run `seed`: the true start shifted horizontally by the vision error in a
/// direction drawn from the seed and turned about the vertical through the centroid by the
/// angular error, its sign drawn too.
pub fn vision_guess(start: &Pose, centroid: Vec3, config: &PhysicsConfig, seed: u64) -> Pose {
    let mut rng = StdRng::seed_from_u64(seed ^ 0x5eed_0f71_510e);
    let phi: f32 = rng.random_range(0.0..std::f32::consts::TAU);
    let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let shift = Vec3::new(phi.cos(), phi.sin(), 0.0) * (config.vision_error_mm * 1e-3);
    let turn = Quat::from_rotation_z(sign * config.vision_error_deg.to_radians());
    let c = start.transform_point(centroid);
    Pose::from_translation(shift) * Pose::new(turn, c - turn * c) * *start
}

/// The physics truth of the run with seed `seed` (the record cached in `cache`).
pub fn physics_trajectory(
    hand: &HandModel,
    object: &ObjectModel,
    scene: &Arc<WeighScene>,
    shared: &PhysicsScene,
    config: &SimConfig,
    seed: u64,
    cache: &TruthCache,
) -> Result<TrueTrajectory> {
    let physics = &config.physics;
    let guess = vision_guess(&shared.start, object.centroid, physics, seed);
    let plan = Plan::new(
        config.scenario,
        &physics.phases,
        hand,
        &shared.grasps,
        &guess,
        physics.grip_torque_nm,
    )?;
    let key = record_key(hand, object, config, seed);
    let (drawn, mass_factor) = physics.drawn(seed);
    let record = cache.get_or_simulate(&key, || {
        let mut world = SimWorld::new(
            hand,
            &shared.body,
            &shared.start,
            &plan.palm_pre,
            &plan.q_open,
            &drawn,
            mass_factor,
        )?;
        simulate(
            hand,
            &mut world,
            &plan,
            config.scenario,
            &drawn,
            config.steps(),
            config.dt(),
        )
    })?;
    let mut trajectory =
        build_trajectory(hand, object, scene, shared, config, &plan, guess, &record)?;
    if let Some(facts) = trajectory.physics.as_mut() {
        facts.object_mass_kg = shared.body.mass.mass() * mass_factor;
    }
    Ok(trajectory)
}

/// Whether a sensor patch (link frame) is pressed by one of `contacts`.
fn pressed(link: usize, patch: &[Vec3], contacts: &[LinkContact], force: f32, radius: f32) -> bool {
    contacts.iter().any(|c| {
        c.link == link
            && c.force >= force
            && patch
                .iter()
                .any(|p| p.distance_squared(c.point_link) <= radius * radius)
    })
}

/// Each sensor's reading (hand sensor order): pressed by one of `contacts`.
fn tactile_readings(
    hand: &HandModel,
    contacts: &[LinkContact],
    physics: &PhysicsConfig,
) -> Vec<(String, bool)> {
    hand.sensors
        .iter()
        .map(|sensor| {
            let on = pressed(
                sensor.link,
                &sensor.points,
                contacts,
                physics.tactile_force_n,
                physics.tactile_radius_m,
            );
            (sensor.name.clone(), on)
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn build_trajectory(
    hand: &HandModel,
    object: &ObjectModel,
    scene: &Arc<WeighScene>,
    shared: &PhysicsScene,
    config: &SimConfig,
    plan: &Plan,
    guess: Pose,
    record: &PhysicsRecord,
) -> Result<TrueTrajectory> {
    let physics = &config.physics;
    let mut probe = TruthProbe::new(scene.clone());
    let link_sets: Vec<usize> = scene
        .sets
        .iter()
        .enumerate()
        .filter(|(_, s)| s.kind == SetKind::Link)
        .map(|(i, _)| i)
        .collect();
    let mut clearance = Vec::with_capacity(record.steps.len());
    let mut steps = Vec::with_capacity(record.steps.len());
    let mut fidelity = FidelityMeter::new(hand, object, scene);
    for s in &record.steps {
        let poses = hand.link_poses_world(&s.palm_world, &s.q)?;
        // Every set's distances, the sensors' too: the fidelity meter checks the pads.
        let pairs = probe.pairs(&s.object_world, &poses)?;
        let min_link_distance = link_sets
            .iter()
            .map(|&i| pairs[i].distance)
            .fold(scene.params.d_max, f32::min);
        clearance.push(min_link_distance);
        let tactile = tactile_readings(hand, &s.contacts, physics);
        fidelity.step(&FidelityStep {
            object_world: &s.object_world,
            link_poses_world: &poses,
            pairs,
            tactile: &tactile,
            in_contact: !s.contacts.is_empty(),
        })?;
        let held = s
            .contacts
            .iter()
            .any(|c| c.force >= physics.tactile_force_n);
        steps.push(TrueStep {
            t: s.t,
            palm_world: s.palm_world,
            object_world: s.object_world,
            q: s.q.clone(),
            tactile,
            held,
            evaluate: true,
            min_link_distance,
            ik_residual: 0.0,
            touch_error: 0.0,
        });
    }
    let joint_links = links_moved_by(hand);
    let mut facts: PhysicsFacts = facts(
        record,
        &FactsInput {
            hand,
            scenario: config.scenario,
            timeline: &plan.timeline,
            centroid: object.centroid,
            long_axis: shared.long_axis,
            clearance: &clearance,
            joint_links: &joint_links,
        },
    );
    facts.fidelity = fidelity.finish();
    facts.object_mass_kg = shared.body.mass.mass();
    facts.object_parts = shared.body.parts;
    facts.vision_error_mm = physics.vision_error_mm;
    facts.vision_error_deg = physics.vision_error_deg;
    let removal_step = facts.events.left_hand;
    if let Some(r) = removal_step {
        for s in &mut steps[r..] {
            s.evaluate = false;
        }
    }
    let attach_step = record
        .steps
        .iter()
        .position(|s| s.t >= plan.timeline.closed)
        .unwrap_or(0);
    Ok(TrueTrajectory {
        grasp: shared.grasps[plan.grasp].clone(),
        contacts: Vec::new(),
        steps,
        removal_step,
        vision_guess: Some(guess),
        attach_step,
        physics: Some(facts),
    })
}
