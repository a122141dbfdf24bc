//! The true trajectory of a scenario: object, palm, joints and tactile readings at every step.
//!
//! It does not depend on the measurement noise, so it is computed once and shared by all runs
//! of a simulation (runs differ in their joint bias, noise and tracker seed).

use std::sync::Arc;

use super::grasp::{auto_grasp, Grasp, TOUCH_DISTANCE};
use super::ik::{contacts_from_pairs, follow_object, ContactPoint, DigitGrip, IkOptions};
use super::measure::tactile_readings;
use super::motion::{FingerMode, Script};
use super::scenario::SimConfig;
use super::truth::TruthProbe;
use crate::hand::HandModel;
use crate::object::ObjectModel;
use crate::pose::Pose;
use crate::weigh::{SetKind, WeighScene};
use crate::Result;

/// Closing speed of the fingers after the object is gone (grasp-failure), rad/s.
pub const CLOSE_ON_NOTHING_SPEED: f32 = 1.5;

/// One true step.
#[derive(Clone, Debug, PartialEq)]
pub struct TrueStep {
    /// Time, seconds.
    pub t: f32,
    /// Palm pose in the world.
    pub palm_world: Pose,
    /// Object pose in the world.
    pub object_world: Pose,
    /// True actuated joints.
    pub q: Vec<f32>,
    /// Tactile readings (sensor name, contact).
    pub tactile: Vec<(String, bool)>,
    /// The object is in the hand.
    pub held: bool,
    /// Errors are evaluated at this step (not after a grasp failure's removal).
    pub evaluate: bool,
    /// Smallest true link pair distance (negative: a link penetrates the true object), metres.
    pub min_link_distance: f32,
    /// Largest slip of a contact point from where it was on the object at this step, metres
    /// (0 when the fingers do not follow).
    pub ik_residual: f32,
    /// Largest |distance − grasp distance| of a phalanx that touched the object at the grasp
    /// (how far the IK let a wrapped phalanx leave or enter the surface), metres.
    pub touch_error: f32,
}

/// The truth of a whole run.
#[derive(Clone, Debug)]
pub struct TrueTrajectory {
    /// The grasp the run starts from.
    pub grasp: Grasp,
    /// The contact points the IK keeps fixed on the object.
    pub contacts: Vec<ContactPoint>,
    /// Every step.
    pub steps: Vec<TrueStep>,
    /// First step without the object (grasp-failure).
    pub removal_step: Option<usize>,
}

/// Computes the true trajectory of `config.scenario`.
pub fn true_trajectory(
    hand: &HandModel,
    object: &ObjectModel,
    scene: &Arc<WeighScene>,
    config: &SimConfig,
) -> Result<TrueTrajectory> {
    let mut probe = TruthProbe::new(scene.clone());
    let grasp = auto_grasp(hand, object, &mut probe, config.scenario, &config.placement)?;
    let grasp_poses = hand.link_poses_world(&Pose::IDENTITY, &grasp.q)?;
    let pairs = probe.pairs(&grasp.object_in_palm, &grasp_poses)?.to_vec();
    let contacts = contacts_from_pairs(
        scene,
        &pairs,
        &grasp_poses,
        &grasp.object_in_palm,
        TOUCH_DISTANCE,
    );
    // One IK problem per digit: a digit's joints move only its own links, so solving the
    // digits apart is exact, and a digit stuck at a joint limit cannot make the line search
    // reject the steps of the others.
    let grips: Vec<DigitGrip> = grasp
        .layout
        .digits
        .iter()
        .map(|d| {
            let own_sets = |touching: bool| -> Vec<(usize, f32)> {
                scene
                    .sets
                    .iter()
                    .enumerate()
                    .filter(|(i, set)| {
                        set.kind == SetKind::Link
                            && d.links.contains(&set.link)
                            && (pairs[*i].distance < TOUCH_DISTANCE) == touching
                    })
                    .map(|(i, _)| (i, pairs[i].distance.max(0.0)))
                    .collect()
            };
            DigitGrip {
                joints: d.joints.clone(),
                contacts: contacts
                    .iter()
                    .filter(|c| d.links.contains(&c.link))
                    .copied()
                    .collect(),
                touching: own_sets(true),
                clear: own_sets(false).into_iter().map(|(i, _)| i).collect(),
            }
        })
        .filter(|g| !g.contacts.is_empty())
        .collect();

    let script = Script::new(config, &grasp, object.centroid);
    let ik = IkOptions {
        iterations: 10,
        damping: 1e-3,
        ..IkOptions::default()
    };
    let link_sets: Vec<usize> = scene
        .sets
        .iter()
        .enumerate()
        .filter(|(_, s)| s.kind == SetKind::Link)
        .map(|(i, _)| i)
        .collect();
    let mut q = grasp.q.clone();
    let mut q_held = grasp.q.clone();
    let mut q_at_removal: Option<Vec<f32>> = None;
    let mut steps = Vec::with_capacity(config.steps());
    let mut removal_step = None;
    for k in 0..config.steps() {
        let t = k as f32 * config.dt();
        let state = script.state(t);
        let mut ik_residual = 0.0;
        let mut touch_error = 0.0;
        match state.fingers {
            FingerMode::FollowContacts => {
                for grip in &grips {
                    let followed = follow_object(
                        hand,
                        &mut probe,
                        &state.palm_world,
                        &state.object_world,
                        grip,
                        &mut q,
                        &ik,
                    )?;
                    ik_residual = f32::max(ik_residual, followed.slip);
                    touch_error = f32::max(touch_error, followed.touch);
                }
                q_held.clone_from(&q);
            }
            FingerMode::Blend(s) => {
                for ((qj, open), held) in q.iter_mut().zip(&grasp.layout.q_open).zip(&q_held) {
                    *qj = open + s * (held - open);
                }
            }
            FingerMode::CloseOnNothing(elapsed) => {
                let start = q_at_removal.get_or_insert_with(|| q.clone()).clone();
                let travel = CLOSE_ON_NOTHING_SPEED * elapsed;
                for (j, qj) in q.iter_mut().enumerate() {
                    let target = grasp.closing_limit[j];
                    let delta = (target - start[j]).clamp(-travel, travel);
                    *qj = start[j] + delta;
                }
                if removal_step.is_none() {
                    removal_step = Some(k);
                }
            }
        }
        let poses = hand.link_poses_world(&state.palm_world, &q)?;
        let pairs = probe.pairs(&state.object_world, &poses)?;
        let tactile = tactile_readings(scene, pairs, config.tactile_threshold_m);
        let min_link_distance = link_sets
            .iter()
            .map(|&i| pairs[i].distance)
            .fold(scene.params.d_max, f32::min);
        steps.push(TrueStep {
            t,
            palm_world: state.palm_world,
            object_world: state.object_world,
            q: q.clone(),
            tactile,
            held: state.held,
            evaluate: removal_step.is_none(),
            min_link_distance,
            ik_residual,
            touch_error,
        });
    }
    Ok(TrueTrajectory {
        grasp,
        contacts,
        steps,
        removal_step,
    })
}
