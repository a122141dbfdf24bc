//! The true trajectory of a scenario: object, palm, joints and tactile readings at every step.
//!
//! It does not depend on the measurement noise, so one truth serves all runs of a simulation
//! (runs differ in their joint bias, noise and tracker seed). A [`TruthPlan`] is computed once
//! (grasp, contact points, script); its steps are then produced one at a time, so a long run
//! never holds its whole trajectory ([`true_trajectory`] collects it for those who want it).
//! The physics scenarios ([`super::physics`]) simulate one truth per run, whole (rapier steps
//! far finer than the measurements, and the record is cached per configuration); it is then
//! streamed from memory by a recorded plan ([`TruthPlan::recorded`]).

use std::sync::Arc;

use super::config::SimConfig;
use super::grasp::{auto_grasp, Grasp, TOUCH_DISTANCE};
use super::ik::{contacts_from_pairs, follow_object, ContactPoint, DigitGrip, IkOptions};
use super::measure::tactile_readings;
use super::motion::{FingerMode, Script};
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

/// The truth of a whole run, collected ([`TruthPlan::collect`]).
#[derive(Clone, Debug)]
pub struct TrueTrajectory {
    /// The grasp the run starts from.
    pub grasp: Grasp,
    /// The contact points the IK keeps fixed on the object.
    pub contacts: Vec<ContactPoint>,
    /// Every step.
    pub steps: Vec<TrueStep>,
    /// First step without the object (grasp-failure; drop: the object has left the hand).
    pub removal_step: Option<usize>,
    /// The pose vision reported, the tracker's initial guess (physics scenarios; the scripted
    /// ones draw theirs per run from `--init-error-*`).
    pub vision_guess: Option<Pose>,
    /// The step from which the "attached to the palm" baseline moves the guess with the palm
    /// (physics scenarios: the closure of the grasp; scripted ones: 0).
    pub attach_step: usize,
    /// What the physics truth did and how well it was simulated (physics scenarios).
    pub physics: Option<super::physics::PhysicsFacts>,
}

/// Everything the truth of a scenario is computed from, once: the grasp, the contact points,
/// each digit's grip and the script. [`TruthPlan::steps`] then computes the steps one at a
/// time (IK state carried from one to the next), so a run of any length holds one step at a
/// time; the same plan always gives the same steps.
#[derive(Clone, Debug)]
pub struct TruthPlan {
    /// The grasp the run starts from.
    pub grasp: Grasp,
    /// The contact points the IK keeps fixed on the object.
    pub contacts: Vec<ContactPoint>,
    /// First step without the object (grasp-failure), known from the script.
    pub removal_step: Option<usize>,
    /// Steps of one run.
    pub len: usize,
    /// The pose vision reported, the tracker's initial guess (physics scenarios; the scripted
    /// ones draw theirs per run from `--init-error-*`).
    pub vision_guess: Option<Pose>,
    /// The step from which the "attached to the palm" baseline moves the guess with the palm
    /// (physics scenarios: the closure of the grasp; scripted ones: 0).
    pub attach_step: usize,
    /// What the physics truth did and how well it was simulated (physics scenarios).
    pub physics: Option<Arc<super::physics::PhysicsFacts>>,
    hand: Arc<HandModel>,
    scene: Arc<WeighScene>,
    /// What the steps are computed from (None: a recorded truth, always cached).
    scripted: Option<Arc<Scripted>>,
    /// The steps, when [`TruthPlan::cache`] kept them (always, for a recorded truth).
    cached: Option<Arc<Vec<TrueStep>>>,
}

/// What a scripted truth computes its steps from.
#[derive(Debug)]
struct Scripted {
    grips: Vec<DigitGrip>,
    script: Script,
    /// The measurement times ([`SimConfig::measurement_times`]).
    times: Vec<f32>,
    tactile_threshold_m: f32,
}

/// Computes the true trajectory of `config.scenario`, every step in memory
/// ([`TruthPlan::new`] then [`TruthPlan::collect`]).
pub fn true_trajectory(
    hand: &Arc<HandModel>,
    object: &ObjectModel,
    scene: &Arc<WeighScene>,
    config: &SimConfig,
) -> Result<TrueTrajectory> {
    let plan = TruthPlan::new(hand, object, scene, config)?;
    plan.trajectory()
}

impl TruthPlan {
    /// The auto-grasp, its contact points and grips, and the script of `config.scenario`.
    pub fn new(
        hand: &Arc<HandModel>,
        object: &ObjectModel,
        scene: &Arc<WeighScene>,
        config: &SimConfig,
    ) -> Result<TruthPlan> {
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
        let times = config.measurement_times();
        let len = times.len();
        let removal_step = (0..len).find(|&k| {
            matches!(
                script.state(times[k]).fingers,
                FingerMode::CloseOnNothing(_)
            )
        });
        Ok(TruthPlan {
            grasp,
            contacts,
            removal_step,
            len,
            vision_guess: None,
            attach_step: 0,
            physics: None,
            hand: hand.clone(),
            scene: scene.clone(),
            scripted: Some(Arc::new(Scripted {
                grips,
                script,
                times,
                tactile_threshold_m: config.tactile_threshold_m,
            })),
            cached: None,
        })
    }

    /// A truth computed whole (a physics simulation), streamed from memory.
    pub fn recorded(
        trajectory: TrueTrajectory,
        hand: &Arc<HandModel>,
        scene: &Arc<WeighScene>,
    ) -> TruthPlan {
        TruthPlan {
            grasp: trajectory.grasp,
            contacts: trajectory.contacts,
            removal_step: trajectory.removal_step,
            len: trajectory.steps.len(),
            vision_guess: trajectory.vision_guess,
            attach_step: trajectory.attach_step,
            physics: trajectory.physics.map(Arc::new),
            hand: hand.clone(),
            scene: scene.clone(),
            scripted: None,
            cached: Some(Arc::new(trajectory.steps)),
        }
    }

    /// The whole trajectory in memory.
    pub fn trajectory(&self) -> Result<TrueTrajectory> {
        Ok(TrueTrajectory {
            grasp: self.grasp.clone(),
            contacts: self.contacts.clone(),
            steps: self.collect()?,
            removal_step: self.removal_step,
            vision_guess: self.vision_guess,
            attach_step: self.attach_step,
            physics: self.physics.as_deref().cloned(),
        })
    }

    /// The steps held in memory ([`TruthPlan::cache`], or a recorded truth), if they are.
    pub fn cached_steps(&self) -> Option<&[TrueStep]> {
        self.cached.as_deref().map(|v| v.as_slice())
    }

    /// The steps, computed one at a time (or read from the cache).
    pub fn steps(&self) -> TruthSteps<'_> {
        TruthSteps {
            plan: self,
            probe: TruthProbe::new(self.scene.clone()),
            q: self.grasp.q.clone(),
            q_held: self.grasp.q.clone(),
            q_at_removal: None,
            k: 0,
        }
    }

    /// Every step in memory.
    pub fn collect(&self) -> Result<Vec<TrueStep>> {
        self.steps().collect()
    }

    /// Keeps every step in memory, so that later [`TruthPlan::steps`] read them instead of
    /// computing them again (for callers that replay one truth many times).
    pub fn cache(&mut self) -> Result<()> {
        if self.cached.is_none() {
            self.cached = Some(Arc::new(self.collect()?));
        }
        Ok(())
    }
}

/// The steps of a [`TruthPlan`], in order.
pub struct TruthSteps<'a> {
    plan: &'a TruthPlan,
    probe: TruthProbe,
    q: Vec<f32>,
    q_held: Vec<f32>,
    q_at_removal: Option<Vec<f32>>,
    k: usize,
}

impl Iterator for TruthSteps<'_> {
    type Item = Result<TrueStep>;

    fn next(&mut self) -> Option<Result<TrueStep>> {
        if self.k >= self.plan.len {
            return None;
        }
        let k = self.k;
        self.k += 1;
        if let Some(cached) = &self.plan.cached {
            return cached.get(k).cloned().map(Ok);
        }
        Some(self.compute(k))
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.plan.len - self.k;
        (left, Some(left))
    }
}

impl TruthSteps<'_> {
    /// Step `k`, from the IK state the previous steps left.
    fn compute(&mut self, k: usize) -> Result<TrueStep> {
        let plan = self.plan;
        let Some(scripted) = plan.scripted.as_deref() else {
            // A recorded plan is always cached; its steps are never computed.
            return Err(crate::Error::invalid(
                "truth",
                format!("a recorded truth has no step {k}"),
            ));
        };
        let (hand, scene) = (&*plan.hand, &*plan.scene);
        let ik = IkOptions {
            iterations: 10,
            damping: 1e-3,
            ..IkOptions::default()
        };
        let t = scripted.times[k];
        let state = scripted.script.state(t);
        let mut ik_residual = 0.0;
        let mut touch_error = 0.0;
        match state.fingers {
            FingerMode::FollowContacts => {
                for grip in &scripted.grips {
                    let followed = follow_object(
                        hand,
                        &mut self.probe,
                        &state.palm_world,
                        &state.object_world,
                        grip,
                        &mut self.q,
                        &ik,
                    )?;
                    ik_residual = f32::max(ik_residual, followed.slip);
                    touch_error = f32::max(touch_error, followed.touch);
                }
                self.q_held.clone_from(&self.q);
            }
            FingerMode::Blend(s) => {
                let layout = &plan.grasp.layout;
                for ((qj, open), held) in self.q.iter_mut().zip(&layout.q_open).zip(&self.q_held) {
                    *qj = open + s * (held - open);
                }
            }
            FingerMode::CloseOnNothing(elapsed) => {
                let q = &self.q;
                let start = self.q_at_removal.get_or_insert_with(|| q.clone()).clone();
                let travel = CLOSE_ON_NOTHING_SPEED * elapsed;
                for (j, qj) in self.q.iter_mut().enumerate() {
                    let target = plan.grasp.closing_limit[j];
                    let delta = (target - start[j]).clamp(-travel, travel);
                    *qj = start[j] + delta;
                }
            }
        }
        let poses = hand.link_poses_world(&state.palm_world, &self.q)?;
        let pairs = self.probe.pairs(&state.object_world, &poses)?;
        let tactile = tactile_readings(scene, pairs, scripted.tactile_threshold_m);
        let min_link_distance = scene
            .sets
            .iter()
            .zip(pairs)
            .filter(|(set, _)| set.kind == SetKind::Link)
            .map(|(_, p)| p.distance)
            .fold(scene.params.d_max, f32::min);
        Ok(TrueStep {
            t,
            palm_world: state.palm_world,
            object_world: state.object_world,
            q: self.q.clone(),
            tactile,
            held: state.held,
            evaluate: plan.removal_step.is_none_or(|r| k < r),
            min_link_distance,
            ik_residual,
            touch_error,
        })
    }
}
